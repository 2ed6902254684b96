"""Rigid closed-chain dynamics: actuator forces, joint reactions, simulation.

Inverse dynamics
----------------
Pinocchio's RNEA on the spanning tree gives ``tau = M a + h - J_E^T w`` (w
the plate load). The closed chain satisfies ``tau = S u + J^T lambda`` with
``J`` the closure Jacobian (see :mod:`ski_pin.mechanism`), so ``[S, J^T]
[u; lambda] = tau``. The actuator forces ``u`` are unique; ``lambda`` is not
(3 redundant closure rows per leg) and the minimum-norm one is returned,
labelled ``reaction_split = "min_norm"``.

Reactions
---------
A second RNEA with the closure wrenches applied as external forces gives,
in ``data.f[i]``, the wrench that the parent body exerts on the child body
through joint i, at the joint frame. For an actuated joint its component
along the joint axis is the actuator force.

Term ablation
-------------
:class:`Terms` switches terms off in the same computation: velocity products
(Coriolis, gyroscopic), the rotational inertia of the end-effector subsystem
(platform, pitch yoke, ski plate), or all inertia (quasi-static).
"""

from __future__ import annotations

import bisect
import functools
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Mapping

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ski_pin.batch import (
    TreeSamples,
    chunks,
    cross,
    rotate,
    rotate_back,
    supports_batch,
    tree_batch,
    use_batch,
)
from ski_pin.kinematics import KinematicState, plate_spatial_targets
from ski_pin.trajectory import Load, Trajectory

if TYPE_CHECKING:
    from ski_pin.mechanism import Mechanism

WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

#: Bodies of the seed's end-effector subsystem (ablation switch b).
END_EFFECTOR_BODIES: tuple[str, ...] = ("platform", "pitch_yoke", "ski_plate")


@dataclass(frozen=True)
class Terms:
    """Which terms of the exact model to keep (all True = the full model).

    Attributes
    ----------
    velocity_products
        Coriolis, centrifugal and gyroscopic terms (v-dependent part of h).
    end_effector_rotational_inertia
        ``I w_dot + w x I w`` of the end-effector bodies (their mass stays).
    inertia
        All inertial terms; False is the quasi-static model (gravity + load).
    """

    velocity_products: bool = True
    end_effector_rotational_inertia: bool = True
    inertia: bool = True

    @property
    def label(self) -> str:
        """Short name of the variant."""
        if not self.inertia:
            return "quasi_static"
        off = []
        if not self.velocity_products:
            off.append("no_velocity_products")
        if not self.end_effector_rotational_inertia:
            off.append("no_end_effector_rotation")
        return "+".join(off) or "full"


FULL = Terms()


@dataclass(frozen=True)
class JointReaction:
    """Wrench that the parent side exerts on the child side of one joint.

    Attributes
    ----------
    name
        Joint (or closure) name.
    joint
        ``(N, 6)`` [force; moment] in the joint frame, moment about its origin
        [N, N m].
    world
        ``(N, 6)`` the same wrench in world axes, moment still about the joint
        frame origin.
    """

    name: str
    joint: NDArray[np.float64]
    world: NDArray[np.float64]

    @property
    def force_world(self) -> NDArray[np.float64]:
        """``(N, 3)`` [N]."""
        return self.world[:, :3]

    @property
    def moment_world(self) -> NDArray[np.float64]:
        """``(N, 3)`` [N m] about the joint frame origin."""
        return self.world[:, 3:]


@dataclass(frozen=True)
class InverseDynamicsResult:
    """Actuator forces and reactions along a trajectory.

    Attributes
    ----------
    actuator_forces
        ``(N, 6)``: L1-L4 [N], pitch and steer [N m].
    actuator_names
        Column names of ``actuator_forces``.
    reactions
        Joint or closure name -> :class:`JointReaction`.
    multipliers
        ``(N, 6 n_closures)`` closure multipliers lambda (wrench on the child
        side, c1 axes, [force; moment] per weld).
    reaction_split
        How the redundant reactions were split: ``"min_norm"`` (rigid model).
    equation_residual
        ``(N,)`` ``||[S, J^T] x - tau||`` [N, N m].
    closure_velocity_error, closure_acceleration_error
        ``(N,)`` from the kinematic state.
    time
        ``(N,)`` [s] or ``None``.
    terms
        The :class:`Terms` used.
    state
        The kinematic state the forces were computed at.
    members
        With the compliant split: member name -> internal-force diagrams and
        end deformations (:class:`ski_pin.compliance.MemberResult`).
    plate_deflection
        With the compliant split: ``(N, 6)`` small ski-plate displacement,
        translation [m] then rotation [rad], world axes.
    split_coefficients
        With the compliant split: ``(N, k)`` move along the null space of
        ``J^T`` from the minimum-norm multipliers.
    geometric_iterations
        With ``geometric_correction``: iterations of the fixed point.
    force_correction
        With ``geometric_correction``: ``(6,)`` peak-normalised change of the
        actuator forces from the rigid ones.
    tree_wrenches, joint_placements
        RNEA's joint wrenches without the closures ``(N, nj, 6)`` and the
        joints' world placements ``(N, nj, 4, 4)``, from which
        :func:`reactions_from` rebuilds the reactions for any split.
    newton_euler_residual
        Batch route only: ``(N,)`` max-abs difference between Pinocchio's RNEA
        torques and the joint-axis components of the Newton-Euler joint
        wrenches the reactions come from [N, N m] (a self-check).
    """

    actuator_forces: NDArray[np.float64]
    actuator_names: tuple[str, ...]
    reactions: Mapping[str, JointReaction]
    multipliers: NDArray[np.float64]
    reaction_split: str
    equation_residual: NDArray[np.float64]
    closure_velocity_error: NDArray[np.float64]
    closure_acceleration_error: NDArray[np.float64]
    time: NDArray[np.float64] | None
    terms: Terms
    state: KinematicState = field(repr=False)
    members: Mapping[str, Any] | None = field(default=None, repr=False)
    plate_deflection: NDArray[np.float64] | None = None
    split_coefficients: NDArray[np.float64] | None = field(default=None, repr=False)
    geometric_iterations: int | None = None
    force_correction: NDArray[np.float64] | None = None
    tree_wrenches: NDArray[np.float64] | None = field(default=None, repr=False)
    joint_placements: NDArray[np.float64] | None = field(default=None, repr=False)
    newton_euler_residual: NDArray[np.float64] | None = None

    def reaction(self, name: str) -> JointReaction:
        """The reaction of joint (or closure) ``name``."""
        try:
            return self.reactions[name]
        except KeyError:
            raise KeyError(
                f"no joint or closure {name!r}; known: {sorted(self.reactions)}"
            ) from None

    @property
    def max_residual(self) -> float:
        """Largest equation or closure residual over all samples."""
        return float(
            max(
                self.equation_residual.max(),
                self.closure_velocity_error.max(),
                self.closure_acceleration_error.max(),
            )
        )


