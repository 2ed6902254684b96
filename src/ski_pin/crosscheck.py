"""Deprecated module path ``ski_pin.crosscheck``, kept for one release.

It moved to:

- ``ski_pin.validation.mujoco``

This shim re-exports their public names for one release and warns on import.
"""

import warnings

from ski_pin.validation.mujoco import *  # noqa: F401,F403

warnings.warn(
    "ski_pin.crosscheck is deprecated; import from " + "ski_pin.validation.mujoco",
    DeprecationWarning,
    stacklevel=2,
)
