"""The real-time API: one inverse-dynamics call per control tick.

``leg.realtime()`` (one chain) or ``SkiSimulator().realtime()`` (both legs)::

    rt = ski_pin.SkiSimulator().realtime()
    u = rt.inverse_dynamics(pose, twist, accel)   # (2, 6) rows left, right -> (2, 6)
    rt.reactions                                  # (2, n_reactions, 6) world wrenches
    rt.multipliers                                # (2, 12)

Inputs are pose vectors and their first and second time derivatives
[m, rad; m/s, rad/s; m/s^2, rad/s^2], outputs the actuator forces [N, N m]
in actuator order. Nothing is allocated per call: the returned array, the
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
from ski_pin.engine.dynamics import FULL, Terms
from ski_pin.engine.trajectory import Load
from ski_pin.exceptions import InputError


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

    def _rows(self, x: ArrayLike, what: str) -> NDArray[np.float64]:
        a = np.asarray(x, dtype=float)
        if a.size != 6 * len(self._mechs):
            raise InputError(
                f"{what} must hold {len(self._mechs)} x 6 numbers, got shape {a.shape}"
            )
        return a.reshape(len(self._mechs), 6)

    def set_load(self, force: ArrayLike, moment: ArrayLike | None = None) -> None:
        """Plate loads held for the next calls: force [N], moment [N m] at E, world."""
        f = np.asarray(force, dtype=float)
        m = np.zeros_like(f) if moment is None else np.asarray(moment, dtype=float)
        n = len(self._mechs)
        self._load = self._rows(
            np.concatenate([np.reshape(f, (n, 3)), np.reshape(m, (n, 3))], axis=1),
            "load",
        )

    def inverse_dynamics(self, pose, twist, accel, load=None):
        """Actuator forces for one sample per chain (see the module doc)."""
        P, T, A = (
            self._rows(x, w)
            for x, w in ((pose, "pose"), (twist, "twist"), (accel, "accel"))
        )
        if load is not None:
            self._load = self._rows(load, "load")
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


_COMPILED: type | None = None


def _compiled_class() -> type:
    """The Python face of the C++ RealTime (made once the kernel loads)."""
    global _COMPILED
    if _COMPILED is None:
        module, _ = kernel._load()

        class CompiledRealTime(module.RealTime):  # type: ignore[misc, name-defined]
            """The real-time interface on the compiled kernel."""

            route = "compiled"

            def set_load(self, force, moment=None):
                """Plate loads held for the next calls [N, N m] (world, at E)."""
                f = np.asarray(force, dtype=float)
                n = len(self)
                m = (
                    np.zeros_like(f)
                    if moment is None
                    else np.asarray(moment, dtype=float)
                )
                if f.size != 3 * n or m.size != 3 * n:
                    raise InputError(
                        f"force and moment must hold {n} x 3 numbers [N, N m]"
                    )
                w = np.concatenate([f.reshape(n, 3), m.reshape(n, 3)], axis=1)
                self._set_loads(np.ascontiguousarray(w))

        _COMPILED = CompiledRealTime
    return _COMPILED


def realtime(mechs: Sequence[Any], squeeze: bool = True, terms: Terms = FULL):
    """The real-time object of one or more chains (compiled when available)."""
    mechs = list(mechs)
    if not kernel.available():
        return NumpyRealTime(mechs, squeeze, terms)
    chains = [kernel.chain_kernel(m, terms) for m in mechs]

    def seed(i: int, pose: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(mechs[i].closed_configuration(pose), dtype=float)

    rt = _compiled_class()(chains, seed, squeeze)
    rt.reaction_names = _reaction_names(mechs[0])
    return rt
