"""Closed-loop kinematic state (q, v, a) and body centre-of-mass kinematics.

Given the end-effector pose and its first two time derivatives, the joint
velocities ``v`` solve the stacked linear system::

    [ J_closure ]       [ 0                 ]
    [ J_plate   ] v  =  [ (xdot, E(angles) angles_dot) ]

where ``J_plate`` is the LOCAL_WORLD_ALIGNED Jacobian of frame E (linear
velocity of E and world angular velocity) and ``E`` maps XYZ Euler-angle
rates to the angular velocity. The accelerations solve the same matrix with
the drift terms moved to the right-hand side. The closure rows are
redundant (rank 9 of 12 per leg) but consistent, so the least-squares
solution is exact; the residuals are returned.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ski_pin.engine.assembly import assemble, close_loops, held_coordinates
from ski_pin.engine.batch import (
    TreeSamples,
    chunks,
    rotate_back,
    tree_batch,
    use_batch,
)
from ski_pin.engine.freedoms import classify, numerical_rank
from ski_pin.engine.idle import OpenFreedoms, open_freedoms
from ski_pin.engine.model import ChainModel
from ski_pin.engine.state_solve import PassiveSplit, independent_rows, solve_rows
from ski_pin.exceptions import SingularConfigurationError

__all__ = [
    "BodyKinematics",
    "KinematicState",
    "WORLD_ALIGNED",
    "driven_state",
    "body_joints",
    "body_kinematics",
    "joint_state",
    "relative_placements",
    "solve_state",
]

WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class KinematicState:
    """Joint-space state of a closed chain along samples.

    Attributes
    ----------
    q, v, a
        ``(N, nq)``, ``(N, nv)``, ``(N, nv)`` joint positions [m, rad],
        velocities [m/s, rad/s], accelerations [m/s^2, rad/s^2].
    actuators, actuator_velocities, actuator_accelerations
        ``(N, 6)`` in order L1, L2, L3, L4, pitch, steer.
    closure_position_error, closure_velocity_error, closure_acceleration_error
        ``(N,)`` max-abs of ``log6``, ``J v`` and ``J a + Jdot v`` per sample.
    time
        ``(N,)`` [s] or ``None``.
    closure_jacobians
        ``(N, 6 n_closures, nv)`` closure Jacobians at ``q`` (reused by the
        dynamics).
    independent_rows
        Indices of a maximal set of independent closure rows.
    tree
        World Jacobians, their rates and the joint placements at the samples
        (:class:`ski_pin.engine.batch.TreeSamples`) when the batch route made them.
    passive_inverse
        ``(N, n_passive, n_passive)`` inverse of the passive columns of the
        independent closure rows, when the batch route could form it (the
        dynamics reuse it for the multipliers).
    """

    q: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]
    actuators: NDArray[np.float64]
    actuator_velocities: NDArray[np.float64]
    actuator_accelerations: NDArray[np.float64]
    closure_position_error: NDArray[np.float64]
    closure_velocity_error: NDArray[np.float64]
    closure_acceleration_error: NDArray[np.float64]
    time: NDArray[np.float64] | None = None
    closure_jacobians: NDArray[np.float64] | None = field(default=None, repr=False)
    independent_rows: NDArray[np.intp] | None = field(default=None, repr=False)
    tree: TreeSamples | None = field(default=None, repr=False)
    passive_inverse: NDArray[np.float64] | None = field(default=None, repr=False)

    def take(self, sl: slice) -> KinematicState:
        """The samples ``sl`` of the state (views)."""

        def cut(x):
            return None if x is None else x[sl]

        return KinematicState(
            self.q[sl],
            self.v[sl],
            self.a[sl],
            self.actuators[sl],
            self.actuator_velocities[sl],
            self.actuator_accelerations[sl],
            self.closure_position_error[sl],
            self.closure_velocity_error[sl],
            self.closure_acceleration_error[sl],
            cut(self.time),
            cut(self.closure_jacobians),
            self.independent_rows,
            None if self.tree is None else self.tree.take(sl),
            cut(self.passive_inverse),
        )

    @staticmethod
    def concatenate(parts: list[KinematicState]) -> KinematicState:
        """The samples of ``parts`` (from one route) one after the other."""

        def cat(name):
            xs = [getattr(p, name) for p in parts]
            return None if any(x is None for x in xs) else np.concatenate(xs)

        trees = [p.tree for p in parts]
        tree = (
            None if any(t is None for t in trees) else TreeSamples.concatenate(trees)  # type: ignore[arg-type]
        )
        return KinematicState(
            cat("q"),
            cat("v"),
            cat("a"),
            cat("actuators"),
            cat("actuator_velocities"),
            cat("actuator_accelerations"),
            cat("closure_position_error"),
            cat("closure_velocity_error"),
            cat("closure_acceleration_error"),
            cat("time"),
            cat("closure_jacobians"),
            parts[0].independent_rows,
            tree,
            cat("passive_inverse"),
        )

    @property
    def max_closure_error(self) -> float:
        """Largest closure error of any kind over all samples."""
        return float(
            max(
                self.closure_position_error.max(),
                self.closure_velocity_error.max(),
                self.closure_acceleration_error.max(),
            )
        )


def solve_state(
    mech: ChainModel,
    q: NDArray[np.float64],
    end_effector_frame: str,
    frame_velocity: NDArray[np.float64],
    frame_acceleration: NDArray[np.float64],
    time: NDArray[np.float64] | None = None,
    task_rows: tuple[int, ...] | None = None,
) -> KinematicState:
    """Velocities and accelerations of a closed chain from its end-effector motion.

    Parameters
    ----------
    mech
        The mechanism.
    q
        ``(N, nq)`` closed configurations.
    end_effector_frame
        The end-effector frame whose motion is prescribed.
    frame_velocity, frame_acceleration
        ``(N, 6)`` world [linear; angular] velocity and classical acceleration,
        or ``(N, k)``: their rows ``task_rows`` (a task, :mod:`ski_pin.engine.task`).
    """
    n = q.shape[0]
    vectorised = bool(mech.closures) and use_batch(mech, n)
    parts = [
        _solve_state(
            mech,
            (_TreeSamplesOf if vectorised else _PinocchioSamplesOf)(
                mech, q[sl], end_effector_frame
            ),
            frame_velocity[sl],
            frame_acceleration[sl],
            None if time is None else time[sl],
            tuple(range(6)) if task_rows is None else task_rows,
        )
        for sl in (chunks(n) if vectorised else [slice(0, n)])
    ]
    return parts[0] if len(parts) == 1 else KinematicState.concatenate(parts)


def _solve_state(
    mech: ChainModel,
    tree: "_PinocchioSamplesOf | _TreeSamplesOf",
    frame_velocity: NDArray[np.float64],
    frame_acceleration: NDArray[np.float64],
    time: NDArray[np.float64] | None,
    task_rows: tuple[int, ...],
) -> KinematicState:
    """The one algorithm of :func:`solve_state`, batch over samples.

    ``[J_closures; J_E] v = [0; v_E]`` and ``[J_closures; J_E] a = [-drift;
    a_E - bias]`` on the independent rows, through the passive split where
    the actuators fix the passive joints; ``tree`` gives the tree quantities
    (vectorised, or sample by sample from Pinocchio for any joint type).
    """
    q = tree.q
    n, nc, k = q.shape[0], mech.n_closure_rows, len(task_rows)
    task = list(task_rows)
    Jc, JE, pos_err = tree.jacobians()
    JE = JE[:, task]
    A = np.concatenate([Jc, JE], axis=1)
    rows = independent_rows(mech, A[0, :nc], nc + k)
    closure_rows = rows[: len(rows) - k]
    rhs = np.zeros((n, nc + k))
    rhs[:, nc:] = frame_velocity
    # Idle freedoms follow the rule of ski_pin.engine.idle; else the passive
    # split where the actuators fix the passive joints, else least squares.
    free = split = None
    if open_freedoms(A[0]):
        free = OpenFreedoms.of(mech, q, A, pose_driven=True, time=time)
        v = free.rates(rhs)
    else:
        split = PassiveSplit.of(mech, Jc, JE, closure_rows) if nc else None
        v = (
            solve_rows(A, rhs, rows)
            if split is None
            else split.solve(A, rhs, rows, None)
        )
    drift, bias = tree.rates(v)
    rhs[:, :nc] = -drift
    rhs[:, nc:] = frame_acceleration - bias[:, task]
    if free is not None:
        a = free.accelerations(rhs, v)
    elif split is not None:
        a = split.solve(A, rhs, rows, drift)
    else:
        a = solve_rows(A, rhs, rows)
    P = None if split is None else split.passive_inverse
    return _state(mech, q, v, a, pos_err, Jc, drift, closure_rows, time, tree.tree, P)


class _PinocchioSamplesOf:
    """Tree quantities of ``q (N, nq)`` sample by sample from Pinocchio.

    Any joint type; the route for few samples and for trees the vectorised
    :class:`~ski_pin.engine.batch.TreeBatch` does not cover.
    """

    tree: TreeSamples | None = None

    def __init__(self, mech: ChainModel, q: NDArray[np.float64], frame: str):
        self.mech, self.q, self.fid = mech, q, mech.frame_id(frame)

    def jacobians(self):
        """Closure Jacobians ``(N, nc, nv)``, E's ``(N, 6, nv)``, residuals."""
        mech, q = self.mech, self.q
        model, data = mech.model, mech.data
        n, nc = q.shape[0], mech.n_closure_rows
        Jc, JE, pos_err = (
            np.zeros((n, nc, model.nv)),
            np.zeros((n, 6, model.nv)),
            np.zeros(n),
        )
        for i in range(n):
            Jc[i], rel = mech._closure_pass(q[i])  # joint Jacobians are now in data
            JE[i] = pin.getFrameJacobian(model, data, self.fid, WORLD_ALIGNED)
            r = mech._residual(rel)
            pos_err[i] = float(np.max(np.abs(r))) if r.size else 0.0
        return Jc, JE, pos_err

    def rates(self, v: NDArray[np.float64]):
        """Closure drift ``(N, nc)`` and E's classical bias ``(N, 6)`` at ``v``."""
        mech, q = self.mech, self.q
        model, data = mech.model, mech.data
        drift, bias = (
            np.zeros((q.shape[0], mech.n_closure_rows)),
            np.zeros((q.shape[0], 6)),
        )
        zero = np.zeros(model.nv)
        for i in range(q.shape[0]):
            pin.forwardKinematics(model, data, q[i], v[i], zero)
            drift[i] = mech._drift_from_data()
            acc = pin.getFrameClassicalAcceleration(
                model, data, self.fid, WORLD_ALIGNED
            )
            bias[i] = acc.vector
        return drift, bias


