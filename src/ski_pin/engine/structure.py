"""Structure of closed-chain mechanisms: mobility, free twists, conditioning."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Mapping

import numpy as np
from numpy.typing import NDArray

from ski_pin.engine.freedoms import (
    RANK_TOL,
    TWIST_LABELS,
    MobilityResult,
    free_twists,
    mobility,
    numerical_rank,
)
from ski_pin.engine.kinematics import solve_state
from ski_pin.engine.mechanism import Mechanism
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
