"""The Python package against the command line: the same numbers to the bit, the same errors.

Run by scripts/test.sh after `pip install ./python`; PRSVIZ_BIN names the CLI binary
(default target/debug/prsviz).
"""

import csv
import json
import math
import os
import re
import subprocess
import sys
import threading
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import prsviz

ROOT = Path(__file__).resolve().parents[2]
BIN = os.environ.get("PRSVIZ_BIN", str(ROOT / "target" / "debug" / "prsviz"))


def cli(*args, check=True):
    out = subprocess.run([BIN, *args], capture_output=True, text=True)
    if check:
        assert out.returncode == 0, out.stderr
    return out


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def bits(a):
    """The exact bits of a float64 array (so 0.0 and -0.0, and NaNs, are told apart or matched)."""
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def column(rows, k):
    return np.array([float(r[k]) if r[k] != "" else math.nan for r in rows])


def test_mechanism_fields_and_round_trip():
    m = prsviz.Mechanism.preset("paper")
    assert m.name == "paper"
    assert m.base_radius_m == 0.055 and m.platform_radius_m == 0.03536 and m.link_length_m == 0.04
    assert m.rail_inclination_deg == 90.0 and m.home_z_m == 0.084846
    assert (m.rail_min_m, m.rail_max_m) == (0.012, 0.2)
    assert m.platform_mass_kg == 0.08500249 and m.slider_mass_kg == 0.0009738
    assert m.platform_inertia_kgm2[2][2] == 5.314e-5 and m.link_inertia_kgm2[0][0] == 1.145e-6
    assert m.gravity_mps2.tolist() == [0.0, 0.0, -9.81] and m.actuator_stiffness_n_per_m is None
    assert m.platform_inertia_kgm2.shape == (3, 3) and m.platform_inertia_kgm2.dtype == np.float64
    again = prsviz.Mechanism.from_str(m.to_toml())
    assert again.to_toml() == m.to_toml()
    path = ROOT / "assets" / "mechanisms" / "paper-rails-75deg.toml"
    assert prsviz.Mechanism.from_toml(path).rail_inclination_deg == 75.0
    assert "paper-rails-75deg" in prsviz.Mechanism.presets()


def test_mechanism_compares_by_value_pickles_and_copies():
    import copy
    import pickle

    m = prsviz.Mechanism.preset("paper")
    same = prsviz.Mechanism.from_str(m.to_toml())
    other = m.with_fields({"geometry.rail_inclination_deg": 75.0})
    assert m == same and hash(m) == hash(same) and m != other and m != "paper"
    assert len({m, same, other}) == 2
    for again in (pickle.loads(pickle.dumps(m)), copy.deepcopy(m), copy.copy(m)):
        assert again == m and again.to_toml() == m.to_toml()
    # Pickled designs keep every bit, and still compute the same numbers.
    tilted = pickle.loads(pickle.dumps(other))
    assert tilted == other
    assert prsviz.pose(tilted, 0.1, 0.0)["ici1"] == prsviz.pose(other, 0.1, 0.0)["ici1"]
    # The repr shows every field, by its attribute name and as it round-trips; it is not a
    # call (Mechanism(...) is no constructor), but <prsviz.Mechanism ...> as Python writes an
    # object that is made another way (from_str, preset, with_fields).
    r = repr(other)
    assert r.startswith("<prsviz.Mechanism name=") and r.endswith(">"), r
    for name in [
        "name", "base_radius_m", "platform_radius_m", "link_length_m", "rail_inclination_deg",
        "home_z_m", "rail_min_m", "rail_max_m", "platform_mass_kg", "platform_inertia_kgm2",
        "link_mass_kg", "link_inertia_kgm2", "slider_mass_kg", "actuator_stiffness_n_per_m",
        "gravity_mps2",
    ]:
        assert f"{name}=" in r, (name, r)
    assert "rail_inclination_deg=75.0" in r and f"home_z_m={other.home_z_m!r}" in r
    assert "platform_inertia_kgm2=[2.838e-05, 2.838e-05, 5.314e-05]".replace("e-05", "e-5") in r


def _sweep_in_child(_):
    m = prsviz.Mechanism.preset("paper")
    return prsviz.sweep(m, [0.0, 0.1], [0.0, 0.2])["ici1"].tolist()


def test_fork_after_a_call_in_the_parent_works():
    import multiprocessing

    # The parent's pool is started (and its threads busy once); forked children must still
    # compute, and get the parent's numbers.
    m = prsviz.Mechanism.preset("paper")
    expected = prsviz.sweep(m, [0.0, 0.1], [0.0, 0.2])["ici1"].tolist()
    ctx = multiprocessing.get_context("fork")
    with ctx.Pool(2) as pool:
        result = pool.map_async(_sweep_in_child, range(4))
        got = result.get(timeout=60)
    assert got == [expected] * 4


def test_ctrl_c_stops_a_long_call_with_keyboard_interrupt():
    import signal

    m = prsviz.Mechanism.preset("paper")
    # A built machine's sweep computes every pose's exact clearance (about 2 µs a pose).
    built = prsviz.Mechanism.preset("paper-built")
    tilts = np.linspace(-0.5, 0.5, 800)

    def interrupt_soon():
        time.sleep(0.5)
        os.kill(os.getpid(), signal.SIGINT)

    # An hour of simulated time, and 2.6 million poses of a built machine, each take seconds
    # here even with the core optimised: the interrupt lands inside the call, which must end
    # with KeyboardInterrupt (never a PanicException) long before it would have finished.
    for call in [
        lambda: prsviz.simulate(m, control="pd", kp=2000, kd=4, duration=3600, samples=2),
        lambda: prsviz.sweep(built, tilts, tilts, [0.08, 0.0825, 0.085, 0.0875]),
    ]:
        threading.Thread(target=interrupt_soon).start()
        started = time.monotonic()
        with pytest.raises(KeyboardInterrupt):
            call()
        assert time.monotonic() - started < 20
    # The package goes on working afterwards.
    assert prsviz.simulate(m, control="pd", kp=2000, kd=4, duration=0.01)["t"][-1] == 0.01


# Each key of `pose` and where the CLI's JSON has it: the same numbers, in the sweep's names.
POSE_KEYS_IN_JSON = {
    "alpha": "alpha_rad", "beta": "beta_rad", "z": "z_m", "x": "x_m", "y": "y_m",
    "gamma": "gamma_rad", "ici1": ("ici", 0), "ici2": ("ici", 1), "ici3": ("ici", 2),
    "m1": ("dominance_kg", 0), "m2": ("dominance_kg", 1), "m3": ("dominance_kg", 2),
    "detJ": "det_j", "beyond_singularity": "beyond_singularity",
    "near_singular": "near_singular", "ici_valid": "ici_valid",
    "dominance_fails": "dominance_fails", "delta": "delta",
    "slider_heights_m": "slider_heights_m", "link_angles_rad": "link_angles_rad",
    "platform_points_m": "platform_points_m", "sliders_m": "sliders_m", "J": "jacobian",
    "M": "mass_matrix", "M_g": "joint_mass_matrix", "G": "gravity",
    "static_forces_n": "static_forces_n",
    "stiffness_n_per_m": ("natural_modes", "stiffness_n_per_m"),
    "frequencies_hz": ("natural_modes", "frequencies_hz"),
    "omega_rad_s": ("natural_modes", "omega_rad_s"),
    "mode_shapes": ("natural_modes", "mode_shapes"),
}


def json_value(theirs, where):
    if isinstance(where, str):
        return theirs[where]
    outer, inner = where
    return theirs[outer][inner]


def test_pose_is_the_cli_json_in_the_sweeps_names():
    m = prsviz.Mechanism.preset("paper-rails-75deg")
    ours = prsviz.pose(m, 0.1, -0.05, 0.088, stiffness=2e5)
    theirs = json.loads(cli("pose", "--preset", "paper-rails-75deg", "--alpha", "0.1",
                            "--beta=-0.05", "--z", "0.088", "--stiffness", "2e5", "--json").stdout)
    assert set(ours) == set(POSE_KEYS_IN_JSON) | {"reachable"}
    assert ours["reachable"] is True
    for key, where in POSE_KEYS_IN_JSON.items():
        expected = np.array(json_value(theirs, where))
        got = ours[key]
        assert np.shape(got) == expected.shape, key
        if expected.dtype == np.bool_:
            assert np.array_equal(got, expected), key
        else:
            assert np.array_equal(bits(got), bits(expected)), key
    assert ours["J"].shape == ours["M"].shape == ours["M_g"].shape == (3, 3)
    assert isinstance(ours["detJ"], float) and isinstance(ours["near_singular"], bool)
    # Without a stiffness (and none in the mechanism) there are no modes.
    assert "frequencies_hz" not in prsviz.pose(m, 0.1, -0.05)
    # M_g = J^-T M J^-1, from the returned matrices.
    j_inv = np.linalg.inv(ours["J"])
    assert np.allclose(j_inv.T @ ours["M"] @ j_inv, ours["M_g"], rtol=1e-12, atol=0)


