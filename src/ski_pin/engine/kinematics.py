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

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ski_pin.engine.assembly import close_loops
from ski_pin.engine.batch import (
    TreeSamples,
    chunks,
    rotate_back,
    tree_batch,
    use_batch,
)
from ski_pin.engine.model import ClosedChain

__all__ = [
    "BodyKinematics",
    "KinematicState",
    "WORLD_ALIGNED",
    "actuated_state",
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
    mech: ClosedChain,
    q: NDArray[np.float64],
    end_effector_frame: str,
    frame_velocity: NDArray[np.float64],
    frame_acceleration: NDArray[np.float64],
    time: NDArray[np.float64] | None = None,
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
        ``(N, 6)`` world [linear; angular] velocity and classical acceleration.
    """
    n = q.shape[0]
    if mech.closures and use_batch(mech, n):
        parts = [
            _solve_state_batch(
                mech,
                q[sl],
                end_effector_frame,
                frame_velocity[sl],
                frame_acceleration[sl],
                None if time is None else time[sl],
            )
            for sl in chunks(n)
        ]
        return parts[0] if len(parts) == 1 else KinematicState.concatenate(parts)
    model, data = mech.model, mech.data
    fid = mech.frame_id(end_effector_frame)
    n, nv = q.shape[0], model.nv
    nc = mech.n_closure_rows
    A = np.zeros((n, nc + 6, nv))
    pos_err = np.zeros(n)
    for i in range(n):
        Jc, rel = mech._closure_pass(q[i])  # joint Jacobians are now in data
        A[i, :nc] = Jc
        A[i, nc:] = pin.getFrameJacobian(model, data, fid, WORLD_ALIGNED)
        r = mech._residual(rel)
        pos_err[i] = float(np.max(np.abs(r))) if r.size else 0.0
    rows = _independent_rows(mech, A[0, :nc], nc + 6)
    rhs_v = np.zeros((n, nc + 6))
    rhs_v[:, nc:] = frame_velocity
    v = _solve_rows(A, rhs_v, rows)
    rhs_a = np.zeros((n, nc + 6))
    drift = np.zeros((n, nc))
    zero = np.zeros(nv)
    for i in range(n):
        pin.forwardKinematics(model, data, q[i], v[i], zero)
        drift[i] = mech._drift_from_data()
        bias = pin.getFrameClassicalAcceleration(model, data, fid, WORLD_ALIGNED)
        rhs_a[i, nc:] = frame_acceleration[i] - bias.vector
    rhs_a[:, :nc] = -drift
    a = _solve_rows(A, rhs_a, rows)
    return _state(mech, q, v, a, pos_err, A[:, :nc], drift, rows[:-6], time)


def _state(
    mech: ClosedChain,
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


def _solve_state_batch(
    mech: ClosedChain,
    q: NDArray[np.float64],
    end_effector_frame: str,
    frame_velocity: NDArray[np.float64],
    frame_acceleration: NDArray[np.float64],
    time: NDArray[np.float64] | None,
) -> KinematicState:
    """:func:`solve_state` with two Pinocchio calls per sample (batch route)."""
    batch = tree_batch(mech)
    frame = mech.frame(end_effector_frame)
    n, nc = q.shape[0], mech.n_closure_rows
    tree = batch.samples(q)
    Jc, frames = batch.closure_jacobian(tree, mech.closures)
    JE, pE = batch.frame_jacobian(tree, frame.parentJoint, frame.placement)
    A = np.concatenate([Jc, JE], axis=1)
    rel = relative_placements(mech, tree)
    pos_err = np.max(np.abs(rel), axis=1)
    rows = _independent_rows(mech, A[0, :nc], nc + 6)
    rhs = np.zeros((n, nc + 6))
    rhs[:, nc:] = frame_velocity
    split = _PassiveSplit.of(mech, Jc, JE, rows[:-6])
    v = _solve_rows(A, rhs, rows) if split is None else split.solve(A, rhs, rows, None)
    tree = batch.with_rates(tree, q, v)
    drift = batch.closure_drift(tree, mech.closures, frames, v)
    bias = batch.frame_classical_bias(tree, frame.parentJoint, pE, v)
    rhs[:, :nc] = -drift
    rhs[:, nc:] = frame_acceleration - bias
    a = _solve_rows(A, rhs, rows) if split is None else split.solve(A, rhs, rows, drift)
    P = None if split is None else split.passive_inverse
    return _state(mech, q, v, a, pos_err, Jc, drift, rows[:-6], time, tree, P)


@dataclass(frozen=True)
class _PassiveSplit:
    """The pose-driven solve through the passive block of the closure rows.

    With ``J_s = [J_sa, J_sp]`` the independent closure rows split into
    actuated and passive columns (``J_sp`` square when the actuators fix the
    passive joints) and ``J_E = [J_Ea, J_Ep]``:
    ``v_p = K v_a - P d`` with ``P = J_sp^-1``, ``K = -P J_sa``, and
    ``(J_Ea + J_Ep K) v_a = b_E + J_Ep P d`` (``d`` the closure rows'
    right-hand side moved over). One 9x9 inverse and two 6x6 solves per
    sample replace two 15x15 solves, and ``P`` serves the multipliers too.
    """

    act: NDArray[np.intp]
    passive: NDArray[np.intp]
    passive_inverse: NDArray[np.float64]
    K: NDArray[np.float64]
    end_effector_matrix: NDArray[np.float64]
    JEp: NDArray[np.float64]

    @classmethod
    def of(cls, mech, Jc, JE, rows) -> "_PassiveSplit | None":
        nv = Jc.shape[2]
        act = np.asarray(mech.actuated_v)
        passive = np.setdiff1d(np.arange(nv), act)
        if len(rows) != passive.size or act.size != JE.shape[1]:
            return None
        Js = Jc[:, rows]
        try:
            P = np.linalg.inv(Js[:, :, passive])
        except np.linalg.LinAlgError:
            return None
        K = -P @ Js[:, :, act]
        JEp = JE[:, :, passive]
        return cls(act, passive, P, K, JE[:, :, act] + JEp @ K, JEp)

    def solve(self, A, rhs, rows, drift):
        """``A x = rhs`` (closure rows ``-drift`` or zero, then end-effector rows)."""
        n, nv = A.shape[0], A.shape[2]
        b_E = rhs[:, -6:]
        x = np.zeros((n, nv))
        if drift is None:
            xa = np.linalg.solve(self.end_effector_matrix, b_E[..., None])[..., 0]
            xp = np.einsum("npa,na->np", self.K, xa)
        else:
            y = np.einsum("npr,nr->np", self.passive_inverse, drift[:, rows[:-6]])
            xa = np.linalg.solve(
                self.end_effector_matrix,
                (b_E + np.einsum("nep,np->ne", self.JEp, y))[..., None],
            )[..., 0]
            xp = np.einsum("npa,na->np", self.K, xa) - y
        x[:, self.act], x[:, self.passive] = xa, xp
        # The closures are redundant but consistent: check the whole system and
        # redo any sample that fails by minimum-norm least squares.
        res = np.max(np.abs(np.einsum("nij,nj->ni", A, x) - rhs), axis=1)
        bad = res > 1e-9 * (1.0 + np.max(np.abs(rhs), axis=1))
        if np.any(bad):
            x[bad] = np.einsum(
                "nij,nj->ni", np.linalg.pinv(A[bad], rcond=1e-10), rhs[bad]
            )
        return x


def relative_placements(mech: ClosedChain, tree: TreeSamples) -> NDArray[np.float64]:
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


def _independent_rows(
    mech: ClosedChain, Jc0: NDArray[np.float64], n_rows: int
) -> NDArray[np.intp]:
    """Closure rows independent at the first sample, plus the end-effector rows.

    ``Jc0 (nc, nv)`` is the first sample's closure Jacobian; ``n_rows`` the
    closure rows plus the end-effector rows. The redundancy of the closures is
    structural, so the selection is made once per data and reused;
    :func:`_solve_rows` checks every sample and falls back to the
    pseudo-inverse where it does not hold.
    """
    cached = mech.chain_data.independent_rows
    if cached is not None and cached[-1] == n_rows - 1:
        return cached
    from scipy.linalg import qr

    nc = Jc0.shape[0]
    _, R, piv = qr(Jc0.T, pivoting=True, mode="economic")
    d = np.abs(np.diag(R))
    rank = int(np.sum(d > 1e-9 * d[0]))
    rows = np.concatenate([np.sort(piv[:rank]), np.arange(nc, n_rows)])
    mech.chain_data.independent_rows = rows
    return rows


def _solve_rows(
    A: NDArray[np.float64], b: NDArray[np.float64], rows: NDArray[np.intp]
) -> NDArray[np.float64]:
    """Solve the consistent, over-determined systems ``A x = b`` per sample.

    Uses the square system of the independent ``rows``; any sample where it is
    ill-conditioned or leaves a residual on the full system is solved again
    by minimum-norm least squares.
    """
    n = A.shape[0]
    As, bs = A[:, rows], b[:, rows]
    x = np.zeros((n, A.shape[2]))
    ok = np.zeros(n, dtype=bool)
    if As.shape[1] == As.shape[2]:
        try:  # a singular sample fails the whole batch: then all go to pinv
            x = np.linalg.solve(As, bs[..., None])[..., 0].astype(np.float64)
            ok[:] = True
        except np.linalg.LinAlgError:
            pass
        res = np.max(np.abs(np.einsum("nij,nj->ni", A, x) - b), axis=1)
        ok &= res <= 1e-9 * (1.0 + np.max(np.abs(b), axis=1))
    redo = ~ok
    if np.any(redo):
        x[redo] = np.einsum("nij,nj->ni", np.linalg.pinv(A[redo], rcond=1e-10), b[redo])
    return x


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


def body_joints(mech: ClosedChain) -> dict[str, int]:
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
    mech: ClosedChain, state: KinematicState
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
    mech: ClosedChain, q: ArrayLike, v: ArrayLike, a: ArrayLike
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


def actuated_state(
    mech: ClosedChain,
    actuators: NDArray[np.float64],
    rates: NDArray[np.float64],
    accels: NDArray[np.float64],
    q_guess: NDArray[np.float64],
    time: NDArray[np.float64] | None = None,
) -> KinematicState:
    """Closed-loop state from actuator trajectories (any mechanism).

    Each sample closes the loops with the actuators held (Newton, warm-started
    from the previous sample, the first from ``q_guess``); ``v`` and ``a``
    solve the closure rows stacked with the actuator rows.

    Parameters
    ----------
    actuators, rates, accels
        ``(N, n_act)`` actuator positions and their time derivatives.
    q_guess
        A configuration near the first sample's assembly.
    """
    model = mech.model
    act = np.atleast_2d(np.asarray(actuators, dtype=float))
    rates = np.atleast_2d(np.asarray(rates, dtype=float))
    accels = np.atleast_2d(np.asarray(accels, dtype=float))
    n, nv, na = act.shape[0], model.nv, len(mech.actuated_joints)
    nc = mech.n_closure_rows
    A = np.zeros((n, nc + na, nv))
    A[:, nc:, :] = mech.selection.T
    q = np.zeros((n, model.nq))
    guess = np.asarray(q_guess, dtype=float)
    pos_err = np.zeros(n)
    for i in range(n):
        q[i] = guess = close_loops(mech, guess, act[i])
        Jc, rel = mech._closure_pass(q[i])
        A[i, :nc] = Jc
        r = mech._residual(rel)
        pos_err[i] = float(np.max(np.abs(r))) if r.size else 0.0
    rhs = np.zeros((n, nc + na))
    rhs[:, nc:] = rates
    v = np.einsum("nij,nj->ni", np.linalg.pinv(A, rcond=1e-10), rhs)
    drift = np.zeros((n, nc))
    for i in range(n):
        drift[i] = mech.closure_drift(q[i], v[i])
    rhs[:, :nc] = -drift
    rhs[:, nc:] = accels
    a = np.einsum("nij,nj->ni", np.linalg.pinv(A, rcond=1e-10), rhs)
    return _state(mech, q, v, a, pos_err, A[:, :nc], drift, None, time)
