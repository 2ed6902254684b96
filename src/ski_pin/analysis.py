"""Structural analysis of closed-chain mechanisms: mobility and platform twists."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ski_pin.mechanism import WORLD_ALIGNED, Mechanism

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
    """

    closure_rows: int
    rank: int
    dof: int
    redundant: int
    singular_values: NDArray[np.float64]
    rank_tol: float
    platform_twists: NDArray[np.float64] | None = None
    platform_labels: tuple[str, ...] = ()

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
    s = np.linalg.svd(J, compute_uv=False)
    if s.size == 0 or s[0] == 0.0:
        return 0, s
    return int(np.sum(s > rank_tol * s[0])), s


def _null_space(J: NDArray[np.float64], rank_tol: float) -> NDArray[np.float64]:
    _, s, Vt = np.linalg.svd(J)
    rank = int(np.sum(s > rank_tol * s[0])) if s.size else 0
    return Vt[rank:].T


def free_twists(
    mech: Mechanism,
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
    mech: Mechanism,
    q: NDArray[np.float64],
    rank_tol: float = RANK_TOL,
    platform: bool = True,
) -> MobilityResult:
    """Mobility of ``mech`` at the closed configuration ``q``.

    For a :class:`~ski_pin.leg.Leg` (``platform=True``) the result also holds
    the free twists of the parallel platform relative to the carriage when the
    three parallel actuators (L1, L2, L3) are free and pulley, pitch and
    steer are locked: the seed's 2T1R, {Tx, Tz, Rx}.
    """
    J = mech.closure_jacobian(q)
    rank, s = numerical_rank(J, rank_tol)
    rows = J.shape[0]
    basis, labels = None, ()
    platform_frame = getattr(mech, "platform_frame", None)
    if platform and platform_frame is not None:
        basis, labels = free_twists(
            mech,
            q,
            platform_frame,
            locked_joints=("pulley", "pitch", "steer"),
            reference_frame="carriage",
            rank_tol=rank_tol,
        )
    return MobilityResult(
        rows, rank, mech.model.nv - rank, rows - rank, s, rank_tol, basis, labels
    )


#: Box that :func:`random_reachable_poses` samples (left leg; y is mirrored for
#: the right): x, y, z [m], alpha, beta, gamma [rad].
SAMPLE_BOX = np.array(
    [
        [-0.20, 0.20],
        [0.10, 4.90],
        [0.70, 1.05],
        [-0.45, 0.45],
        [-0.45, 0.45],
        [-1.4, 1.4],
    ]
)


def random_reachable_poses(
    leg,
    n: int,
    rng: np.random.Generator | None = None,
    box: NDArray[np.float64] = SAMPLE_BOX,
    min_rod_tilt: float = 0.1,
) -> NDArray[np.float64]:
    """``n`` random poses ``(n, 6)`` of ``leg`` inside strokes and workspace.

    Poses are drawn uniformly in ``box`` (y mirrored for a right leg) and kept
    when the closed-form IK is inside every stroke and each PRU rod is at least
    ``min_rod_tilt`` [rad] away from vertical and horizontal (singular).
    """
    from ski_pin.exceptions import SkiPinError

    rng = np.random.default_rng(0) if rng is None else rng
    out: list[NDArray[np.float64]] = []
    while len(out) < n:
        cand = box[:, 0] + (box[:, 1] - box[:, 0]) * rng.random((4 * n, 6))
        if leg.side == "right":
            cand[:, 1] *= -1.0
        for pose in cand:
            try:
                q = leg.closed_configuration(pose)
            except SkiPinError:
                continue
            tilt = abs(q[leg.q_index("pru_front_hinge")])
            if min_rod_tilt < tilt < np.pi / 2 - min_rod_tilt:
                out.append(pose)
                if len(out) == n:
                    break
    return np.array(out)