def test_pose_takes_arrays_that_broadcast():
    m = prsviz.Mechanism.preset("paper")
    a = np.linspace(-0.3, 0.3, 5)[:, None]
    b = np.array([-0.2, 0.0, 0.1, 1.4])
    out = prsviz.pose(m, a, b, stiffness=[2e4, 3e4, 4e4])
    assert out["ici1"].shape == (5, 4) and out["reachable"].dtype == np.bool_
    assert out["J"].shape == (5, 4, 3, 3) and out["slider_heights_m"].shape == (5, 4, 3)
    assert out["mode_shapes"].shape == (5, 4, 3, 3) and out["dominance_fails"].shape == (5, 4, 3)
    # Every pose is the one-pose call's, to the bit; one that cannot be taken is NaN there.
    for i in range(5):
        for j in range(4):
            try:
                one = prsviz.pose(m, a[i, 0], b[j], stiffness=[2e4, 3e4, 4e4])
            except prsviz.PoseError:
                assert not out["reachable"][i, j]
                assert np.isnan(out["ici1"][i, j]) and np.isnan(out["M_g"][i, j]).all()
                assert out["alpha"][i, j] == a[i, 0] and out["beta"][i, j] == b[j]
                continue
            for key, v in one.items():
                assert np.array_equal(bits(out[key][i, j]) if out[key].dtype != np.bool_
                                      else out[key][i, j],
                                      bits(v) if out[key].dtype != np.bool_ else v), key
    assert (~out["reachable"][:, 3]).all() and out["reachable"][:, :3].all()
    # The sweep's numbers at the same poses: the kernel and the reference analysis agree.
    s = prsviz.sweep(m, a[:, 0], b[:3], matrices=True)
    assert np.allclose(s["ici1"], out["ici1"][:, :3], rtol=1e-11, atol=0)
    for key in ["J", "M", "M_g"]:
        assert np.array_equal(bits(s[key]), bits(out[key][:, :3])), key
    with pytest.raises(ValueError, match="broadcast"):
        prsviz.pose(m, np.zeros(3), np.zeros(4))
    with pytest.raises(ValueError, match="poses held in memory"):
        prsviz.pose(m, np.zeros(10**5)[:, None], np.zeros(10**3))


def test_pose_reports_a_built_machines_limits():
    """paper-built sets joint ranges and a drive force (docs/real-machine.md): pose gives each
    joint's angle and the limit that binds under the CLI JSON's keys; `reachable` is false
    where a joint is beyond its range; over a grid, `limited_by` is an array of str."""
    m = prsviz.Mechanism.preset("paper-built")
    ours = prsviz.pose(m, 0.61, 0.0)
    theirs = json.loads(cli("pose", "--preset", "paper-built", "--alpha", "0.61",
                            "--json").stdout)
    keys = [f"{j}{i}_deg" for j in ("spherical", "revolute") for i in (1, 2, 3)]
    for key in keys:
        assert np.array_equal(bits(ours[key]), bits(np.array(theirs[key]))), key
    assert ours["limited_by"] == theirs["limited_by"] == "spherical2"
    assert ours["reachable"] is False and theirs["reachable"] is False
    assert ours["spherical2_deg"] > 30.0
    # Its [shapes]: the smallest clearance between parts and the pair that leaves it.
    assert np.array_equal(bits(ours["clearance_m"]), bits(theirs["clearance_m"]))
    assert ours["closest_pair"] == theirs["closest_pair"] != ""
    assert 0.0 < ours["clearance_m"] < 0.004
    # The paper's mechanism sets no limits: no such keys.
    assert "limited_by" not in prsviz.pose(prsviz.Mechanism.preset("paper"), 0.61, 0.0)
    grid = prsviz.pose(m, np.linspace(-0.6, 0.6, 5)[:, None], np.zeros(3))
    assert grid["limited_by"].shape == (5, 3) and grid["limited_by"].dtype.kind == "U"
    assert grid["limited_by"][2, 0] == "" and grid["reachable"][2, 0]
    assert set(grid["limited_by"].ravel()) <= {"", "spherical1", "spherical2", "spherical3",
                                               "revolute1", "revolute2", "revolute3",
                                               "force1", "force2", "force3"}
    # The sweep over the same grid: the same angles and names, as arrays shaped like it.
    sw = prsviz.sweep(m, np.linspace(-0.6, 0.6, 5), np.zeros(3))
    assert sw["limited_by"].shape == (5, 3)
    assert (sw["limited_by"] == grid["limited_by"]).all()
    assert np.array_equal(sw["reachable"], grid["reachable"])
    reached = grid["reachable"]
    for key in keys + ["clearance_m"]:
        assert np.array_equal(bits(sw[key][reached]), bits(grid[key][reached])), key
    assert "limited_by" not in prsviz.sweep(prsviz.Mechanism.preset("paper"), 0.1, 0.0)
    # A joint that binds makes the pose unreachable; a free pose of this grid is reachable.
    for reachable, limit in zip(grid["reachable"].ravel(), grid["limited_by"].ravel()):
        assert reachable == (not limit.startswith(("spherical", "revolute"))), limit


def test_signatures_show_their_defaults():
    import inspect
    for f in [prsviz.pose, prsviz.export, prsviz.sweep, prsviz.render, prsviz.design_indices,
              prsviz.simulate, prsviz.mjcf]:
        assert "Ellipsis" not in str(inspect.signature(f)), f.__name__
    assert inspect.signature(prsviz.render).parameters["size"].default == (1280, 720)


@pytest.mark.parametrize("trajectory", ["paper-eq23", "tilt-circle"])
def test_export_is_the_cli_csv_to_the_bit(tmp_path, trajectory):
    m = prsviz.Mechanism.preset("paper")
    ours = prsviz.export(m, trajectory, 201)
    out = tmp_path / "e.csv"
    cli("export", "--trajectory", trajectory, "--samples", "201", "--out", str(out))
    header, rows = read_csv(out)
    assert list(ours) == header
    for k, name in enumerate(header):
        assert np.array_equal(bits(ours[name]), bits(column(rows, k))), name


def test_export_of_a_built_machine_has_its_limits_columns(tmp_path):
    """paper-built's export goes on with the sweep's limits' columns (docs/real-machine.md):
    the same names and values as the CLI's CSV, to the bit, `limited_by` an array of str."""
    m = prsviz.Mechanism.preset("paper-built")
    ours = prsviz.export(m, "paper-eq23", 31)
    out = tmp_path / "e.csv"
    cli("export", "--preset", "paper-built", "--trajectory", "paper-eq23", "--samples", "31",
        "--out", str(out))
    with open(out, newline="") as f:
        table = list(csv.reader(f))
    header, rows = table[0], table[1:]
    assert list(ours) == header and header[-2:] == ["clearance_m", "limited_by"]
    for k, name in enumerate(header[:-1]):
        assert np.array_equal(bits(ours[name]), bits(np.array([float(r[k]) for r in rows]))), name
    assert ours["limited_by"].dtype.kind == "U"
    assert list(ours["limited_by"]) == [r[-1] for r in rows] == [""] * 31
    assert (ours["clearance_m"] > 0.001).all()


def test_trajectory_warnings_are_python_warnings_with_the_cli_text():
    # edge-sweep passes where M_2 and M_3 <= 0: the CLI prints two `warning:` lines, Python
    # issues the same two texts as TrajectoryWarning (a UserWarning), and the result comes back.
    m = prsviz.Mechanism.preset("paper")
    out = subprocess.run(
        [BIN, "check", "edge-sweep"], capture_output=True, text=True, check=True
    ).stdout
    expected = [
        "trajectory `edge-sweep`: " + line[len("warning: ") :]
        for line in out.splitlines()
        if line.startswith("warning: ")
    ]
    assert len(expected) == 2
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        columns = prsviz.export(m, "edge-sweep", 101)
        prsviz.simulate(m, "edge-sweep", control="pd", kp=2000, kd=4, duration=0.01)
    assert issubclass(prsviz.TrajectoryWarning, UserWarning)
    got = [str(w.message) for w in caught if w.category is prsviz.TrajectoryWarning]
    assert got == expected + expected
    assert len(columns["t"]) == 101
    # As errors, they stop the call before it computes anything.
    with warnings.catch_warnings():
        warnings.simplefilter("error", prsviz.TrajectoryWarning)
        with pytest.raises(prsviz.TrajectoryWarning, match="M_2"):
            prsviz.export(m, "edge-sweep", 101)
    # A trajectory without problems warns of nothing.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        prsviz.export(m, "tilt-circle", 11)
    assert [w for w in caught if w.category is prsviz.TrajectoryWarning] == []


def test_export_takes_a_path_and_toml_text(tmp_path):
    m = prsviz.Mechanism.preset("paper")
    text = 'duration = 1.0\nalpha = "0.1*t"\nbeta = 0.0\nz = 0.084846\n'
    path = tmp_path / "t.toml"
    path.write_text(text)
    a = prsviz.export(m, text, 11)
    b = prsviz.export(m, str(path), 11)
    for name in a:
        assert np.array_equal(bits(a[name]), bits(b[name])), name


@pytest.mark.parametrize("preset,z", [("paper", "0.070:0.100:3"), ("paper-rails-75deg", "0.080:0.092:3")])
def test_sweep_is_the_cli_csv_to_the_bit(tmp_path, preset, z):
    out = tmp_path / "s.csv"
    cli("sweep", "--preset", preset, "--alpha=-45deg:45deg:37", "--beta=-45deg:45deg:31",
        "--z", z, "--out", str(out))
    header, rows = read_csv(out)
    alphas = list(dict.fromkeys(float(r[0]) for r in rows))
    betas = list(dict.fromkeys(float(r[1]) for r in rows))
    zs = list(dict.fromkeys(float(r[2]) for r in rows))
    assert (len(alphas), len(betas), len(zs)) == (37, 31, 3)
    m = prsviz.Mechanism.preset(preset)
    ours = prsviz.sweep(m, np.array(alphas), np.array(betas), np.array(zs))
    assert list(ours) == header
    for k, name in enumerate(header):
        # Shaped as the grid; raveled, in the CSV's row order.
        assert ours[name].shape == (37, 31, 3), name
        flat = ours[name].ravel()
        if name in ("reachable", "beyond_singularity"):
            theirs = np.array([r[k] == "true" for r in rows])
            assert ours[name].dtype == np.bool_
            assert np.array_equal(flat, theirs), name
        else:
            assert np.array_equal(bits(flat), bits(column(rows, k))), name
    # Some poses are unreachable at ±45°: the empty fields are NaN.
    assert (~ours["reachable"]).any() and np.isnan(ours["ici1"][~ours["reachable"]]).all()


