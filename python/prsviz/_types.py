"""The dictionaries prsviz's functions return, as TypedDicts: ``mypy --strict`` checks every key
and value a program reads from them (``prsviz.pose(m, 0, 0)["icl1"]`` is an error). They are
importable for annotations (``prsviz.Pose``, ``prsviz.ExportColumns``, ...) and exist at run
time, where ``python/tests`` checks each against what its function returns: the same keys, each
value of the type written here.

Keys that only some mechanisms or arguments give are optional (``total=False``): a built
machine's limits (docs/real-machine.md), ``sweep(matrices=True)``'s matrices, ``replay``'s
measured forces and commanded travels. Keys that are not Python identifiers (the parameters'
names, ``platform.mass_kg``) use the functional form.
"""

from typing import List, Optional, TypedDict, Union

import numpy as np
import numpy.typing as npt

_F = npt.NDArray[np.float64]
_B = npt.NDArray[np.bool_]
_S = npt.NDArray[np.str_]

# pose: one pose (every argument a number): floats, bools and small arrays.


class _PoseRequired(TypedDict):
    alpha: float
    beta: float
    z: float
    x: float
    y: float
    gamma: float
    reachable: bool
    ici1: float
    ici2: float
    ici3: float
    m1: float
    m2: float
    m3: float
    detJ: float
    beyond_singularity: bool
    near_singular: bool
    ici_valid: bool
    dominance_fails: _B
    delta: _F
    slider_heights_m: _F
    link_angles_rad: _F
    platform_points_m: _F
    sliders_m: _F
    J: _F
    M: _F
    M_g: _F
    G: _F
    static_forces_n: _F


class Pose(_PoseRequired, total=False):
    """``pose`` at one pose. With ``stiffness``: the natural modes; on a built machine: its
    joints' angles, the closest parts and the limit that binds."""

    stiffness_n_per_m: _F
    frequencies_hz: _F
    omega_rad_s: _F
    mode_shapes: _F
    spherical1_deg: float
    spherical2_deg: float
    spherical3_deg: float
    revolute1_deg: float
    revolute2_deg: float
    revolute3_deg: float
    clearance_m: float
    closest_pair: str
    limited_by: str


class _PoseArraysRequired(TypedDict):
    alpha: _F
    beta: _F
    z: _F
    x: _F
    y: _F
    gamma: _F
    reachable: _B
    ici1: _F
    ici2: _F
    ici3: _F
    m1: _F
    m2: _F
    m3: _F
    detJ: _F
    beyond_singularity: _B
    near_singular: _B
    ici_valid: _B
    dominance_fails: _B
    delta: _F
    slider_heights_m: _F
    link_angles_rad: _F
    platform_points_m: _F
    sliders_m: _F
    J: _F
    M: _F
    M_g: _F
    G: _F
    static_forces_n: _F


class PoseArrays(_PoseArraysRequired, total=False):
    """``pose`` over arrays of poses (broadcast as numpy does): every value an array of the
    broadcast shape, with the per-leg and matrix axes last."""

    stiffness_n_per_m: _F
    frequencies_hz: _F
    omega_rad_s: _F
    mode_shapes: _F
    spherical1_deg: _F
    spherical2_deg: _F
    spherical3_deg: _F
    revolute1_deg: _F
    revolute2_deg: _F
    revolute3_deg: _F
    clearance_m: _F
    closest_pair: _S
    limited_by: _S


class _DesignIndicesRequired(TypedDict):
    ici_mean: Optional[float]
    ici_max: Optional[float]
    dominance_min_kg: Optional[float]
    detj_min_m2: Optional[float]
    usable_fraction: float
    rho_mean: Optional[float]
    cond_mean: Optional[float]
    crosstalk_mean_m: Optional[float]
    crosstalk_max_m: Optional[float]
    cells: int


class DesignIndices(_DesignIndicesRequired, total=False):
    """``design_indices``: None where no cell of the region has the index (or, for the
    crosstalk, without ``crosstalk=True``)."""

    real_fraction: Optional[float]
    limit_removing_most: Optional[str]


class CrosstalkPose(TypedDict):
    alpha_rad: float
    beta_rad: float
    z_m: float


class CrosstalkGains(TypedDict):
    kp_n_per_m: _F
    kd_ns_per_m: _F


class Crosstalk(TypedDict):
    """``crosstalk``: the matrices row i the leg stepped."""

    nonlinear_m: _F
    linear_m: _F
    kappa: _F
    ici: _F
    delta: _F
    poles_per_s: _F
    pose: CrosstalkPose
    start_pose: CrosstalkPose
    gains: CrosstalkGains
    step_m: float
    rise_secs: float
    duration_secs: float
    decay_fraction: float
    control: str
    controller_mechanism: Optional[str]


class IdentifiedBase(TypedDict):
    """One base parameter of ``identify``'s report."""

    combination: str
    pivot: str
    absorbs: List[List[Union[str, float]]]  # [parameter, coefficient] pairs
    unit: str
    estimate: float
    std: float
    std_independent: float
    relative_std: float
    size: float
    identified_by_run: bool
    prior: float
    identified: float


