"""Deprecated module path ``ski_pin.flexible``, kept for one release.

It moved to:

- ``ski_pin.machines.ski.flexible``

This shim re-exports their public names for one release and warns on import.
"""

import warnings

from ski_pin.machines.ski.flexible import *  # noqa: F401,F403

warnings.warn(
    "ski_pin.flexible is deprecated; import from " + "ski_pin.machines.ski.flexible",
    DeprecationWarning,
    stacklevel=2,
)
