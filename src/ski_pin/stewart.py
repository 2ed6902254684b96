"""Deprecated module path ``ski_pin.stewart``, kept for one release.

It moved to:

- ``ski_pin.machines.stewart.platform``

This shim re-exports their public names for one release and warns on import.
"""

import warnings

from ski_pin.machines.stewart.platform import *  # noqa: F401,F403

warnings.warn(
    "ski_pin.stewart is deprecated; import from " + "ski_pin.machines.stewart.platform",
    DeprecationWarning,
    stacklevel=2,
)