def test_sweep_takes_floats_and_lists():
    m = prsviz.Mechanism.preset("paper")
    one = prsviz.sweep(m, 0.1, [0.0, 0.05])
    assert one["ici1"].shape == (2,) and (one["z"] == m.home_z_m).all()
    # An axis given as an array is a dimension (alpha, beta, z in that order, indexing "ij");
    # one given as a float, or z left out, is none.
    a, b, z = np.array([-0.1, 0.0, 0.1]), np.array([-0.2, 0.0, 0.1, 0.2]), np.array([0.08, 0.09])
    assert prsviz.sweep(m, a, b)["ici1"].shape == (3, 4)
    full = prsviz.sweep(m, a, b, z)
    assert full["ici1"].shape == (3, 4, 2) and full["reachable"].shape == (3, 4, 2)
    i, j, k = np.meshgrid(range(3), range(4), range(2), indexing="ij")
    assert (full["alpha"] == a[i]).all() and (full["beta"] == b[j]).all()
    assert (full["z"] == z[k]).all()
    assert prsviz.sweep(m, 0.1, b, z)["ici1"].shape == (4, 2)
    assert prsviz.sweep(m, 0.1, 0.0)["ici1"].shape == ()
    # Each pose is the same wherever the grid puts it.
    assert np.array_equal(full["ici2"][1, 2, 0], prsviz.sweep(m, 0.0, 0.1, 0.08)["ici2"])


def test_design_indices_are_the_cli_evaluate():
    m = prsviz.Mechanism.preset("paper")
    ours = prsviz.design_indices(m)
    theirs = json.loads(cli("design", "evaluate", "--json").stdout)
    for name in ["ici_mean", "ici_max", "dominance_min_kg", "detj_min_m2", "usable_fraction",
                 "rho_mean", "cond_mean"]:
        assert ours[name] == theirs[name], name
    assert ours["cells"] == theirs["cells"]
    assert ours["crosstalk_max_m"] is None
    region = ("--alpha", "-5deg:5deg:3", "--beta", "-5deg:5deg:3")
    ours = prsviz.design_indices(m, (math.radians(-5), math.radians(5), 3),
                                 (math.radians(-5), math.radians(5), 3), crosstalk=True, kd=8.0)
    theirs = json.loads(cli("design", "evaluate", "--json", "--crosstalk-kd", "8", *region).stdout)
    for name in ["crosstalk_mean_m", "crosstalk_max_m"]:
        assert ours[name] == theirs[name] and ours[name] > 0, name
    with pytest.raises(ValueError, match="crosstalk=True"):
        prsviz.design_indices(m, kp=1000.0)


def test_with_fields_is_the_design_sweep(tmp_path):
    # Each design of a CLI design sweep, made in Python by with_fields, has the sweep's indices.
    out = tmp_path / "d.csv"
    cli("design", "sweep", "--vary", "geometry.rail_inclination_deg=60:90:3",
        "--vary", "link.mass_kg=0.002:0.004:2", "--out", str(out))
    header, rows = read_csv(out)
    base = prsviz.Mechanism.preset("paper")
    assert "geometry.rail_inclination_deg" in prsviz.Mechanism.design_fields()
    for r in rows:
        m = base.with_fields({header[0]: float(r[0]), header[1]: float(r[1])})
        assert (m.rail_inclination_deg, m.link_mass_kg) == (float(r[0]), float(r[1]))
        ours = prsviz.design_indices(m)
        for k, name in enumerate(header[2:-1], start=2):
            # The crosstalk columns are empty unless the sweep asks for them, as ours are None.
            assert ours[name] == (float(r[k]) if r[k] else None), name
    # The home height follows θ so the sliders keep their home travel: as the shipped preset.
    tilted = base.with_fields({"geometry.rail_inclination_deg": 75.0})
    assert tilted.home_z_m != base.home_z_m
    h_home = prsviz.pose(tilted, 0.0, 0.0)["slider_heights_m"]
    assert max(abs(h - prsviz.pose(base, 0.0, 0.0)["slider_heights_m"][0]) for h in h_home) < 1e-12
    assert base.home_z_m == 0.084846  # unchanged: with_fields makes a new design
    with pytest.raises(ValueError, match="unknown field `geometry.radius`"):
        base.with_fields({"geometry.radius": 0.05})
    with pytest.raises(ValueError, match="link_length_m"):
        base.with_fields({"geometry.link_length_m": -0.04})
    with pytest.raises(TypeError, match="link.mass_kg"):
        base.with_fields({"link.mass_kg": "heavy"})


def test_mjcf_is_the_cli_file_and_loads_in_mujoco(tmp_path):
    m = prsviz.Mechanism.preset("paper-rails-75deg")
    out = tmp_path / "m.xml"
    cli("mjcf", "--preset", "paper-rails-75deg", "--timestep", "0.0002", "--out", str(out))
    text = prsviz.mjcf(m, timestep=0.0002)
    assert text == out.read_text()
    assert prsviz.mjcf(m) == prsviz.mjcf(m, 1e-4)
    with pytest.raises(ValueError, match="timestep"):
        prsviz.mjcf(m, timestep=0.0)
    mujoco = pytest.importorskip("mujoco")
    model = mujoco.MjModel.from_xml_string(text)
    # The platform's free joint (7) and per leg a slide and a hinge; three connect constraints.
    assert (model.nq, model.nu, model.neq) == (13, 3, 3)
    assert model.opt.timestep == 0.0002


def cli_error(*args):
    out = cli(*args, check=False)
    assert out.returncode == 1, out
    return out.stderr.strip().removeprefix("error: ")


def test_errors_are_python_exceptions_with_the_cli_messages(tmp_path):
    m = prsviz.Mechanism.preset("paper")
    with pytest.raises(prsviz.PoseError) as e:
        prsviz.pose(m, 1.4, 0.0)
    assert str(e.value) == cli_error("pose", "--alpha", "1.4")
    assert isinstance(e.value, ValueError)
    with pytest.raises(FileNotFoundError) as e:
        prsviz.Mechanism.from_toml(tmp_path / "missing.toml")
    assert str(e.value) == cli_error("pose", "--mechanism", str(tmp_path / "missing.toml"))
    bad = tmp_path / "bad.toml"
    bad.write_text((ROOT / "assets" / "mechanisms" / "paper.toml").read_text()
                   .replace("mass_kg = 0.002705", "mass_kg = -1"))
    with pytest.raises(ValueError) as e:
        prsviz.Mechanism.from_toml(bad)
    assert str(e.value) == cli_error("pose", "--mechanism", str(bad))
    assert "link.mass_kg" in str(e.value)
    with pytest.raises(ValueError) as e:
        prsviz.Mechanism.preset("nope")
    assert str(e.value) == cli_error("pose", "--preset", "nope")
    with pytest.raises(ValueError):
        prsviz.export(m, "nope")
    with pytest.raises(FileNotFoundError):
        prsviz.export(m, str(tmp_path / "missing.toml"))
    leaving = 'duration = 3\nalpha = "-deg(8*t^2)"\nbeta = 0\nz = 0.084846\n'
    with pytest.raises(prsviz.PoseError) as e:
        prsviz.export(m, leaving)
    assert "cannot be used" in str(e.value)
    for samples in [0, -5]:
        with pytest.raises(ValueError, match="samples"):
            prsviz.export(m, "paper-eq23", samples)
    with pytest.raises(ValueError, match="samples"):
        prsviz.export(m, "paper-eq23", 10**12)
    with pytest.raises(ValueError):
        prsviz.sweep(m, float("nan"), 0.0)
    with pytest.raises(ValueError):
        prsviz.sweep(m, np.zeros((2, 2)), 0.0)
    with pytest.raises(ValueError):
        prsviz.render(m, 0.0, 0.0, size=(4, 4))
    with pytest.raises(prsviz.PoseError):
        prsviz.render(m, 1.4, 0.0)


@pytest.mark.skipif(os.environ.get("PRSVIZ_SKIP_GPU_TESTS") == "1", reason="no GPU adapter")
def test_render_returns_an_image_that_is_not_blank():
    m = prsviz.Mechanism.preset("paper")
    img = prsviz.render(m, 0.15, -0.1, size=(320, 180), azimuth=60.0)
    assert img.shape == (180, 320, 4) and img.dtype == np.uint8
    assert (img[:, :, 3] == 255).all()
    colours = np.unique(img[:, :, :3].reshape(-1, 3), axis=0)
    assert len(colours) > 200, len(colours)
    assert img[:, :, :3].std() > 10
    # A different pose is a different picture.
    other = prsviz.render(m, -0.15, 0.1, size=(320, 180), azimuth=60.0)
    assert (other != img).any()


def test_the_gil_is_released_while_rust_sweeps():
    m = prsviz.Mechanism.preset("paper-rails-75deg")
    grid = np.linspace(-0.6, 0.6, 301)
    in_call = threading.Event()
    done = threading.Event()

    def work():
        in_call.set()
        prsviz.sweep(m, grid, grid, np.linspace(0.08, 0.09, 8))
        in_call.clear()
        done.set()

    t = threading.Thread(target=work)
    t.start()
    # Ticks of the main thread while the sweep is in Rust. With the GIL held there, the main
    # thread could run at most around the call's entry and exit (a tick or two, whatever the
    # machine's speed); released, it ticks all along (hundreds in the 0.7 M-pose sweep).
    ticks_in_call = 0
    while not done.is_set():
        if in_call.is_set():
            ticks_in_call += 1
        time.sleep(0.001)
    t.join()
    assert ticks_in_call >= 20, ticks_in_call


SIMULATIONS = [
    # Open loop over the first second of paper-eq23 (before rounding grows: docs/simulation.md).
    (dict(trajectory="paper-eq23", duration=1.0, samples=101),
     ["--trajectory", "paper-eq23", "--duration", "1", "--samples", "101"]),
    # PD tracking with per-slider gains and gravity feedforward, on inclined rails.
    (dict(trajectory="tilt-circle", control="pd", kp=[1e4, 2e4, 3e4], kd=40.0,
          feedforward="gravity", duration=0.5, samples=51),
     ["--trajectory", "tilt-circle", "--control", "pd", "--kp", "1e4,2e4,3e4", "--kd", "40",
      "--feedforward", "gravity", "--duration", "0.5", "--samples", "51"]),
    # A held pose, a set-point step given both ways, and a wrench.
    (dict(alpha=0.1, beta=-0.05, control="pd", kp=2e4, kd=50.0,
          steps=[(2, 0.001, 0.05), "3=-0.5mm@0.1"], wrench=(0.1, 0.0, -0.5, 0.0, 0.001, 0.0),
          duration=0.2, samples=201),
     ["--alpha", "0.1", "--beta=-0.05", "--control", "pd", "--kp", "2e4", "--kd", "50",
      "--step", "2=1mm@0.05", "--step", "3=-0.5mm@0.1", "--wrench=0.1,0,-0.5,0,0.001,0",
      "--duration", "0.2", "--samples", "201"]),
]