class _Variant:
    """A model (possibly with some rotational inertias zeroed) and its data."""

    def __init__(self, mech: Mechanism, terms: Terms) -> None:
        self.model = mech.model
        if not terms.end_effector_rotational_inertia:
            self.model = mech.model.copy()
            for body in END_EFFECTOR_BODIES:
                if mech.model.existFrame(body):
                    j = mech.frame(body).parentJoint
                    I = self.model.inertias[j]
                    self.model.inertias[j] = pin.Inertia(
                        I.mass, I.lever, np.zeros((3, 3))
                    )
        self.data = self.model.createData()


def _variant(mech: Mechanism, terms: Terms) -> _Variant:
    cache = mech.__dict__.setdefault("_dynamics_variants", {})
    if terms not in cache:
        cache[terms] = _Variant(mech, terms)
    return cache[terms]


def plate_load_local(
    mech: Mechanism, plate_frame: str, poses: NDArray[np.float64], load: Load | None
) -> NDArray[np.float64] | None:
    """The plate load as ``(N, 6)`` forces in the plate joint's local frame."""
    if load is None:
        return None
    from scipy.spatial.transform import Rotation

    n = poses.shape[0]
    f, m = load.samples(n)
    Rt = Rotation.from_euler("XYZ", poses[:, 3:]).as_matrix().transpose(0, 2, 1)
    f_plate = np.hstack(
        [np.einsum("nij,nj->ni", Rt, f), np.einsum("nij,nj->ni", Rt, m)]
    )
    X = mech.frame(plate_frame).placement.toDualActionMatrix()
    return f_plate @ X.T


def inverse_dynamics(
    mech: Mechanism,
    state: KinematicState,
    plate_frame: str,
    plate_poses: NDArray[np.float64],
    load: Load | None = None,
    terms: Terms = FULL,
) -> InverseDynamicsResult:
    """Actuator forces and reactions of a closed chain along a kinematic state.

    Parameters
    ----------
    mech
        The mechanism.
    state
        Closed-loop q, v, a ``(N, ...)``.
    plate_frame
        Frame E where the load acts.
    plate_poses
        ``(N, 6)`` poses of E (used to rotate the load).
    load
        External load on E, or ``None``.
    terms
        Terms of the model to keep.
    """
    var = _variant(mech, terms)
    model, data = var.model, var.data
    n, nv = state.q.shape[0], model.nv
    plate_joint = mech.frame(plate_frame).parentJoint
    f_load = plate_load_local(mech, plate_frame, plate_poses, load)
    v_dyn = (
        state.v
        if (terms.velocity_products and terms.inertia)
        else np.zeros_like(state.v)
    )
    a_dyn = state.a if terms.inertia else np.zeros_like(state.a)
    rnea_check = None
    if use_batch(mech, n):
        # Batch route, chunk by chunk: Pinocchio's RNEA of each chunk in one
        # call, the joint wrenches from the subtree Newton-Euler sums.
        parts = [
            _batch_chunk(
                mech,
                model,
                state.take(sl),
                v_dyn[sl],
                a_dyn[sl],
                plate_joint,
                None if f_load is None else f_load[sl],
            )
            for sl in chunks(n)
        ]
        u = np.concatenate([p[0] for p in parts])
        lam = np.concatenate([p[1] for p in parts])
        residual = np.concatenate([p[2] for p in parts])
        f0 = np.concatenate([p[3] for p in parts])
        placements = np.concatenate([p[4] for p in parts])
        rnea_check = np.concatenate([p[5] for p in parts])
        reactions = {
            name: JointReaction(
                name,
                np.concatenate([p[6][name].joint for p in parts]),
                np.concatenate([p[6][name].world for p in parts]),
            )
            for name in parts[0][6]
        }
        return InverseDynamicsResult(
            u,
            mech.actuator_names,
            reactions,
            lam,
            "min_norm",
            residual,
            state.closure_velocity_error,
            state.closure_acceleration_error,
            state.time,
            terms,
            state,
            tree_wrenches=f0,
            joint_placements=placements,
            newton_euler_residual=rnea_check,
        )
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    tau = np.zeros((n, nv))
    nj = model.njoints - 1
    f0 = np.zeros((n, nj, 6))
    placements = np.zeros((n, nj, 4, 4))
    for i in range(n):
        if f_load is not None:
            fext[plate_joint] = pin.Force(f_load[i])
        tau[i] = pin.rnea(model, data, state.q[i], v_dyn[i], a_dyn[i], fext)
        pin.updateGlobalPlacements(model, data)  # rnea fills liMi, not oMi
        # Joint wrenches of the tree without the closures, and placements.
        f0[i] = [f.vector for f in data.f[1:]]
        placements[i] = [M.homogeneous for M in data.oMi[1:]]
    J = state.closure_jacobians
    if J is None:
        J = np.array([mech.closure_jacobian(q) for q in state.q])
    u, lam, residual = solve_actuation(
        mech.selection, J, tau, state.independent_rows, state.passive_inverse
    )
    reactions = reactions_from(mech, f0, placements, lam)
    return InverseDynamicsResult(
        u,
        mech.actuator_names,
        reactions,
        lam,
        "min_norm",
        residual,
        state.closure_velocity_error,
        state.closure_acceleration_error,
        state.time,
        terms,
        state,
        tree_wrenches=f0,
        joint_placements=placements,
        newton_euler_residual=rnea_check,
    )


