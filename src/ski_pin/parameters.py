"""Deprecated module path ``ski_pin.parameters``, kept for one release.

It moved to:

- ``ski_pin.machines.ski.parameters``

This shim re-exports their public names for one release and warns on import.
"""

import warnings

from ski_pin.machines.ski.parameters import *  # noqa: F401,F403

_MOVED = ("ski_pin.machines.ski.parameters",)

warnings.warn(
    f"ski_pin.parameters is deprecated; import from {', '.join(_MOVED)}",
    DeprecationWarning,
    stacklevel=2,
)