@pytest.mark.parametrize("kwargs,args", SIMULATIONS)
def test_simulate_is_the_cli_csv_to_the_bit(tmp_path, kwargs, args):
    preset = "paper-rails-75deg" if kwargs.get("trajectory") == "tilt-circle" else "paper"
    m = prsviz.Mechanism.preset(preset)
    ours = prsviz.simulate(m, **kwargs)
    out = tmp_path / "s.csv"
    cli("simulate", "--preset", preset, *args, "--out", str(out))
    header, rows = read_csv(out)
    assert list(ours) == header and len(rows) == kwargs["samples"]
    for k, name in enumerate(header):
        assert np.array_equal(bits(ours[name]), bits(column(rows, k))), name
    assert ours["t"][-1] == kwargs["duration"]


def test_design_indices_of_a_built_machine_have_its_real_fraction():
    """paper-built's indices are over the region its limits allow; `real_fraction` and the
    limit removing most as `design evaluate --json` gives them; the paper has neither."""
    m = prsviz.Mechanism.preset("paper-built")
    a = (math.radians(-30.0), math.radians(30.0), 13)
    ours = prsviz.design_indices(m, a, a)
    theirs = json.loads(cli("design", "evaluate", "--preset", "paper-built",
                            "--alpha=-30deg:30deg:13", "--beta=-30deg:30deg:13", "--json").stdout)
    assert ours["real_fraction"] == theirs["real_fraction"] and 0.5 < ours["real_fraction"] < 1
    assert ours["limit_removing_most"] == theirs["limit_removing_most"] == "spherical"
    assert "real_fraction" not in prsviz.design_indices(prsviz.Mechanism.preset("paper"))


def test_a_built_machines_drives_saturate(tmp_path):
    """paper-built's 5 N drives (docs/real-machine.md): a PD step that asks for more gets
    5 N, `saturated1..3` bool arrays say where, the same as the CLI's CSV."""
    m = prsviz.Mechanism.preset("paper-built")
    ours = prsviz.simulate(m, control="pd", kp=2000, kd=40, steps=["1=5mm@0.05"],
                           duration=0.1, samples=101)
    out = tmp_path / "s.csv"
    cli("simulate", "--preset", "paper-built", "--control", "pd", "--kp", "2000", "--kd", "40",
        "--step", "1=5mm@0.05", "--duration", "0.1", "--samples", "101", "--out", str(out))
    with open(out, newline="") as f:
        table = list(csv.reader(f))
    header, rows = table[0], table[1:]
    assert list(ours) == header
    assert header[-3:] == ["saturated1", "saturated2", "saturated3"]
    for k, name in enumerate(header):
        theirs = [r[k] for r in rows]
        if name.startswith("saturated"):
            assert ours[name].dtype == bool
            assert list(ours[name]) == [v == "true" for v in theirs], name
        else:
            assert np.array_equal(bits(ours[name]), bits(np.array([float(v) for v in theirs]))), name
    assert ours["saturated1"].any() and (np.abs(ours["tau1"]) <= 5.0).all()
    paper = prsviz.simulate(prsviz.Mechanism.preset("paper"), control="pd", kp=2000, kd=4,
                            duration=0.01)
    assert "saturated1" not in paper


def test_a_stopped_simulation_raises_with_the_rows_before_it(tmp_path):
    # Open loop over the whole of paper-eq23 departs and reaches a singular or an unbounded J
    # (which of the two depends on rounding, which the instability amplifies: docs/simulation.md).
    m = prsviz.Mechanism.preset("paper")
    with pytest.raises(prsviz.SimulationStopped) as e:
        prsviz.simulate(m, "paper-eq23", samples=301)
    assert isinstance(e.value, prsviz.PoseError)
    out = tmp_path / "s.csv"
    theirs = cli_error("simulate", "--trajectory", "paper-eq23", "--samples", "301",
                       "--out", str(out)).splitlines()[-1].removeprefix("error: ")
    # The same cause (time, leg, reason), then each says where the rows are.
    assert str(e.value).split("; ")[0] == theirs.split("; ")[0]
    cause = str(e.value).split("; ")[0]
    assert ("J becomes singular" in cause or "J becomes unbounded" in cause), cause
    assert "columns" in str(e.value)
    header, rows = read_csv(out)
    columns = e.value.columns
    assert list(columns) == header and 100 < len(rows) < 301
    for k, name in enumerate(header):
        assert np.array_equal(bits(columns[name]), bits(column(rows, k))), name


def test_simulate_errors_are_the_cli_messages(tmp_path):
    m = prsviz.Mechanism.preset("paper")
    out = str(tmp_path / "x.csv")
    cases = [
        (dict(trajectory="paper-eq23", kp=1e4),
         ["--trajectory", "paper-eq23", "--kp", "1e4"]),
        (dict(control="pd", kp=1e4),
         ["--control", "pd", "--kp", "1e4"]),
        (dict(),
         []),
        (dict(control="pd", kp=1e4, kd=10.0, steps=["2=1mm@9"]),
         ["--control", "pd", "--kp", "1e4", "--kd", "10", "--step", "2=1mm@9"]),
        (dict(trajectory="paper-eq23", duration=5.0),
         ["--trajectory", "paper-eq23", "--duration", "5"]),
    ]
    for kwargs, args in cases:
        with pytest.raises(ValueError) as e:
            prsviz.simulate(m, **kwargs)
        # The same message, each naming the parameter as its caller spells it: `kp=K` and
        # `control="pd"` from Python, `--kp K` and `--control pd` from the command line.
        ours, theirs = str(e.value), cli_error("simulate", *args, "--out", out)
        assert "--" not in ours, ours
        spoken = re.sub(r'(\w+)="([\w-]+)"', r"\1 \2", ours)
        spoken = re.sub(r"\b(kp|kd)=", r"\1 ", spoken).replace("steps", "step")
        assert spoken == theirs.replace("--", ""), (ours, theirs)
    # A held pose out of reach is a PoseError, with the CLI's message.
    with pytest.raises(prsviz.PoseError) as e:
        prsviz.simulate(m, alpha=1.4, control="none")
    assert str(e.value) == cli_error("simulate", "--alpha", "1.4", "--control", "none",
                                     "--out", out)
    # What only Python can get wrong.
    for kwargs in [dict(control="pid"), dict(control="pd", kp=1e4, kd=1.0, feedforward="all"),
                   dict(control="pd", kp=-1.0, kd=1.0), dict(control="pd", kp=[1.0, 2.0], kd=1.0),
                   dict(control="pd", kp=1.0, kd=1.0, steps=[(4, 0.001, 0.1)]),
                   dict(control="pd", kp=1.0, kd=1.0, steps=["1=2xm@0.1"]),
                   dict(control="pd", kp=1.0, kd=1.0, steps=[(1, float("nan"), 0.1)]),
                   dict(control="none", samples=1), dict(control="none", samples=-3),
                   dict(control="none", samples=10**12), dict(control="none", duration=-1.0),
                   dict(control="none", wrench=(0, 0, float("inf"), 0, 0, 0))]:
        with pytest.raises(ValueError) as e:
            prsviz.simulate(m, **kwargs)
        assert not isinstance(e.value, prsviz.PoseError), kwargs
        assert str(e.value), kwargs
    assert not (tmp_path / "x.csv").exists()


