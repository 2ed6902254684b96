"""Which backend runs: the compiled kernel where it loads, else numpy.

``pip install`` compiles the kernel (``ski_pin.engine._kernel``) against the
pin wheel's own ``libpinocchio``. It runs when the extension imports and was
built against the installed pin; ``SKI_PIN_KERNEL=0`` forces the numpy
reference. A chain's data (:class:`ski_pin.engine.data.ChainData`) asks once,
when it is made, and keeps the answer: every query of that data runs on the
backend chosen then. Nothing here is cached: each answer reads the
environment and the (already imported) extension afresh.
"""

from __future__ import annotations

import contextlib
import os
import warnings
from typing import Any, Iterator

__all__ = ["available", "compiled_module", "kernel_info", "numpy_route"]


def _probe() -> tuple[Any, dict[str, Any]]:
    """The extension module (or ``None``) and why."""
    import pinocchio as pin

    info: dict[str, Any] = {
        "route": "numpy",
        "reason": "",
        "pin_built": None,
        "pin_runtime": pin.__version__,
    }
    if os.environ.get("SKI_PIN_KERNEL", "1").strip() == "0":
        info["reason"] = "SKI_PIN_KERNEL=0 forces the numpy route"
        return None, info
    try:
        from ski_pin.engine import _kernel as module  # type: ignore[attr-defined]
    except ImportError as exc:
        info["reason"] = (
            f"the compiled kernel is not available ({exc}); reinstall with a C++ "
            "compiler (g++) present: pip install -e ."
        )
        return None, info
    info["pin_built"] = module.PIN_VERSION
    if module.PIN_VERSION != pin.__version__:
        info["reason"] = (
            f"the kernel was built against pin {module.PIN_VERSION} but pin "
            f"{pin.__version__} is installed; reinstall ski_pin"
        )
        return None, info
    info["route"] = "compiled"
    info["reason"] = f"the kernel is built and loaded (pin {pin.__version__})"
    return module, info


def kernel_info(chain: Any = None) -> dict[str, Any]:
    """Which backend new data runs on, and why; or a chain's data, with ``chain``.

    ``{"route": "compiled" | "numpy", "reason": str, "pin_built": str | None,
    "pin_runtime": str}``. With a chain, ``route`` and ``reason`` are its
    data's: a chain whose open freedoms the kernel does not resolve runs on
    numpy after its first query, and the reason says so.
    """
    info = _probe()[1]
    if chain is not None:
        data = chain.chain_data
        info["route"] = "compiled" if data.compiled else "numpy"
        info["reason"] = data.reason
    return info


def available(warn: bool = True) -> bool:
    """Whether the compiled kernel runs; with ``warn``, a warning says why not.

    Python's warning filter shows the warning once per place that asks (a
    forced numpy route, ``SKI_PIN_KERNEL=0``, is not warned about).
    """
    module, info = _probe()
    if module is None and warn and "SKI_PIN_KERNEL=0" not in info["reason"]:
        warnings.warn(
            f"ski_pin runs on its numpy route: {info['reason']}",
            RuntimeWarning,
            stacklevel=3,
        )
    return module is not None


def compiled_module() -> Any:
    """The extension module; :class:`RuntimeError` when it does not run."""
    module, info = _probe()
    if module is None:
        raise RuntimeError(f"the compiled kernel is not available: {info['reason']}")
    return module


@contextlib.contextmanager
def numpy_route() -> Iterator[None]:
    """Data made inside the block runs on numpy (benchmarks and tests).

    It sets ``SKI_PIN_KERNEL=0`` for the block, so it affects data *made*
    inside it (a model built there, or ``model.create_data()``), not data
    made before, whose backend was chosen when it was made.
    """
    saved = os.environ.get("SKI_PIN_KERNEL")
    os.environ["SKI_PIN_KERNEL"] = "0"
    try:
        yield
    finally:
        if saved is None:
            del os.environ["SKI_PIN_KERNEL"]
        else:
            os.environ["SKI_PIN_KERNEL"] = saved
