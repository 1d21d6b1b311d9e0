"""prsviz's dynamics checked against MuJoCo, an independent engine (docs/simulation.md, "The MuJoCo model and the cross-check").

The model is the one `prsviz mjcf` writes. prsviz's numbers come from its own command line
(`pose --json`, `export`, `simulate`), so what is compared is what a user gets.

Run by scripts/test.sh (which installs mujoco, numpy and pytest into target/venv);
PRSVIZ_BIN names the binary (default target/debug/prsviz).
"""

import csv
import json
import math
import os
import subprocess
from pathlib import Path

import mujoco
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
BIN = os.environ.get("PRSVIZ_BIN", str(ROOT / "target" / "debug" / "prsviz"))

# The open-loop motion of paper-eq23 is unstable with its forces held: prsviz's linearisation
# gives a growth rate of 15.7/s (crates/prsviz-core/src/simulate/tests.rs checks the simulated departure against
# it). Any difference between two engines grows at this rate.
OPEN_LOOP_GROWTH_PER_S = 15.7


def prsviz(*args):
    return subprocess.run([BIN, *args], check=True, capture_output=True, text=True).stdout


def pose(preset, alpha, beta, z=None):
    args = ["pose", "--json", "--preset", preset, "--alpha", repr(alpha), "--beta", repr(beta)]
    if z is not None:
        args += ["--z", repr(z)]
    return json.loads(prsviz(*args))


def model(tmp_path, preset):
    path = tmp_path / f"{preset}.xml"
    prsviz("mjcf", "--preset", preset, "--out", str(path))
    return mujoco.MjModel.from_xml_path(str(path))


def rotation(alpha, beta, gamma):
    """T = Rz(γ) Ry(β) Rx(α) (docs/corrections.md)."""
    ca, sa, cb, sb, cg, sg = (math.cos(alpha), math.sin(alpha), math.cos(beta),
                              math.sin(beta), math.cos(gamma), math.sin(gamma))
    rz = np.array([[cg, -sg, 0], [sg, cg, 0], [0, 0, 1]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    return rz @ ry @ rx


def qpos_of(m, p, home):
    """MuJoCo's qpos for a prsviz pose: the mapping documented in crates/prsviz-core/src/mjcf.rs."""
    q = np.zeros(m.nq)
    q[0:3] = [p["x_m"], p["y_m"], p["z_m"]]
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rotation(p["alpha_rad"], p["beta_rad"], p["gamma_rad"]).flatten())
    q[3:7] = quat
    for i in range(3):
        q[m.jnt_qposadr[m.joint(f"slide{i + 1}").id]] = (
            p["slider_heights_m"][i] - home["slider_heights_m"][i])
        q[m.jnt_qposadr[m.joint(f"hinge{i + 1}").id]] = -(
            p["link_angles_rad"][i] - home["link_angles_rad"][i])
    return q


def constraint_jacobian(m, d):
    """d(link end − platform point)/dq of the three spherical joints (9 × nv)."""
    jac = np.zeros((9, m.nv))
    for i in range(3):
        a = np.zeros((3, m.nv))
        b = np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, a, None, m.site(f"link_end{i + 1}").id)
        mujoco.mj_jacSite(m, d, b, None, m.site(f"spherical{i + 1}").id)
        jac[3 * i:3 * i + 3] = a - b
    return jac


def slide_dofs(m):
    return [m.jnt_dofadr[m.joint(f"slide{i + 1}").id] for i in range(3)]


def null_space(m, d):
    """q̇ = S ḣ: the velocities that keep every spherical joint closed, the slides as coordinates."""
    jac = constraint_jacobian(m, d)
    ind = slide_dofs(m)
    dep = [i for i in range(m.nv) if i not in ind]
    s = np.zeros((m.nv, 3))
    s[ind, :] = np.eye(3)
    s[dep, :] = -np.linalg.solve(jac[:, dep], jac[:, ind])
    return s