def _batch_chunk(mech, model, state, v_dyn, a_dyn, plate_joint, f_load):
    """The batch route on one chunk of samples.

    Returns ``(u, lambda, residual, tree wrenches, placements, RNEA check,
    reactions)``.
    """
    batch = tree_batch(mech)
    tree = state.tree
    if tree is None or tree.jacobian_rate is None:
        tree = batch.with_rates(batch.samples(state.q), state.q, state.v)
    if not np.any(v_dyn):
        tree = TreeSamples(
            tree.jacobian, tree.rotation, tree.position, np.zeros_like(tree.jacobian)
        )
    external = None if f_load is None else {plate_joint: f_load}
    f0, world = batch.joint_wrenches(model, tree, v_dyn, a_dyn, external)
    tau = batch.rnea(model, state.q, v_dyn, a_dyn)
    if f_load is not None:
        # RNEA's -J^T fext: the load's world wrench on the plate's supports.
        Rj = tree.rotation[..., plate_joint - 1]
        pj = tree.position[..., plate_joint - 1]
        fw = rotate(Rj, f_load[:, :3].T)
        w_load = np.concatenate([fw, rotate(Rj, f_load[:, 3:].T) + cross(pj, fw)])
        J_plate = tree.jacobian * batch.support[plate_joint - 1]
        tau -= np.sum(J_plate * w_load[..., None], axis=0)
    rnea_check = np.max(np.abs(batch.joint_torques(tree, world) - tau), axis=1)
    J = state.closure_jacobians
    if J is None:
        J = np.array([mech.closure_jacobian(q) for q in state.q])
    u, lam, residual = solve_actuation(
        mech.selection, J, tau, state.independent_rows, state.passive_inverse
    )
    placements = tree.placements()
    reactions = reactions_from(
        mech, f0, placements, lam, (tree.rotation, tree.position)
    )
    return u, lam, residual, f0, placements, rnea_check, reactions


Frames = tuple[NDArray[np.float64], NDArray[np.float64]]


def joint_frames(placements: NDArray[np.float64]) -> Frames:
    """Component-first ``R (3, 3, N, nj)`` and ``p (3, N, nj)`` of placements."""
    R = np.ascontiguousarray(np.moveaxis(placements[..., :3, :3], (2, 3), (0, 1)))
    return R, np.ascontiguousarray(np.moveaxis(placements[..., :3, 3], 2, 0))


def reactions_from(
    mech: Mechanism,
    tree_wrenches: NDArray[np.float64],
    placements: NDArray[np.float64],
    lam: NDArray[np.float64],
    frames: Frames | None = None,
) -> dict[str, JointReaction]:
    """Joint and weld reactions for closure multipliers ``lam``, batched.

    ``tree_wrenches (N, nj, 6)`` are RNEA's joint wrenches of the tree with the
    external load but without the closures, ``placements (N, nj, 4, 4)`` the
    joints' world placements (``frames``: the same as :func:`joint_frames`
    gives, if at hand). RNEA is linear in the external forces, so the welds'
    wrenches (``+lambda`` on the child side, ``-lambda`` on the parent side)
    add to every joint whose subtree holds that side.
    """
    n, nj = tree_wrenches.shape[:2]
    R, p = joint_frames(placements) if frames is None else frames
    joint_w = closure_wrenches(
        mech, tree_wrenches, placements, lam, np.arange(nj), (R, p)
    )
    jw = np.moveaxis(joint_w, 2, 0)
    world_w = np.moveaxis(np.concatenate([rotate(R, jw[:3]), rotate(R, jw[3:])]), 0, 2)
    out = {
        name: JointReaction(name, joint_w[:, k], world_w[:, k])
        for k, name in enumerate(mech.joint_names)
    }
    for k, (c, sl) in enumerate(zip(mech.closures, mech.closure_slices)):
        lam6 = np.zeros((n, 6))
        lam6[:, : c.rows] = lam[:, sl]
        Rc, _ = _closure_frame(c, R, p)
        world = np.concatenate([rotate(Rc, lam6[:, :3].T), rotate(Rc, lam6[:, 3:].T)])
        out[c.name] = JointReaction(c.name, lam6, world.T.copy())
    return out


def _closure_frame(
    c, R: NDArray[np.float64], p: NDArray[np.float64]
) -> tuple[NDArray[np.float64], ...]:
    """World ``R (3, 3, N)``, ``p (3, N)`` of a closure's c1 frame."""
    X1 = c.parent_placement
    Rj, pj = R[..., c.parent_joint - 1], p[..., c.parent_joint - 1]
    Rc = np.einsum("ijn,jk->ikn", Rj, X1.rotation)
    return Rc, pj + rotate(Rj, X1.translation[:, None])


