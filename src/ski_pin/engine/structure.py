"""Structure of closed-chain mechanisms: mobility, free twists, conditioning."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Mapping, Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ski_pin.engine.kinematics import solve_state
from ski_pin.engine.mechanism import Mechanism
from ski_pin.engine.model import WORLD_ALIGNED, ChainModel
from ski_pin.engine.trajectory import euler_rate_matrix
from ski_pin.exceptions import SkiPinError

__all__ = [
    "Conditioning",
    "MobilityResult",
    "NEAR_SINGULAR_ANGLE",
    "NEAR_SINGULAR_CONDITION",
    "POSE_AXES",
    "RANK_TOL",
    "TWIST_LABELS",
    "actuation_jacobian",
    "conditioning",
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
    return MobilityResult(
        rows, rank, mech.model.nv - rank, rows - rank, s, rank_tol, basis, labels
    )


# ------------------------------------------------------------- conditioning
#: A pose is near-singular when the scaled actuation Jacobian's condition
#: number exceeds this, or a transmission angle comes within
#: NEAR_SINGULAR_ANGLE of its singular value.
NEAR_SINGULAR_CONDITION = 1.0e3
NEAR_SINGULAR_ANGLE = np.radians(5.0)


@dataclass(frozen=True)
class Conditioning:
    """Kinematic conditioning of one pose.

    Attributes
    ----------
    status
        ``"regular"``, ``"near_singular"`` or ``"unreachable"``.
    reason
        Why it is not regular (the chain or limit), else ``""``.
    singular_values
        ``(n_act,)`` of the scaled actuation Jacobian d q_act / d pose (rotations
        times the mechanism's ``characteristic_length``), descending
        [dimensionless].
    condition_number
        Their ratio (``inf`` when unreachable).
    closure_sigma_min
        Smallest non-zero singular value of the closure Jacobian.
    stroke_margin
        ``(n_act,)`` distance to the nearer stroke end per actuator [m or rad]
        (negative when outside).
    transmission_angles
        The machine's named transmission angles [rad] (``{name: angle}``, from
        :meth:`~ski_pin.engine.mechanism.Mechanism.transmission`); empty for a
        machine that reports none, or where the pose is unreachable.
    """

    status: str
    reason: str
    singular_values: NDArray[np.float64]
    condition_number: float
    closure_sigma_min: float
    stroke_margin: NDArray[np.float64]
    transmission_angles: Mapping[str, float] = field(default_factory=dict)


def actuation_jacobian(
    mech: Mechanism, pose: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``d q_act / d pose`` ``(6, 6)`` at a pose, exact (closed-loop velocity solve)."""
    pose = np.asarray(pose, dtype=float)
    q = np.repeat(mech.closed_configuration(pose, check_limits=False)[None], 6, axis=0)
    E = euler_rate_matrix(pose[None, 3:])[0]
    vel = np.zeros((6, 6))
    vel[:3, :3] = np.eye(3)
    vel[3:, 3:] = E  # pose-rate unit vectors -> end-effector twists
    st = solve_state(mech, q, mech.end_effector_frame, vel.T.copy(), np.zeros((6, 6)))
    return st.actuator_velocities.T


def conditioning(
    mech: Mechanism,
    pose: NDArray[np.float64],
    characteristic_length: float | None = None,
) -> Conditioning:
    """Conditioning, stroke margins and transmission angles of a pose.

    Rotations are scaled by ``characteristic_length`` [m] (default: the
    mechanism's own) to make the actuation Jacobian dimensionless. The stroke
    margins use the mechanism's actuator bounds; the transmission
    angles and their near-singular test come from
    :meth:`~ski_pin.engine.mechanism.Mechanism.transmission` (none for a
    mechanism that reports none).
    """
    pose = np.asarray(pose, dtype=float)
    n_act = len(mech.actuated_joints)
    nan = np.full(n_act, np.nan)
    try:
        act = mech.inverse_kinematics(pose, check_limits=False)
    except SkiPinError as exc:
        return Conditioning(
            "unreachable",
            str(exc),
            nan,
            np.inf,
            np.nan,
            nan,
        )
    margin = np.minimum(act - mech.actuator_lower, mech.actuator_upper - act)
    q = mech.closed_configuration(pose, check_limits=False)
    Lc = (
        mech.characteristic_length
        if characteristic_length is None
        else characteristic_length
    )
    base = _generic_conditioning(mech, pose, q, margin, Lc)
    angles = mech.transmission(pose, q)
    if angles is None:
        return base
    named, why = angles
    status, reason = base.status, base.reason
    if status == "regular" and why:
        status, reason = "near_singular", why
    return replace(
        base,
        status=status,
        reason=reason,
        transmission_angles={k: float(v) for k, v in named.items()},
    )


def _generic_conditioning(mech, pose, q, margin, Lc) -> Conditioning:
    """Conditioning of any mechanism: scaled actuation Jacobian, closures, margins."""
    G = actuation_jacobian(mech, pose)
    Dp = np.diag([1, 1, 1, Lc, Lc, Lc])
    # Rotational actuators are scaled by Lc too (prismatic ones stay in m).
    revolute = [
        mech.model.joints[mech.joint_id(j)].shortname().startswith("JointModelR")
        for j in mech.actuated_joints
    ]
    Da = np.diag([Lc if r else 1.0 for r in revolute])
    s = np.linalg.svd(Da @ G @ np.linalg.inv(Dp), compute_uv=False).astype(np.float64)
    kappa = float(s[0] / s[-1]) if s[-1] > 0 else np.inf
    sc = np.linalg.svd(mech.closure_jacobian(q), compute_uv=False)
    rank = int(np.sum(sc > RANK_TOL * sc[0])) if sc.size else 0
    status, reason = "regular", ""
    if np.any(margin < 0):
        k = int(np.argmin(margin))
        status, reason = (
            "unreachable",
            (
                f"actuator {mech.actuator_names[k]} outside its "
                f"stroke by {-margin[k]:.4g}"
            ),
        )
    elif kappa > NEAR_SINGULAR_CONDITION:
        status, reason = "near_singular", f"condition number {kappa:.3g}"
    return Conditioning(
        status,
        reason,
        s,
        kappa,
        float(sc[rank - 1]) if rank else np.nan,
        margin,
    )


# ------------------------------------------------------------ workspace map
POSE_AXES: tuple[str, ...] = ("x", "y", "z", "alpha", "beta", "gamma")
