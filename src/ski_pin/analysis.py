"""Structural analysis of closed-chain mechanisms: mobility and platform twists."""

from __future__ import annotations

from dataclasses import dataclass, replace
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
    s = np.linalg.svd(J, compute_uv=False).astype(np.float64)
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
    basis: NDArray[np.float64] | None = None
    labels: tuple[str, ...] = ()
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


# ------------------------------------------------------------- conditioning
#: Characteristic length that makes angles commensurate with lengths in the
#: actuation Jacobian [m]: rotations are scaled by it (the PRU rod length).
CHARACTERISTIC_LENGTH = 0.8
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
        ``(6,)`` of the scaled actuation Jacobian d q_act / d pose (rotations
        times :data:`CHARACTERISTIC_LENGTH`), descending [dimensionless].
    condition_number
        Their ratio (``inf`` when unreachable).
    closure_sigma_min
        Smallest non-zero singular value of the closure Jacobian.
    stroke_margin
        ``(6,)`` distance to the nearer stroke end per actuator [m or rad]
        (negative when outside).
    rod_tilt
        ``(2,)`` front and rear PRU rod angle from vertical [rad].
    cylinder_arm_angle
        Angle between the cylinder (D -> C2) and the platform arm (P -> C2)
        [rad]; pi/2 transmits best, 0 or pi is singular.
    """

    status: str
    reason: str
    singular_values: NDArray[np.float64]
    condition_number: float
    closure_sigma_min: float
    stroke_margin: NDArray[np.float64]
    rod_tilt: NDArray[np.float64]
    cylinder_arm_angle: float


def actuation_jacobian(leg, pose: NDArray[np.float64]) -> NDArray[np.float64]:
    """``d q_act / d pose`` ``(6, 6)`` at a pose, exact (closed-loop velocity solve)."""
    from ski_pin.kinematics import euler_rate_matrix, solve_state

    pose = np.asarray(pose, dtype=float)
    q = np.repeat(leg.closed_configuration(pose, check_limits=False)[None], 6, axis=0)
    E = euler_rate_matrix(pose[None, 3:])[0]
    vel = np.zeros((6, 6))
    vel[:3, :3] = np.eye(3)
    vel[3:, 3:] = E  # pose-rate unit vectors -> plate twists
    st = solve_state(leg, q, leg.plate_frame, vel.T.copy(), np.zeros((6, 6)))
    return st.actuator_velocities.T


def conditioning(leg, pose) -> Conditioning:
    """Conditioning, stroke margins and transmission angles of a pose."""
    from ski_pin.exceptions import SkiPinError
    from ski_pin.leg import Leg

    pose = np.asarray(pose, dtype=float)
    is_leg = isinstance(leg, Leg)
    if is_leg:
        lo, hi = leg.params.strokes.lower, leg.params.strokes.upper
    else:  # any mechanism: its actuated joints' position limits
        lo = leg.model.lowerPositionLimit[leg.actuated_q]
        hi = leg.model.upperPositionLimit[leg.actuated_q]
    nan6 = np.full(6, np.nan)
    try:
        act = leg.inverse_kinematics(pose, check_limits=False)
    except SkiPinError as exc:
        return Conditioning(
            "unreachable",
            str(exc),
            nan6,
            np.inf,
            np.nan,
            nan6,
            np.full(2, np.nan),
            np.nan,
        )
    margin = np.minimum(act - lo, hi - act)
    q = leg.closed_configuration(pose, check_limits=False)
    base = _generic_conditioning(leg, pose, q, margin)
    if not is_leg:
        return base
    # The leg's transmission angles: PRU rod tilts and the cylinder-arm angle.
    tilt = np.abs(
        np.array([q[leg.q_index("pru_front_hinge")], q[leg.q_index("pru_rear_hinge")]])
    )
    phi = q[leg.q_index("prpr_base_hinge")]  # cylinder and arm in the y-z plane
    alpha = pose[3] if leg.side == "left" else -pose[3]
    cyl = np.array([-np.sin(phi), np.cos(phi)])
    arm = np.array([np.cos(alpha), np.sin(alpha)])
    arm_angle = float(np.arccos(np.clip(cyl @ arm, -1.0, 1.0)))
    status, reason = base.status, base.reason
    if status == "regular" and (
        np.any(tilt < NEAR_SINGULAR_ANGLE)
        or np.any(tilt > np.pi / 2 - NEAR_SINGULAR_ANGLE)
    ):
        status = "near_singular"
        reason = (
            f"PRU rod tilt {np.degrees(tilt).round(2)} deg near vertical or horizontal"
        )
    elif (
        status == "regular" and min(arm_angle, np.pi - arm_angle) < NEAR_SINGULAR_ANGLE
    ):
        status, reason = (
            "near_singular",
            f"cylinder-arm angle {np.degrees(arm_angle):.2f} deg",
        )
    return replace(
        base, status=status, reason=reason, rod_tilt=tilt, cylinder_arm_angle=arm_angle
    )


def _generic_conditioning(mech, pose, q, margin) -> Conditioning:
    """Conditioning of any mechanism: scaled actuation Jacobian, closures, margins."""
    G = actuation_jacobian(mech, pose)
    Lc = CHARACTERISTIC_LENGTH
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
        np.full(0, np.nan),
        np.nan,
    )


# ------------------------------------------------------------ workspace map
POSE_AXES: tuple[str, ...] = ("x", "y", "z", "alpha", "beta", "gamma")


@dataclass(frozen=True)
class WorkspaceMap:
    """A sweep of the workspace over 2 or 3 pose coordinates.

    Attributes
    ----------
    axes
        Swept coordinate names (from :data:`POSE_AXES`).
    values
        The grid values per axis [m or rad].
    fixed
        The full nominal pose the others are held at.
    reachable
        Bool array of the grid shape (IK inside every stroke and workspace).
    condition_number
        Of the scaled actuation Jacobian (``nan`` where unreachable).
    peak_force
        Largest |u| over L1-L4 for the static skier load [N] (``nan`` where
        unreachable).
    limiting
        Name of the limiting constraint: the violated stroke or chain where
        unreachable, else the actuator nearest its stroke end.
    """

    axes: tuple[str, ...]
    values: tuple[NDArray[np.float64], ...]
    fixed: NDArray[np.float64]
    reachable: NDArray[np.bool_]
    condition_number: NDArray[np.float64]
    peak_force: NDArray[np.float64]
    limiting: NDArray[np.object_]

    def poses(self) -> NDArray[np.float64]:
        """All grid poses ``(*shape, 6)``."""
        mesh = np.meshgrid(*self.values, indexing="ij")
        out = np.broadcast_to(self.fixed, mesh[0].shape + (6,)).copy()
        for name, m in zip(self.axes, mesh):
            out[..., POSE_AXES.index(name)] = m
        return out


def workspace_map(
    leg,
    grid: dict[str, NDArray[np.float64]],
    fixed: NDArray[np.float64] | None = None,
    skier_force: float = 392.4,
) -> WorkspaceMap:
    """Sweep a grid of poses: reachability, conditioning, static skier force.

    Parameters
    ----------
    leg
        The leg.
    grid
        2 or 3 pose coordinates (``"x"``, ``"z"``, ``"alpha"``, ...) -> values.
    fixed
        The pose the other coordinates take (default: the MECHANISM.md
        self-check pose, mirrored for a right leg).
    skier_force
        Static vertical plate load [N] for the force map (default 40 kg g).
    """
    from ski_pin.dynamics import inverse_dynamics
    from ski_pin.trajectory import Load, as_trajectory

    if not 2 <= len(grid) <= 3 or any(a not in POSE_AXES for a in grid):
        raise ValueError(f"grid needs 2 or 3 of {POSE_AXES}, got {list(grid)}")
    if fixed is None:
        fixed = np.array([0.0, 0.32 if leg.side == "left" else -0.32, 0.92, 0, 0, 0])
    axes = tuple(grid)
    values = tuple(np.asarray(grid[a], dtype=float) for a in axes)
    wm = WorkspaceMap(
        axes,
        values,
        np.asarray(fixed, float),
        np.zeros(0, bool),
        np.zeros(0),
        np.zeros(0),
        np.zeros(0, object),
    )
    poses = wm.poses()
    shape = poses.shape[:-1]
    flat = poses.reshape(-1, 6)
    n = flat.shape[0]
    kappa = np.full(n, np.nan)
    force = np.full(n, np.nan)
    # Vectorised closed form for reachability and the limiting constraint.
    act, limiting = leg.reachability(flat)
    reach = np.all(np.isfinite(act), axis=1) & np.char.startswith(
        limiting.astype(str), "nearest"
    )
    ok_idx = list(np.flatnonzero(reach))
    if ok_idx:
        idx = np.array(ok_idx)
        traj = as_trajectory(flat[idx])
        state = leg.kinematic_state(flat[idx])
        res = inverse_dynamics(
            leg,
            state,
            leg.plate_frame,
            traj.pose,
            Load(np.array([0.0, 0.0, -skier_force])),
        )
        force[idx] = np.max(np.abs(res.actuator_forces[:, :4]), axis=1)
        for i in idx:
            kappa[i] = conditioning(leg, flat[i]).condition_number
    return WorkspaceMap(
        axes,
        values,
        wm.fixed,
        reach.reshape(shape),
        kappa.reshape(shape),
        force.reshape(shape),
        limiting.reshape(shape),
    )


# ----------------------------------------------------------- actuator sizing
@dataclass(frozen=True)
class ActuatorSizing:
    """Sizing figures of one actuator over a motion.

    Forces are N (L1-L4) or N m (pitch, steer); speeds m/s or rad/s; power W;
    energy J.
    """

    actuator: str
    peak_force: float
    rms_force: float
    peak_speed: float
    peak_power: float
    positive_work: float
    net_work: float
    motor_torque_peak: float | None = None  #: motor side, pitch only [N m]
    motor_speed_peak: float | None = None  #: motor side, pitch only [rad/s]
    force_margin: float | None = None  #: rated / peak (>= 1 is within)
    speed_margin: float | None = None
    power_margin: float | None = None


@dataclass(frozen=True)
class SizingReport:
    """Per-actuator sizing of a motion, and how fast it could be played.

    Attributes
    ----------
    actuators
        One :class:`ActuatorSizing` per actuator, in order.
    fastest_time_scale
        Smallest time-scale factor s (t -> s t; s < 1 is faster) at which the
        motion stays within every rating, or ``None`` without ratings.
    active_limit
        The rating that becomes active at ``fastest_time_scale``.
    """

    actuators: tuple[ActuatorSizing, ...]
    fastest_time_scale: float | None = None
    active_limit: str | None = None

    def table(self) -> str:
        """Plain-text table."""
        head = (
            f"{'actuator':<8}{'peak F':>12}{'rms F':>12}{'peak v':>10}"
            f"{'peak P':>10}{'W+ [J]':>10}{'margin F/v/P':>22}"
        )
        rows = [head]
        for a in self.actuators:
            m = (
                ""
                if a.force_margin is None
                else f"{a.force_margin:.2f}/{a.speed_margin:.2f}/{a.power_margin:.2f}"
            )
            rows.append(
                f"{a.actuator:<8}{a.peak_force:>12.4g}{a.rms_force:>12.4g}"
                f"{a.peak_speed:>10.4g}{a.peak_power:>10.4g}"
                f"{a.positive_work:>10.4g}{m:>22}"
            )
            if a.motor_torque_peak is not None:
                rows.append(
                    f"{'  motor':<8}{a.motor_torque_peak:>12.4g}{'':>12}"
                    f"{a.motor_speed_peak:>10.4g}   (pitch motor side, reducer)"
                )
        if self.fastest_time_scale is not None:
            rows.append(
                f"fastest playable time scale s = {self.fastest_time_scale:.4g} "
                f"(x{1 / self.fastest_time_scale:.3g} speed), limited by "
                f"{self.active_limit}"
            )
        return "\n".join(rows)


def _sizing_rows(result, ratio: float, ratings) -> tuple[ActuatorSizing, ...]:
    u = result.actuator_forces
    v = result.state.actuator_velocities
    t = result.time if result.time is not None else np.arange(u.shape[0], dtype=float)
    P = u * v
    rows = []
    for k, name in enumerate(result.actuator_names):
        base = name.split("_")[-1]
        pf, pv = float(np.abs(u[:, k]).max()), float(np.abs(v[:, k]).max())
        pp = float(np.abs(P[:, k]).max())
        extra: dict = {}
        if base == "pitch":
            extra = {"motor_torque_peak": pf / ratio, "motor_speed_peak": pv * ratio}
        if ratings is not None:
            r = ratings[k]
            extra.update(
                force_margin=r.force / pf if pf > 0 else np.inf,
                speed_margin=r.speed / pv if pv > 0 else np.inf,
                power_margin=r.power / pp if pp > 0 else np.inf,
            )
        rows.append(
            ActuatorSizing(
                name,
                pf,
                float(np.sqrt(np.mean(u[:, k] ** 2))),
                pv,
                pp,
                float(np.trapezoid(np.maximum(P[:, k], 0.0), t)),
                float(np.trapezoid(P[:, k], t)),
                **extra,
            )
        )
    return tuple(rows)


def time_scaled(trajectory, s: float):
    """The same path played with time scale ``s`` (t -> t0 + s (t - t0))."""
    from ski_pin.trajectory import Trajectory

    t0 = trajectory.time[0]
    return Trajectory(
        t0 + s * (trajectory.time - t0),
        trajectory.pose,
        trajectory.twist / s,
        trajectory.accel / s**2,
        name=f"{trajectory.name} x{s:g}",
    )


def actuator_report(
    result,
    limits=None,
    *,
    leg=None,
    trajectory=None,
    load=None,
    gear_ratio: float | None = None,
    rtol: float = 1e-6,
) -> SizingReport:
    """Peak and RMS force, peak speed and power, work per cycle, margins.

    Parameters
    ----------
    result
        An :class:`~ski_pin.dynamics.InverseDynamicsResult` over one cycle.
    limits
        Ratings per actuator (``MechanismParameters.ratings``), or ``None``.
    leg, trajectory, load
        With ``limits``: the bisection on the time-scale factor re-solves the
        motion played faster or slower (the load is kept per sample).
    gear_ratio
        Pitch reducer ratio; default ``leg.params.pitch_gear_ratio`` or 500.
    rtol
        Relative tolerance of the bisection on ``s``.
    """
    from ski_pin.dynamics import inverse_dynamics

    ratio = gear_ratio or (leg.params.pitch_gear_ratio if leg is not None else 500.0)
    rows = _sizing_rows(result, ratio, limits)
    if limits is None or leg is None or trajectory is None:
        return SizingReport(rows)

    def worst(s: float) -> tuple[float, str]:
        traj = time_scaled(trajectory, s)
        res = inverse_dynamics(
            leg, leg.kinematic_state(traj), leg.plate_frame, traj.pose, load
        )
        ratios = []
        for a in _sizing_rows(res, ratio, limits):
            for kind in ("force", "speed", "power"):
                m = getattr(a, f"{kind}_margin")
                ratios.append((1.0 / m if m > 0 else np.inf, f"{a.actuator} {kind}"))
        return max(ratios)

    lo, hi = 1e-3, 1e3  # bracket s: fails at lo, passes at hi
    if worst(hi)[0] > 1.0:
        return SizingReport(rows, None, "not within the ratings at any time scale")
    if worst(lo)[0] <= 1.0:
        return SizingReport(rows, lo, "none up to s = 1e-3")
    while hi / lo > 1.0 + rtol:
        mid = np.sqrt(lo * hi)
        if worst(mid)[0] <= 1.0:
            hi = mid
        else:
            lo = mid
    return SizingReport(rows, float(hi), worst(hi)[1])
