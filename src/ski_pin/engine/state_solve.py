"""The linear algebra of the closed-loop state: independent rows, passive split.

The rows of ``[J_closures; J_E]`` that are independent at the first sample
(the closures' redundancy is structural), the least-squares solve on them
with a per-sample check, and the passive split that solves through the
passive block when the actuators fix the passive joints. Used by
:func:`ski_pin.engine.kinematics.solve_state` and the compiled route.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ski_pin.engine.model import ChainModel

__all__ = ["PassiveSplit", "independent_rows", "solve_rows"]


@dataclass(frozen=True)
class PassiveSplit:
    """The pose-driven solve through the passive block of the closure rows.

    With ``J_s = [J_sa, J_sp]`` the independent closure rows split into
    actuated and passive columns (``J_sp`` square when the actuators fix the
    passive joints) and ``J_E = [J_Ea, J_Ep]``:
    ``v_p = K v_a - P d`` with ``P = J_sp^-1``, ``K = -P J_sa``, and
    ``(J_Ea + J_Ep K) v_a = b_E + J_Ep P d`` (``d`` the closure rows'
    right-hand side moved over). One 9x9 inverse and two 6x6 solves per
    sample replace two 15x15 solves, and ``P`` serves the multipliers too.
    """

    act: NDArray[np.intp]
    passive: NDArray[np.intp]
    passive_inverse: NDArray[np.float64]
    K: NDArray[np.float64]
    end_effector_matrix: NDArray[np.float64]
    JEp: NDArray[np.float64]

    @classmethod
    def of(cls, mech, Jc, JE, rows) -> "PassiveSplit | None":
        """The split of ``Jc[:, rows]``, or ``None`` where it does not apply.

        It applies when the independent rows square the passive block (the
        actuators fix the passive joints), there are as many actuators as
        end-effector coordinates, and the block is invertible at every sample.
        """
        nv = Jc.shape[2]
        act = np.asarray(mech.actuated_v)
        passive = np.setdiff1d(np.arange(nv), act)
        if len(rows) != passive.size or act.size != JE.shape[1]:
            return None
        Js = Jc[:, rows]
        try:
            P = np.linalg.inv(Js[:, :, passive])
        except np.linalg.LinAlgError:
            return None
        K = -P @ Js[:, :, act]
        JEp = JE[:, :, passive]
        return cls(act, passive, P, K, JE[:, :, act] + JEp @ K, JEp)

    def solve(self, A, rhs, rows, drift):
        """``A x = rhs`` (closure rows ``-drift`` or zero, then end-effector rows)."""
        n, nv = A.shape[0], A.shape[2]
        k = self.end_effector_matrix.shape[1]
        b_E = rhs[:, -k:]
        x = np.zeros((n, nv))
        if drift is None:
            xa = np.linalg.solve(self.end_effector_matrix, b_E[..., None])[..., 0]
            xp = np.einsum("npa,na->np", self.K, xa)
        else:
            y = np.einsum("npr,nr->np", self.passive_inverse, drift[:, rows[:-k]])
            xa = np.linalg.solve(
                self.end_effector_matrix,
                (b_E + np.einsum("nep,np->ne", self.JEp, y))[..., None],
            )[..., 0]
            xp = np.einsum("npa,na->np", self.K, xa) - y
        x[:, self.act], x[:, self.passive] = xa, xp
        # The closures are redundant but consistent: check the whole system and
        # redo any sample that fails by minimum-norm least squares.
        res = np.max(np.abs(np.einsum("nij,nj->ni", A, x) - rhs), axis=1)
        bad = res > 1e-9 * (1.0 + np.max(np.abs(rhs), axis=1))
        if np.any(bad):
            x[bad] = np.einsum(
                "nij,nj->ni", np.linalg.pinv(A[bad], rcond=1e-10), rhs[bad]
            )
        return x


def independent_rows(
    mech: ChainModel, Jc0: NDArray[np.float64], n_rows: int
) -> NDArray[np.intp]:
    """Closure rows independent at the first sample, plus the end-effector rows.

    ``Jc0 (nc, nv)`` is the first sample's closure Jacobian; ``n_rows`` the
    closure rows plus the end-effector rows. The redundancy of the closures is
    structural, so the selection is made once per data and reused;
    :func:`solve_rows` checks every sample and falls back to the
    pseudo-inverse where it does not hold.
    """
    cached = mech.chain_data.independent_rows
    if cached is not None and cached[-1] == n_rows - 1:
        return cached
    from scipy.linalg import qr

    nc = Jc0.shape[0]
    _, R, piv = qr(Jc0.T, pivoting=True, mode="economic")
    d = np.abs(np.diag(R))
    rank = int(np.sum(d > 1e-9 * d[0]))
    rows = np.concatenate([np.sort(piv[:rank]), np.arange(nc, n_rows)])
    mech.chain_data.independent_rows = rows
    return rows


def solve_rows(
    A: NDArray[np.float64], b: NDArray[np.float64], rows: NDArray[np.intp]
) -> NDArray[np.float64]:
    """Solve the consistent, over-determined systems ``A x = b`` per sample.

    Uses the square system of the independent ``rows``; any sample where it is
    ill-conditioned or leaves a residual on the full system is solved again
    by minimum-norm least squares.
    """
    n = A.shape[0]
    As, bs = A[:, rows], b[:, rows]
    x = np.zeros((n, A.shape[2]))
    ok = np.zeros(n, dtype=bool)
    if As.shape[1] == As.shape[2]:
        try:  # a singular sample fails the whole batch: then all go to pinv
            x = np.linalg.solve(As, bs[..., None])[..., 0].astype(np.float64)
            ok[:] = True
        except np.linalg.LinAlgError:
            pass
        res = np.max(np.abs(np.einsum("nij,nj->ni", A, x) - b), axis=1)
        ok &= res <= 1e-9 * (1.0 + np.max(np.abs(b), axis=1))
    redo = ~ok
    if np.any(redo):
        x[redo] = np.einsum("nij,nj->ni", np.linalg.pinv(A[redo], rcond=1e-10), b[redo])
    return x
