"""The data of a chain: every cache, workspace and the compiled kernel.

As in Pinocchio, a model (:class:`ski_pin.engine.model.ChainModel`)
describes the machine and never changes after it is built, and a
:class:`ChainData` made from it (``model.create_data()``, one per thread)
holds what the queries compute and keep: Pinocchio's ``Data`` scratch, the
dynamics variants of each set of terms, the batch route's tree, the compiled
kernels, the independent closure rows, the subtree masks of the reactions.
Nothing is stored on the model, so no cache can outlive what it was computed
from: a different end-effector frame or parameter is a new model, with new
data.

The backend is chosen when the data is made, once: ``"compiled"`` (the C++
kernel) where it is built and loads against the installed pin, unless
``SKI_PIN_KERNEL=0``; else ``"reference"`` (numpy). Every query of this data
then runs on it (:func:`ski_pin.engine.backend.kernel_info` says why).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ski_pin.exceptions import InputError, choices_hint

__all__ = ["BACKENDS", "ChainData"]

#: The backends a data object runs its queries on.
BACKENDS = ("compiled", "reference")


class ChainData:
    """Caches and workspaces of one model (see the module docstring).

    Parameters
    ----------
    model
        The :class:`~ski_pin.engine.model.ChainModel` it is made for
        (``model.create_data()`` is the usual way).
    backend
        ``"compiled"``, ``"reference"``, or ``None`` for the default (compiled
        where the kernel is available, :func:`ski_pin.engine.backend.available`).

    Attributes
    ----------
    backend
        The backend every query of this data runs on.
    pin
        Pinocchio's ``Data`` of the model's tree (scratch of the queries).
    """

    def __init__(self, model: Any, backend: str | None = None) -> None:
        from ski_pin.engine import backend as kernel

        if backend is None:
            backend = "compiled" if kernel.available() else "reference"
        elif backend not in BACKENDS:
            raise InputError(
                f"unknown backend {backend!r}; expected one of {BACKENDS}"
                + choices_hint(str(backend), BACKENDS)
            )
        elif backend == "compiled" and not kernel.available(warn=False):
            raise InputError(
                "backend 'compiled' asked for, but the compiled kernel does not "
                f"run: {kernel.kernel_info()['reason']}"
            )
        self.backend: str = backend
        self.model = model
        self.pin: pin.Data = model.model.createData()
        #: The dynamics variant (model with some inertias zeroed) per Terms.
        self.variants: dict[Any, Any] = {}
        #: The compiled kernel per Terms (compiled backend only).
        self.kernels: dict[Any, Any] = {}
        #: The batch route's tree quantities (built on first use).
        self.tree_batch: Any = None
        #: Independent closure rows found at the first sample (structural).
        self.independent_rows: NDArray[np.intp] | None = None
        #: ``(nj, n_closures, 2)`` subtree masks of the reaction recovery.
        self.subtree_masks: NDArray[np.bool_] | None = None
        #: The last closure pass's full 6D blocks (scratch of the residual).
        self.closure_blocks: list[NDArray[np.float64]] = []
        #: Why this data runs on its backend (see :meth:`fall_back`).
        self.reason: str = (
            kernel.kernel_info()["reason"] if backend == "compiled" else
            "the reference backend was asked for, or the kernel does not run"
        )  # fmt: skip
        #: Whether the chain's freedoms were checked against the compiled
        #: route at a closed configuration (:func:`ski_pin.engine.idle.check_route`).
        self.route_checked: bool = backend != "compiled"

    def fall_back(self, reason: str) -> None:
        """Run every later query on the reference backend, for ``reason``.

        The compiled kernel solves through the passive block of the closure
        rows, which open freedoms (an idle rod spin) make singular; the data
        of such a chain moves to the reference route the first time a query
        sees them, and keeps the reason for :func:`kernel_info`.
        """
        self.backend = "reference"
        self.reason = reason
        self.kernels.clear()

    @property
    def compiled(self) -> bool:
        """Whether the queries run on the compiled kernel."""
        return self.backend == "compiled"

    def __repr__(self) -> str:
        return f"ChainData({self.model.source!r}, backend={self.backend!r})"