class _TreeSamplesOf:
    """The same quantities from the vectorised tree (two Pinocchio calls)."""

    def __init__(self, mech: ChainModel, q: NDArray[np.float64], frame: str):
        self.mech, self.q = mech, q
        self.batch = tree_batch(mech)
        self.frame = mech.frame(frame)
        self.tree: TreeSamples = self.batch.samples(q)

    def jacobians(self):
        """Closure Jacobians, E's Jacobian and the closure residuals."""
        tree = self.tree
        self.Jc_frames = self.batch.closure_jacobian(tree, self.mech.closures)
        JE, self.pE = self.batch.frame_jacobian(
            tree, self.frame.parentJoint, self.frame.placement
        )
        rel = relative_placements(self.mech, tree)
        return self.Jc_frames[0], JE, np.max(np.abs(rel), axis=1)

    def rates(self, v: NDArray[np.float64]):
        """Closure drift and E's classical bias at ``v`` (the tree gains rates)."""
        self.tree = tree = self.batch.with_rates(self.tree, self.q, v)
        frames = self.Jc_frames[1]
        drift = self.batch.closure_drift(tree, self.mech.closures, frames, v)
        bias = self.batch.frame_classical_bias(tree, self.frame.parentJoint, self.pE, v)
        return drift, bias


