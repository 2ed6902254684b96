"""Deprecated module path ``ski_pin.kinematics``, kept for one release.

It moved to:

- ``ski_pin.engine.kinematics``

This shim re-exports their public names for one release and warns on import.
"""

import warnings

from ski_pin.engine.kinematics import *  # noqa: F401,F403

warnings.warn(
    "ski_pin.kinematics is deprecated; import from " + "ski_pin.engine.kinematics",
    DeprecationWarning,
    stacklevel=2,
)
