"""Physically consistent inertial parameters: the log-Cholesky parametrisation.

A body's ten parameters are physically consistent (positive mass, inertia
positive definite and satisfying the triangle inequalities at the centre of
mass) exactly when its 4x4 pseudo-inertia ``J = [[Sigma, h], [h^T, m]]``
(``Sigma = tr(I)/2 1 - I`` about the joint origin, ``h = m c``) is positive
definite (Wensing, Kim and Slotine 2017). Writing ``J = U U^T`` with ``U``
upper triangular and an exponential on its diagonal (Rucker and Wensing
2022) makes every real vector ``theta`` a consistent body, so an
unconstrained least-squares solver keeps the fit physical.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "LOG_BOUND",
    "consistent",
    "from_log_cholesky",
    "from_log_cholesky_batch",
    "inertia_about_origin",
    "parameters_of",
    "pseudo_inertia",
    "to_log_cholesky",
]


def pseudo_inertia(pi: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(4, 4)`` pseudo-inertia of one body's ten parameters (Pinocchio order)."""
    m, hx, hy, hz, ixx, ixy, iyy, ixz, iyz, izz = pi
    I = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    J = np.zeros((4, 4))
    J[:3, :3] = 0.5 * np.trace(I) * np.eye(3) - I
    J[:3, 3] = J[3, :3] = (hx, hy, hz)
    J[3, 3] = m
    return J


def parameters_of(J: NDArray[np.float64]) -> NDArray[np.float64]:
    """The ten parameters of a pseudo-inertia (inverse of :func:`pseudo_inertia`)."""
    S = J[:3, :3]
    I = np.trace(S) * np.eye(3) - S
    h = J[:3, 3]
    return np.array([J[3, 3], *h, I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2], I[2, 2]])


def inertia_about_origin(pi: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(3, 3)`` rotational inertia about the joint origin of ten parameters."""
    _, _, _, _, ixx, ixy, iyy, ixz, iyz, izz = pi
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def consistent(pi: NDArray[np.float64], tol: float = 0.0) -> bool:
    """Whether a body's parameters are physically consistent (J > tol)."""
    return bool(np.linalg.eigvalsh(pseudo_inertia(pi)).min() > tol)


#: Bound on the log-Cholesky logarithms (exp(+-30): 1e-13 to 1e13 of the unit).
LOG_BOUND = 30.0


def _upper(theta: NDArray[np.float64]) -> NDArray[np.float64]:
    a, d1, d2, d3, s12, s23, s13, t1, t2, t3 = theta
    a, d1, d2, d3 = np.clip((a, d1, d2, d3), -LOG_BOUND, LOG_BOUND)
    U = np.array(
        [
            [np.exp(d1), s12, s13, t1],
            [0.0, np.exp(d2), s23, t2],
            [0.0, 0.0, np.exp(d3), t3],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )
    return np.exp(a) * U


def from_log_cholesky(theta: NDArray[np.float64]) -> NDArray[np.float64]:
    """A body's ten parameters from its ten log-Cholesky coordinates."""
    U = _upper(theta)
    return parameters_of(U @ U.T)


def to_log_cholesky(pi: NDArray[np.float64]) -> NDArray[np.float64]:
    """The log-Cholesky coordinates of consistent parameters (raises otherwise)."""
    J = pseudo_inertia(pi)
    P = np.eye(4)[::-1]
    L = np.linalg.cholesky(P @ J @ P)  # J = (P L P)(P L P)^T, P L P upper
    U = P @ L @ P
    a = np.log(U[3, 3])
    U = U / U[3, 3]
    return np.array(
        [
            a,
            np.log(U[0, 0]),
            np.log(U[1, 1]),
            np.log(U[2, 2]),
            U[0, 1],
            U[1, 2],
            U[0, 2],
            U[0, 3],
            U[1, 3],
            U[2, 3],
        ]
    )


def from_log_cholesky_batch(theta: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(nb, 10)`` parameters of ``(nb, 10)`` coordinates (vectorised)."""
    theta = np.atleast_2d(theta)
    logs = np.clip(theta[:, :4], -LOG_BOUND, LOG_BOUND)
    a, d1, d2, d3 = logs.T
    s12, s23, s13, t1, t2, t3 = theta[:, 4:].T
    nb = theta.shape[0]
    U = np.zeros((nb, 4, 4))
    U[:, 0, 0], U[:, 0, 1], U[:, 0, 2], U[:, 0, 3] = np.exp(d1), s12, s13, t1
    U[:, 1, 1], U[:, 1, 2], U[:, 1, 3] = np.exp(d2), s23, t2
    U[:, 2, 2], U[:, 2, 3] = np.exp(d3), t3
    U[:, 3, 3] = 1.0
    U *= np.exp(a)[:, None, None]
    J = U @ U.transpose(0, 2, 1)
    S = J[:, :3, :3]
    tr = np.trace(S, axis1=1, axis2=2)
    I = tr[:, None, None] * np.eye(3)[None] - S
    h = J[:, :3, 3]
    return np.column_stack(
        [
            J[:, 3, 3],
            h,
            I[:, 0, 0],
            I[:, 0, 1],
            I[:, 1, 1],
            I[:, 0, 2],
            I[:, 1, 2],
            I[:, 2, 2],
        ]
    )