def _state(
    mech: ChainModel,
    q: NDArray[np.float64],
    v: NDArray[np.float64],
    a: NDArray[np.float64],
    pos_err: NDArray[np.float64],
    Jc: NDArray[np.float64],
    drift: NDArray[np.float64],
    rows: NDArray[np.intp] | None,
    time: NDArray[np.float64] | None,
    tree: TreeSamples | None = None,
    passive_inverse: NDArray[np.float64] | None = None,
) -> KinematicState:
    """The state with its closure velocity and acceleration residuals."""
    vel_err = np.max(np.abs(np.einsum("nij,nj->ni", Jc, v)), axis=1, initial=0.0)
    acc_err = np.max(
        np.abs(np.einsum("nij,nj->ni", Jc, a) + drift), axis=1, initial=0.0
    )
    act_v = mech.actuated_v
    return KinematicState(
        q,
        v,
        a,
        q[:, mech.actuated_q],
        v[:, act_v],
        a[:, act_v],
        pos_err,
        vel_err,
        acc_err,
        time,
        Jc,
        rows,
        tree,
        passive_inverse,
    )


def relative_placements(mech: ChainModel, tree: TreeSamples) -> NDArray[np.float64]:
    """Closure residuals ``(N, n_rows)`` from the batched placements.

    A weld's residual is ``log6(c1Mc2)``: near the identity (every closed
    sample) its first-order form, which differs by ``O(|r|^2)``; samples
    beyond 1e-9 call ``pin.log6``. A point's is the c1 -> c2 offset in c1
    axes.
    """
    out = []
    for c in mech.closures:
        R1, p1 = tree.frame(c.parent_joint, c.parent_placement)
        R2, p2 = tree.frame(c.child_joint, c.child_placement)
        dp = rotate_back(R1, p2 - p1).T
        if c.rows == 3:
            out.append(dp)
            continue
        dR = np.einsum("jin,jkn->nik", R1, R2)  # R1^T R2
        ang = 0.5 * np.stack(
            [
                dR[:, 2, 1] - dR[:, 1, 2],
                dR[:, 0, 2] - dR[:, 2, 0],
                dR[:, 1, 0] - dR[:, 0, 1],
            ],
            axis=1,
        )
        res = np.concatenate([dp, ang], axis=1)
        far = np.max(np.abs(res), axis=1) > 1e-9
        for i in np.flatnonzero(far):
            res[i] = pin.log6(pin.SE3(dR[i], dp[i])).vector
        out.append(res)
    return np.concatenate(out, axis=1)