def closure_wrenches(
    mech: Mechanism,
    tree_wrenches: NDArray[np.float64],
    placements: NDArray[np.float64],
    lam: NDArray[np.float64],
    joints: NDArray[np.intp],
    frames: Frames | None = None,
) -> NDArray[np.float64]:
    """Joint wrenches ``(N, m, 6)`` at ``joints`` (ids - 1) with the welds' wrenches.

    ``tree_wrenches (N, m, 6)`` are the tree's wrenches at those joints (joint
    frames); the multipliers ``lam (N, n_rows)`` act ``+lambda`` on each weld's
    child side and ``-lambda`` on its parent side, and add to every joint whose
    subtree holds that side (RNEA is linear in the external forces).
    """
    n = lam.shape[0]
    sub = _subtree_masks(mech)[joints]  # (m, n_closures, 2)
    R_all, p_all = joint_frames(placements) if frames is None else frames
    R, p = R_all[..., joints], p_all[..., joints]  # (3, 3, N, m), (3, N, m)
    delta_w = np.zeros((6, n, len(joints)))  # at the world origin, world axes
    for k, (c, sl) in enumerate(zip(mech.closures, mech.closure_slices)):
        lam6 = np.zeros((6, n))
        lam6[: c.rows] = lam[:, sl].T
        Rc, pc = _closure_frame(c, R_all, p_all)
        fw = rotate(Rc, lam6[:3])
        w = np.concatenate([fw, rotate(Rc, lam6[3:]) + cross(pc, fw)])
        sign = sub[:, k, 1].astype(float) - sub[:, k, 0].astype(float)  # (m,)
        delta_w += w[..., None] * sign
    # world-origin wrench -> each joint frame: f = R^T f_w, m = R^T (m_w - p x f_w)
    f_loc = rotate_back(R, delta_w[:3])
    m_loc = rotate_back(R, delta_w[3:] - cross(p, delta_w[:3]))
    return tree_wrenches + np.moveaxis(np.concatenate([f_loc, m_loc]), 0, 2)


def _subtree_masks(mech: Mechanism) -> NDArray[np.bool_]:
    """``(nj, n_closures, 2)``: is the closure's child / parent joint in subtree(j)."""
    cache = mech.__dict__.get("_subtree_masks")
    if cache is None:
        model = mech.model
        nj = model.njoints - 1
        cache = np.zeros((nj, len(mech.closures), 2), dtype=bool)
        for j in range(1, model.njoints):
            members = set(model.subtrees[j])
            for k, c in enumerate(mech.closures):
                cache[j - 1, k] = (c.child_joint in members, c.parent_joint in members)
        mech.__dict__["_subtree_masks"] = cache
    return cache


def solve_actuation(
    S: NDArray[np.float64],
    J: NDArray[np.float64],
    tau: NDArray[np.float64],
    rows: NDArray[np.intp] | None = None,
    passive_inverse: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], ...]:
    """Solve ``[S, J^T] [u; lambda] = tau`` per sample, minimum-norm lambda.

    Batched over samples. With ``J_s`` the independent closure rows (``rows``),
    ``[S, J_s^T] [u; mu] = tau`` is square; then ``J = C J_s`` with
    ``C = J J_s^T (J_s J_s^T)^-1`` and the minimum-norm multiplier is
    ``lambda = C (C^T C)^-1 mu`` (it lies in range(J), orthogonal to the null
    space of J^T). Samples where this leaves a residual are redone with the
    pseudo-inverse.

    With ``passive_inverse`` (``P = J_sp^-1``, the passive columns of the
    independent rows, from :func:`ski_pin.kinematics.solve_state`) no system is
    factorised: the passive rows give ``mu = P^T tau_p``, the actuated rows
    ``u = tau_a - J_sa^T mu``, and ``C_r = J_rp P``.

    ``tau`` is ``(N, nv)``, or ``(N, nv, m)`` for m torque cases at once (one
    factorisation per sample serves them all).

    Returns
    -------
    u : ``(N, n_act)``, lambda : ``(N, n_rows)``, residual : ``(N,)`` [N, N m];
    with m cases ``(N, n_act, m)``, ``(N, n_rows, m)`` and the worst case's
    residual.
    """
    single = tau.ndim == 2
    T = tau[..., None] if single else tau
    n, nv, m = T.shape
    na, nc = S.shape[1], J.shape[1]
    x = np.zeros((n, na + nc, m))
    ok = np.zeros(n, dtype=bool)
    act = np.argmax(S, axis=0)
    passive = _complement(nv, act)
    if (
        passive_inverse is not None
        and rows is not None
        and passive_inverse.shape[1:] == (passive.size, len(rows))
    ):
        mu = np.einsum("npr,npm->nrm", passive_inverse, T[:, passive])
        x[:, :na] = T[:, act] - np.einsum("nra,nrm->nam", J[:, rows][:, :, act], mu)
        x[:, na:] = _min_norm_multipliers(J, rows, mu, passive_inverse, passive)
        ok[:] = True
    elif rows is not None and na + len(rows) == nv:
        Asq = np.concatenate(
            [np.broadcast_to(S, (n, nv, na)), J[:, rows].transpose(0, 2, 1)], axis=2
        )
        try:  # a singular sample fails the whole batch: then all go to pinv
            sol = np.linalg.solve(Asq, T)
            x[:, :na] = sol[:, :na]
            x[:, na:] = _min_norm_multipliers(J, rows, sol[:, na:])
            ok[:] = True
        except np.linalg.LinAlgError:
            pass
    A = np.concatenate([np.broadcast_to(S, (n, nv, na)), J.transpose(0, 2, 1)], axis=2)
    residual = np.linalg.norm(A @ x - T, axis=1).max(axis=1)
    ok &= residual <= 1e-9 * (1.0 + np.abs(T).max(axis=(1, 2)))
    redo = ~ok
    if np.any(redo):
        x[redo] = np.linalg.pinv(A[redo], rcond=1e-10) @ T[redo]
        residual[redo] = np.linalg.norm(A[redo] @ x[redo] - T[redo], axis=1).max(axis=1)
    if single:
        return x[:, :na, 0], x[:, na:, 0], residual
    return x[:, :na], x[:, na:], residual


