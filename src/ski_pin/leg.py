"""Deprecated module path ``ski_pin.leg``, kept for one release.

It moved to:

- ``ski_pin.machines.ski.leg``

This shim re-exports their public names for one release and warns on import.
"""

import warnings

from ski_pin.machines.ski.leg import *  # noqa: F401,F403

warnings.warn(
    "ski_pin.leg is deprecated; import from " + "ski_pin.machines.ski.leg",
    DeprecationWarning,
    stacklevel=2,
)