def test_one_exception_vocabulary_naming_the_parameter(tmp_path):
    m = prsviz.Mechanism.preset("paper")
    wrong_types = [
        (lambda: prsviz.pose("paper", 0.0, 0.0), "mech"),
        (lambda: prsviz.sweep(None, 0.0, 0.0), "mech"),
        (lambda: prsviz.pose(m, True, 0.0), "alpha"),
        (lambda: prsviz.pose(m, 0.0, 1j), "beta"),
        (lambda: prsviz.pose(m, 0.0, 0.0, "0.08"), "z"),
        (lambda: prsviz.pose(m, np.array([True, False]), 0.0), "alpha"),
        (lambda: prsviz.pose(m, np.ma.masked_array([0.0, 0.1], mask=[0, 1]), 0.0), "alpha"),
        (lambda: prsviz.pose(m, 0.0, 0.0, stiffness=True), "stiffness"),
        (lambda: prsviz.sweep(m, [0.0, 0.1], np.array([0j, 1j])), "beta"),
        (lambda: prsviz.sweep(m, 0.0, 0.0, matrices=1), "matrices"),
        (lambda: prsviz.export(m, "paper-eq23", samples=10.0), "samples"),
        (lambda: prsviz.export(m, "paper-eq23", samples=True), "samples"),
        (lambda: prsviz.export(m, 42), "trajectory"),
        (lambda: prsviz.simulate(m, control="pd", kp="2000", kd=4), "kp"),
        (lambda: prsviz.simulate(m, control=3), "control"),
        (lambda: prsviz.simulate(m, control="none", duration=False), "duration"),
        (lambda: prsviz.simulate(m, control="pd", kp=1.0, kd=1.0, steps="1=1mm@0.1"), "steps"),
        (lambda: prsviz.render(m, 0.0, 0.0, orthographic="yes"), "orthographic"),
        (lambda: prsviz.render(m, 0.0, 0.0, size=(320.0, 200)), "width"),
        (lambda: prsviz.mjcf(m, timestep="1e-4"), "timestep"),
        (lambda: prsviz.Mechanism.preset(3), "name"),
        (lambda: prsviz.Mechanism.from_toml(3), "path"),
        (lambda: prsviz.Mechanism.from_str(b"x"), "text"),
        (lambda: m.with_fields([("link.mass_kg", 1.0)]), "fields"),
        (lambda: prsviz.design_indices(m, alpha=(0.0, 0.1, 2.5)), "alpha's count"),
    ]
    for call, name in wrong_types:
        with pytest.raises(TypeError) as e:
            call()
        assert name in str(e.value), (name, str(e.value))
        assert "extract" not in str(e.value) and "PyString" not in str(e.value)
    wrong_values = [
        (lambda: prsviz.pose(m, float("nan"), 0.0), "alpha"),
        (lambda: prsviz.pose(m, 0.0, 0.0, stiffness=[1.0, 2.0]), "stiffness"),
        (lambda: prsviz.pose(m, 0.0, 0.0, stiffness=-1.0), "stiffness"),
        (lambda: prsviz.pose(m, [[0.0, 0.1], [0.2]], 0.0), "alpha"),
        (lambda: prsviz.sweep(m, np.zeros((2, 2)), 0.0), "alpha"),
        (lambda: prsviz.export(m, "paper-eq23", samples=-1), "samples"),
        (lambda: prsviz.export(m, "paper-eq23", samples=2**70), "samples"),
        (lambda: prsviz.simulate(m, control="none", wrench=[0.0] * 5), "wrench"),
        (lambda: prsviz.render(m, 0.0, 0.0, target=(0.0, float("nan"), 0.0)), "target"),
        (lambda: prsviz.render(m, 0.0, 0.0, target=(0.0, 0.0)), "target"),
        (lambda: prsviz.render(m, 0.0, 0.0, distance=float("inf")), "distance"),
        (lambda: prsviz.render(m, 0.0, 0.0, distance=-1.0), "distance"),
        (lambda: prsviz.render(m, 0.0, 0.0, ici_range=(0.6, 0.0)), "ici_range"),
        (lambda: prsviz.render(m, 0.0, 0.0, ici_range=(0.0, float("nan"))), "ici_range"),
        (lambda: prsviz.render(m, 0.0, 0.0, elevation=95.0), "elevation"),
        (lambda: prsviz.design_indices(m, alpha=(0.0, 0.1)), "alpha"),
    ]
    for call, name in wrong_values:
        with pytest.raises(ValueError) as e:
            call()
        assert name in str(e.value), (name, str(e.value))
        assert "--" not in str(e.value), str(e.value)
    # Lists, tuples and arrays alike; numpy scalars and ints as numbers.
    k = prsviz.simulate(m, control="pd", kp=[2e4] * 3, kd=(50.0, 50, np.float32(50)),
                        duration=np.float64(0.01), samples=np.int64(11))
    assert np.array_equal(k["h1"], prsviz.simulate(m, control="pd", kp=np.full(3, 2e4), kd=50,
                                                   duration=0.01, samples=11)["h1"])
    assert prsviz.pose(m, np.float32(0.25), 0)["alpha"] == float(np.float32(0.25))
    assert prsviz.design_indices(m, alpha=(-0.1, 0.1, 5)) == prsviz.design_indices(
        m, alpha=(np.float64(-0.1), 0.1, np.int64(5)))
    # One convention (issue 38): a tuple is a range where one is taken, a list or an array is
    # values; each place refuses the other, saying how to write it.
    with pytest.raises(TypeError, match=r"alpha is a range here: a tuple \(start, stop, count\)"):
        prsviz.design_indices(m, alpha=[-0.1, 0.1, 5])
    with pytest.raises(TypeError, match="alpha takes values.*numpy.linspace"):
        prsviz.sweep(m, (-0.2, 0.2, 5), 0.0)
    assert prsviz.sweep(m, [-0.2, 0.2, 5], 0.0)["ici1"].shape == (3,)


def test_paths_are_paths_and_text_is_text(tmp_path, monkeypatch):
    m = prsviz.Mechanism.preset("paper")
    text = 'duration = 1.0\nalpha = "0.1*t"\nbeta = 0.0\nz = 0.084846\n'
    # A file whose name looks like TOML is still a file, by str or by pathlib.Path.
    monkeypatch.chdir(tmp_path)
    named = tmp_path / "kp=2000.toml"
    named.write_text(text)
    by_text = prsviz.export(m, text, 11)
    for spec in ["kp=2000.toml", named, str(named)]:
        got = prsviz.export(m, spec, 11)
        assert np.array_equal(got["alpha"], by_text["alpha"]), spec
    assert np.array_equal(prsviz.simulate(m, named, duration=0.5, samples=3)["t"],
                          prsviz.simulate(m, text, duration=0.5, samples=3)["t"])
    with pytest.raises(ValueError, match="newline"):
        prsviz.export(m, 'duration = 1.0')
    with pytest.raises(FileNotFoundError):
        prsviz.export(m, tmp_path / "paper-eq23")
    mech_file = tmp_path / "m.toml"
    mech_file.write_text(m.to_toml())
    assert prsviz.Mechanism.from_toml(mech_file) == prsviz.Mechanism.from_toml(str(mech_file)) == m


def test_crosstalk_is_the_cli_json_as_arrays():
    m = prsviz.Mechanism.preset("paper")
    ours = prsviz.crosstalk(m, math.radians(9), math.radians(-16), kp=[2000, 2000, 2500],
                            kd=4.0, step=5e-4)
    theirs = json.loads(cli("crosstalk", "--json", "--alpha", "9deg", "--beta", "-16deg",
                            "--kp", "2000,2000,2500", "--kd", "4", "--step", "0.5mm").stdout)
    assert set(ours) == set(theirs)
    for key in ("nonlinear_m", "linear_m", "kappa"):
        assert ours[key].shape == (3, 3) and ours[key].dtype == np.float64
        assert np.array_equal(bits(ours[key]), bits(np.array(theirs[key]))), key
    for key in ("ici", "delta"):
        assert np.array_equal(bits(ours[key]), bits(np.array(theirs[key]))), key
    assert ours["poles_per_s"].shape == (6, 2)
    assert np.array_equal(ours["gains"]["kp_n_per_m"], [2000, 2000, 2500])
    assert ours["step_m"] == 5e-4 and ours["pose"]["z_m"] == theirs["pose"]["z_m"]


def test_crosstalk_map_is_crosstalk_cell_by_cell():
    m = prsviz.Mechanism.preset("paper")
    tilts = np.radians([-40.0, 0.0, 9.0])
    grid = prsviz.crosstalk_map(m, tilts, np.radians([-16.0, 20.0]))
    assert grid["crosstalk_max_m"].shape == (3, 2) and grid["linear_m"].shape == (3, 2, 3, 3)
    one = prsviz.crosstalk(m, tilts[2], math.radians(-16))
    assert np.array_equal(grid["linear_m"][2, 0], one["linear_m"])
    off = one["linear_m"][~np.eye(3, dtype=bool)]
    assert grid["crosstalk_max_m"][2, 0] == off.max()
    assert grid["crosstalk_mean_m"][2, 0] == pytest.approx(off.mean(), rel=1e-15)
    # α = −40° lies beyond the singularity of J: no crosstalk there, NaN.
    assert np.isnan(grid["crosstalk_max_m"][0, 0]) and not np.isnan(grid["ici_max"][1, 0])
    one_row = prsviz.crosstalk_map(m, 0.0, tilts)
    assert one_row["crosstalk_max_m"].shape == (3,)


def test_crosstalk_errors_name_the_parameter():
    m = prsviz.Mechanism.preset("paper")
    with pytest.raises(ValueError, match="kp"):
        prsviz.crosstalk(m, kp=-1.0)
    with pytest.raises(ValueError, match="kp, kd"):
        prsviz.crosstalk(m, kd=0.0)
    with pytest.raises(ValueError, match="step"):
        prsviz.crosstalk(m, step=0.0)
    with pytest.raises(TypeError, match="step"):
        prsviz.crosstalk(m, step="1mm")
    with pytest.raises(prsviz.PoseError, match="cannot reach"):
        prsviz.crosstalk(m, alpha=math.radians(80))
    with pytest.raises(ValueError, match="alpha"):
        prsviz.crosstalk_map(m, np.zeros((2, 2)), 0.0)


def test_computed_torque_with_a_wrong_payload_is_the_cli():
    m = prsviz.Mechanism.preset("paper")
    heavy = m.with_fields({"platform.mass_kg": m.platform_mass_kg * 1.02})
    ours = prsviz.crosstalk(m, math.radians(9), math.radians(-16), control="computed-torque",
                            controller=heavy)
    assert ours["control"] == "computed-torque"
    off = ours["nonlinear_m"][~np.eye(3, dtype=bool)]
    assert 1e-6 < off.max() < 1e-5          # PD: 155.7 µm; this model 2 % heavy: ~4 µm
    with pytest.raises(ValueError, match="controller"):
        prsviz.crosstalk(m, controller=heavy)
    with pytest.raises(TypeError, match="controller"):
        prsviz.crosstalk(m, control="computed-torque", controller="paper")
    with pytest.raises(ValueError, match="geometry"):
        prsviz.crosstalk(m, control="computed-torque",
                         controller=prsviz.Mechanism.preset("paper-rails-75deg"))


def test_decoupled_control_and_moves_are_the_cli():
    m = prsviz.Mechanism.preset("paper")
    ours = prsviz.crosstalk(m, math.radians(9), math.radians(-16), control="decoupled",
                            rise_time=0.02)
    theirs = json.loads(cli("crosstalk", "--json", "--alpha", "9deg", "--beta", "-16deg",
                            "--control", "decoupled", "--rise-time", "20ms").stdout)
    assert ours["control"] == "decoupled" and ours["rise_secs"] == 0.02
    for key in ("nonlinear_m", "linear_m"):
        assert np.array_equal(bits(ours[key]), bits(np.array(theirs[key]))), key
    pd = prsviz.crosstalk(m, math.radians(9), math.radians(-16), rise_time=0.02)
    off = ~np.eye(3, dtype=bool)
    assert ours["linear_m"][off].max() < 0.8 * pd["linear_m"][off].max()
    # A move as a tuple and as text: the same run.
    runs = [prsviz.simulate(m, control="decoupled", kp=2000, kd=4, steps=[s], duration=0.05)
            for s in ["1=1mm@0.01~20ms", (1, 1e-3, 0.01, 0.02)]]
    assert np.array_equal(runs[0]["err2"], runs[1]["err2"])
    href = runs[0]["href1"]
    assert href[20] - href[0] == pytest.approx(0.5e-3, abs=1e-12)
    with pytest.raises(ValueError, match="rise_time"):
        prsviz.crosstalk(m, rise_time=-1.0)
    with pytest.raises(ValueError, match="rise time"):
        prsviz.simulate(m, control="pd", kp=2000, kd=4, steps=[(1, 1e-3, 0.0, -0.01)])