class FarFromPrior(TypedDict):
    """A parameter written more than 3 times or less than a third of its prior."""

    parameter: str
    prior: float
    written: float
    ratio: float


class IdentifyUncertainty(TypedDict):
    method: str
    blocks: int
    block_secs: Optional[float]


Parameters = TypedDict(
    "Parameters",
    {
        "platform.mass_kg": float,
        "platform.inertia_xx": float,
        "platform.inertia_xy": float,
        "platform.inertia_xz": float,
        "platform.inertia_yy": float,
        "platform.inertia_yz": float,
        "platform.inertia_zz": float,
        "link.mass_kg": float,
        "link.inertia_axis": float,
        "slider.mass_kg": float,
        "slider.friction_coulomb_n": float,
        "slider.friction_viscous_n_s_per_m": float,
    },
)
Parameters.__doc__ = "Every parameter identify estimates, by its mechanism file's name."


class IdentifyReport(TypedDict):
    """``identify``'s report, as ``prsviz identify --json`` prints it."""

    samples: int
    span_secs: List[float]
    transient_until_secs: Optional[float]
    transient_from_secs: Optional[float]
    window_secs: float
    slow_left_out: int
    uncertainty: IdentifyUncertainty
    not_identified: List[str]
    far_from_prior: List[FarFromPrior]
    base: List[IdentifiedBase]
    unidentifiable: List[str]
    condition_number: float
    leg_sigma_n: List[float]
    residual_rms_prior_n: List[float]
    residual_rms_base_n: List[float]
    residual_rms_identified_n: List[float]
    optimum_consistent: bool
    at_floor: List[str]
    inertia_raised: bool
    prior: Parameters
    identified: Parameters


# The columns of export, simulate, replay and sweep: arrays named as the CSV's header, float64
# but where said.


class _ExportRequired(TypedDict):
    t: _F
    alpha: _F
    beta: _F
    z: _F
    x: _F
    y: _F
    gamma: _F
    h1: _F
    h2: _F
    h3: _F
    hd1: _F
    hd2: _F
    hd3: _F
    hdd1: _F
    hdd2: _F
    hdd3: _F
    tau1: _F
    tau2: _F
    tau3: _F
    ici1: _F
    ici2: _F
    ici3: _F
    m1: _F
    m2: _F
    m3: _F
    detJ: _F


class ExportColumns(_ExportRequired, total=False):
    """``export``'s columns (N,); a built machine adds its limits' (``limited_by`` of str)."""

    spherical1_deg: _F
    spherical2_deg: _F
    spherical3_deg: _F
    revolute1_deg: _F
    revolute2_deg: _F
    revolute3_deg: _F
    clearance_m: _F
    limited_by: _S


class _SimulateRequired(_ExportRequired):
    href1: _F
    href2: _F
    href3: _F
    err1: _F
    err2: _F
    err3: _F
    energy_j: _F


class SimulateColumns(_SimulateRequired, total=False):
    """``simulate``'s columns: ``export``'s of the simulated motion, the set-points, the tracking
    errors and the energy; with a built machine's drives, whether each drive saturated (bool)."""

    saturated1: _B
    saturated2: _B
    saturated3: _B


class _ReplayRequired(_ExportRequired):
    hm1: _F
    hm2: _F
    hm3: _F


class ReplayColumns(_ReplayRequired, total=False):
    """``replay``'s columns: ``export``'s of the measured motion and the measured travels; with
    ``tau`` the measured forces and residuals, with ``href`` the commanded travels and errors."""

    tau_meas1: _F
    tau_meas2: _F
    tau_meas3: _F
    res1: _F
    res2: _F
    res3: _F
    href1: _F
    href2: _F
    href3: _F
    err1: _F
    err2: _F
    err3: _F


class _SweepRequired(TypedDict):
    alpha: _F
    beta: _F
    z: _F
    x: _F
    y: _F
    gamma: _F
    ici1: _F
    ici2: _F
    ici3: _F
    m1: _F
    m2: _F
    m3: _F
    detJ: _F
    reachable: _B
    beyond_singularity: _B


class SweepColumns(_SweepRequired, total=False):
    """``sweep``'s columns, shaped as the grid; ``matrices=True`` adds J, M, M_g (*grid, 3, 3), a
    built machine its limits'."""

    J: _F
    M: _F
    M_g: _F
    spherical1_deg: _F
    spherical2_deg: _F
    spherical3_deg: _F
    revolute1_deg: _F
    revolute2_deg: _F
    revolute3_deg: _F
    clearance_m: _F
    limited_by: _S


class CrosstalkMap(TypedDict):
    """``crosstalk_map``, shaped as the grid (``linear_m`` (*grid, 3, 3))."""

    crosstalk_max_m: _F
    crosstalk_mean_m: _F
    kappa_max: _F
    ici_max: _F
    detJ: _F
    linear_m: _F
