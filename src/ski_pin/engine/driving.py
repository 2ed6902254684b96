"""What drives a mechanism: its end effector, its actuators or chosen joints.

The end effector by its whole pose or a task, the actuators, or any 1-DOF joints.

The queries of :class:`ski_pin.engine.mechanism.Mechanism` that make a
:class:`~ski_pin.engine.kinematics.KinematicState`:

- :func:`closed_configuration` and :func:`pose_state`: driven by the end
  effector, its whole pose or a task (``"xy"``, ``"xyz+yaw"``, see
  :mod:`ski_pin.engine.task`);
- :func:`state_from_actuators`: driven by the actuators (forward kinematics
  along a trajectory);
- :func:`state_from_joints`: driven by any 1-DOF joints, named.

Freedoms the driving coordinates leave open follow the rule of
:mod:`ski_pin.engine.idle`.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ski_pin.engine.assembly import solve_pose
from ski_pin.engine.kinematics import KinematicState, driven_state, solve_state
from ski_pin.engine.model import ChainModel
from ski_pin.engine.task import Task, as_task, task_targets
from ski_pin.engine.trajectory import Trajectory, end_effector_targets
from ski_pin.engine.trajectory import as_trajectory as trajectory_of
from ski_pin.exceptions import InputError, StrokeLimitError

__all__ = [
    "as_trajectory",
    "closed_configuration",
    "kinematic_state",
    "pose_state",
    "state_from_actuators",
    "state_from_joints",
]


def closed_configuration(
    mech: ChainModel,
    poses: ArrayLike,
    times=None,
    check_limits: bool = True,
    task: str | Task | None = None,
) -> NDArray[np.float64]:
    """Closed configurations of poses (or a task's positions), with continuation.

    Each sample starts from the previous solution, the first from the
    chain's ``q_guess`` (default: the neutral configuration). Returns
    ``(nq,)`` for one sample, ``(N, nq)`` for a batch. ``check_limits``
    checks the actuated joints against the model's position limits.
    """
    t = as_task(task)
    P = np.atleast_2d(np.asarray(poses, dtype=float))
    if P.ndim != 2 or P.shape[1] != len(t):
        raise InputError(
            f"task {t.spec!r} has {len(t)} components: poses must have shape "
            f"({len(t)},) or (N, {len(t)}), got {np.shape(poses)}"
        )
    out = np.zeros((P.shape[0], mech.model.nq))
    q = mech.q_guess
    for i, pose in enumerate(P):
        q = solve_pose(mech, pose, q, task=None if t.full else t)
        out[i] = q
    if check_limits:
        _check_assembled_strokes(mech, out[:, mech.actuated_q], times)
    return out[0] if np.ndim(poses) == 1 else out


def pose_state(
    mech: ChainModel,
    positions: ArrayLike,
    velocities: ArrayLike | None = None,
    accelerations: ArrayLike | None = None,
    task: str | Task | None = None,
    times: NDArray[np.float64] | None = None,
) -> KinematicState:
    """The closed-loop state driven by the end effector (its pose or a task).

    With the whole pose, ``positions`` are poses ``[x, y, z, alpha, beta,
    gamma]`` and the derivatives are the pose vector's; with a task, each
    array has the task's components as columns.
    """
    t = as_task(task)
    p, v, a = task_targets(t, positions, velocities, accelerations)
    if t.full:  # the machine's own IK (a closed form, where it has one)
        q = np.atleast_2d(mech.closed_configuration(p, times))  # type: ignore[attr-defined]
        vel, acc = end_effector_targets(p, v, a)
        return solve_state(mech, q, mech.end_effector_frame, vel, acc, times)
    q = np.atleast_2d(closed_configuration(mech, p, times, task=t))
    return solve_state(mech, q, mech.end_effector_frame, v, a, times, task_rows=t.rows)


def kinematic_state(
    mech: ChainModel,
    pose: ArrayLike | Trajectory,
    twist: ArrayLike | None = None,
    accel: ArrayLike | None = None,
    task: str | Task | None = None,
) -> KinematicState:
    """:meth:`Mechanism.kinematic_state`: a Trajectory, pose arrays or a task's."""
    if task is not None and not as_task(task).full:
        if isinstance(pose, Trajectory):
            raise InputError("a task takes arrays of its components, not a Trajectory")
        return pose_state(mech, pose, twist, accel, task)
    traj = as_trajectory(pose, twist, accel)
    times = traj.time if isinstance(pose, Trajectory) else None
    return pose_state(mech, traj.pose, traj.twist, traj.accel, None, times)


def as_trajectory(pose, twist, accel) -> Trajectory:
    """A Trajectory as given, or one of pose/twist/accel arrays (not both)."""
    if isinstance(pose, Trajectory):
        if twist is not None or accel is not None:
            raise InputError("pass either a Trajectory or pose/twist/accel arrays")
        return pose
    return trajectory_of(pose, twist, accel)


def state_from_actuators(
    mech: ChainModel,
    actuators: ArrayLike,
    rates: ArrayLike,
    accels: ArrayLike,
    q_guess: ArrayLike | None = None,
    time: ArrayLike | None = None,
) -> KinematicState:
    """Closed-loop q, v, a from actuator trajectories ``(N, n_act)``.

    Forward kinematics sample by sample from ``q_guess`` (default the
    chain's ``q_guess``, else neutral); see
    :func:`ski_pin.engine.kinematics.driven_state` for the rule on the
    freedoms the actuators leave open.
    """
    return _driven(mech, None, actuators, rates, accels, q_guess, time)


def state_from_joints(
    mech: ChainModel,
    names: Sequence[str],
    positions: ArrayLike,
    rates: ArrayLike,
    accels: ArrayLike,
    q_guess: ArrayLike | None = None,
    time: ArrayLike | None = None,
) -> KinematicState:
    """Closed-loop q, v, a driven by the named joints' trajectories ``(N, n)``.

    Any 1-DOF joints, actuated or not (a planar linkage by its two elbow
    angles, a limb by its knee). The state's ``actuators`` are still the actuated
    joints' coordinates, which the inverse dynamics needs.
    """
    names = [str(n) for n in names]
    return _driven(mech, names, positions, rates, accels, q_guess, time)


def _driven(mech, names, positions, rates, accels, q_guess, time) -> KinematicState:
    n_held = len(mech.actuated_joints) if names is None else len(names)
    what = "actuators" if names is None else f"joints {names}"
    arrays = []
    for label, x in (("positions", positions), ("rates", rates), ("accels", accels)):
        a = np.atleast_2d(np.asarray(x, dtype=float))
        if a.ndim != 2 or a.shape[1] != n_held:
            raise InputError(
                f"{mech.source}: {label} of the {what} must have shape (N, "
                f"{n_held}), got {np.shape(x)}"
            )
        bad = np.argwhere(~np.isfinite(a))
        if bad.size:
            raise InputError(
                f"{mech.source}: {label} of the {what} are not finite at sample "
                f"{bad[0][0]}"
            )
        arrays.append(a)
    if not arrays[0].shape == arrays[1].shape == arrays[2].shape:
        raise InputError(
            f"{mech.source}: positions, rates and accels of the {what} differ in "
            f"shape: {[a.shape for a in arrays]}"
        )
    guess = mech.q_guess if q_guess is None else np.asarray(q_guess, dtype=float)
    if guess is None:
        guess = mech.neutral()
    t = None if time is None else np.asarray(time, dtype=float)
    pos, vel, acc = arrays
    return driven_state(mech, pos, vel, acc, guess, t, names)


def _check_assembled_strokes(mech, act, times) -> None:
    """Strokes of numeric-IK configurations; the remedy when it began at neutral."""
    try:
        mech.check_strokes(act, times)
    except StrokeLimitError as exc:
        if mech.q_guess is not None:
            raise
        # From the neutral configuration the IK may find another assembly
        # mode than the one meant.
        raise exc.with_hint(
            "the numeric IK started from the neutral configuration; set q_guess "
            "to an assembled configuration near the pose to pick its assembly mode"
        ) from None