def _complement(n: int, idx: NDArray[np.intp]) -> NDArray[np.intp]:
    """Sorted indices in ``range(n)`` not in ``idx`` (cached: structural sets)."""
    return _complement_cached(n, tuple(int(i) for i in idx))


@functools.lru_cache(maxsize=64)
def _complement_cached(n: int, idx: tuple[int, ...]) -> NDArray[np.intp]:
    out = np.setdiff1d(np.arange(n), np.array(idx, dtype=np.intp))
    out.flags.writeable = False
    return out


def _min_norm_multipliers(
    J: NDArray[np.float64],
    rows: NDArray[np.intp],
    mu: NDArray[np.float64],
    passive_inverse: NDArray[np.float64] | None = None,
    passive: NDArray[np.intp] | None = None,
) -> NDArray[np.float64]:
    """Minimum-norm ``lambda`` with ``J^T lambda = J_s^T mu`` (``J_s = J[rows]``).

    The other rows are ``J_r = C_r J_s`` with ``C_r^T = G^-1 J_s J_r^T``,
    ``G = J_s J_s^T``; ``lambda = C (C^T C)^-1 mu`` with ``C = [I; C_r]``, and
    Woodbury turns ``(I + C_r^T C_r)^-1`` into a solve of the redundant
    rows' size. ``mu`` is ``(N, r)`` or ``(N, r, m)`` (m right-hand sides).
    With ``passive_inverse`` ``P = J_sp^-1`` (passive columns ``passive``),
    ``C_r = J_rp P`` needs no solve.
    """
    single = mu.ndim == 2
    mu3 = mu[..., None] if single else mu
    n, nc = J.shape[:2]
    red = _complement(nc, rows)
    lam = np.zeros((n, nc, mu3.shape[2]))
    if red.size == 0:
        lam[:, rows] = mu3
        return lam[..., 0] if single else lam
    Js, Jr = J[:, rows], J[:, red]
    if passive_inverse is not None and passive is not None:
        Cr = Jr[:, :, passive] @ passive_inverse  # (N, k, r)
        CrT = Cr.transpose(0, 2, 1)
    else:
        G = Js @ Js.transpose(0, 2, 1)
        CrT = np.asarray(np.linalg.solve(G, Js @ Jr.transpose(0, 2, 1)), np.float64)
        Cr = CrT.transpose(0, 2, 1)  # CrT: (N, r, k)
    small = np.eye(red.size) + Cr @ CrT
    z = mu3 - CrT @ np.linalg.solve(small, Cr @ mu3)
    lam[:, rows] = z
    lam[:, red] = Cr @ z
    return lam[..., 0] if single else lam


def closure_forces(
    mech: Mechanism, data: pin.Data, lam: NDArray[np.float64]
) -> list[tuple[int, pin.Force, int, pin.Force]]:
    """Closure multipliers as joint-local forces on the child and parent joints.

    Needs forward kinematics in ``data``. Returns, per closure,
    ``(child_joint, force, parent_joint, force)``.
    """
    out = []
    for k, c in enumerate(mech.closures):
        o1 = data.oMi[c.parent_joint] * c.parent_placement
        o2 = data.oMi[c.child_joint] * c.child_placement
        w6 = np.zeros(6)
        w6[: c.rows] = lam[mech.closure_slices[k]]
        f_c1 = pin.Force(w6)
        # On the child: +lambda, moved from c1 to c2, then to the child joint.
        f_child = c.child_placement.act(o1.actInv(o2).actInv(f_c1))
        f_parent = -c.parent_placement.act(f_c1)
        out.append((c.child_joint, f_child, c.parent_joint, f_parent))
    return out


# ---------------------------------------------------------------- simulation
@dataclass(frozen=True)
class SimulationResult:
    """Forward simulation output.

    Attributes
    ----------
    time
        ``(N,)`` [s].
    q, v, a
        ``(N, nq)``, ``(N, nv)``, ``(N, nv)``.
    actuator_forces
        ``(N, n_act)`` applied [N, N m].
    closure_error
        ``(N,)`` max-abs ``log6`` of the welds [m, rad].
    """

    time: NDArray[np.float64]
    q: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]
    actuator_forces: NDArray[np.float64]
    closure_error: NDArray[np.float64]


ActuatorInput = Callable[
    [float, NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]
]
#: ``load(t, q) -> (6,)`` [force; moment] in world axes at a frame [N, N m].
LoadFunction = Callable[[float, NDArray[np.float64]], NDArray[np.float64]]


INTEGRATORS = ("rk4", "midpoint", "euler")


