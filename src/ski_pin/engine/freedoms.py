"""The freedoms of a closed chain: mobility, redundancy, idle and passive motions.

At a closed configuration the closure Jacobian's null space holds the
chain's feasible velocities (its dimension is the mobility, ``dof``); the
closure rows beyond its rank are redundant. Of the feasible motions:

- ``actuated``: the rank of the map to the actuators' rates (the motions
  the actuators fix);
- ``idle``: those that move neither an actuator nor the end effector (a
  rod spinning about its own axis between two spherical joints): they
  change no output of the machine;
- ``underactuated``: the rest, motions of the end effector with every
  actuator held (passive freedoms the actuators do not fix).

``dof = actuated + idle + underactuated``. Without an end-effector frame
every motion that moves no actuator counts as idle.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ski_pin.engine.model import WORLD_ALIGNED, ChainModel

__all__ = [
    "MobilityResult",
    "classify",
    "RANK_TOL",
    "TWIST_LABELS",
    "free_twists",
    "mobility",
    "numerical_rank",
]


#: Rank decision: a singular value counts when it exceeds RANK_TOL * sigma_max.
#: At the default machine's closed configurations the retained singular values
#: are above 1e-2 sigma_max and the dropped ones below 1e-15 sigma_max (checked
#: in the tests), so the decision is 13 orders of magnitude from either side.
RANK_TOL = 1e-9


TWIST_LABELS: tuple[str, ...] = ("Tx", "Ty", "Tz", "Rx", "Ry", "Rz")


@dataclass(frozen=True)
class MobilityResult:
    """Mobility of a closed-chain mechanism at one configuration.

    Attributes
    ----------
    closure_rows
        Number of closure equations (6 per weld).
    rank
        Their rank (decided with ``rank_tol``).
    dof
        Mechanism degrees of freedom, ``nv - rank``.
    redundant
        Redundant closure rows, ``closure_rows - rank``.
    singular_values
        Of the closure Jacobian, descending.
    rank_tol
        Relative threshold of the rank decision.
    platform_twists
        Orthonormal basis ``(6, k)`` of the free twists of the platform relative
        to the carriage ([v; w] at the platform centre P, world axes), or
        ``None`` if not asked for.
    platform_labels
        Elementary twists (``Tx`` ... ``Rz``) that the basis spans.
    actuated
        Rank of the feasible motions' map to the actuators' rates.
    idle
        Feasible motions that move neither an actuator nor the end effector.
    underactuated
        Feasible motions of the end effector with every actuator held.
    idle_basis, underactuated_basis
        Orthonormal bases ``(nv, idle)`` and ``(nv, underactuated)`` of those
        joint velocities (``None`` when not computed).
    """

    closure_rows: int
    rank: int
    dof: int
    redundant: int
    singular_values: NDArray[np.float64]
    rank_tol: float
    platform_twists: NDArray[np.float64] | None = None
    platform_labels: tuple[str, ...] = ()
    actuated: int = 0
    idle: int = 0
    underactuated: int = 0
    idle_basis: NDArray[np.float64] | None = None
    underactuated_basis: NDArray[np.float64] | None = None

    @property
    def rank_gap(self) -> tuple[float, float]:
        """(smallest retained, largest dropped) singular value over sigma_max."""
        s = self.singular_values / self.singular_values[0]
        kept = s[self.rank - 1]
        dropped = s[self.rank] if self.rank < len(s) else 0.0
        return float(kept), float(dropped)


def numerical_rank(
    J: NDArray[np.float64], rank_tol: float = RANK_TOL
) -> tuple[int, NDArray[np.float64]]:
    """Rank of ``J`` with a relative singular-value threshold, and the values."""
    s = np.linalg.svd(J, compute_uv=False).astype(np.float64)
    if s.size == 0 or s[0] == 0.0:
        return 0, s
    return int(np.sum(s > rank_tol * s[0])), s


def _null_space(J: NDArray[np.float64], rank_tol: float) -> NDArray[np.float64]:
    _, s, Vt = np.linalg.svd(J)
    rank = int(np.sum(s > rank_tol * s[0])) if s.size else 0
    return Vt[rank:].T


def free_twists(
    mech: ChainModel,
    q: NDArray[np.float64],
    moving_frame: str,
    locked_joints: Sequence[str],
    reference_frame: str | None = None,
    rank_tol: float = RANK_TOL,
    label_tol: float = 1e-9,
) -> tuple[NDArray[np.float64], tuple[str, ...]]:
    """Free twists of ``moving_frame`` when ``locked_joints`` are held.

    The twists are [v; w] of the frame's origin in world axes, relative to
    ``reference_frame`` (world if ``None``), over the null space of the
    closure Jacobian restricted to the unlocked joints.

    Returns
    -------
    basis : ``(6, k)`` orthonormal basis of the twist space.
    labels : the elementary twists (``Tx`` ... ``Rz``) with a component in it.
    """
    model, data = mech.model, mech.data
    J = mech.closure_jacobian(q)
    locked = {mech.v_index(j) for j in locked_joints}
    free = np.array([i for i in range(model.nv) if i not in locked])
    Nf = _null_space(J[:, free], rank_tol)
    N = np.zeros((model.nv, Nf.shape[1]))
    N[free] = Nf
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    Jm = pin.getFrameJacobian(model, data, mech.frame_id(moving_frame), WORLD_ALIGNED)
    if reference_frame is not None:
        # Twist of the reference body, shifted to the moving frame's origin.
        fr = mech.frame_id(reference_frame)
        Jr = pin.getFrameJacobian(model, data, fr, WORLD_ALIGNED)
        r = data.oMf[mech.frame_id(moving_frame)].translation - data.oMf[fr].translation
        shift = np.eye(6)
        shift[:3, 3:] = -pin.skew(r)  # v_at_moving = v_ref + w x r
        Jm = Jm - shift @ Jr
    T = Jm @ N
    U, s, _ = np.linalg.svd(T, full_matrices=False)
    k = int(np.sum(s > rank_tol * max(s[0], 1e-300))) if s.size else 0
    basis = U[:, :k]
    labels = tuple(
        TWIST_LABELS[i] for i in range(6) if np.linalg.norm(basis[i]) > label_tol
    )
    return basis, labels


def mobility(
    mech: ChainModel,
    q: NDArray[np.float64],
    rank_tol: float = RANK_TOL,
    platform: bool = True,
) -> MobilityResult:
    """Mobility of ``mech`` at the closed configuration ``q``.

    When the mechanism declares a :attr:`~ChainModel.parallel_module` (and
    ``platform=True``) the result also holds the free twists of that
    module's moving frame relative to its reference frame with the module's
    locked joints held: for the ski leg, the platform relative to the
    carriage with pulley, pitch and steer locked, the seed's 2T1R
    {Tx, Tz, Rx}.
    """
    J = mech.closure_jacobian(q)
    rank, s = numerical_rank(J, rank_tol)
    rows = J.shape[0]
    basis: NDArray[np.float64] | None = None
    labels: tuple[str, ...] = ()
    module = mech.parallel_module
    if platform and module is not None:
        basis, labels = free_twists(
            mech,
            q,
            module.moving_frame,
            locked_joints=module.locked_joints,
            reference_frame=module.reference_frame,
            rank_tol=rank_tol,
        )
    actuated, idle, passive = classify(mech, q, J, rank_tol)
    return MobilityResult(
        rows, rank, mech.model.nv - rank, rows - rank, s, rank_tol, basis, labels,
        actuated, idle.shape[1], passive.shape[1], idle, passive,
    )  # fmt: skip


def classify(
    mech: ChainModel,
    q: NDArray[np.float64],
    closure_jacobian: NDArray[np.float64] | None = None,
    rank_tol: float = RANK_TOL,
) -> tuple[int, NDArray[np.float64], NDArray[np.float64]]:
    """The feasible motions at ``q``: actuated rank, idle and passive bases.

    ``N`` spans the closure Jacobian's null space; ``A = N[actuated]`` maps
    a feasible motion to the actuators' rates and ``E = J_E N`` to the end
    effector's twist. Idle motions span ``null([A; E])``; the underactuated
    ones complete them to ``null(A)`` (their end-effector twist is not zero).
    Returns ``(rank A, idle basis (nv, i), underactuated basis (nv, u))``.
    """
    J = mech.closure_jacobian(q) if closure_jacobian is None else closure_jacobian
    nv = mech.model.nv
    N = _null_space(J, rank_tol) if J.shape[0] else np.eye(nv)
    if N.shape[1] == 0:
        return 0, np.zeros((nv, 0)), np.zeros((nv, 0))
    A = N[mech.actuated_v] if len(mech.actuated_v) else np.zeros((0, N.shape[1]))
    actuated, _ = numerical_rank(A, rank_tol) if A.size else (0, None)
    if mech.end_effector_frames:
        model, data = mech.model, mech.data
        pin.computeJointJacobians(model, data, q)
        fid = mech.frame_id(mech.end_effector_frame)
        E = pin.getFrameJacobian(model, data, fid, WORLD_ALIGNED) @ N
    else:
        E = np.zeros((0, N.shape[1]))
    scale = max(1.0, float(np.abs(E).max(initial=0.0)))
    K_still = _null_space(A, rank_tol) if A.size else np.eye(N.shape[1])
    moved = np.vstack([A, E / scale])
    K_idle = _null_space(moved, rank_tol) if moved.shape[0] else np.eye(N.shape[1])
    idle = _orthonormal(N @ K_idle)
    # The motions with the actuators held, less the idle ones.
    still = N @ K_still
    rest = still - idle @ (idle.T @ still)
    passive = _orthonormal(rest, rank_tol)
    return int(actuated), idle, passive


def _orthonormal(
    M: NDArray[np.float64], rank_tol: float = RANK_TOL
) -> NDArray[np.float64]:
    """An orthonormal basis of the columns of ``M`` (numerical rank)."""
    if M.size == 0:
        return np.zeros((M.shape[0], 0))
    U, s, _ = np.linalg.svd(M, full_matrices=False)
    k = int(np.sum(s > rank_tol * max(1.0, s[0]))) if s.size else 0
    return U[:, :k]
