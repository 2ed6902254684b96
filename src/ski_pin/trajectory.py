"""Deprecated module path ``ski_pin.trajectory``, kept for one release.

It moved to:

- ``ski_pin.engine.trajectory``
- ``ski_pin.machines.ski.motions``

This shim re-exports their public names for one release and warns on import.
"""

import warnings

from ski_pin.engine.trajectory import *  # noqa: F401,F403
from ski_pin.engine.trajectory import Load as _Load
from ski_pin.engine.trajectory import Trajectory as _Trajectory
from ski_pin.machines.ski import motions as _motions
from ski_pin.machines.ski.motions import *  # noqa: F401,F403


class Trajectory(_Trajectory):  # type: ignore[no-redef]
    """The engine's Trajectory with the old ski constructors (deprecated)."""

    paper = staticmethod(_motions.paper)
    carving = staticmethod(_motions.carving)

    def for_right_leg(self, delay: float = 0.0) -> _Trajectory:
        """Deprecated: :func:`ski_pin.machines.ski.motions.for_right_leg`."""
        return _motions.for_right_leg(self, delay)


class Load(_Load):  # type: ignore[no-redef]
    """The engine's Load with the old skier constructor (deprecated)."""

    carving_skier = staticmethod(_motions.carving_skier)


_MOVED = (
    "ski_pin.engine.trajectory",
    "ski_pin.machines.ski.motions",
)

warnings.warn(
    f"ski_pin.trajectory is deprecated; import from {', '.join(_MOVED)}",
    DeprecationWarning,
    stacklevel=2,
)