def simulate(
    mech: Mechanism,
    q0: NDArray[np.float64],
    v0: NDArray[np.float64],
    actuator_input: ActuatorInput | NDArray[np.float64],
    dt: float,
    steps: int,
    *,
    plate_frame: str | None = None,
    load_fn: Callable[[float, NDArray[np.float64]], NDArray[np.float64]] | None = None,
    frame_loads: Mapping[str, LoadFunction] | None = None,
    baumgarte_kp: float = 400.0,
    baumgarte_kd: float = 40.0,
    mu: float = 1e-8,
    solver_iterations: int = 5,
    t0: float = 0.0,
    integrator: str = "rk4",
    progress: bool = False,
) -> SimulationResult:
    """Integrate the closed-chain forward dynamics.

    Each stage calls ``pin.constraintDynamics`` (Baumgarte-stabilised welds,
    proximal solver with ``mu > 0`` for the redundant rows); positions are
    advanced with ``pin.integrate``.

    Parameters
    ----------
    mech
        The mechanism.
    q0, v0
        Initial closed configuration and consistent velocity.
    actuator_input
        ``(steps + 1, n_act)`` force schedule at the step times (linearly
        interpolated at the RK4 stages), or a callable ``u(t, q, v)`` (a
        controller, called at every stage).
    dt
        Step [s].
    steps
        Number of steps.
    plate_frame, load_fn
        Optional load: ``load_fn(t, q) -> (6,)`` [force; moment] in world axes
        at ``plate_frame``.
    frame_loads
        More loads of the same kind: frame name -> ``load_fn``.
    baumgarte_kp, baumgarte_kd
        Closure stabilisation gains [1/s^2, 1/s].
    mu
        Proximal regularisation of the constraint solver.
    solver_iterations
        Proximal iterations per solve. With ``mu = 1e-8`` the accelerations
        settle in two or three; the solver's own stopping test also waits for
        the undetermined (redundant) multipliers and would use all 20
        (measured: 5 and 20 iterations give the same motion to 1e-16 m, and 5
        is 11 % faster per step).
    integrator
        ``"rk4"`` (classical Runge-Kutta on the manifold, four dynamics calls
        per step; the accurate default), ``"midpoint"`` (explicit midpoint,
        two calls, second order) or ``"euler"`` (semi-implicit Euler, MuJoCo's
        default scheme: one call per step, first order).
    """
    from tqdm import tqdm

    if integrator not in INTEGRATORS:
        raise ValueError(
            f"unknown integrator {integrator!r}; expected one of {INTEGRATORS}"
        )
    model = mech.model
    data = model.createData()
    nv, na = model.nv, len(mech.actuated_joints)
    cms = pin.StdVec_RigidConstraintModel()
    for cm in mech.constraint_models:
        cm_copy = pin.RigidConstraintModel(cm)
        cm_copy.m_baumgarte_parameters.Kp = baumgarte_kp
        cm_copy.m_baumgarte_parameters.Kd = baumgarte_kd
        cms.append(cm_copy)
    cds = pin.StdVec_RigidConstraintData()
    for cm in cms:
        cds.append(cm.createData())
    pin.initConstraintDynamics(model, data, cms, cds)
    act_v = mech.actuated_v
    schedule = (
        None if callable(actuator_input) else np.asarray(actuator_input, dtype=float)
    )
    if schedule is not None and schedule.shape != (steps + 1, na):
        raise ValueError(
            f"actuator schedule must have shape ({steps + 1}, {na}), "
            f"got {schedule.shape}"
        )
    loads = (
        []
        if frame_loads is None
        else [(mech.frame_id(f), fn) for f, fn in frame_loads.items()]
    )
    if load_fn is not None and plate_frame is not None:
        loads.append((mech.frame_id(plate_frame), load_fn))
    # One settings object for the run: constraintDynamics only writes its
    # outputs (iterations, residual) into it.
    if solver_iterations < 1:
        raise ValueError(f"solver_iterations must be >= 1, got {solver_iterations}")
    prox = pin.ProximalSettings(1e-12, mu, int(solver_iterations))

    tau_buf = np.zeros(nv)  # reused: constraintDynamics reads it during the call

    def accel(q, v, u, t):
        tau = tau_buf
        tau[act_v] = u  # the other entries stay zero unless loads add to them
        if loads:
            tau[:] = 0.0
            tau[act_v] = u
            pin.computeJointJacobians(model, data, q)
            for fid, fn in loads:
                J = pin.getFrameJacobian(model, data, fid, WORLD_ALIGNED)
                np.add(tau, J.T @ fn(t, q), out=tau)
        return pin.constraintDynamics(model, data, q, v, tau, cms, cds, prox).copy()

    q, v = np.array(q0, dtype=float), np.array(v0, dtype=float)
    Q = np.zeros((steps + 1, model.nq))
    V = np.zeros((steps + 1, nv))
    Acc = np.zeros((steps + 1, nv))
    U = np.zeros((steps + 1, na))
    times = t0 + dt * np.arange(steps + 1)
    step_times = times.tolist()
    # The welds' placement errors of each step, as constraintDynamics left them.
    err_rows = np.zeros((steps + 1, 6 * len(cds)))
    row_slices = [
        (cd, slice(6 * k, 6 * k + c.rows))
        for k, (cd, c) in enumerate(zip(cds, mech.closures))
    ]

    def force(k, t, q, v):
        # Actuator force at time t (a stage of step k): the controller, or the
        # schedule interpolated linearly between its samples.
        if schedule is None:
            u = actuator_input(t, q, v)  # type: ignore[operator]
            if type(u) is not np.ndarray or u.dtype != np.float64:
                u = np.asarray(u, dtype=float)
        else:
            s = min(max((t - t0) / dt - k, 0.0), 1.0)
            u = (
                schedule[k]
                if k == steps
                else (1 - s) * schedule[k] + s * schedule[k + 1]
            )
        if u.shape != (na,) or not math.isfinite(float(u.sum())):
            raise ValueError(
                f"actuator input at step {k} (t = {t:.6g} s) must be "
                f"{na} finite numbers, got {u!r}"
            )
        return u

    h2, h6 = 0.5 * dt, dt / 6.0
    if supports_batch(mech):
        # Every joint is a 1-DOF revolute or prismatic: the manifold step is
        # the plain sum (what pin.integrate computes for them).
        def integrate(model, q, dq):
            return q + dq

    else:
        integrate = pin.integrate
    for k in tqdm(range(steps + 1), disable=not progress, desc="simulate", unit="step"):
        t = step_times[k]
        u = force(k, t, q, v)
        a1 = accel(q, v, u, t)
        Q[k], V[k], Acc[k], U[k] = q, v, a1, u
        for cd, sl in row_slices:
            err_rows[k, sl] = cd.contact_placement_error.vector[: sl.stop - sl.start]
        if k == steps:
            break
        if integrator == "euler":
            v = v + dt * a1
            q = integrate(model, q, dt * v)
        elif integrator == "midpoint":
            th = t + h2
            v2 = v + h2 * a1
            q2 = integrate(model, q, h2 * v)
            a2 = accel(q2, v2, force(k, th, q2, v2), th)
            q = integrate(model, q, dt * v2)
            v = v + dt * a2
        else:
            th, t1 = t + h2, t + dt
            v2 = v + h2 * a1
            q2 = integrate(model, q, h2 * v)
            a2 = accel(q2, v2, force(k, th, q2, v2), th)
            v3 = v + h2 * a2
            q3 = integrate(model, q, h2 * v2)
            a3 = accel(q3, v3, force(k, th, q3, v3), th)
            v4 = v + dt * a3
            q4 = integrate(model, q, dt * v3)
            a4 = accel(q4, v4, force(k, t1, q4, v4), t1)
            q = integrate(model, q, h6 * (v + 2.0 * (v2 + v3) + v4))
            v = v + h6 * (a1 + 2.0 * (a2 + a3) + a4)
        if not math.isfinite(float(q.sum() + v.sum())):
            raise FloatingPointError(
                f"simulation diverged at step {k + 1} (t = {times[k + 1]:.6g} s)"
            )
    err = np.max(np.abs(err_rows), axis=1, initial=0.0)
    return SimulationResult(times.astype(np.float64), Q, V, Acc, U, err)


