"""Deprecated module path ``ski_pin.plots``, kept for one release.

It moved to:

- ``ski_pin.viz.plots``

This shim re-exports their public names for one release and warns on import.
"""

import warnings

from ski_pin.viz.plots import *  # noqa: F401,F403

warnings.warn(
    "ski_pin.plots is deprecated; import from " + "ski_pin.viz.plots",
    DeprecationWarning,
    stacklevel=2,
)
