"""prsviz from Python: the 3-PRS parallel mechanism's kinematics, dynamics and inertia coupling
index, computed by the same Rust code as the ``prsviz`` command line, to the bit.

>>> import prsviz
>>> mech = prsviz.Mechanism.preset("paper")
>>> round(prsviz.pose(mech, 0.0, 0.0)["ici1"], 6)
0.31558
>>> prsviz.sweep(mech, [0.0, 0.1], [0.0, 0.1, 0.2], matrices=True)["M_g"].shape
(2, 3, 3, 3)

Functions: :func:`pose`, :func:`export`, :func:`sweep`, :func:`render`, :func:`html`, :func:`design_indices`,
:func:`simulate`, :func:`mjcf`, :func:`crosstalk`, :func:`crosstalk_map`; designs: :meth:`Mechanism.with_fields`. Errors: ``TypeError``
(a wrong type) and ``ValueError`` (a wrong value), each naming the parameter;
``FileNotFoundError`` (a missing file); :class:`PoseError` (a ``ValueError``: a pose the
mechanism cannot take) and :class:`SimulationStopped` (a ``PoseError``: a simulation that stopped
early, with the rows before it). docs/python.md in the repository is the reference. A trajectory that is
usable but passes near a singularity or where some M_i <= 0 gives a :class:`TrajectoryWarning`
(a ``UserWarning``) per problem, through :mod:`warnings`. The GIL is released while Rust computes.
"""

import os as _os

from . import _prsviz
from ._types import (  # the returned dictionaries' types, for annotations
    Crosstalk,
    CrosstalkGains,
    CrosstalkMap,
    CrosstalkPose,
    DesignIndices,
    ExportColumns,
    FarFromPrior,
    IdentifiedBase,
    IdentifyReport,
    IdentifyUncertainty,
    Parameters,
    Pose,
    PoseArrays,
    ReplayColumns,
    SimulateColumns,
    SweepColumns,
)
from ._prsviz import (
    Mechanism,
    Page,
    PoseError,
    SimulationStopped,
    TrajectoryWarning,
    __version__,
    crosstalk,
    crosstalk_map,
    design_indices,
    export,
    html,
    identify,
    mjcf,
    pose,
    render,
    replay,
    simulate,
    sweep,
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

# A forked child (multiprocessing's default start method on Linux) has none of the parent's
# threads: the package then starts a thread pool of its own at the child's first call.
if hasattr(_os, "register_at_fork"):
    _os.register_at_fork(after_in_child=_prsviz._after_fork_in_child)