def held_load(load: Load, trajectory: Trajectory) -> LoadFunction:
    """``load`` as ``load_fn(t, q)``: the sample nearest ``t``, held within a step.

    The trajectory's samples must be evenly spaced (as :func:`simulate` needs).
    """
    f, m = load.samples(len(trajectory))
    table = np.hstack([f, m])
    t0 = float(trajectory.time[0])
    h = float(trajectory.time[1] - trajectory.time[0])
    last = len(trajectory) - 1

    def load_fn(t: float, q: NDArray[np.float64]) -> NDArray[np.float64]:
        return table[min(max(int(round((t - t0) / h)), 0), last)]

    return load_fn


def _closure_errors(mech: Mechanism, Q: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(N,)`` max-abs closure residual of each configuration [m, rad]."""
    if not mech.closures:
        return np.zeros(Q.shape[0])
    if supports_batch(mech):
        from ski_pin.kinematics import relative_placements

        return np.max(
            np.abs(relative_placements(mech, tree_batch(mech).samples(Q))), axis=1
        )
    return np.array([np.max(np.abs(mech.closure_residual(q))) for q in Q])


def tracking_controller(
    mech: Mechanism,
    reference: InverseDynamicsResult,
    kp: float = 2000.0,
    kd: float = 100.0,
) -> ActuatorInput:
    """Feed-forward forces of ``reference`` plus a PD on the actuator errors.

    ``u(t) = u_ref(t) + kp (q_ref(t) - q) + kd (qdot_ref(t) - qdot)`` on the
    actuated joints, with the reference interpolated linearly in time. The
    default gains (2000 N/m or N m/rad, 100 N s/m or N m s/rad) are light: they
    only stop open-loop drift.
    """
    if reference.time is None:
        raise ValueError("the reference needs sample times (use a Trajectory)")
    return tracking_controller_from(
        mech,
        reference.time,
        reference.actuator_forces,
        reference.state.actuators,
        reference.state.actuator_velocities,
        kp,
        kd,
    )


def tracking_controller_from(
    mech: Mechanism,
    time: NDArray[np.float64],
    forces: NDArray[np.float64],
    positions: NDArray[np.float64],
    velocities: NDArray[np.float64],
    kp: float = 2000.0,
    kd: float = 100.0,
) -> ActuatorInput:
    """:func:`tracking_controller` from reference arrays ``(N, n_act)``.

    ``time (N,)`` [s]; ``forces`` [N, N m], ``positions`` [m, rad] and
    ``velocities`` [m/s, rad/s] of the actuated joints, in the mechanism's
    actuator order.
    """
    t_ref = np.asarray(time, dtype=float)
    na = len(mech.actuated_joints)
    table = np.hstack([forces, positions, velocities]).astype(float)
    if t_ref.ndim != 1 or t_ref.size < 2 or table.shape != (t_ref.size, 3 * na):
        raise ValueError(
            f"the reference needs at least two samples and ({t_ref.size}, {na}) "
            f"arrays of forces, positions and velocities, got {table.shape}"
        )
    if np.any(np.diff(t_ref) <= 0):
        raise ValueError("the reference times must increase strictly")
    # u = u_ref + kp (q_ref - q) + kd (v_ref - v) = offset(t) - kp q - kd v:
    # one interpolated row per call.
    offset = table[:, :na] + kp * table[:, na : 2 * na] + kd * table[:, 2 * na :]
    slope = np.diff(offset, axis=0) / np.diff(t_ref)[:, None]
    times = t_ref.tolist()
    qa, va = mech.actuated_q, mech.actuated_v
    last = len(times) - 2

    def controller(t: float, q: NDArray[np.float64], v: NDArray[np.float64]):
        # Linear interpolation, held constant outside the samples (np.interp).
        i = min(max(bisect.bisect_right(times, t) - 1, 0), last)
        dt = min(max(t - times[i], 0.0), times[i + 1] - times[i])
        return offset[i] + dt * slope[i] - kp * q[qa] - kd * v[va]

    return controller


# ------------------------------------------------------------------ ablation
#: Variants of the ablation study (MECHANISM.md section 7, issue 4 item 5).
ABLATIONS: dict[str, Terms] = {
    "no_velocity_products": Terms(velocity_products=False),
    "no_end_effector_rotation": Terms(end_effector_rotational_inertia=False),
    "quasi_static": Terms(inertia=False),
}

#: The seed's figures, for comparison in reports.
SEED_FIGURES: dict[str, str] = {
    "conventional_newton_euler_moment_deviation": "9.25% (abstract), 9.61% (Fig. 8d)",
    "rigid_force_error_vs_adams": "<= 0.53%",
}


def peak_normalised_error(
    a: NDArray[np.float64], b: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Per column ``max_t |a - b| / max_t |b|`` (MECHANISM.md section 7).

    Columns where the reference is identically zero give ``max |a|`` itself
    (an absolute error; the relative one is undefined).
    """
    num = np.max(np.abs(a - b), axis=0)
    den = np.max(np.abs(b), axis=0)
    return np.where(den > 0, num / np.where(den > 0, den, 1.0), num)


@dataclass(frozen=True)
class AblationCase:
    """Peak-normalised errors of each variant against the full model.

    Attributes
    ----------
    trajectory
        Name of the motion.
    errors
        Variant label -> ``(6,)`` error per actuator (fraction, not %).
    peak_forces
        ``(6,)`` peak |u| of the full model [N, N m].
    """

    trajectory: str
    errors: dict[str, NDArray[np.float64]]
    peak_forces: NDArray[np.float64]


@dataclass(frozen=True)
class AblationStudy:
    """The term-ablation study over several motions, with the seed's figures."""

    cases: tuple[AblationCase, ...]
    actuator_names: tuple[str, ...]
    seed_figures: dict[str, str]

    def table(self) -> str:
        """A plain-text table of the errors in percent."""
        lines = [
            f"{'motion':<22}{'variant':<28}"
            + "".join(f"{n:>10}" for n in self.actuator_names)
        ]
        for c in self.cases:
            for label, e in c.errors.items():
                lines.append(
                    f"{c.trajectory:<22}{label:<28}"
                    + "".join(f"{100 * x:>9.3g}%" for x in e)
                )
        lines.append(
            "seed: " + "; ".join(f"{k}: {v}" for k, v in self.seed_figures.items())
        )
        return "\n".join(lines)


def ablation_study(
    leg, trajectories: Mapping[str, tuple[Trajectory, Load | None]] | None = None
) -> AblationStudy:
    """Peak-normalised error of each ablated variant against the full model.

    By default: ``paper`` at time scales 1 and 0.01 (no load) and ``carving``
    with the skier load.
    """
    if trajectories is None:
        carving = Trajectory.carving(side=leg.side)
        trajectories = {
            "paper s=1": (Trajectory.paper(1.0, 100.0, side=leg.side), None),
            "paper s=0.01": (Trajectory.paper(0.01, 1000.0, side=leg.side), None),
            "carving + skier": (
                carving,
                Load.carving_skier(carving, leg.params.gravity),
            ),
        }
    cases = []
    for name, (traj, load) in trajectories.items():
        state = leg.kinematic_state(traj)
        full = inverse_dynamics(leg, state, leg.plate_frame, traj.pose, load, FULL)
        errors = {
            label: peak_normalised_error(
                inverse_dynamics(
                    leg, state, leg.plate_frame, traj.pose, load, terms
                ).actuator_forces,
                full.actuator_forces,
            )
            for label, terms in ABLATIONS.items()
        }
        cases.append(
            AblationCase(name, errors, np.max(np.abs(full.actuator_forces), axis=0))
        )
    return AblationStudy(tuple(cases), leg.actuator_names, dict(SEED_FIGURES))


def plate_velocity(traj: Trajectory) -> NDArray[np.float64]:
    """World [linear; angular] velocity ``(N, 6)`` of E along a trajectory."""
    return plate_spatial_targets(traj.pose, traj.twist, traj.accel)[0]


#: Compliant members of the leg and the joint at their base (MECHANISM.md §5).
MEMBER_BASE_JOINTS: dict[str, str] = {
    "pru_front_rod": "pru_front_hinge",
    "pru_rear_rod": "pru_rear_hinge",
    "cylinder": "L2",
}


def member_axial_forces(
    result: InverseDynamicsResult,
) -> dict[str, NDArray[np.float64]]:
    """Axial force at the base of each compliant member ``(N,)`` [N].

    The component along the member's axis (its joint frame z) of the wrench
    that the joint at its base exerts on it; positive is compression. For
    the cylinder it is the force of the barrel on the piston rod (= L2).
    """
    return {
        m: result.reaction(j).joint[:, 2].copy() for m, j in MEMBER_BASE_JOINTS.items()
    }
