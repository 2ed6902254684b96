"""Freedoms the prescribed motion leaves open, resolved by a stated rule.

The kinematic state solves ``A v = b`` and ``A a = c`` with ``A`` the
closure rows stacked with what is prescribed: the end effector's twist
(pose-driven) or the actuators' rates (actuator-driven). Where ``A`` has a
null space ``N`` at a closed configuration, the prescribed motion leaves
freedoms open: idle ones (a rod's spin about its own axis, which moves
neither an actuator nor the end effector) and, driven by the actuators, the
underactuated ones. They are resolved by this rule:

- **rates**: the kinetic energy is least, ``N^T M v = 0`` (a rod between
  two spheres does not spin about its axis);
- **accelerations**: no generalised force acts along them,
  ``N^T (M a + h) = 0`` (Gauss's principle: what a forward simulation does,
  since no actuator and no closure acts along an open freedom).

``M`` and ``h`` are the physical model's mass matrix and nonlinear effects
(Coriolis, centrifugal and gravity). Where ``N^T M N`` is singular (a
freedom that carries no inertia) the minimum-norm solution stands for that
part. With this rule the actuation equation stays consistent, so the
actuator forces are unique and no query calls an open freedom singular.

A genuine singularity is still one: in a pose-driven state an open motion
that moves an actuator, or a sample whose null space differs in size from
the first sample's, raises :class:`SingularConfigurationError`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ski_pin.engine.freedoms import RANK_TOL
from ski_pin.engine.model import WORLD_ALIGNED, ChainModel
from ski_pin.exceptions import SingularConfigurationError

__all__ = [
    "OpenFreedoms",
    "check_route",
    "check_route_anywhere",
    "has_open_freedoms",
]


def check_route(chain: ChainModel, q: NDArray[np.float64]) -> None:
    """Move the chain's data to the reference route if ``q`` shows open freedoms.

    Once per data, at the first closed configuration a compiled query sees:
    the closure rows stacked with the end-effector rows (or, without an end
    effector, the actuator rows) leave a null space there, which the
    kernel's passive-block solve does not resolve.
    """
    data = chain.chain_data
    if data.route_checked:
        return
    data.route_checked = True
    Jc = chain.closure_jacobian(q)
    if chain.end_effector_frames:
        pin.computeJointJacobians(chain.model, data.pin, q)
        fid = chain.frame_id(chain.end_effector_frame)
        drive = pin.getFrameJacobian(chain.model, data.pin, fid, WORLD_ALIGNED)
    else:
        drive = chain.selection.T
    A0 = np.vstack([Jc, drive])
    if has_open_freedoms(A0):
        s = np.linalg.svd(A0, compute_uv=False)
        k = A0.shape[1] - int(np.sum(s > RANK_TOL * s[0]))
        data.fall_back(
            f"{chain.source}: the prescribed motion leaves {k} freedoms open "
            "(idle ones, such as a rod's spin); the compiled kernel solves "
            "through the passive block and does not resolve them, so this "
            "chain runs on the numpy reference (the rule of ski_pin.engine.idle)"
        )


def check_route_anywhere(chain: ChainModel) -> None:
    """:func:`check_route` at an assembled configuration, where one is found.

    For queries made before any pose (the real-time object): the loops are
    closed from the chain's guess (damped least squares, no random starts);
    where they do not close the check waits for the first closed query.
    """
    if chain.chain_data.route_checked:
        return
    from ski_pin.engine.assembly import assemble
    from ski_pin.exceptions import ConvergenceError

    try:
        q = assemble(chain, chain.q_guess, seeds=0).q
    except ConvergenceError:
        return
    check_route(chain, q)


def has_open_freedoms(A0: NDArray[np.float64], rank_tol: float = RANK_TOL) -> bool:
    """Whether the stacked rows ``A0 (m, nv)`` of one sample leave a null space."""
    s = np.linalg.svd(A0, compute_uv=False)
    rank = int(np.sum(s > rank_tol * s[0])) if s.size and s[0] > 0 else 0
    return rank < A0.shape[1]


@dataclass(frozen=True)
class OpenFreedoms:
    """The per-sample pseudo-inverse and null space of ``A``, with the masses.

    Attributes
    ----------
    pinv
        ``(N, nv, m)`` minimum-norm pseudo-inverse of ``A``.
    basis
        ``(N, nv, k)`` orthonormal basis of the null space (the open freedoms).
    q
        ``(N, nq)`` the configurations.
    """

    mech: ChainModel
    q: NDArray[np.float64]
    pinv: NDArray[np.float64]
    basis: NDArray[np.float64]

    @classmethod
    def of(
        cls,
        mech: ChainModel,
        q: NDArray[np.float64],
        A: NDArray[np.float64],
        pose_driven: bool,
        time: NDArray[np.float64] | None = None,
        rank_tol: float = RANK_TOL,
    ) -> "OpenFreedoms":
        """Decompose ``A (N, m, nv)``; raise where the open freedoms are singular."""
        U, s, Vt = np.linalg.svd(A)
        keep = s > rank_tol * s[:, :1]
        rank = keep.sum(axis=1)
        differs = np.flatnonzero(rank != rank[0])
        if differs.size:
            i = int(differs[0])
            raise SingularConfigurationError(
                f"{mech.source}: singular configuration at sample {i}"
                f"{_when(time, i)}: the prescribed motion leaves "
                f"{A.shape[2] - rank[i]} freedoms open there, "
                f"{A.shape[2] - rank[0]} at the first sample"
            )
        r = int(rank[0])
        inv_s = np.where(keep, 1.0 / np.where(keep, s, 1.0), 0.0)[:, :r]
        pinv = np.einsum("nkv,nk,nmk->nvm", Vt[:, :r], inv_s, U[:, :, :r])
        basis = Vt[:, r:].transpose(0, 2, 1)
        if pose_driven and len(mech.actuated_v):
            moved = np.abs(basis[:, mech.actuated_v]).max(axis=(1, 2))
            bad = np.flatnonzero(moved > 1e-9)
            if bad.size:
                raise SingularConfigurationError(
                    f"{mech.source}: singular configuration at sample {bad[0]}"
                    f"{_when(time, int(bad[0]))}: the end-effector pose leaves "
                    f"{basis.shape[2]} motions open and they move the actuators "
                    "(the pose does not determine them)"
                )
        return cls(mech, q, pinv, basis)

    def rates(self, rhs: NDArray[np.float64]) -> NDArray[np.float64]:
        """``v`` with ``A v = rhs`` and the least kinetic energy."""
        v0 = np.einsum("nvm,nm->nv", self.pinv, rhs)
        model, data = self.mech.model, self.mech.chain_data.pin
        out = np.empty_like(v0)
        for i, (q, v) in enumerate(zip(self.q, v0)):
            M = _mass(model, data, q)
            out[i] = v - self._along(i, M, M @ v)
        return out

    def accelerations(
        self, rhs: NDArray[np.float64], v: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """``a`` with ``A a = rhs`` and no generalised force along the freedoms."""
        a0 = np.einsum("nvm,nm->nv", self.pinv, rhs)
        model, data = self.mech.model, self.mech.chain_data.pin
        out = np.empty_like(a0)
        for i, (q, vi, a) in enumerate(zip(self.q, v, a0)):
            M = _mass(model, data, q)
            h = pin.nonLinearEffects(model, data, q, vi)
            out[i] = a - self._along(i, M, M @ a + h)
        return out

    def _along(
        self, i: int, M: NDArray[np.float64], force: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """The step ``N (N^T M N)^+ N^T force`` that zeroes the freedoms' force.

        Least squares where they carry no inertia.
        """
        N = self.basis[i]
        if N.shape[1] == 0:
            return np.zeros(M.shape[0])
        G = N.T @ M @ N
        beta = np.linalg.lstsq(G, N.T @ force, rcond=1e-12)[0]
        return N @ beta


def _mass(model: pin.Model, data: pin.Data, q: NDArray[np.float64]):
    M = pin.crba(model, data, q)
    return np.triu(M) + np.triu(M, 1).T


def _when(time: NDArray[np.float64] | None, i: int) -> str:
    return "" if time is None else f" (t = {float(time[i]):.6g} s)"