@dataclass(frozen=True)
class BodyKinematics:
    """World-frame motion of one body's centre of mass along samples.

    Attributes
    ----------
    position, velocity, acceleration
        ``(N, 3)`` of the CoM [m, m/s, m/s^2] (acceleration is classical).
    angular_velocity, angular_acceleration
        ``(N, 3)`` [rad/s, rad/s^2].
    """

    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    angular_velocity: NDArray[np.float64]
    angular_acceleration: NDArray[np.float64]


def body_joints(mech: ChainModel) -> dict[str, int]:
    """Body (link) name -> id of the joint that moves it, for every moving body."""
    model = mech.model
    out = {}
    for f in model.frames:
        if f.type != pin.FrameType.BODY or f.parentJoint == 0:
            continue
        parent = model.frames[f.parentFrame]
        if (
            parent.type == pin.FrameType.JOINT
            and model.inertias[f.parentJoint].mass > 0
        ):
            out[f.name] = int(f.parentJoint)
    return out


def body_kinematics(
    mech: ChainModel, state: KinematicState
) -> dict[str, BodyKinematics]:
    """CoM velocities and accelerations of every body (seed eqs. 12-19, general)."""
    model, data = mech.model, mech.data
    bodies = body_joints(mech)
    n = state.q.shape[0]
    buf = {name: np.zeros((5, n, 3)) for name in bodies}
    for i in range(n):
        pin.forwardKinematics(model, data, state.q[i], state.v[i], state.a[i])
        for name, j in bodies.items():
            com = model.inertias[j].lever
            M = data.oMi[j]
            vj, aj = data.v[j], data.a[j]
            v_c = vj.linear + np.cross(vj.angular, com)
            a_c = aj.linear + np.cross(aj.angular, com) + np.cross(vj.angular, v_c)
            R = M.rotation
            b = buf[name]
            b[0, i] = M.act(com)
            b[1, i] = R @ v_c
            b[2, i] = R @ a_c
            b[3, i] = R @ vj.angular
            b[4, i] = R @ aj.angular
    return {name: BodyKinematics(*b) for name, b in buf.items()}


def joint_state(
    mech: ChainModel, q: ArrayLike, v: ArrayLike, a: ArrayLike
) -> KinematicState:
    """A kinematic state from joint trajectories ``(N, nq)``, ``(N, nv)`` as given.

    No closure is solved; the state carries the closure residuals of the
    given q, v, a (zero for a tree with no closures).
    """
    Q, V, A = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, v, a))
    n = Q.shape[0]
    J = np.array([mech.closure_jacobian(qi) for qi in Q]).reshape(
        n, mech.n_closure_rows, mech.model.nv
    )
    pos_err = np.array(
        [np.max(np.abs(mech.closure_residual(qi)), initial=0.0) for qi in Q]
    )
    drift = np.array([mech.closure_drift(qi, vi) for qi, vi in zip(Q, V)]).reshape(
        n, mech.n_closure_rows
    )
    return _state(mech, Q, V, A, pos_err, J, drift, None, None)