def violation(m, d):
    """The largest gap of a spherical joint (m)."""
    return max(
        np.linalg.norm(d.site(f"link_end{i + 1}").xpos - d.site(f"spherical{i + 1}").xpos)
        for i in range(3))


@pytest.mark.parametrize("preset", ["paper", "paper-rails-75deg"])
def test_joint_space_mass_matrix_matches_mujoco(tmp_path, preset):
    """M_g = Sᵀ M S from MuJoCo's mass matrix and constraint Jacobian equals prsviz's
    J⁻ᵀ M J⁻¹ to 1e-9 (relative to its largest entry) at random poses; at each pose the MJCF's
    spherical joints close to rounding, so the pose mapping and the geometry agree too."""
    m = model(tmp_path, preset)
    d = mujoco.MjData(m)
    home = pose(preset, 0.0, 0.0)
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(12):
        alpha, beta = rng.uniform(-0.17, 0.17, size=2)
        z = home["z_m"] + rng.uniform(-0.004, 0.004)
        p = pose(preset, float(alpha), float(beta), float(z))
        d.qpos[:] = qpos_of(m, p, home)
        d.qvel[:] = 0
        mujoco.mj_forward(m, d)
        assert violation(m, d) < 1e-13, violation(m, d)
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        s = null_space(m, d)
        mg = s.T @ full @ s
        ours = np.array(p["joint_mass_matrix"])
        err = np.abs(mg - ours).max() / np.abs(ours).max()
        worst = max(worst, err)
    print(f"{preset}: largest relative difference of M_g {worst:.3e}")
    assert worst <= 1e-9, worst


def test_open_loop_paper_eq23_tracks_prsviz(tmp_path):
    """MuJoCo driven by prsviz's open-loop forces along paper-eq23 follows prsviz's simulated
    motion. The tolerance comes from what separates the two engines:

    - MuJoCo's constraints are soft: under the actuator forces each spherical joint opens by a
      steady gap v (about 1e-9 m with the model's solref 0.0005 s / solimp 0.9999), and the
      sliders are off by about that much from the start;
    - RK4 at 1e-4 s with the force held over each step (its mid-step value): O(dt²) in τ,
      below 1e-12 m here;
    - the open-loop motion is unstable (growth 15.7/s), so any difference grows by e^(λt).

    So |Δh(t)| ≤ 2 v while e^(λt) is small (the first 0.2 s), and later the difference grows at
    prsviz's rate λ (within 5 %). The run covers the first second (the unstable growth makes a
    longer open-loop comparison meaningless: by 1 s it is already 6e6 times its seed)."""
    m = model(tmp_path, "paper")
    d = mujoco.MjData(m)
    dt = m.opt.timestep
    duration = 1.0
    traj = tmp_path / "eq23-1s.toml"
    traj.write_text(
        'name = "paper-eq23, first second"\n'
        "duration = 1.0\n"
        'alpha = "pi*t/90"\nbeta = 0.0\nz = "0.084846 + 0.005*t^3"\n')
    steps = round(duration / dt)
    forces = tmp_path / "forces.csv"
    prsviz("export", "--trajectory", str(traj), "--samples", str(steps + 1), "--out", str(forces))
    rows = list(csv.DictReader(forces.open()))
    tau = np.array([[float(r[f"tau{i}"]) for i in (1, 2, 3)] for r in rows])
    simulated = tmp_path / "sim.csv"
    prsviz("simulate", "--trajectory", str(traj), "--samples", "101", "--out", str(simulated))
    ours = {round(float(r["t"]), 9): np.array([float(r[f"h{i}"]) for i in (1, 2, 3)])
            for r in csv.DictReader(simulated.open())}
    h_home = np.array([float(rows[0][f"h{i}"]) for i in (1, 2, 3)])
    # At t = 0 the trajectory is at home: qpos0, with the trajectory's slider rates.
    mujoco.mj_forward(m, d)
    d.qvel[:] = null_space(m, d) @ np.array([float(rows[0][f"hd{i}"]) for i in (1, 2, 3)])
    slides = [m.jnt_qposadr[m.joint(f"slide{i + 1}").id] for i in range(3)]
    gap = 0.0
    diff = {}
    for k in range(steps):
        d.ctrl[:] = 0.5 * (tau[k] + tau[k + 1])
        mujoco.mj_step(m, d)
        gap = max(gap, violation(m, d))
        t = round((k + 1) * dt, 9)
        if t in ours:
            diff[t] = np.abs(d.qpos[slides] + h_home - ours[t]).max()
    assert len(diff) == 100
    assert gap < 1e-8, f"the spherical joints opened by {gap} m: the constraints are too soft"
    for t, e in diff.items():
        if t <= 0.2:
            assert e <= 2 * gap, (t, e, gap)
    growth = math.log(diff[1.0] / diff[0.5]) / 0.5
    print(f"gap {gap:.3e} m; |dh| {diff[0.1]:.3e} m at 0.1 s, {diff[0.2]:.3e} at 0.2 s, "
          f"{diff[1.0]:.3e} at 1 s; growth {growth:.3f}/s")
    assert abs(growth - OPEN_LOOP_GROWTH_PER_S) <= 0.05 * OPEN_LOOP_GROWTH_PER_S, growth


