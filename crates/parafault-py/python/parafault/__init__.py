"""parafault: fault tolerance of parallel manipulators after joint failure.

What a failed joint takes from the platform, whether the healthy joints of the leg
recover it fully or only partly, and with which correctional joint velocities
(*Motion Recovery after Joint Failure in Parallel Manipulators*, sec. 3, eq. 1-24).

Conventions: twists at the platform point P in the base frame, linear part first
(planar ``[vx, vy, wz]``, spatial ``[vx, vy, vz, wx, wy, wz]``); SI units and radians
(degrees only where ``degrees=True`` says so); legs and joints numbered from 1 where a
person names them (``"1.d"``). Arrays are numpy ``float64``.

The engine is the Rust library ``parafault``; this package only translates (see the
extension module ``parafault._parafault``). The type stub ``__init__.pyi`` documents
every name with units, frames and shapes.
"""

from ._parafault import (
    Configuration,
    InputError,
    Inspection,
    MAX_POSES_UNFORCED,
    KinematicsError,
    LegRecovery,
    MapResult,
    ModelError,
    Recovery,
    Robot,
    Simulation,
    __version__,
    failure_measures,
    finish_dataset,
    load,
    models,
)

__all__ = [
    "Configuration",
    "InputError",
    "Inspection",
    "KinematicsError",
    "LegRecovery",
    "MapResult",
    "finish_dataset",
    "ModelError",
    "Recovery",
    "Robot",
    "Simulation",
    "__version__",
    "failure_measures",
    "load",
    "models",
]