def driven_state(
    mech: ChainModel,
    positions: NDArray[np.float64],
    rates: NDArray[np.float64],
    accels: NDArray[np.float64],
    q_guess: NDArray[np.float64],
    time: NDArray[np.float64] | None = None,
    joints: Sequence[str] | None = None,
) -> KinematicState:
    """Closed-loop state from trajectories of driving joints (any mechanism).

    Each sample closes the loops with the driving joints held (Newton,
    warm-started from the previous sample, the first from ``q_guess``); ``v``
    and ``a`` solve the closure rows stacked with the driving joints' rows.
    The freedoms they leave open (idle ones,
    :func:`ski_pin.engine.freedoms.classify`, and underactuated ones) follow
    the rule of :mod:`ski_pin.engine.idle`: least kinetic energy for the
    rates, no generalised force along them for the accelerations. The loops
    close by damped least squares (:func:`ski_pin.engine.assembly.assemble`)
    where Newton calls the configuration singular because of an open
    freedom.

    Parameters
    ----------
    positions, rates, accels
        ``(N, n)`` the driving joints' positions and their time derivatives.
    q_guess
        A configuration near the first sample's assembly.
    joints
        The driving joints (1-DOF each), default the actuated ones. Driven by
        the actuators, a singular passive Jacobian is accepted only where its
        deficiency is the chain's idle freedoms; driven by other joints, the
        freedoms they leave open are resolved whatever their kind.
    """
    model = mech.model
    held_q, held_v, _ = held_coordinates(mech, joints)
    pos = np.atleast_2d(np.asarray(positions, dtype=float))
    rates = np.atleast_2d(np.asarray(rates, dtype=float))
    accels = np.atleast_2d(np.asarray(accels, dtype=float))
    n, nv, na = pos.shape[0], model.nv, len(held_q)
    nc = mech.n_closure_rows
    A = np.zeros((n, nc + na, nv))
    A[:, np.arange(nc, nc + na), held_v] = 1.0
    q = np.zeros((n, model.nq))
    guess = np.asarray(q_guess, dtype=float)
    pos_err = np.zeros(n)
    newton = True  # until Newton calls an open freedom singular
    for i in range(n):
        if newton:
            try:
                guess = close_loops(mech, guess, pos[i], held_joints=joints)
            except SingularConfigurationError:
                newton = False
        if not newton:
            guess = _closed_with_open_freedoms(mech, guess, pos[i], joints)
        q[i] = guess
        Jc, rel = mech._closure_pass(q[i])
        A[i, :nc] = Jc
        r = mech._residual(rel)
        pos_err[i] = float(np.max(np.abs(r))) if r.size else 0.0
    rhs = np.zeros((n, nc + na))
    rhs[:, nc:] = rates
    free = OpenFreedoms.of(mech, q, A, pose_driven=False, time=time)
    v = free.rates(rhs)
    drift = np.zeros((n, nc))
    for i in range(n):
        drift[i] = mech.closure_drift(q[i], v[i])
    rhs[:, :nc] = -drift
    rhs[:, nc:] = accels
    a = free.accelerations(rhs, v)
    return _state(mech, q, v, a, pos_err, A[:, :nc], drift, None, time)


def _closed_with_open_freedoms(
    mech: ChainModel,
    guess: NDArray[np.float64],
    positions: NDArray[np.float64],
    joints: Sequence[str] | None,
) -> NDArray[np.float64]:
    """The loops closed by damped least squares, where Newton saw a singularity.

    Driven by the actuators, the result stands when the passive Jacobian's
    rank deficiency is exactly the chain's idle freedoms there; any other
    deficiency is a genuine singularity, raised as
    :class:`SingularConfigurationError`.
    """
    q = assemble(mech, guess, positions, seeds=0, held_joints=joints).q
    if joints is not None:
        return q
    J = mech.closure_jacobian(q)
    _, idle, _ = classify(mech, q, J)
    Jp = J[:, mech.passive_v]
    deficiency = Jp.shape[1] - numerical_rank(Jp)[0]
    if idle.shape[1] == 0 or deficiency != idle.shape[1]:
        where = np.array2string(q, precision=4)
        raise SingularConfigurationError(
            f"{mech.source}: singular configuration, the passive closure Jacobian "
            f"lacks {deficiency} of rank {Jp.shape[1]} and the chain has "
            f"{idle.shape[1]} idle freedoms there (q = {where})"
        )
    return q
