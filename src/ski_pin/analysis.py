"""Deprecated module path ``ski_pin.analysis``, kept for one release.

It moved to:

- ``ski_pin.engine.structure``
- ``ski_pin.machines.ski.workspace``
- ``ski_pin.machines.ski.sizing``

This shim re-exports their public names for one release and warns on import.
"""

import warnings

from ski_pin.engine.structure import *  # noqa: F401,F403
from ski_pin.machines.ski.sizing import *  # noqa: F401,F403
from ski_pin.machines.ski.workspace import *  # noqa: F401,F403

_MOVED = (
    "ski_pin.engine.structure",
    "ski_pin.machines.ski.workspace",
    "ski_pin.machines.ski.sizing",
)

warnings.warn(
    f"ski_pin.analysis is deprecated; import from {', '.join(_MOVED)}",
    DeprecationWarning,
    stacklevel=2,
)
