"""The actuation equation ``[S, J^T] [u; lambda] = tau``, batched over samples.

The actuator forces ``u`` are unique; the closure multipliers ``lambda`` are
not where closure rows are redundant, and the minimum-norm ones are returned.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["solve_actuation"]


def solve_actuation(
    S: NDArray[np.float64],
    J: NDArray[np.float64],
    tau: NDArray[np.float64],
    rows: NDArray[np.intp] | None = None,
    passive_inverse: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], ...]:
    """Solve ``[S, J^T] [u; lambda] = tau`` per sample, minimum-norm lambda.

    Batched over samples. With ``J_s`` the independent closure rows (``rows``),
    ``[S, J_s^T] [u; mu] = tau`` is square; then ``J = C J_s`` with
    ``C = J J_s^T (J_s J_s^T)^-1`` and the minimum-norm multiplier is
    ``lambda = C (C^T C)^-1 mu`` (it lies in range(J), orthogonal to the null
    space of J^T). Samples where this leaves a residual are redone with the
    pseudo-inverse.

    With ``passive_inverse`` (``P = J_sp^-1``, the passive columns of the
    independent rows, from :func:`ski_pin.engine.kinematics.solve_state`) no system is
    factorised: the passive rows give ``mu = P^T tau_p``, the actuated rows
    ``u = tau_a - J_sa^T mu``, and ``C_r = J_rp P``.

    ``tau`` is ``(N, nv)``, or ``(N, nv, m)`` for m torque cases at once (one
    factorisation per sample serves them all).

    Returns
    -------
    u : ``(N, n_act)``, lambda : ``(N, n_rows)``, residual : ``(N,)`` [N, N m];
    with m cases ``(N, n_act, m)``, ``(N, n_rows, m)`` and the worst case's
    residual.
    """
    single = tau.ndim == 2
    T = tau[..., None] if single else tau
    n, nv, m = T.shape
    na, nc = S.shape[1], J.shape[1]
    x = np.zeros((n, na + nc, m))
    ok = np.zeros(n, dtype=bool)
    act = np.argmax(S, axis=0)
    passive = _complement(nv, act)
    if (
        passive_inverse is not None
        and rows is not None
        and passive_inverse.shape[1:] == (passive.size, len(rows))
    ):
        mu = np.einsum("npr,npm->nrm", passive_inverse, T[:, passive])
        x[:, :na] = T[:, act] - np.einsum("nra,nrm->nam", J[:, rows][:, :, act], mu)
        x[:, na:] = _min_norm_multipliers(J, rows, mu, passive_inverse, passive)
        ok[:] = True
    elif rows is not None and na + len(rows) == nv:
        Asq = np.concatenate(
            [np.broadcast_to(S, (n, nv, na)), J[:, rows].transpose(0, 2, 1)], axis=2
        )
        try:  # a singular sample fails the whole batch: then all go to pinv
            sol = np.linalg.solve(Asq, T)
            x[:, :na] = sol[:, :na]
            x[:, na:] = _min_norm_multipliers(J, rows, sol[:, na:])
            ok[:] = True
        except np.linalg.LinAlgError:
            pass
    A = np.concatenate([np.broadcast_to(S, (n, nv, na)), J.transpose(0, 2, 1)], axis=2)
    residual = np.linalg.norm(A @ x - T, axis=1).max(axis=1)
    ok &= residual <= 1e-9 * (1.0 + np.abs(T).max(axis=(1, 2)))
    redo = ~ok
    if np.any(redo):
        x[redo] = np.linalg.pinv(A[redo], rcond=1e-10) @ T[redo]
        residual[redo] = np.linalg.norm(A[redo] @ x[redo] - T[redo], axis=1).max(axis=1)
    if single:
        return x[:, :na, 0], x[:, na:, 0], residual
    return x[:, :na], x[:, na:], residual


def _complement(n: int, idx: NDArray[np.intp]) -> NDArray[np.intp]:
    """Sorted indices in ``range(n)`` not in ``idx`` (once per call, not per sample)."""
    return np.setdiff1d(np.arange(n), np.asarray(idx, dtype=np.intp))


def _min_norm_multipliers(
    J: NDArray[np.float64],
    rows: NDArray[np.intp],
    mu: NDArray[np.float64],
    passive_inverse: NDArray[np.float64] | None = None,
    passive: NDArray[np.intp] | None = None,
) -> NDArray[np.float64]:
    """Minimum-norm ``lambda`` with ``J^T lambda = J_s^T mu`` (``J_s = J[rows]``).

    The other rows are ``J_r = C_r J_s`` with ``C_r^T = G^-1 J_s J_r^T``,
    ``G = J_s J_s^T``; ``lambda = C (C^T C)^-1 mu`` with ``C = [I; C_r]``, and
    Woodbury turns ``(I + C_r^T C_r)^-1`` into a solve of the redundant
    rows' size. ``mu`` is ``(N, r)`` or ``(N, r, m)`` (m right-hand sides).
    With ``passive_inverse`` ``P = J_sp^-1`` (passive columns ``passive``),
    ``C_r = J_rp P`` needs no solve.
    """
    single = mu.ndim == 2
    mu3 = mu[..., None] if single else mu
    n, nc = J.shape[:2]
    red = _complement(nc, rows)
    lam = np.zeros((n, nc, mu3.shape[2]))
    if red.size == 0:
        lam[:, rows] = mu3
        return lam[..., 0] if single else lam
    Js, Jr = J[:, rows], J[:, red]
    if passive_inverse is not None and passive is not None:
        Cr = Jr[:, :, passive] @ passive_inverse  # (N, k, r)
        CrT = Cr.transpose(0, 2, 1)
    else:
        G = Js @ Js.transpose(0, 2, 1)
        CrT = np.asarray(np.linalg.solve(G, Js @ Jr.transpose(0, 2, 1)), np.float64)
        Cr = CrT.transpose(0, 2, 1)  # CrT: (N, r, k)
    small = np.eye(red.size) + Cr @ CrT
    z = mu3 - CrT @ np.linalg.solve(small, Cr @ mu3)
    lam[:, rows] = z
    lam[:, red] = Cr @ z
    return lam[..., 0] if single else lam
