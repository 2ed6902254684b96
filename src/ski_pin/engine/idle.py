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

from ski_pin.engine.freedoms import RANK_TOL, numerical_rank
from ski_pin.engine.model import WORLD_ALIGNED, ChainModel
from ski_pin.exceptions import SingularConfigurationError

__all__ = [
    "OpenFreedoms",
    "check_route",
    "check_route_anywhere",
    "open_freedoms",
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
    k = open_freedoms(np.vstack([Jc, drive]))
    if k:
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


def open_freedoms(A0: NDArray[np.float64], rank_tol: float = RANK_TOL) -> int:
    """How many freedoms the stacked rows ``A0 (m, nv)`` of one sample leave open."""
    return A0.shape[1] - numerical_rank(A0, rank_tol)[0]


@dataclass(frozen=True)
class OpenFreedoms:
    """The per-sample pseudo-inverse and null space of ``A``, with the masses.

    Attributes
    ----------
    q
        ``(N, nq)`` the configurations.
    pinv
        ``(N, nv, m)`` minimum-norm pseudo-inverse of ``A``.
    mass
        ``(N, nv, nv)`` the mass matrices at ``q``, or ``None`` where no
        freedom is open (the pseudo-inverse solution stands as it is).
    projector
        ``(N, nv, nv)`` ``N (N^T M N)^+ N^T`` with ``N`` the orthonormal null
        space of ``A`` (the open freedoms): it maps a generalised force to
        the step along the freedoms that zeroes their part of it (least
        squares where they carry no inertia).
    """

    mech: ChainModel
    q: NDArray[np.float64]
    pinv: NDArray[np.float64]
    mass: NDArray[np.float64] | None
    projector: NDArray[np.float64] | None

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
        if not basis.shape[2]:
            return cls(mech, q, pinv, None, None)
        model, data = mech.model, mech.chain_data.pin
        mass = np.array([_mass(model, data, qi) for qi in q])
        gram = np.einsum("nvk,nvw,nwl->nkl", basis, mass, basis)
        inv = np.linalg.pinv(gram, rcond=1e-12)
        return cls(mech, q, pinv, mass, basis @ inv @ basis.transpose(0, 2, 1))

    def rates(self, rhs: NDArray[np.float64]) -> NDArray[np.float64]:
        """``v`` with ``A v = rhs`` and the least kinetic energy."""
        v = np.einsum("nvm,nm->nv", self.pinv, rhs)
        if self.mass is None or self.projector is None:
            return v
        return v - np.einsum(
            "nvw,nw->nv", self.projector, np.einsum("nvw,nw->nv", self.mass, v)
        )

    def accelerations(
        self, rhs: NDArray[np.float64], v: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """``a`` with ``A a = rhs`` and no generalised force along the freedoms."""
        a = np.einsum("nvm,nm->nv", self.pinv, rhs)
        if self.mass is None or self.projector is None:
            return a
        model, data = self.mech.model, self.mech.chain_data.pin
        h = np.array(
            [pin.nonLinearEffects(model, data, q, vi) for q, vi in zip(self.q, v)]
        )
        force = np.einsum("nvw,nw->nv", self.mass, a) + h
        return a - np.einsum("nvw,nw->nv", self.projector, force)


def _mass(model: pin.Model, data: pin.Data, q: NDArray[np.float64]):
    M = pin.crba(model, data, q)
    return np.triu(M) + np.triu(M, 1).T


def _when(time: NDArray[np.float64] | None, i: int) -> str:
    return "" if time is None else f" (t = {float(time[i]):.6g} s)"
