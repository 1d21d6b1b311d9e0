"""Type stubs of prsviz (the compiled module prsviz._prsviz). docs/python.md is the reference:
every function's parameters, returns (shapes, dtypes, units) and exceptions."""

from os import PathLike
from typing import Any, Literal, Optional, Sequence, Tuple, Union, final, overload

import numpy as np
import numpy.typing as npt

# The returned dictionaries, typed key by key (each checked against its function in python/tests).
from ._types import (
    Crosstalk as Crosstalk,
    CrosstalkGains as CrosstalkGains,
    CrosstalkMap as CrosstalkMap,
    CrosstalkPose as CrosstalkPose,
    DesignIndices as DesignIndices,
    ExportColumns as ExportColumns,
    FarFromPrior as FarFromPrior,
    IdentifiedBase as IdentifiedBase,
    IdentifyReport as IdentifyReport,
    IdentifyUncertainty as IdentifyUncertainty,
    Parameters as Parameters,
    Pose as Pose,
    PoseArrays as PoseArrays,
    ReplayColumns as ReplayColumns,
    SimulateColumns as SimulateColumns,
    SweepColumns as SweepColumns,
)

__all__ = [
    "Crosstalk",
    "CrosstalkGains",
    "CrosstalkMap",
    "CrosstalkPose",
    "DesignIndices",
    "ExportColumns",
    "FarFromPrior",
    "IdentifiedBase",
    "IdentifyReport",
    "IdentifyUncertainty",
    "Parameters",
    "Pose",
    "PoseArrays",
    "ReplayColumns",
    "SimulateColumns",
    "SweepColumns",
    "Mechanism",
    "Page",
    "PoseError",
    "SimulationStopped",
    "TrajectoryWarning",
    "__version__",
    "crosstalk",
    "crosstalk_map",
    "design_indices",
    "export",
    "html",
    "identify",
    "mjcf",
    "pose",
    "render",
    "replay",
    "simulate",
    "sweep",
]

__version__: str

# Private aliases (they exist only here, for the signatures).
_Real = Union[float, int, np.floating[Any], np.integer[Any]]
_Reals = Union[_Real, Sequence[_Real], npt.NDArray[np.floating[Any]], npt.NDArray[np.integer[Any]]]
_Path = Union[str, "PathLike[str]"]
# A range: a number, or a tuple (start, stop, count); a list would be values, and is refused.
_Axis = Union[_Real, Tuple[_Real, _Real, _Real]]
_PerLeg = Union[_Real, Sequence[_Real], npt.NDArray[np.float64]]

class PoseError(ValueError):
    """A pose (or a trajectory's pose) the mechanism cannot take: a leg cannot reach, a rail
    ends, or J is singular."""

class SimulationStopped(PoseError):
    """A simulation that stopped before its end (a leg out of reach, a rail's end, a singular
    J); the message names the time, the leg and the reason. ``columns`` holds the rows before
    the stop, like :func:`simulate`'s result."""

    columns: dict[str, npt.NDArray[np.float64]]

class TrajectoryWarning(UserWarning):
    """A trajectory the mechanism can follow, but near a singularity or where some M_i <= 0
    (the ICI is not valid there); issued by :func:`export` and :func:`simulate`."""