def test_replay_and_identify_are_the_command_lines(tmp_path):
    """prsviz.replay of export's arrays is `prsviz replay` of export's CSV to the bit, and
    prsviz.identify reports what `prsviz identify --json` does."""
    data = tmp_path / "e.csv"
    cli("export", "--trajectory", "figure-eight", "--samples", "1501", "--out", str(data))
    header, rows = read_csv(data)
    col = {name: column(rows, k) for k, name in enumerate(header)}
    t = col["t"]
    h = np.stack([col["h1"], col["h2"], col["h3"]], axis=1)
    tau = np.stack([col["tau1"], col["tau2"], col["tau3"]], axis=1)
    mech = prsviz.Mechanism.preset("paper")
    out = tmp_path / "r.csv"
    cli("replay", "--data", str(data), "--out", str(out))
    r_header, r_rows = read_csv(out)
    got = prsviz.replay(mech, t, h, tau=tau)
    assert list(got) == r_header
    for k, name in enumerate(r_header):
        assert got[name].dtype == np.float64 and got[name].shape == (1501,)
        assert np.array_equal(bits(got[name]), bits(column(r_rows, k))), name
    assert "href1" not in got and "res1" in got
    ident = tmp_path / "id.toml"
    report = json.loads(
        cli("identify", "--data", str(data), "--window", "0.006", "--json", "--out", str(ident)).stdout
    )
    identified, py_report = prsviz.identify(mech, t, h, tau, window=0.006)
    assert py_report == report
    assert identified.name == "paper (identified)"
    assert identified.platform_mass_kg == report["identified"]["platform.mass_kg"]
    assert prsviz.Mechanism.from_toml(ident).platform_mass_kg == identified.platform_mass_kg
    # A span of the run: t_from/t_to are --from/--to.
    report = json.loads(
        cli("identify", "--data", str(data), "--window", "0.006", "--from", "0.5", "--to", "2",
            "--json", "--out", str(ident)).stdout
    )
    _, py_report = prsviz.identify(mech, t, h, tau, window=0.006, t_from=0.5, t_to=2)
    assert py_report == report
    assert abs(report["span_secs"][0] - 0.5) < 1e-9 and abs(report["span_secs"][1] - 2) < 1e-9
    assert report["transient_until_secs"] is None and report["window_secs"] == 0.006
    with pytest.raises(TypeError, match="t_from must be a number of seconds"):
        prsviz.identify(mech, t, h, tau, t_from="soon")
    with pytest.raises(ValueError, match="t_from = 2 must be before t_to = 1"):
        prsviz.identify(mech, t, h, tau, t_from=2.0, t_to=1.0)
    with pytest.raises(ValueError, match="t_to must be finite"):
        prsviz.identify(mech, t, h, tau, t_to=float("inf"))
    with pytest.raises(ValueError, match="holds no sample"):
        prsviz.identify(mech, t, h, tau, t_from=100.0)


def test_replay_refuses_bad_arrays_by_name():
    mech = prsviz.Mechanism.preset("paper")
    t = np.arange(10) * 1e-3
    h = np.full((10, 3), 0.05)
    with pytest.raises(ValueError, match=r"h must have shape \(10, 3\)"):
        prsviz.replay(mech, t, h[:9])
    with pytest.raises(ValueError, match=r"t must be one-dimensional"):
        prsviz.replay(mech, h, h)
    bad = t.copy()
    bad[4] = bad[3]
    with pytest.raises(ValueError, match=r"sample\[4\]: time 0.003 s does not come after"):
        prsviz.replay(mech, bad, h)
    off = h.copy()
    off[6, 1] = 0.5
    with pytest.raises(ValueError, match=r"sample\[6\]: h2 = 0.5 m is off the rail"):
        prsviz.replay(mech, t, off)
    with pytest.raises(TypeError, match="h must be a real number or an array of them, not bool"):
        prsviz.replay(mech, t, h > 0)
    with pytest.raises(ValueError, match="degree must be 2 to 5"):
        prsviz.replay(mech, t, h, degree=1)
    with pytest.raises(ValueError, match="the run has no measured forces|tau must have shape"):
        prsviz.identify(mech, t, h, h[:3])


def test_html_is_the_cli_page_and_shows_in_a_notebook(tmp_path):
    """`prsviz.html` gives the bytes `prsviz html` writes; a notebook shows it (and a design)
    in an iframe whose srcdoc is the page; bad arguments name the parameter."""
    mech = prsviz.Mechanism.preset("paper")
    page = prsviz.html(mech, "tilt-circle")
    out = tmp_path / "cli.html"
    cli("html", "--trajectory", "tilt-circle", "--out", str(out))
    assert page.html == out.read_text()
    assert len(page) == out.stat().st_size <= 2_000_000
    saved = tmp_path / "saved.html"
    page.save(saved)
    assert saved.read_text() == page.html
    frame = page._repr_html_()
    assert frame.startswith("<iframe") and 'sandbox="allow-scripts"' in frame
    srcdoc = frame.split('srcdoc="', 1)[1].rsplit('"></iframe>', 1)[0]
    assert '"' not in srcdoc
    assert srcdoc.replace("&quot;", '"').replace("&amp;", "&") == page.html
    design = mech.page()._repr_html_()
    assert design.startswith("<iframe") and "home on paper" in design
    rails = prsviz.Mechanism.preset("paper-rails-75deg")
    ghost = prsviz.html(mech, "tilt-circle", samples=5, ghost=rails, size=(640, 400))
    assert '"ghost":"paper-rails-75deg"' in ghost.html and '"size":[640,400]' in ghost.html
    with pytest.raises(ValueError, match="samples"):
        prsviz.html(mech, "tilt-circle", samples=1)
    with pytest.raises(ValueError, match="size"):
        prsviz.html(mech, "tilt-circle", size=(10, 10))
    with pytest.raises(TypeError, match="ghost"):
        prsviz.html(mech, "tilt-circle", ghost="paper")
    with pytest.raises(ValueError, match="trajectory"):
        prsviz.html(mech, "no-such-trajectory")


def test_the_fourth_collection_of_wrong_calls_is_refused_by_name(tmp_path):
    """issue 38's Python cases, each with the right exception naming its parameter: a count
    beyond any (not "negative"), a save that fails as OSError of its errno (a full disk, a
    missing folder), a flag that is not a bool, text with a lone surrogate, and html's size
    range the command line's (16 to 8192)."""
    import errno

    mech = prsviz.Mechanism.preset("paper")
    t = np.linspace(0.0, 1.0, 101)
    h = np.tile(np.asarray(prsviz.pose(mech, 0.0, 0.0)["slider_heights_m"]), (101, 1))
    with pytest.raises(ValueError, match="degree = 1180591620717411303424 is beyond any count"):
        prsviz.replay(mech, t, h, degree=2**70)
    with pytest.raises(ValueError, match="degree must not be negative"):
        prsviz.replay(mech, t, h, degree=-1)
    page = prsviz.html(mech, "tilt-circle", samples=5)
    with pytest.raises(OSError) as full:
        page.save("/dev/full")
    assert full.value.errno == errno.ENOSPC and "/dev/full" in str(full.value)
    with pytest.raises(FileNotFoundError) as missing:
        page.save(tmp_path / "no" / "such" / "page.html")
    assert missing.value.errno == errno.ENOENT
    with pytest.raises(TypeError, match="crosstalk must be True or False, not int"):
        prsviz.design_indices(mech, crosstalk=1)
    with pytest.raises(ValueError, match="text is not valid Unicode"):
        prsviz.Mechanism.from_str("name = 'x\ud800'")
    small = prsviz.html(mech, "tilt-circle", samples=5, size=(16, 16))
    assert '"size":[16,16]' in small.html
    with pytest.raises(ValueError, match="16 to 8192"):
        prsviz.html(mech, "tilt-circle", samples=5, size=(8193, 100))


def test_a_first_call_interrupted_early_raises_keyboard_interrupt(tmp_path):
    """issue 38: in a fresh process, a first long call (`export` of 400 000 samples) interrupted
    at once raised PanicException ("Failed to access NumPy array API capsule") in 7 of 34
    trials; numpy's API is now loaded at import, so each of eight trials, the signal 20 ms to
    0.8 s into the call, raises KeyboardInterrupt (past 0.2 s the call may have finished)."""
    script = tmp_path / "first.py"
    script.write_text(
        "import os, signal, sys, threading, time\n"
        "import prsviz\n"
        "m = prsviz.Mechanism.preset('paper')\n"
        "delay = float(sys.argv[1])\n"
        "threading.Thread(target=lambda: (time.sleep(delay), "
        "os.kill(os.getpid(), signal.SIGINT)), daemon=True).start()\n"
        "try:\n"
        "    prsviz.export(m, 'tilt-circle', samples=400000)\n"
        "    print('finished')\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted')\n"
    )
    for delay in [0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.5, 0.8]:
        out = subprocess.run([sys.executable, str(script), repr(delay)], capture_output=True,
                             text=True, timeout=120)
        assert "PanicException" not in out.stderr, (delay, out.stderr)
        assert out.stdout.strip() in ("interrupted", "finished"), (delay, out.stdout, out.stderr)
        if delay <= 0.2:
            assert out.stdout.strip() == "interrupted", (delay, out.stdout, out.stderr)


