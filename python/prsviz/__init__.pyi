"""Type stubs of prsviz (the compiled module prsviz._prsviz)."""

from os import PathLike
from typing import Any, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

Floats = Union[float, Sequence[float], npt.NDArray[np.float64]]
Axis = Union[float, Tuple[float, float, int]]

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

class Mechanism:
    """A 3-PRS mechanism: a preset, a mechanism file, or mechanism TOML text. SI units."""

    @staticmethod
    def preset(name: str) -> "Mechanism": ...
    @staticmethod
    def presets() -> list[str]: ...
    @staticmethod
    def from_toml(path: Union[str, "PathLike[str]"]) -> "Mechanism": ...
    @staticmethod
    def from_str(text: str) -> "Mechanism": ...
    @staticmethod
    def design_fields() -> list[str]: ...
    def with_fields(self, fields: dict[str, float]) -> "Mechanism":
        """This design with fields changed by TOML path, validated; the home height follows
        changes of R, r, l or θ unless ``geometry.home_z_m`` is given."""
    def to_toml(self) -> str: ...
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
    def platform_inertia_kgm2(self) -> list[list[float]]: ...
    @property
    def link_mass_kg(self) -> float: ...
    @property
    def link_inertia_kgm2(self) -> list[list[float]]: ...
    @property
    def slider_mass_kg(self) -> float: ...
    @property
    def actuator_stiffness_n_per_m(self) -> Optional[float]: ...
    @property
    def gravity_mps2(self) -> list[float]: ...

def pose(
    mech: Mechanism,
    alpha: float,
    beta: float,
    z: Optional[float] = None,
    stiffness: Optional[Union[float, Sequence[float]]] = None,
) -> dict[str, Any]:
    """Everything ``prsviz pose --json`` reports at one pose (radians, metres)."""

def export(
    mech: Mechanism, trajectory: str, samples: Optional[int] = None
) -> dict[str, npt.NDArray[np.float64]]:
    """The ``export`` columns of a trajectory (a built-in name, a path, or TOML text)."""

def sweep(
    mech: Mechanism, alpha: Floats, beta: Floats, z: Optional[Floats] = None
) -> dict[str, npt.NDArray[Any]]:
    """The ``sweep`` columns over the grid alpha × beta × z, each shaped as the grid: an axis
    given as an array is a dimension (alpha, beta, z in that order, ``indexing="ij"``), one given
    as a float (or z left out) none; ``ravel()`` is the CSV's row order. NaN where the CSV is
    empty; ``reachable`` and ``beyond_singularity`` are bool arrays."""

def render(
    mech: Mechanism,
    alpha: float,
    beta: float,
    z: Optional[float] = None,
    size: Tuple[int, int] = (1280, 720),
    azimuth: float = 75.0,
    elevation: float = 24.0,
    distance: Optional[float] = None,
    target: Optional[Tuple[float, float, float]] = None,
    orthographic: bool = False,
    ici_range: Tuple[float, float] = (0.0, 0.6),
    text: bool = True,
) -> npt.NDArray[np.uint8]:
    """A frame as ``prsviz render`` draws it: H × W × 4 uint8 (RGBA)."""

def design_indices(
    mech: Mechanism,
    alpha: Optional[Axis] = None,
    beta: Optional[Axis] = None,
    z: Optional[Axis] = None,
) -> dict[str, Optional[float]]:
    """The global coupling indices over a region (default ±10°, 21 × 21, home height)."""

def simulate(
    mech: Mechanism,
    trajectory: Optional[str] = None,
    *,
    alpha: float = 0.0,
    beta: float = 0.0,
    z: Optional[float] = None,
    control: Optional[Literal["open-loop", "pd", "none"]] = None,
    kp: Optional[Union[float, Sequence[float]]] = None,
    kd: Optional[Union[float, Sequence[float]]] = None,
    feedforward: Literal["reference", "gravity", "none"] = "reference",
    steps: Optional[Sequence[Union[str, Tuple[int, float, float]]]] = None,
    duration: Optional[float] = None,
    samples: Optional[int] = None,
    wrench: Optional[Tuple[float, float, float, float, float, float]] = None,
) -> dict[str, npt.NDArray[np.float64]]:
    """The forward simulation, as ``prsviz simulate`` runs it: the ``simulate`` CSV's columns
    (``export``'s of the simulated motion, then href1..3, err1..3, energy_j). A trajectory is
    tracked open loop (default) or with ``control="pd"`` (``kp`` N/m, ``kd`` N·s/m, per slider
    or one value); without one the pose alpha, beta, z is held. ``steps``: set-point steps,
    ``"1=2mm@0.05"`` or ``(leg, delta_m, at_s)``. Raises :class:`SimulationStopped` when the
    run stops early."""

def mjcf(mech: Mechanism, timestep: float = 1e-4) -> str:
    """The mechanism as a MuJoCo model (MJCF text), as ``prsviz mjcf`` writes it."""