@final
class Mechanism:
    """A 3-PRS mechanism: a preset, a mechanism file, or mechanism TOML text. SI units.
    Immutable; compares by value, hashes, pickles and copies."""

    @staticmethod
    def preset(name: str) -> Mechanism: ...
    @staticmethod
    def presets() -> list[str]: ...
    @staticmethod
    def from_toml(path: _Path) -> Mechanism: ...
    @staticmethod
    def from_str(text: str) -> Mechanism: ...
    @staticmethod
    def design_fields() -> list[str]: ...
    def with_fields(self, fields: dict[str, _Real]) -> Mechanism:
        """This design with fields changed by TOML path, validated; the home height follows
        changes of R, r, l or θ unless ``geometry.home_z_m`` is given."""
    def to_toml(self) -> str: ...
    def __eq__(self, other: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __reduce__(self) -> tuple[Any, tuple[str]]: ...
    def __copy__(self) -> Mechanism: ...
    def __deepcopy__(self, memo: Any) -> Mechanism: ...
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def base_radius_m(self) -> float: ...
    @property
    def platform_radius_m(self) -> float: ...
    @property
    def link_length_m(self) -> float: ...
    @property
    def rail_inclination_deg(self) -> float: ...
    @property
    def home_z_m(self) -> float: ...
    @property
    def rail_min_m(self) -> Optional[float]: ...
    @property
    def rail_max_m(self) -> Optional[float]: ...
    @property
    def platform_mass_kg(self) -> float: ...
    @property
    def platform_inertia_kgm2(self) -> npt.NDArray[np.float64]: ...
    @property
    def link_mass_kg(self) -> float: ...
    @property
    def link_inertia_kgm2(self) -> npt.NDArray[np.float64]: ...
    @property
    def slider_mass_kg(self) -> float: ...
    @property
    def actuator_stiffness_n_per_m(self) -> Optional[float]: ...
    @property
    def gravity_mps2(self) -> npt.NDArray[np.float64]: ...
    def page(self) -> Page:
        """The full interactive page of :func:`html` holding the design's home pose."""
    def _repr_html_(self) -> str:
        """The design in a notebook, lightly: a still of its home pose and its key numbers
        (about 65 kB); :meth:`page` is the full page (0.75 MB)."""

@overload
def pose(  # type: ignore[overload-overlap]
    mech: Mechanism,
    alpha: _Real,
    beta: _Real,
    z: Optional[_Real] = None,
    stiffness: Optional[_PerLeg] = None,
) -> Pose: ...
@overload
def pose(
    mech: Mechanism,
    alpha: _Reals,
    beta: _Reals,
    z: Optional[_Reals] = None,
    stiffness: Optional[_PerLeg] = None,
) -> PoseArrays:
    """Everything ``prsviz pose`` reports, named as ``sweep``'s columns (``ici1``, ``m1``,
    ``detJ``; ``J``, ``M``, ``M_g`` as (3, 3) arrays); alpha, beta, z broadcast as numpy does."""

def export(
    mech: Mechanism, trajectory: _Path, samples: Optional[int] = None
) -> ExportColumns:
    """The ``export`` columns of a trajectory (a built-in name, a path, or TOML text with a
    newline)."""

def sweep(
    mech: Mechanism,
    alpha: _Reals,
    beta: _Reals,
    z: Optional[_Reals] = None,
    *,
    matrices: bool = False,
) -> SweepColumns:
    """The ``sweep`` columns over the grid alpha × beta × z, each shaped as the grid: an axis
    given as an array is a dimension (alpha, beta, z in that order, ``indexing="ij"``), one given
    as a number (or z left out) none; ``ravel()`` is the CSV's row order. NaN where the CSV is
    empty; ``reachable`` and ``beyond_singularity`` are bool arrays. ``matrices=True`` adds
    ``J``, ``M``, ``M_g`` of shape (*grid, 3, 3)."""

def render(
    mech: Mechanism,
    alpha: _Real,
    beta: _Real,
    z: Optional[_Real] = None,
    size: Sequence[int] = (1280, 720),
    azimuth: _Real = 75.0,
    elevation: _Real = 24.0,
    distance: Optional[_Real] = None,
    target: Optional[Sequence[_Real]] = None,
    orthographic: bool = False,
    ici_range: Sequence[_Real] = (0.0, 0.6),
    text: bool = True,
) -> npt.NDArray[np.uint8]:
    """A frame as ``prsviz render`` draws it: H × W × 4 uint8 (RGBA). Defaults: size
    (1280, 720), azimuth 75°, elevation 24°, the mechanism framed, perspective, ici_range
    (0, 0.6), text drawn."""

def design_indices(
    mech: Mechanism,
    alpha: Optional[_Axis] = None,
    beta: Optional[_Axis] = None,
    z: Optional[_Axis] = None,
    *,
    crosstalk: bool = False,
    kp: Optional[_PerLeg] = None,
    kd: Optional[_PerLeg] = None,
) -> DesignIndices:
    """The global coupling indices over a region (default ±10°, 21 × 21, home height); each
    axis a number or a tuple (start, stop, count) (a list is values, refused). ``cells`` is an int, the others floats or None.
    ``crosstalk=True`` adds ``crosstalk_mean_m`` and ``crosstalk_max_m`` (the linearised
    crosstalk of a 1 mm step under slider PD with ``kp``, ``kd``, default 2000 N/m and
    4 N·s/m); without it they are None."""

def simulate(
    mech: Mechanism,
    trajectory: Optional[_Path] = None,
    *,
    alpha: _Real = 0.0,
    beta: _Real = 0.0,
    z: Optional[_Real] = None,
    control: Optional[Literal["open-loop", "pd", "computed-torque", "decoupled", "none"]] = None,
    kp: Optional[_PerLeg] = None,
    kd: Optional[_PerLeg] = None,
    feedforward: Literal["reference", "gravity", "none"] = "reference",
    steps: Optional[Sequence[Union[str, Sequence[_Real]]]] = None,
    duration: Optional[_Real] = None,
    samples: Optional[int] = None,
    wrench: Optional[Sequence[_Real]] = None,
    controller: Optional[Mechanism] = None,
) -> SimulateColumns:
    """The forward simulation, as ``prsviz simulate`` runs it: the ``simulate`` CSV's columns
    (``export``'s of the simulated motion, then href1..3, err1..3, energy_j). A trajectory is
    tracked open loop (default) or with ``control="pd"`` (``kp`` N/m, ``kd`` N·s/m, per slider
    or one value); without one the pose alpha, beta, z (default 0, 0, home) is held.
    ``steps``: set-point steps, ``"1=2mm@0.05"`` or ``(leg, delta_m, at_s)``, or moves,
    ``"1=2mm@0.05~20ms"`` or ``(leg, delta_m, at_s, rise_s)``. Raises
    :class:`SimulationStopped` when the run stops early."""

def crosstalk(
    mech: Mechanism,
    alpha: _Real = 0.0,
    beta: _Real = 0.0,
    z: Optional[_Real] = None,
    *,
    kp: _PerLeg = 2000.0,
    kd: _PerLeg = 4.0,
    step: _Real = 0.001,
    rise_time: _Real = 0.0,
    control: Literal["pd", "computed-torque", "decoupled"] = "pd",
    controller: Optional[Mechanism] = None,
) -> Crosstalk:
    """The crosstalk matrix at a pose held by slider PD, as ``prsviz crosstalk --json`` prints
    it: ``nonlinear_m`` (simulated) and ``linear_m`` (linearised), (3, 3) float64 with row i the
    leg stepped by ``step`` m; ``ici``, ``delta`` (3,), ``kappa`` (3, 3), ``poles_per_s`` (6, 2);
    ``pose``, ``start_pose`` and ``gains`` dicts; ``step_m``, ``rise_secs``, ``duration_secs``,
    ``decay_fraction`` floats; ``control`` and ``controller_mechanism`` (computed torque's or
    decoupled control's model's name, else None). ``rise_time`` (s) moves each set-point along
    the minimum-jerk profile instead of stepping it."""

def crosstalk_map(
    mech: Mechanism,
    alpha: _Reals,
    beta: _Reals,
    z: Optional[_Real] = None,
    *,
    kp: _PerLeg = 2000.0,
    kd: _PerLeg = 4.0,
    step: _Real = 0.001,
) -> CrosstalkMap:
    """The linearised crosstalk over alpha × beta at height z: ``crosstalk_max_m``,
    ``crosstalk_mean_m``, ``kappa_max``, ``ici_max``, ``detJ`` shaped as the grid and
    ``linear_m`` (*grid, 3, 3); NaN where the pose cannot be reached or the loop does not
    settle."""

def mjcf(mech: Mechanism, timestep: _Real = 0.0001) -> str:
    """The mechanism as a MuJoCo model (MJCF text), as ``prsviz mjcf`` writes it (timestep
    default 1e-4 s)."""

def replay(
    mech: Mechanism,
    t: _Reals,
    h: npt.ArrayLike,
    *,
    tau: Optional[npt.ArrayLike] = None,
    href: Optional[npt.ArrayLike] = None,
    window: Optional[_Real] = None,
    degree: int = 3,
) -> ReplayColumns:
    """A measured run replayed on the model, as ``prsviz replay`` writes it: ``t`` (N,) s,
    strictly increasing; ``h`` (N, 3) measured slider travels (m); ``tau`` (N, 3) measured
    forces (N) and ``href`` (N, 3) commanded travels (m) where there are. Returns a dict of (N,)
    float64 arrays named by the replay CSV's header: ``export``'s columns of the measured motion
    (its pose by forward kinematics, rates and accelerations by the smoothing differentiator of
    ``window`` s, default 20 median spacings, and ``degree``, the model's forces ``tau1..3``,
    the ICI), ``hm1..3``, and ``tau_meas1..3``, ``res1..3`` (with ``tau``) and ``href1..3``,
    ``err1..3`` (with ``href``). ValueError names the sample (``sample[k]``) or the
    parameter."""

def identify(
    mech: Mechanism,
    t: _Reals,
    h: npt.ArrayLike,
    tau: npt.ArrayLike,
    *,
    window: Optional[_Real] = None,
    degree: int = 3,
    t_from: Optional[_Real] = None,
    t_to: Optional[_Real] = None,
) -> Tuple[Mechanism, IdentifyReport]:
    """The robot's masses, inertias and friction identified from a run with forces, ``mech``
    the prior (its geometry, and the parameters to start from). Returns the identified
    Mechanism (named "<prior> (identified)") and the report ``prsviz identify --json`` prints:
    ``base`` (list of dicts: ``combination``, ``pivot``, ``absorbs``, ``unit``, ``estimate``,
    ``std``, ``std_independent``, ``relative_std``, ``size``, ``identified_by_run``, ``prior``,
    ``identified``), ``uncertainty`` (``method`` "blocks" or "independent", ``blocks``,
    ``block_secs``), ``slow_left_out``,
    ``unidentifiable``, ``not_identified``, ``far_from_prior``, ``condition_number``,
    ``leg_sigma_n``, ``residual_rms_prior_n``, ``residual_rms_base_n``,
    ``residual_rms_identified_n``, ``optimum_consistent``, ``at_floor``, ``inertia_raised``,
    ``samples``, ``span_secs``, ``window_secs``, ``transient_until_secs``,
    ``transient_from_secs``, and ``prior`` and ``identified`` dicts of every parameter.
    ``t_from``/``t_to`` (s) fit only the samples at or after, at or before them (as
    ``--from``/``--to``); without them a start-up or closing transient the residual shows is
    left out. TypeError for a ``t_from``/``t_to`` that is not a number; ValueError for one not
    finite, ``t_from`` not before ``t_to``, or a span with no sample."""

@final
class Page:
    """A self-contained HTML page, as ``prsviz html`` writes it: ``html`` its text, ``save``
    writes it, a notebook shows it inline (``_repr_html_``, in an iframe)."""

    @property
    def html(self) -> str: ...
    def save(self, path: _Path) -> None: ...
    def __len__(self) -> int: ...
    def _repr_html_(self) -> str: ...

def html(
    mech: Mechanism,
    trajectory: _Path,
    samples: Optional[int] = None,
    ghost: Optional[Mechanism] = None,
    size: Optional[Sequence[int]] = None,
) -> Page:
    """The page of ``trajectory`` on ``mech``, the same bytes as ``prsviz html``: the 3D
    mechanism coloured by its live ICI, the workspace map, the plots, play/scrub; ``samples``
    over [0, duration] (default the file's, else 301; 2 to 20001), a ``ghost`` design, the 3D
    view's ``size`` (default (800, 500))."""
