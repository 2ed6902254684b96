"""Deprecated module path ``ski_pin.batch``, kept for one release.

It moved to:

- ``ski_pin.engine.batch``

This shim re-exports their public names for one release and warns on import.
"""

import warnings

from ski_pin.engine.batch import *  # noqa: F401,F403

warnings.warn(
    "ski_pin.batch is deprecated; import from " + "ski_pin.engine.batch",
    DeprecationWarning,
    stacklevel=2,
)