@pytest.fixture(scope="module")
def long_run():
    """400 001 samples of figure-eight as a measured run (t, h, tau): replay and identify of it
    take 6 and 10 s here."""
    m = prsviz.Mechanism.preset("paper")
    ex = prsviz.export(m, "figure-eight", samples=400001)
    legs = lambda k: np.stack([ex[f"{k}1"], ex[f"{k}2"], ex[f"{k}3"]], axis=1)
    return ex["t"], legs("h"), legs("tau")


# Every call that can run for seconds, each sized to run past 1.5 s here (what each takes here
# whole, measured 2026-12-22): Ctrl-C half a second in must stop it within 0.2 s.
_TILTS = np.linspace(-0.5, 0.5, 400)
_WIDE = (-0.5, 0.5, 400)
LONG_CALLS = {
    # 3 000² poses with their matrices (1.9 GB), 7.6 s: the NaN fill was serial, 6 s late.
    "sweep(matrices=True)": lambda m, run: prsviz.sweep(
        m, np.linspace(-0.5, 0.5, 3000), np.linspace(-0.5, 0.5, 3000), matrices=True),
    # A built machine's exact clearances, 4 million poses, 14 s.
    "sweep of a built machine": lambda m, run: prsviz.sweep(
        prsviz.Mechanism.preset("paper-built"), np.linspace(-0.5, 0.5, 2000),
        np.linspace(-0.5, 0.5, 2000)),
    "pose of a grid": lambda m, run: prsviz.pose(
        m, np.linspace(-0.4, 0.4, 1500)[:, None], np.linspace(-0.4, 0.4, 1500)[None, :]),
    # 1.6 s, 0.8 s late (1.5 s under load) before its samples were computed in blocks.
    "export": lambda m, run: prsviz.export(m, "figure-eight", samples=800000),
    # 8192² is 6 s of lavapipe's time in one submission: now bands of a megapixel.
    "render 8192²": lambda m, run: prsviz.render(m, 0.0, 0.0, size=(8192, 8192)),
    "design_indices(crosstalk=True)": lambda m, run: prsviz.design_indices(
        m, _WIDE, _WIDE, crosstalk=True),
    "crosstalk_map": lambda m, run: prsviz.crosstalk_map(m, _TILTS, _TILTS),
    "simulate an hour": lambda m, run: prsviz.simulate(
        m, control="pd", kp=2000, kd=4, duration=3600, samples=2),
    "crosstalk at a stiff gain": lambda m, run: prsviz.crosstalk(m, kp=1e9, kd=4),
    # 6, 10 and 4 s; 3.9, 6.2 and 2.9 s late before they looked at the stop flag.
    "replay": lambda m, run: prsviz.replay(m, run[0], run[1], tau=run[2]),
    "identify": lambda m, run: prsviz.identify(m, *run),
    "html of 20001 samples": lambda m, run: prsviz.html(m, "figure-eight", samples=20001),
}


def _stops_within(call):
    """Sends SIGINT 0.5 s into `call`, which must raise KeyboardInterrupt; returns how late it
    was after the signal. A call that ends before the signal fails the test, and the signal is
    then not sent (it would stop the rest of the session)."""
    import signal

    signalled, ended = [], threading.Event()

    def interrupt_soon():
        if not ended.wait(0.5):
            signalled.append(time.monotonic())
            os.kill(os.getpid(), signal.SIGINT)

    sender = threading.Thread(target=interrupt_soon)
    sender.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            call()
    finally:
        ended.set()
        sender.join()
    return time.monotonic() - signalled[0]


_NO_GPU = os.environ.get("PRSVIZ_SKIP_GPU_TESTS") == "1"
_needs_gpu = pytest.mark.skipif(_NO_GPU, reason="no GPU adapter")


@pytest.mark.parametrize("name", [
    pytest.param(n, marks=_needs_gpu) if n.startswith("render") else n for n in LONG_CALLS])
def test_ctrl_c_stops_every_long_call_within_a_fifth_of_a_second(name, long_run):
    """issue 38 §2: every call that can run longer than 0.2 s stops within 0.2 s of Ctrl-C
    (0.4 s allowed here for a loaded test machine's thread wake-ups; measured 0.002 to 0.05 s),
    with KeyboardInterrupt, and the package works afterwards."""
    m = prsviz.Mechanism.preset("paper")
    late = _stops_within(lambda: LONG_CALLS[name](m, long_run))
    assert late < 0.4, (name, late)
    assert prsviz.design_indices(m)["cells"] == 441


def test_ctrl_c_stops_long_calls_under_load_too(long_run):
    """With every core kept busy by other processes (export was 1.5 s late so), export and a
    large render still stop within 0.4 s."""
    burners = [subprocess.Popen([sys.executable, "-c", "while True: pass"])
               for _ in range(os.cpu_count() or 2)]
    try:
        m = prsviz.Mechanism.preset("paper")
        for name in ["export", "replay"] + ([] if _NO_GPU else ["render 8192²"]):
            late = _stops_within(lambda: LONG_CALLS[name](m, long_run))
            assert late < 0.4, (name, late)
    finally:
        for b in burners:
            b.kill()
            b.wait()


@_needs_gpu
def test_the_environment_is_left_as_it_is_and_mesa_kept_quiet(tmp_path):
    """issue 38 §2: importing the package set XDG_RUNTIME_DIR (and made a folder) for the whole
    process, unsound once threads read the environment. Now neither import nor render changes
    the environment (a subprocess sees it unset), and Mesa's complaint about the missing
    folder is kept off standard error while the renderer starts, while what Python writes to
    standard error still arrives, in order."""
    script = tmp_path / "quiet.py"
    script.write_text(
        "import os, subprocess, sys\n"
        "import prsviz\n"
        "assert 'XDG_RUNTIME_DIR' not in os.environ, 'import set it'\n"
        "sys.stderr.write('before\\n'); sys.stderr.flush()\n"
        "m = prsviz.Mechanism.preset('paper')\n"
        "frame = prsviz.render(m, 0.0, 0.0, size=(64, 48))\n"
        "assert frame.shape == (48, 64, 4)\n"
        "sys.stderr.write('after\\n'); sys.stderr.flush()\n"
        "assert 'XDG_RUNTIME_DIR' not in os.environ, 'render set it'\n"
        "child = subprocess.run(['env'], capture_output=True, text=True).stdout\n"
        "assert 'XDG_RUNTIME_DIR' not in child, 'a child saw it'\n"
        "print('ok')\n"
    )
    # The premise: Mesa's device-selection layer, which complains, is installed (it comes with
    # mesa-vulkan-drivers, which the tests install). Without it the test would prove nothing.
    layer = "/usr/share/vulkan/implicit_layer.d/VkLayer_MESA_device_select.json"
    assert os.path.exists(layer), f"{layer} is missing: the test would check nothing"
    env = {k: v for k, v in os.environ.items() if k != "XDG_RUNTIME_DIR"}
    env["WGPU_BACKEND"] = "vulkan"
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         env=env, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "ok", (out.stdout, out.stderr)
    assert "XDG_RUNTIME_DIR" not in out.stderr, out.stderr
    assert out.stderr.splitlines()[:2] == ["before", "after"], out.stderr


def _conforms(value, hint, where):
    """Asserts that `value` is of the type `hint` names (the TypedDicts' vocabulary: float, int,
    bool, str, Optional, List, NDArray of a dtype, Any, a nested TypedDict)."""
    import typing

    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is typing.Any:
        return
    if typing.is_typeddict(hint):
        _check_typed_dict(value, hint, where)
    elif origin is typing.Union:
        errors = []
        for a in args:
            try:
                _conforms(value, a, where)
                return
            except AssertionError as e:
                errors.append(e)
        raise AssertionError((where, type(value), "none of", args))
    elif origin is list:
        assert isinstance(value, list), (where, type(value))
        for k, v in enumerate(value):
            _conforms(v, args[0], f"{where}[{k}]")
    elif origin is np.ndarray:
        assert isinstance(value, np.ndarray), (where, type(value))
        dtype = typing.get_args(args[1])[0]
        assert np.issubdtype(value.dtype, dtype), (where, value.dtype, dtype)
    elif hint is float:
        assert type(value) is float, (where, type(value))
    elif hint is int:
        assert type(value) is int, (where, type(value))
    elif hint is type(None):
        assert value is None, (where, type(value))
    else:
        assert type(value) is hint, (where, type(value), hint)


def _check_typed_dict(d, td, where):
    import typing

    assert isinstance(d, dict), (where, type(d))
    keys = set(d)
    assert td.__required_keys__ <= keys, (where, "missing", td.__required_keys__ - keys)
    extra = keys - td.__required_keys__ - td.__optional_keys__
    assert not extra, (where, "not in the TypedDict", extra)
    hints = typing.get_type_hints(td)
    for k, v in d.items():
        _conforms(v, hints[k], f"{where}[{k!r}]")


