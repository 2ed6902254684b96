"""Deprecated module path ``ski_pin.dynamics``, kept for one release.

It moved to:

- ``ski_pin.engine.dynamics``
- ``ski_pin.engine.reactions``
- ``ski_pin.engine.actuation``
- ``ski_pin.engine.simulation``
- ``ski_pin.validation.metrics``
- ``ski_pin.machines.ski.members``

This shim re-exports their public names for one release and warns on import.
"""

import warnings

from ski_pin.engine.actuation import *  # noqa: F401,F403
from ski_pin.engine.dynamics import *  # noqa: F401,F403
from ski_pin.engine.reactions import *  # noqa: F401,F403
from ski_pin.engine.simulation import *  # noqa: F401,F403
from ski_pin.machines.ski.members import *  # noqa: F401,F403
from ski_pin.validation.metrics import *  # noqa: F401,F403

_MOVED = (
    "ski_pin.engine.dynamics",
    "ski_pin.engine.reactions",
    "ski_pin.engine.actuation",
    "ski_pin.engine.simulation",
    "ski_pin.validation.metrics",
    "ski_pin.machines.ski.members",
)

warnings.warn(
    f"ski_pin.dynamics is deprecated; import from {', '.join(_MOVED)}",
    DeprecationWarning,
    stacklevel=2,
)
