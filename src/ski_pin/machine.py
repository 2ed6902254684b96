"""Deprecated module path ``ski_pin.machine``, kept for one release.

It moved to:

- ``ski_pin.machines.ski.machine``

This shim re-exports their public names for one release and warns on import.
"""

import warnings

from ski_pin.machines.ski.machine import *  # noqa: F401,F403

warnings.warn(
    "ski_pin.machine is deprecated; import from " + "ski_pin.machines.ski.machine",
    DeprecationWarning,
    stacklevel=2,
)