@pytest.mark.parametrize("alpha_deg,beta_deg", [(0, 0), (9, -16), (20, 20)])
def test_pd_crosstalk_matches_mujoco(alpha_deg, beta_deg):
    """`prsviz crosstalk`'s simulated X (leg 1 stepped by 1 mm) against MuJoCo running the same
    PD as position actuators (kp = K_p, kv = K_d, evaluated in every RK4 stage) with the static
    forces on the motors. MuJoCo holds the pose first (its soft constraints sag a little under
    the forces, docs/simulation.md), then steps leg 1's set-point; each other leg's peak
    departure is read off MuJoCo's 1e-4 s steps (which miss a peak by at most (ω Δt)²/8 of it,
    1.4e-4 at ω = 330/s). Measured agreement: docs/crosstalk.md, "Checks"."""
    gains = (2000.0, 4.0)
    xml = prsviz("mjcf", "--preset", "paper", "--out", "-")
    pd = "".join(f'    <position name="pd{i}" joint="slide{i}" kp="{gains[0]}" kv="{gains[1]}"/>\n'
                 for i in (1, 2, 3))
    m = mujoco.MjModel.from_xml_string(xml.replace("  </actuator>", pd + "  </actuator>"))
    d = mujoco.MjData(m)
    alpha, beta = math.radians(alpha_deg), math.radians(beta_deg)
    x = json.loads(prsviz("crosstalk", "--json", "--alpha", repr(alpha), "--beta", repr(beta)))
    p = pose("paper", alpha, beta)
    home = pose("paper", 0.0, 0.0)
    d.qpos[:] = qpos_of(m, p, home)
    mujoco.mj_forward(m, d)
    slides = [m.jnt_qposadr[m.joint(f"slide{i + 1}").id] for i in range(3)]
    held = np.array(p["slider_heights_m"]) - np.array(home["slider_heights_m"])
    d.ctrl[0:3] = p["static_forces_n"]
    d.ctrl[3:6] = held
    for _ in range(round(0.3 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    rest = d.qpos[slides].copy()
    gap = violation(m, d)
    d.ctrl[3] += 1e-3
    peak = np.zeros(3)
    for _ in range(round(x["duration_secs"] / m.opt.timestep)):
        mujoco.mj_step(m, d)
        peak = np.maximum(peak, np.abs(d.qpos[slides] - rest))
    ours = np.array(x["nonlinear_m"][0])
    rel = np.abs(peak[1:] - ours[1:]) / ours[1:]
    print(f"α {alpha_deg}°, β {beta_deg}°: MuJoCo {peak[1:] * 1e6} µm, prsviz {ours[1:] * 1e6} µm, "
          f"relative {rel}, gap {gap:.2e} m, rest {np.abs(rest - held).max():.2e} m from the pose")
    assert gap < 1e-8
    # The sampling's 1.4e-4 and the constraints' softness: measured 6e-6 to 1.1e-4.
    assert (rel < 3e-4).all(), rel


def quat_to_alpha_beta(q):
    """α, β of the platform's orientation quaternion (w, x, y, z), T = Rz(γ) Ry(β) Rx(α)."""
    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, np.asarray(q, dtype=np.float64))
    r = r.reshape(3, 3)
    return math.atan2(r[2, 1], r[2, 2]), -math.asin(r[2, 0])


def mujoco_log(tmp_path, truth_path, excite, quantum_m, force_noise_n, seed):
    """MuJoCo's run of the mechanism `truth_path` along the trajectory `excite` (10 s) by a
    digital drive at 10 kHz (the paper's nominal feedforward plus slider PD, each force held
    over a MuJoCo step), logged at 1 kHz with encoders quantised to `quantum_m`, force noise of
    `force_noise_n` and the forces one control period late: the CSV written, and MuJoCo's
    platform (α, β, z) at each logged sample."""
    m = mujoco.MjModel.from_xml_string(prsviz("mjcf", "--mechanism", str(truth_path), "--out", "-"))
    d = mujoco.MjData(m)
    dt = m.opt.timestep
    duration = 10.0
    steps = round(duration / dt)
    nominal = tmp_path / "nominal.csv"
    prsviz("export", "--trajectory", str(excite), "--samples", str(steps + 1), "--out", str(nominal))
    rows = list(csv.DictReader(nominal.open()))
    tau_ff = np.array([[float(r[f"tau{i}"]) for i in (1, 2, 3)] for r in rows])
    h_ref = np.array([[float(r[f"h{i}"]) for i in (1, 2, 3)] for r in rows])
    h_home = np.array(pose("paper", 0.0, 0.0)["slider_heights_m"])
    mujoco.mj_forward(m, d)
    slides = [m.jnt_qposadr[m.joint(f"slide{i + 1}").id] for i in range(3)]
    slide_dofs_ = [m.jnt_dofadr[m.joint(f"slide{i + 1}").id] for i in range(3)]
    kp, kd = 2000.0, 4.0
    rng = np.random.default_rng(seed)
    log, platform = [], []
    previous = None
    for k in range(steps):
        h = d.qpos[slides] + h_home
        u = 0.5 * (tau_ff[k] + tau_ff[k + 1]) + kp * (h_ref[k] - h) - kd * d.qvel[slide_dofs_]
        if k % 10 == 0:
            # The drive reports the force it applied over the last control period.
            late = u if previous is None else previous
            log.append([k * dt, *(np.round(h / quantum_m) * quantum_m),
                        *(late + rng.normal(0.0, force_noise_n, 3))])
            platform.append([*quat_to_alpha_beta(d.qpos[3:7]), d.qpos[2]])
        previous = u
        d.ctrl[0:3] = u
        mujoco.mj_step(m, d)
    run = tmp_path / "run.csv"
    with run.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", "h1", "h2", "h3", "tau1", "tau2", "tau3"])
        w.writerows([[repr(float(v)) for v in row] for row in log])
    return run, np.array(platform)


def truth_mechanism(tmp_path):
    """The paper's mechanism with the platform 30 % heavier, the link 30 % lighter, the slider
    20 % heavier and viscous friction 0.5 N·s/m: its file, and its parameters by name."""
    text = (ROOT / "assets" / "mechanisms" / "paper.toml").read_text()
    text = (text.replace("mass_kg = 0.08500249", "mass_kg = 0.110503237")
                .replace("mass_kg = 0.002705", "mass_kg = 0.0018935")
                .replace("mass_kg = 0.0009738", "mass_kg = 0.00116856\n"
                         "friction_viscous_n_s_per_m = 0.5"))
    truth_path = tmp_path / "truth.toml"
    truth_path.write_text(text)
    truth = {"platform.mass_kg": 0.110503237, "platform.inertia_xx": 2.838e-5,
             "platform.inertia_xy": 0.0, "platform.inertia_xz": 0.0,
             "platform.inertia_yy": 2.838e-5, "platform.inertia_yz": 0.0,
             "platform.inertia_zz": 5.314e-5, "link.mass_kg": 0.0018935,
             "link.inertia_axis": 1.145e-6, "slider.mass_kg": 0.00116856,
             "slider.friction_coulomb_n": 0.0, "slider.friction_viscous_n_s_per_m": 0.5}
    return truth_path, truth


def test_identification_from_mujoco_measurements(tmp_path):
    """"Measurements" made with MuJoCo, an independent simulator, of a mechanism whose masses
    and friction are not the paper's, driven along the excitation trajectory by a digital
    drive at 10 kHz (the paper's nominal feedforward plus slider PD, each force held over a
    MuJoCo step), logged at 1 kHz with 0.1 µm encoder quantisation, 1 mN force noise and the
    forces one control period (0.1 ms) late. `prsviz replay` of the log gives MuJoCo's platform
    pose within the quantisation's effect; `prsviz identify` on the paper's prior finds every
    mass and inertia base parameter within three standard deviations of the truth's value of
    that combination, the viscous friction within 3 % (see below), and the residual falls to
    the noise. Friction here is viscous only: MuJoCo's dry friction
    (`frictionloss`) is a soft constraint, not prsviz's smoothed Coulomb law, and identifying it
    from MuJoCo is not a check of prsviz. docs/measured-data.md."""
    truth_path, truth = truth_mechanism(tmp_path)
    excite = ROOT / "tests" / "mujoco" / "excite-paper.toml"
    run, platform = mujoco_log(tmp_path, truth_path, excite, 1e-7, 1e-3, 5)
    replayed = tmp_path / "replay.csv"
    prsviz("replay", "--data", str(run), "--mechanism", str(truth_path), "--out", str(replayed))
    rep = list(csv.DictReader(replayed.open()))
    ours = np.array([[float(r["alpha"]), float(r["beta"]), float(r["z"])] for r in rep])
    # 0.1 µm on a slider tilts the platform by about 0.1 µm / (1.5 r) = 2e-6 rad; MuJoCo's
    # soft constraints open the spherical joints by about 1e-9 m.
    err = np.abs(ours - platform).max(axis=0)
    print(f"replayed pose against MuJoCo's: |Δα| {err[0]:.2e}, |Δβ| {err[1]:.2e} rad, "
          f"|Δz| {err[2]:.2e} m")
    assert err[0] < 5e-6 and err[1] < 5e-6 and err[2] < 5e-7, err
    report = json.loads(prsviz("identify", "--data", str(run), "--json",
                               "--out", str(tmp_path / "identified.toml")))
    assert report["unidentifiable"] == ["link.mass_kg"]
    friction = {}
    for b in report["base"]:
        t = truth[b["pivot"]] + sum(c * truth[name] for name, c in b["absorbs"])
        sigmas = (b["estimate"] - t) / b["std"]
        print(f"{b['combination']:<48} {b['estimate']:>13.6e} ± {b['std']:.2e}  truth {t:.6e}"
              f"  ({sigmas:+.2f} σ)")
        if b["pivot"].startswith("slider.friction"):
            friction[b["pivot"]] = b["estimate"]
        else:
            assert abs(sigmas) < 3.0, b["combination"]
    # The friction pair carries the smoothing's bias (0.76 % on a noiseless log at the default
    # window, vanishing as the window shrinks) and this seed's noise (docs/measured-data.md,
    # "The friction pair, explained"): b 1.9 % high (3.5 σ) with a Coulomb term of −5.5e-5 N
    # (4.3 σ) beside it. It is bounded here by what it was measured to be, with a margin.
    assert abs(friction["slider.friction_viscous_n_s_per_m"] / 0.5 - 1.0) < 0.03, friction
    assert abs(friction["slider.friction_coulomb_n"]) < 1e-4, friction
    before, after = report["residual_rms_prior_n"], report["residual_rms_identified_n"]
    print(f"residual RMS: prior {before}, identified {after} N")
    assert max(after) < 1.5e-3 and min(before) > 10 * max(after)


def test_an_excitation_for_identifiability_identifies_what_it_predicts(tmp_path):
    """issue 37 §4 on an independent simulator: `prsviz excite --harmonics 12` for the paper's
    mechanism (the predicted relative standard deviations' geometric mean minimised), run in
    MuJoCo on the test's truth (masses 20–30 % off the prior's, viscous friction) over 10 s,
    logged at 1 kHz with 1 µm encoders and 10 mN force noise as issue 37 has it, identified on
    the paper's prior. Every base parameter the excitation predicts within 10 % (the masses,
    the friction and the platform's I_xx: docs/measured-data.md, "What the paper's mechanism
    allows") is found within 10 %, with a standard deviation within 0.67–1.5 of the
    prediction's (made on the prior, not the truth, and for force noise only), and each mass
    and inertia estimate within three standard deviations of the truth."""
    truth_path, truth = truth_mechanism(tmp_path)
    excite = tmp_path / "excite.toml"
    plan = json.loads(prsviz("excite", "--preset", "paper", "--harmonics", "12",
                             "--force-noise-n", "0.01", "--rate-hz", "1000", "--json",
                             "--out", str(excite)))
    assert plan["objective"] == "rsd" and plan["duration_secs"] == 10.0
    predicted = {p["pivot"]: p for p in plan["predicted"]}
    run, _ = mujoco_log(tmp_path, truth_path, excite, 1e-6, 1e-2, 9)
    report = json.loads(prsviz("identify", "--data", str(run), "--json",
                               "--out", str(tmp_path / "identified.toml")))
    assert report["uncertainty"]["method"] == "blocks"
    checked = 0
    for b in report["base"]:
        p = predicted[b["pivot"]]
        t = truth[b["pivot"]] + sum(c * truth[name] for name, c in b["absorbs"])
        sigmas = (b["estimate"] - t) / b["std"]
        print(f"{b['combination']:<48} predicted {100 * p['relative_std']:8.2f} %, found "
              f"{100 * b['relative_std']:8.2f} %  ({sigmas:+.2f} σ from the truth)")
        if p["relative_std"] > 0.1:
            continue
        checked += 1
        assert b["relative_std"] <= 0.1, b["combination"]
        assert 0.67 <= b["std"] / p["std"] <= 1.5, (b["combination"], b["std"], p["std"])
        if not b["pivot"].startswith("slider.friction"):
            assert abs(sigmas) < 3.0, b["combination"]
    assert checked >= 5
    assert "platform.inertia_xx" in [
        p["pivot"] for p in plan["predicted"] if p["relative_std"] <= 0.1]


def built(tmp_path, link_radius_m, clearance_m):
    """paper-built with its links `link_radius_m` thick and `clearance_m` allowed: a mechanism
    file where parts meet inside the map (docs/real-machine.md)."""
    text = (ROOT / "assets" / "mechanisms" / "paper-built.toml").read_text()
    lines = []
    for line in text.splitlines():
        if line.startswith("link_radius_m"):
            line = f"link_radius_m = {link_radius_m!r}"
        elif line.startswith("clearance_m"):
            line = f"clearance_m = {clearance_m!r}"
        lines.append(line)
    path = tmp_path / "thick.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def part_of(geom):
    """The prsviz part a geom of the MJCF belongs to (crates/prsviz-core/src/mjcf.rs)."""
    if geom.startswith("link"):
        return geom[:5]
    if geom.startswith("pin"):
        return "slider" + geom[3]
    if geom == "plate" or geom.startswith("ball"):
        return "platform"
    return geom


def pair_name(g1, g2):
    """prsviz's name of the pair two geoms' parts make: links first (the lower first), then the
    platform."""
    a, b = part_of(g1), part_of(g2)
    rank = lambda p: (0 if p.startswith("link") else 1 if p == "platform" else 2, p)
    a, b = sorted([a, b], key=rank)
    return f"{a}-{b}"


def test_mujoco_finds_the_interference_prsviz_reports(tmp_path):
    """The MJCF of a mechanism with [shapes] carries every part's solid and a contact pair for
    every two that are not joined: at poses over ±50° MuJoCo's smallest contact distance (every
    pair's margin opened to 5 cm) is prsviz's clearance, between the same two parts, to 1e-6 m
    (MuJoCo's convex collision tolerance); with the margins as written (the clearance allowed),
    MuJoCo reports a contact closer than the clearance exactly at the poses where prsviz reports
    interference, between the pairs it names. The hinges carry the
    revolute range less the home angle, the motors the drives' force."""
    mech = built(tmp_path, 0.004, 0.001)
    xml = tmp_path / "thick.xml"
    prsviz("mjcf", "--mechanism", str(mech), "--out", str(xml))
    m = mujoco.MjModel.from_xml_path(str(xml))
    d = mujoco.MjData(m)

    def at(alpha, beta, z=None):
        args = ["pose", "--json", "--mechanism", str(mech), "--alpha", repr(alpha),
                "--beta", repr(beta)]
        if z is not None:
            args += ["--z", repr(z)]
        return json.loads(prsviz(*args))

    home = at(0.0, 0.0)
    assert np.allclose(m.actuator_forcerange, [[-5.0, 5.0]] * 3)
    hinge_home = math.radians(home["revolute1_deg"])
    for i in range(3):
        lo, hi = m.jnt_range[m.joint(f"hinge{i + 1}").id]
        assert abs(lo - (math.radians(-10.0) - hinge_home)) < 1e-12
        assert abs(hi - (math.radians(60.0) - hinge_home)) < 1e-12
    margin = m.pair_margin.copy()
    assert np.all(margin == 0.001) and np.all(m.pair_gap == 0.001)
    rng = np.random.default_rng(11)
    met, free, checked = 0, 0, 0
    for _ in range(60):
        alpha, beta = (float(x) for x in rng.uniform(-0.87, 0.87, size=2))
        z = home["z_m"] + float(rng.uniform(-0.01, 0.01))
        try:
            p = at(alpha, beta, z)
        except subprocess.CalledProcessError:
            continue  # a leg cannot reach
        d.qpos[:] = qpos_of(m, p, home)
        # The hinge is the revolute angle less its home value.
        for i in range(3):
            q = d.qpos[m.jnt_qposadr[m.joint(f"hinge{i + 1}").id]]
            assert abs(q + hinge_home - math.radians(p[f"revolute{i + 1}_deg"])) < 1e-9
        m.pair_margin[:] = 0.05
        m.pair_gap[:] = 0.05
        mujoco.mj_forward(m, d)
        assert violation(m, d) < 1e-12
        contacts = [(d.contact[k].dist, pair_name(m.geom(d.contact[k].geom1).name,
                                                  m.geom(d.contact[k].geom2).name))
                    for k in range(d.ncon)]
        dist, pair = min(contacts)
        assert abs(dist - p["clearance_m"]) < 1e-6, (dist, p["clearance_m"], alpha, beta)
        if abs(sorted(contacts)[1][0] - dist) > 1e-6 if len(contacts) > 1 else True:
            assert pair == p["closest_pair"], (pair, p["closest_pair"])
        m.pair_margin[:] = margin
        m.pair_gap[:] = margin
        mujoco.mj_forward(m, d)
        # MuJoCo may list a contact a little beyond the margin (its narrow phase keeps what its
        # bounding test let through); the distance it gives decides.
        theirs = {pair_name(m.geom(d.contact[k].geom1).name, m.geom(d.contact[k].geom2).name)
                  for k in range(d.ncon) if d.contact[k].dist < 0.001}
        ours = set(p["interfering"])
        # Away from the clearance itself (where rounding decides), the same pairs meet.
        if all(abs(c - 0.001) > 1e-6 for c, _ in contacts):
            assert theirs == ours, (alpha, beta, theirs, ours)
            checked += 1
            met += bool(ours)
            free += not ours
    print(f"interference: {checked} poses compared, {met} where parts meet, {free} free")
    assert checked >= 40 and met >= 10 and free >= 10, (checked, met, free)
