"""Deprecated module path ``ski_pin.replay``, kept for one release.

It moved to:

- ``ski_pin.viz.replay``

This shim re-exports their public names for one release and warns on import.
"""

import warnings

from ski_pin.viz.replay import *  # noqa: F401,F403

warnings.warn(
    "ski_pin.replay is deprecated; import from " + "ski_pin.viz.replay",
    DeprecationWarning,
    stacklevel=2,
)
