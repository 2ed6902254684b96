"""Deprecated module path ``ski_pin.report``, kept for one release.

It moved to:

- ``ski_pin.validation.cases``
- ``ski_pin.validation.report``
- ``ski_pin.validation.stewart_report``

This shim re-exports their public names for one release and warns on import.
"""

import warnings

from ski_pin.validation.cases import *  # noqa: F401,F403
from ski_pin.validation.report import *  # noqa: F401,F403
from ski_pin.validation.stewart_report import *  # noqa: F401,F403

_MOVED = (
    "ski_pin.validation.cases",
    "ski_pin.validation.report",
    "ski_pin.validation.stewart_report",
)

warnings.warn(
    f"ski_pin.report is deprecated; import from {', '.join(_MOVED)}",
    DeprecationWarning,
    stacklevel=2,
)
