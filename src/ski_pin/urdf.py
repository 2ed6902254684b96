"""Deprecated module path ``ski_pin.urdf``, kept for one release.

It moved to:

- ``ski_pin.engine.description``
- ``ski_pin.machines.ski.description``
- ``ski_pin.machines.catalog``

This shim re-exports their public names for one release and warns on import.
"""

import warnings

from ski_pin.engine.description import *  # noqa: F401,F403
from ski_pin.machines.catalog import *  # noqa: F401,F403
from ski_pin.machines.ski.description import *  # noqa: F401,F403

_MOVED = (
    "ski_pin.engine.description",
    "ski_pin.machines.ski.description",
    "ski_pin.machines.catalog",
)

warnings.warn(
    f"ski_pin.urdf is deprecated; import from {', '.join(_MOVED)}",
    DeprecationWarning,
    stacklevel=2,
)
