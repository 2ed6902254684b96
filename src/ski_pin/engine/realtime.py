"""The real-time API: one inverse-dynamics call per control tick.

``leg.realtime()`` (one chain) or ``SkiSimulator().realtime()`` (both legs)::

    rt = ski_pin.SkiSimulator().realtime()
    u = rt.inverse_dynamics(pose, twist, accel)   # (2, 6) rows left, right -> (2, 6)
    rt.reactions                                  # (2, n_reactions, 6) world wrenches
    rt.multipliers                                # (2, 12)

Inputs are pose vectors and their first and second time derivatives
[m, rad; m/s, rad/s; m/s^2, rad/s^2], one row per chain: shape ``(n, 6)``,
or ``(6,)`` (also ``(1, 6)``) for one chain. ``load`` (world axes, at the
end-effector point) is either rows ``(n, 6)`` of [force, moment] [N, N m] or
the pair ``(force, moment)`` of ``(n, 3)`` arrays; ``set_load(force,
moment)`` takes the pair. Any other shape raises
:class:`ski_pin.exceptions.InputError`, even one with the right number of
elements, and so does a non-finite number. Outputs are the actuator forces
[N, N m] in actuator order. Nothing is allocated per call: the returned array, the
reactions and the multipliers are views of buffers that the next call
overwrites (copy them to keep them). Each chain keeps its last
configuration, from which the next call's Newton solve starts; the first call
(and one after a stroke error) starts from the machine's closed form.

On the compiled kernel every call runs in C++ (the stroke check included,
raising :class:`ski_pin.exceptions.StrokeLimitError` with the actuator's
name); without it, :class:`NumpyRealTime` gives the same results through the
numpy route, much slower.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ski_pin.engine import kernel
from ski_pin.engine.backend import compiled_module
from ski_pin.engine.dynamics import FULL, Terms
from ski_pin.engine.idle import check_route_anywhere
from ski_pin.engine.trajectory import Load
from ski_pin.exceptions import InputError

__all__ = ["NumpyRealTime", "chain_rows", "load_argument", "load_rows", "realtime"]

_UNITS = {
    "pose": "[m, rad]",
    "twist": "[m/s, rad/s]",
    "accel": "[m/s^2, rad/s^2]",
}


def _layout(n: int, width: int) -> str:
    return f"({width},) or (1, {width})" if n == 1 else f"({n}, {width})"


def _numbers(x: ArrayLike, what: str) -> NDArray[np.float64]:
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be an array of numbers") from None
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise InputError(
            f"{what} element {bad[0]} is {a.ravel()[bad[0]]}: "
            "every number must be finite"
        )
    return a


def _shaped(a: NDArray[np.float64], n: int, width: int) -> bool:
    return (a.ndim == 2 and a.shape == (n, width)) or (
        n == 1 and a.ndim == 1 and a.shape == (width,)
    )


def chain_rows(x: ArrayLike, what: str, n: int) -> NDArray[np.float64]:
    """``x`` as ``(n, 6)`` rows, one per chain; any other layout raises.

    Accepts ``(n, 6)``, and ``(6,)`` for one chain. A shape with the right
    number of elements but another layout (``(12,)``, ``(3, 4)``) is refused,
    as the compiled route refuses it.
    """
    a = _numbers(x, what)
    if not _shaped(a, n, 6):
        raise InputError(
            f"{what} must be {_layout(n, 6)} rows, one per chain, of x, y, z, "
            f"alpha, beta, gamma {_UNITS.get(what, '')}; got shape {a.shape}"
        )
    return a.reshape(n, 6)


def load_rows(
    force: ArrayLike, moment: ArrayLike | None, n: int
) -> NDArray[np.float64]:
    """``(n, 6)`` [force, moment] rows from ``force`` and ``moment`` ``(n, 3)``.

    For one chain ``(3,)`` is accepted too; ``moment=None`` is zero.
    """
    f = _numbers(force, "load force")
    m = np.zeros_like(f) if moment is None else _numbers(moment, "load moment")
    for a, what in ((f, "force [N]"), (m, "moment [N m]")):
        if not _shaped(a, n, 3):
            raise InputError(
                f"load {what} must be {_layout(n, 3)}, one row per chain, world "
                f"axes at E; got shape {a.shape}"
            )
    return np.ascontiguousarray(
        np.concatenate([f.reshape(n, 3), m.reshape(n, 3)], axis=1)
    )


def load_argument(load: ArrayLike, n: int) -> NDArray[np.float64]:
    """The ``load=`` argument as ``(n, 6)`` rows.

    Either rows ``(n, 6)`` [force, moment] or the pair ``(force, moment)``
    of ``(n, 3)`` arrays, which numpy reads as ``(2, n, 3)`` (``(2, 3)`` for
    one chain): the layouts the compiled route takes.
    """
    a = _numbers(load, "load")
    if (a.ndim == 3 and a.shape == (2, n, 3)) or (n == 1 and a.shape == (2, 3)):
        return load_rows(a[0], a[1], n)
    if not _shaped(a, n, 6):
        raise InputError(
            f"load must be {_layout(n, 6)} rows [Fx, Fy, Fz, Mx, My, Mz] or a pair "
            f"(force, moment) of {_layout(n, 3)} arrays, world axes at E "
            f"[N, N m]; got shape {a.shape}"
        )
    return a.reshape(n, 6)


def _reaction_names(mech) -> list[str]:
    return list(mech.joint_names) + [c.name for c in mech.closures]


class NumpyRealTime:
    """The real-time interface on the numpy route (the fallback)."""

    def __init__(self, mechs: Sequence[Any], squeeze: bool, terms: Terms) -> None:
        self._mechs = list(mechs)
        self._squeeze = squeeze and len(self._mechs) == 1
        self._terms = terms
        n = len(self._mechs)
        self.reaction_names = _reaction_names(self._mechs[0])
        na = len(self._mechs[0].actuated_joints)
        nc = self._mechs[0].n_closure_rows
        self._u = np.zeros((n, na))
        self._lam = np.zeros((n, nc))
        self._react = np.zeros((n, len(self.reaction_names), 6))
        self._load = np.zeros((n, 6))
        self.route = "numpy"

    def set_load(self, force: ArrayLike, moment: ArrayLike | None = None) -> None:
        """End-effector loads held for the next calls: force [N], moment [N m]."""
        self._load = load_rows(force, moment, len(self._mechs))

    def inverse_dynamics(self, pose, twist, accel, load=None):
        """Actuator forces for one sample per chain (see the module doc)."""
        n = len(self._mechs)
        P, T, A = (
            chain_rows(x, w, n)
            for x, w in ((pose, "pose"), (twist, "twist"), (accel, "accel"))
        )
        if load is not None:
            self._load = load_argument(load, n)
        for i, mech in enumerate(self._mechs):
            ld = (
                Load(self._load[i, :3], self._load[i, 3:])
                if np.any(self._load[i])
                else None
            )
            res = mech.inverse_dynamics(
                P[i][None], T[i][None], A[i][None], load=ld, terms=self._terms
            )
            self._u[i] = res.actuator_forces[0]
            self._lam[i] = res.multipliers[0]
            for k, name in enumerate(self.reaction_names):
                self._react[i, k] = res.reactions[name].world[0]
        return self.forces

    @property
    def forces(self):
        """The last call's actuator forces [N, N m]."""
        return self._u[0] if self._squeeze else self._u

    @property
    def multipliers(self):
        """The last call's closure multipliers (minimum norm)."""
        return self._lam[0] if self._squeeze else self._lam

    @property
    def reactions(self):
        """The last call's reaction wrenches, world axes [N, N m]."""
        return self._react[0] if self._squeeze else self._react


def _compiled_class() -> type:
    """The Python face of the C++ RealTime."""
    module = compiled_module()

    class CompiledRealTime(module.RealTime):  # type: ignore[misc, name-defined]
        """The real-time interface on the compiled kernel."""

        route = "compiled"

        def set_load(self, force, moment=None):
            """End-effector loads held for the next calls [N, N m] (world)."""
            self._set_loads(load_rows(force, moment, len(self)))

    return CompiledRealTime


def realtime(mechs: Sequence[Any], squeeze: bool = True, terms: Terms = FULL):
    """The real-time object of one or more chains, on their data's backend.

    Compiled when every chain's data is; the numpy reference otherwise.
    """
    mechs = list(mechs)
    for m in mechs:
        check_route_anywhere(m)
    if not all(m.chain_data.compiled for m in mechs):
        return NumpyRealTime(mechs, squeeze, terms)
    chains = [kernel.chain_kernel(m, terms) for m in mechs]

    def seed(i: int, pose: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(mechs[i].closed_configuration(pose), dtype=float)

    rt = _compiled_class()(chains, seed, squeeze)
    rt.reaction_names = _reaction_names(mechs[0])
    return rt
