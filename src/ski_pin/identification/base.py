"""Base parameters: the combinations of inertial parameters the data identify.

The regressor's columns are linearly dependent (a body's parameters that
never move the actuators, bodies whose motions are tied by the closures).
A QR factorisation with column pivoting of the column-normalised regressor
``W`` picks ``r`` independent columns (``|R_kk| > tol |R_00|``, stated by
:data:`RANK_TOLERANCE`); every other column is a combination of them,
``W_dep = W_ind K``, so ``W pi = W_ind beta`` with the base parameters
``beta = pi_ind + K pi_dep``, each named by the parameters it lumps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

__all__ = [
    "BaseParameters",
    "COLUMN_FLOOR",
    "NAME_COEFFICIENT_FLOOR",
    "RANK_TOLERANCE",
    "base_parameters",
]

#: Relative threshold on QR's diagonal for a column to count as independent.
RANK_TOLERANCE = 1e-8
#: A column whose norm is below this fraction of the largest is round-off
#: (a parameter that does not move the actuators): it is left unseen. The ski
#: leg's regressor has a gap of 13 decades there (1e-2 to 1e-15).
COLUMN_FLOOR = 1e-9
#: A lumped parameter's coefficient below this is left out of its name.
NAME_COEFFICIENT_FLOOR = 1e-6


@dataclass(frozen=True)
class BaseParameters:
    """The map from the full parameters to the base ones.

    Attributes
    ----------
    independent
        ``(r,)`` column indices of the full parameters kept.
    dependent
        The other columns that move the forces (a combination of the kept).
    unseen
        Columns whose regressor is zero (to round-off): parameters that do
        not move the actuators on this data.
    K
        ``(r, len(dependent))``: ``beta = pi[independent] + K pi[dependent]``.
    names
        ``(r,)`` each base parameter's formula, e.g. ``m[ski_plate] +
        0.32*mx[pitch_yoke]``.
    """

    independent: NDArray[np.intp]
    dependent: NDArray[np.intp]
    unseen: NDArray[np.intp]
    K: NDArray[np.float64]
    names: tuple[str, ...]
    n_full: int

    def of(self, pi: NDArray[np.float64]) -> NDArray[np.float64]:
        """The base parameters of full parameters ``pi`` (``(..., n_full)``)."""
        pi = np.asarray(pi, dtype=float)
        return pi[..., self.independent] + pi[..., self.dependent] @ self.K.T

    @property
    def matrix(self) -> NDArray[np.float64]:
        """``(r, n_full)`` the linear map ``beta = B pi``."""
        B = np.zeros((len(self.independent), self.n_full))
        B[np.arange(len(self.independent)), self.independent] = 1.0
        B[:, self.dependent] = self.K
        return B


def base_parameters(W: NDArray[np.float64], names: list[str]) -> BaseParameters:
    """The base parameters of the stacked regressor ``W`` ``(rows, n_full)``."""
    norms = np.linalg.norm(W, axis=0)
    top = float(norms.max()) if norms.size else 0.0
    seen = np.flatnonzero(norms > COLUMN_FLOOR * top)
    unseen = np.flatnonzero(norms <= COLUMN_FLOOR * top)
    Ws = W[:, seen] / norms[seen]
    _, R, perm = scipy.linalg.qr(Ws, mode="economic", pivoting=True)
    d = np.abs(np.diag(R))
    r = int(np.sum(d > RANK_TOLERANCE * d[0]))
    ind_s, dep_s = perm[:r], perm[r:]
    Ks = scipy.linalg.solve_triangular(R[:r, :r], R[:r, r:])  # scaled columns
    ind, dep = seen[ind_s], seen[dep_s]
    # Unscale: W_dep = W_ind K with K_ij = Ks_ij n_dep_j / n_ind_i.
    K = Ks * norms[dep][None, :] / norms[ind][:, None]
    order = np.argsort(ind)
    ind, K = ind[order], K[order]
    labels = []
    for i, col in enumerate(ind):
        terms = [names[col]]
        for j, dcol in enumerate(dep):
            c = K[i, j]
            if abs(c) > NAME_COEFFICIENT_FLOOR:
                terms.append(f"{c:+.4g}*{names[dcol]}")
        labels.append(" ".join(terms))
    return BaseParameters(ind, dep, unseen, K, tuple(labels), W.shape[1])