def test_every_returned_dictionary_is_its_typed_dict(long_run):
    """issue 38 §2: the stubs' TypedDicts (prsviz._types) against what each function returns,
    for the mechanisms and arguments that give each optional key: every required key there,
    no key the TypedDict lacks, each value of its type; and every optional key seen in some
    case, so that no TypedDict promises a key no call gives."""
    paper = prsviz.Mechanism.preset("paper")
    built = prsviz.Mechanism.preset("paper-built")
    ex = prsviz.export(paper, "figure-eight", samples=2001)
    t = ex["t"]
    h = np.stack([ex["h1"], ex["h2"], ex["h3"]], axis=1)
    tau = np.stack([ex["tau1"], ex["tau2"], ex["tau3"]], axis=1)
    grid = np.linspace(-0.1, 0.1, 3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", prsviz.TrajectoryWarning)
        cases = [
            (prsviz.Pose, prsviz.pose(paper, 0.0, 0.0)),
            (prsviz.Pose, prsviz.pose(built, 0.05, 0.0, stiffness=1e5)),
            (prsviz.PoseArrays, prsviz.pose(paper, grid, 0.0)),
            (prsviz.PoseArrays, prsviz.pose(built, grid[:, None], grid[None, :], stiffness=1e5)),
            (prsviz.DesignIndices, prsviz.design_indices(paper)),
            (prsviz.DesignIndices, prsviz.design_indices(built, crosstalk=True)),
            (prsviz.Crosstalk, prsviz.crosstalk(paper)),
            (prsviz.CrosstalkMap, prsviz.crosstalk_map(paper, grid, grid)),
            (prsviz.IdentifyReport, prsviz.identify(paper, t, h, tau)[1]),
            # A prior a tenth of the platform's mass: far_from_prior lists it.
            (prsviz.IdentifyReport, prsviz.identify(
                paper.with_fields({"platform.mass_kg": 0.0085}), t, h, tau)[1]),
            (prsviz.ExportColumns, ex),
            (prsviz.ExportColumns, prsviz.export(built, "figure-eight", samples=11)),
            (prsviz.SimulateColumns,
             prsviz.simulate(paper, control="pd", kp=2000, kd=4, duration=0.01)),
            (prsviz.SimulateColumns,
             prsviz.simulate(built, control="pd", kp=2000, kd=4, duration=0.01)),
            (prsviz.ReplayColumns, prsviz.replay(paper, t, h)),
            (prsviz.ReplayColumns, prsviz.replay(paper, t, h, tau=tau, href=h)),
            (prsviz.SweepColumns, prsviz.sweep(paper, grid, grid)),
            (prsviz.SweepColumns, prsviz.sweep(built, grid, grid, matrices=True)),
        ]
    assert cases[9][1]["far_from_prior"], "the far prior's case lists nothing"
    seen = {}
    for k, (td, d) in enumerate(cases):
        _check_typed_dict(d, td, f"case {k} ({td.__name__})")
        seen.setdefault(td, set()).update(d)
    for td, keys in seen.items():
        assert td.__optional_keys__ <= keys, (td.__name__, "never given",
                                              td.__optional_keys__ - keys)


def test_mypy_strict_checks_the_keys_and_types_read(tmp_path):
    """A program that reads a key the dictionary does not have, or uses a float as an array,
    fails `mypy --strict` against the installed stubs; the same program written right passes."""
    right = tmp_path / "right.py"
    right.write_text(
        "import prsviz\n"
        "m = prsviz.Mechanism.preset('paper')\n"
        "p = prsviz.pose(m, 0.0, 0.0)\n"
        "ici: float = p['ici1']\n"
        "j = p['J'] @ p['J']\n"
        "d = prsviz.design_indices(m)\n"
        "cells: int = d['cells']\n"
        "mech, report = prsviz.identify(m, [0.0, 1.0], [[0.0] * 3] * 2, [[0.0] * 3] * 2)\n"
        "mass: float = report['identified']['platform.mass_kg']\n"
        "sigma: float = report['base'][0]['std']\n"
        "col = prsviz.export(m, 'tilt-circle')['tau1'].mean()\n"
    )
    wrong = tmp_path / "wrong.py"
    wrong.write_text(
        "import prsviz\n"
        "m = prsviz.Mechanism.preset('paper')\n"
        "p = prsviz.pose(m, 0.0, 0.0)\n"
        "ici = p['icl1']\n"
        "x: str = prsviz.design_indices(m)['cells']\n"
        "k = prsviz.identify(m, [0.0], [[0.0] * 3], [[0.0] * 3])[1]['prior']['platform.mass']\n"
    )
    run = lambda f: subprocess.run([sys.executable, "-m", "mypy", "--strict", "--no-incremental",
                                    str(f)], capture_output=True, text=True, cwd=tmp_path,
                                   timeout=300)
    ok = run(right)
    assert ok.returncode == 0, ok.stdout + ok.stderr
    bad = run(wrong)
    assert bad.returncode == 1, bad.stdout
    assert '"Pose" has no key "icl1"' in bad.stdout, bad.stdout
    assert 'Incompatible types in assignment (expression has type "int"' in bad.stdout, bad.stdout
    assert '"Parameters" has no key "platform.mass"' in bad.stdout, bad.stdout


@_needs_gpu
def test_a_notebook_shows_a_mechanism_lightly(tmp_path):
    """issue 38 §2: a cell showing a Mechanism stored the whole page (0.8 MB). Now a still of
    its home pose (a 480 × 300 PNG that is the frame `render` draws there) and its key numbers
    (those `pose` computes at home), under 100 kB; the page on request (`page()`)."""
    import base64
    import html as html_module
    import io

    mech = prsviz.Mechanism.preset("paper")
    cell = mech._repr_html_()
    assert len(cell) < 100_000, len(cell)
    assert "<iframe" not in cell and ".page()" in cell
    png = base64.b64decode(cell.split('src="data:image/png;base64,', 1)[1].split('"', 1)[0])
    assert png.startswith(b"\x89PNG")
    # The still is render's frame of the home pose without its text, pixel for pixel.
    from PIL import Image

    still = np.asarray(Image.open(io.BytesIO(png)).convert("RGBA"))
    frame = prsviz.render(mech, 0.0, 0.0, size=(480, 300), text=False)
    assert still.shape == frame.shape == (300, 480, 4)
    assert np.array_equal(still, frame) and frame.std() > 5
    text = html_module.unescape(cell)
    home = prsviz.pose(mech, 0.0, 0.0)
    assert f"ICI at home</th><td>{home['ici1']:.6g}" in text, text[-1500:]
    assert "paper" in text and "0.055 m" in text and "det J at home" in text
    # The full page on request, a Page as prsviz.html gives.
    page = mech.page()
    assert isinstance(page, prsviz.Page) and len(page) > 10 * len(cell)


def test_no_number_is_printed_in_full_whatever_its_size():
    """issue 38 §1 (huge numbers), in Python as on the command line: every parameter of every
    function, given 1e308, -1e308 and 1e-308 alone and as each sequence length a parameter
    may take, either works or raises a ValueError or TypeError (a PoseError is a ValueError)
    whose message prints no run of 20 digits; nothing else escapes. The parameters are read
    from each function's signature, so a new one is tried as soon as it is added."""
    import inspect

    m = prsviz.Mechanism.preset("paper")
    ex = prsviz.export(m, "tilt-circle", samples=401)
    t = ex["t"]
    h = np.stack([ex["h1"], ex["h2"], ex["h3"]], axis=1)
    tau = np.stack([ex["tau1"], ex["tau2"], ex["tau3"]], axis=1)
    base = {
        prsviz.pose: ((m, 0.0, 0.0), {}),
        prsviz.export: ((m, "tilt-circle"), {"samples": 11}),
        prsviz.sweep: ((m, [0.0], [0.0]), {}),
        **({} if _NO_GPU else {prsviz.render: ((m, 0.0, 0.0), {"size": (32, 32)})}),
        prsviz.design_indices: ((m,), {"alpha": 0.0, "beta": 0.0}),
        prsviz.simulate: ((m,), {"control": "pd", "kp": 2000, "kd": 4, "duration": 0.01}),
        prsviz.crosstalk: ((m,), {}),
        prsviz.crosstalk_map: ((m, [0.0], [0.0]), {}),
        prsviz.mjcf: ((m,), {}),
        prsviz.replay: ((m, t, h), {}),
        prsviz.identify: ((m, t, h, tau), {}),
        prsviz.html: ((m, "tilt-circle"), {"samples": 5, "size": (16, 16)}),
    }
    # Parameters that take a name, a flag or an object, not a number.
    not_numbers = {"mech", "trajectory", "control", "feedforward", "steps", "controller",
                   "ghost", "matrices", "crosstalk", "text", "orthographic"}
    failures, tried = [], 0

    def attempt(call, what):
        nonlocal tried
        tried += 1
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                call()
        except (ValueError, TypeError) as e:
            if re.search(r"\d{20}", str(e)):
                failures.append(f"{what}: {type(e).__name__}: {str(e)[:300]}")
        except Exception as e:  # anything else is a defect
            failures.append(f"{what}: {type(e).__name__}: {str(e)[:300]}")

    for f, (args, kwargs) in base.items():
        positional = [p.name for p in inspect.signature(f).parameters.values()][:len(args)]
        for name in inspect.signature(f).parameters:
            if name in not_numbers:
                continue
            for v in (1e308, -1e308, 1e-308):
                for form in (v, (v, v), (v, v, v), (v,) * 6, [v, v, v]):
                    a, k = list(args), dict(kwargs)
                    if name in positional:
                        a[positional.index(name)] = form
                    else:
                        k[name] = form
                    attempt(lambda: f(*a, **k), f"{f.__name__}({name}={form!r})")
    for field in prsviz.Mechanism.design_fields():
        for v in (1e308, -1e308, 1e-308):
            attempt(lambda: m.with_fields({field: v}), f"with_fields({field}={v!r})")
    assert tried > 500, tried
    assert not failures, "\n".join(failures)


def test_a_stop_ends_the_calls_of_other_threads_without_partial_results():
    """Only the main thread sees Ctrl-C, and the stop is process-wide: a call running in
    another thread skips its work too. It must raise KeyboardInterrupt, never return what it
    skipped as a result (a matrix sweep's skipped poses were zero, a check's skipped samples
    unexamined, once the main thread had withdrawn the stop)."""
    m = prsviz.Mechanism.preset("paper")
    grid = np.linspace(-0.5, 0.5, 3000)
    outcome = {}

    def in_a_thread():
        try:
            d = prsviz.sweep(m, grid, grid, matrices=True)
            outcome["returned"] = int(np.count_nonzero(d["J"][d["reachable"]] == 0.0))
        except KeyboardInterrupt:
            outcome["raised"] = True

    worker = threading.Thread(target=in_a_thread)
    worker.start()
    time.sleep(0.2)
    _stops_within(lambda: LONG_CALLS["crosstalk_map"](m, None))
    worker.join(timeout=120)
    assert outcome == {"raised": True}, outcome
    # Both work afterwards.
    assert prsviz.sweep(m, 0.0, 0.0, matrices=True)["J"].shape == (3, 3)
