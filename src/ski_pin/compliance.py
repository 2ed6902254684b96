"""Deprecated module path ``ski_pin.compliance``, kept for one release.

It moved to:

- ``ski_pin.engine.beams``
- ``ski_pin.engine.compliance``

This shim re-exports their public names for one release and warns on import.
"""

import warnings

from ski_pin.engine.beams import *  # noqa: F401,F403
from ski_pin.engine.compliance import *  # noqa: F401,F403

_MOVED = (
    "ski_pin.engine.beams",
    "ski_pin.engine.compliance",
)

warnings.warn(
    f"ski_pin.compliance is deprecated; import from {', '.join(_MOVED)}",
    DeprecationWarning,
    stacklevel=2,
)
