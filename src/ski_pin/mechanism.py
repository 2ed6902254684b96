"""Deprecated module path ``ski_pin.mechanism``, kept for one release.

It moved to:

- ``ski_pin.engine.model``
- ``ski_pin.engine.assembly``
- ``ski_pin.engine.mechanism``

This shim re-exports their public names for one release and warns on import.
"""

import warnings

from ski_pin.engine.assembly import *  # noqa: F401,F403
from ski_pin.engine.mechanism import *  # noqa: F401,F403
from ski_pin.engine.model import *  # noqa: F401,F403

_MOVED = (
    "ski_pin.engine.model",
    "ski_pin.engine.assembly",
    "ski_pin.engine.mechanism",
)

warnings.warn(
    f"ski_pin.mechanism is deprecated; import from {', '.join(_MOVED)}",
    DeprecationWarning,
    stacklevel=2,
)
