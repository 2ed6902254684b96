"""Bar compliance: the compatible split of the redundant reactions.

The rigid model fixes the actuator forces but leaves the closure multipliers
free in the null space of ``J^T`` (3-dimensional per leg of the ski simulator).
The physical split is the one whose member deformations fit together: by
Menabrea's theorem it minimises the complementary elastic energy

    U*(c) = sum over members of  integral  N^2/2EA + (Mx^2 + My^2)/2EI + T^2/2GJ  dx

over all statically admissible reactions ``lambda = lambda_min + N c``. The
internal forces are affine in ``c``, so ``U*`` is quadratic: ``c = -H^+ g``
(a compliance-weighted generalised inverse). Members are Euler-Bernoulli
beams (shear deformation neglected); joints and all other bodies are rigid.

Internal forces come from one end's reaction wrench plus the member's own
distributed gravity and d'Alembert inertia load, which is linear along the
bar, so every integral here has a closed form or is exact with 5-point
Gauss-Legendre quadrature on each piece between the ends of the bar's own
mass (the integrands are polynomials of degree <= 6 there).

The end-effector deflection follows from the unit-load method: a unit wrench at
the end-effector frame, carried with the actuators locked, gives a virtual
internal-force field; its work through the true member curvatures is the
conjugate displacement.

The members come from the mechanism's description (the sidecar's
``members``, :class:`ski_pin.engine.description.MemberSpec`): any machine
that declares its elastic bars gets the compatible split.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

from ski_pin.engine.actuation import solve_actuation
from ski_pin.engine.batch import cross, rotate_back, to_frame, tree_batch
from ski_pin.engine.beams import (
    _GL_W,
    _GL_X,
    Segment,
    Stiffness,
    _end_deformations,
    internal_forces,
)
from ski_pin.engine.description import MemberSpec
from ski_pin.engine.dynamics import (
    FULL,
    InverseDynamicsResult,
    Terms,
    end_effector_load,
    inverse_dynamics,
    variant,
)
from ski_pin.engine.kinematics import KinematicState
from ski_pin.engine.model import ChainModel
from ski_pin.engine.reactions import closure_wrenches, reactions_from
from ski_pin.engine.trajectory import Load, Trajectory
from ski_pin.exceptions import ConvergenceError, InputError, SingularConfigurationError

__all__ = [
    "MemberResult",
    "compliant_inverse_dynamics",
    "deflected_poses",
    "geometric_iteration",
    "member_extents",
    "member_segment",
]


@dataclass(frozen=True)
class MemberResult:
    """Internal forces and deformations of one compliant member along a motion.

    Attributes
    ----------
    name
        Member name.
    stations
        ``(S,)`` evenly spaced positions along the member axis [m] (body z).
    internal_forces
        ``(N, S, 6)`` (N, Vx, Vy, Mx, My, T) [N, N m], member axes.
    end_deformation
        ``(N, 6)`` (dL, dx, dy [m], rx, ry, twist [rad]) of the far end.
    """

    name: str
    stations: NDArray[np.float64]
    internal_forces: NDArray[np.float64]
    end_deformation: NDArray[np.float64]

    @property
    def axial_force(self) -> NDArray[np.float64]:
        """``(N, S)`` axial force, tension positive [N]."""
        return self.internal_forces[:, :, 0]


def _null_basis(J: NDArray[np.float64], tol: float = 1e-9) -> NDArray[np.float64]:
    """Orthonormal bases ``(N, n_rows, k)`` of the null spaces of ``J^T (N, ...)``.

    The redundancy is structural, so ``k`` is the same at every sample; a
    sample where it is not is a singular configuration.
    """
    U, s, _ = np.linalg.svd(J)
    rank = np.sum(s > tol * s[:, :1], axis=1)
    bad = np.flatnonzero(rank != rank[0])
    if bad.size:
        raise SingularConfigurationError(
            f"closure Jacobian rank {rank[bad[0]]} at sample {bad[0]} differs from "
            f"{rank[0]} at sample 0: the motion passes a singular configuration"
        )
    return U[:, :, rank[0] :]


def member_segment(member: MemberSpec) -> Segment:
    """The beam segment of a declared member, at its nominal extent."""
    span = member.mass_end - member.mass_start
    return Segment(
        member.name,
        member.z_start,
        member.z_end,
        Stiffness(
            member.youngs_modulus * member.area,
            member.youngs_modulus * member.second_moment,
            member.shear_modulus * member.polar_moment,
        ),
        member.known_end,
        member.mass_start,
        member.mass_end,
        member.mass / span if span > 0.0 and member.mass > 0.0 else 0.0,
    )


def member_extents(
    mech: ChainModel, member: MemberSpec, q: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """Per-sample extent ``(z0 (N,), z1 (N,))`` of a member of varying length.

    ``None`` for a member of fixed length. The free length is the joint
    coordinate minus the offset, measured from the known end (at least 1 um).
    """
    if member.free_length_joint is None:
        return None
    free = np.maximum(
        q[:, mech.q_index(member.free_length_joint)] - member.free_length_offset,
        1e-6,
    )
    if member.known_end == "end":
        z1 = np.full(q.shape[0], member.z_end)
        return z1 - free, z1
    z0 = np.full(q.shape[0], member.z_start)
    return z0, z0 + free


def _gauss_stations(seg: Segment, extent):
    """Gauss stations and weights ``(N or 1, S)`` over a fixed or moving extent.

    The extent is cut where the bar's own mass starts and ends (clipped to
    the extent; a piece of zero length has zero weight), so each piece's
    integrand is one polynomial and 5-point Gauss-Legendre is exact on it.
    """
    if extent is None:
        z0, z1 = np.array([seg.z_start]), np.array([seg.z_end])
    else:
        z0, z1 = extent
    if seg.line_density > 0.0:
        a = np.clip(seg.mass_start, z0, z1)
        b = np.clip(seg.mass_end, z0, z1)
        edges = np.stack([z0, a, b, z1], axis=1)  # (N, 4), ascending
    else:
        edges = np.stack([z0, z1], axis=1)
    half = 0.5 * np.diff(edges, axis=1)[..., None]  # (N, pieces, 1)
    mid = 0.5 * (edges[:, 1:] + edges[:, :-1])[..., None]
    n = edges.shape[0]
    return (mid + half * _GL_X).reshape(n, -1), (half * _GL_W).reshape(n, -1)


def _distributed_load(batch, tree, jid, v_dyn, a_dyn, g, terms, n):
    """The body's gravity minus d'Alembert load per kg, ``p(z) = p0 + z p1``.

    In the body (joint) frame; returns ``(p0 (N, 3), p1 (N, 3))`` [N/kg, N/(kg m)].
    """
    ez = np.array([0.0, 0.0, 1.0])[:, None]
    R = tree.rotation
    Rj, pj = R[..., jid - 1], tree.position[..., jid - 1]
    g_b = rotate_back(Rj, g)
    if not terms.inertia:
        return g_b.T, np.zeros((n, 3))
    Vw = batch.body_motion(tree.jacobian, jid, v_dyn)
    Aw = batch.body_motion(tree.jacobian, jid, a_dyn)
    if np.any(v_dyn):
        Aw = Aw + batch.body_motion(tree.jacobian_rate, jid, v_dyn)
    Vl, Al = to_frame(Rj, pj, Vw), to_frame(Rj, pj, Aw)
    w_, al = Vl[3:], Al[3:]
    load0 = g_b - (Al[:3] + cross(w_, Vl[:3]))
    load1 = -(cross(al, ez) + cross(w_, cross(w_, ez)))
    return load0.T, load1.T


def _known_wrenches(mech, member, W_all, col, R):
    """The wrench on the member at its known end, body axes, per case.

    Returns ``(W (N, K, 6), z_known)``: the reaction of its own joint (known
    start), or minus the reaction of a child joint rotated into the member's
    frame (known end); ``z_known`` is that joint's origin on the axis [m].
    """
    jid, kid = mech.joint_id(member.joint), mech.joint_id(member.loaded_by)
    if member.known_end == "start":
        return W_all[:, :, col[member.joint]], 0.0
    w = W_all[:, :, col[member.loaded_by]]
    R_rel = np.einsum("jin,jkn->nik", R[..., jid - 1], R[..., kid - 1])
    W = -np.concatenate(
        [
            np.einsum("nij,nkj->nki", R_rel, w[..., :3]),
            np.einsum("nij,nkj->nki", R_rel, w[..., 3:]),
        ],
        axis=2,
    )
    return W, float(mech.model.jointPlacements[kid].translation[2])


@dataclass(frozen=True)
class _MemberField:
    """One member's load cases at its Gauss stations (the split's workspace).

    ``forces (N, K, S, 6)`` internal forces of every case (the rigid split,
    the null moves, the unit end-effector wrenches), ``known (N, K, 6)`` the
    wrench at its known end, ``load0``/``load1`` its distributed load, the
    Gauss stations ``z_gauss`` and weights ``w_gauss``, ``weights`` those
    times the section's compliance.
    """

    segment: Any
    extent: Any
    forces: NDArray[np.float64]
    known: NDArray[np.float64]
    z_known: float
    load0: Any
    load1: Any
    z_gauss: NDArray[np.float64]
    w_gauss: NDArray[np.float64]
    weights: NDArray[np.float64]


def compliant_inverse_dynamics(
    mech: ChainModel,
    state: KinematicState,
    end_effector_poses: NDArray[np.float64],
    load: Load | None = None,
    terms: Terms = FULL,
    n_stations: int = 11,
    rigid: InverseDynamicsResult | None = None,
) -> InverseDynamicsResult:
    """Inverse dynamics with the compatible (compliant) reaction split.

    Returns the rigid result with ``reaction_split = "compliant"``, the
    compatible multipliers and reactions, ``members`` (internal-force
    diagrams at ``n_stations`` evenly spaced stations, end deformations),
    ``end_effector_deflection (N, 6)`` (translation [m], rotation [rad], world axes)
    and ``split_coefficients (N, k)``.

    Every step is batched over the samples: the static load cases (unit moves
    along the null space of ``J^T``, unit end-effector wrenches with the
    actuators locked) are linear in their loads, so their joint wrenches come
    from the same subtree sums as the reactions
    (:func:`ski_pin.engine.reactions.reactions_from`).
    """
    if not mech.members:
        raise InputError(f"{mech.source}: the description declares no elastic members")
    if rigid is None:
        rigid = inverse_dynamics(
            mech, state, mech.end_effector_frame, end_effector_poses, load, terms
        )
    if rigid.tree_wrenches is None or rigid.joint_placements is None:
        raise InputError("the rigid result carries no tree wrenches to re-split")
    model = variant(mech, terms).model
    n = state.q.shape[0]
    batch = tree_batch(mech)
    tree = state.tree
    if tree is None or tree.jacobian_rate is None:
        tree = batch.with_rates(batch.samples(state.q), state.q, state.v)
    ee_joint = mech.frame(mech.end_effector_frame).parentJoint
    v_dyn, a_dyn = terms.dynamic_rates(state.v, state.a)
    J = state.closure_jacobians
    if J is None:
        J = np.array([mech.closure_jacobian(q) for q in state.q])
    placements = rigid.joint_placements
    null = _null_basis(J)  # (N, nc, k)
    k_null = null.shape[2]
    # Unit end-effector wrenches (world axes), carried with the actuators locked.
    unit_local = np.array(
        [
            end_effector_load(
                mech,
                mech.end_effector_frame,
                end_effector_poses,
                Load(np.eye(6)[k, :3], np.eye(6)[k, 3:]),
            )
            for k in range(6)
        ]
    )  # (6, N, 6)
    unit_tree, unit_tau = zip(
        *(batch.external_wrenches(tree, ee_joint, unit_local[k]) for k in range(6))
    )
    unit_lam = solve_actuation(
        mech.selection,
        J,
        np.stack(unit_tau, axis=2),
        state.independent_rows,
        state.passive_inverse,
    )[1]  # (N, nc, 6)
    members = mech.members
    needed = sorted(
        {j for m in members for j in (m.joint, m.loaded_by)}, key=mech.joint_id
    )
    col = {name: i for i, name in enumerate(needed)}
    idx = np.array([mech.joint_id(j) - 1 for j in needed])
    # Case wrenches at the needed joints, joint frames: (N, K, n_needed, 6).
    cases = [np.stack([rigid.reactions[j].joint for j in needed], axis=1)]
    zero_tree = np.zeros((n, len(needed), 6))
    frames = (tree.rotation, tree.position)
    for k in range(k_null):
        cases.append(
            closure_wrenches(mech, zero_tree, placements, null[:, :, k], idx, frames)
        )
    for k in range(6):
        cases.append(
            closure_wrenches(
                mech, unit_tree[k][:, idx], placements, unit_lam[:, :, k], idx, frames
            )
        )
    W_all = np.stack(cases, axis=1)
    K = W_all.shape[1]
    g = model.gravity.linear[:, None]
    H = np.zeros((n, k_null, k_null))
    grad = np.zeros((n, k_null))
    fields = []
    for member in members:
        seg = member_segment(member)
        extent = member_extents(mech, member, state.q)
        W, z_known = _known_wrenches(mech, member, W_all, col, tree.rotation)
        jid = mech.joint_id(member.joint)
        load0, load1 = _distributed_load(batch, tree, jid, v_dyn, a_dyn, g, terms, n)
        z_g, w_g = _gauss_stations(seg, extent)
        s_g = np.broadcast_to(z_g, (n, z_g.shape[1]))
        F = internal_forces(
            seg, W.reshape(n * K, 6), z_known, np.repeat(s_g, K, axis=0)
        ).reshape(n, K, -1, 6)
        F[:, 0] = internal_forces(seg, W[:, 0], z_known, s_g, load0, load1)
        wc = w_g[..., None] * seg.stiffness.compliance  # (N or 1, S, 6)
        D = F[:, 1 : 1 + k_null]
        H += np.einsum("nisc,njsc->nij", D * wc[:, None], D)
        grad += np.einsum("nisc,nsc->ni", D * wc[:, None], F[:, 0])
        fields.append(
            _MemberField(seg, extent, F, W, z_known, load0, load1, z_g, w_g, wc)
        )
    if k_null:
        c = -np.einsum("nij,nj->ni", np.linalg.pinv(H, rcond=1e-12), grad)
    else:
        c = np.zeros((n, 0))
    lam = rigid.multipliers + np.einsum("nrk,nk->nr", null, c)
    deflection = np.zeros((n, 6))
    results = {}
    for f in fields:
        seg, extent, F, W, z_known = f.segment, f.extent, f.forces, f.known, f.z_known
        load0, load1, z_g, w_g, wc = f.load0, f.load1, f.z_gauss, f.w_gauss, f.weights
        D = F[:, 1 : 1 + k_null]
        true = F[:, 0] + np.einsum("nk,nksc->nsc", c, D)
        deflection += np.einsum("nksc,nsc->nk", F[:, 1 + k_null :] * wc[:, None], true)
        W_true = W[:, 0] + np.einsum("nk,nkc->nc", c, W[:, 1 : 1 + k_null])
        if extent is not None:
            st = np.linspace(extent[0], extent[1], n_stations, axis=1)  # (N, S)
            z0, z1 = extent
        else:
            st = np.broadcast_to(seg.stations(n_stations), (n, n_stations))
            z0, z1 = np.full(n, seg.z_start), np.full(n, seg.z_end)
        far = z1 if seg.known_end == "start" else z0
        diag = internal_forces(seg, W_true, z_known, st, load0, load1)
        results[seg.name] = MemberResult(
            seg.name, st[0].copy(), diag, _end_deformations(seg, z_g, w_g, far, true)
        )
    reactions = reactions_from(mech, rigid.tree_wrenches, placements, lam, frames)
    return replace(
        rigid,
        reactions=reactions,
        multipliers=lam,
        reaction_split="compliant",
        members=results,
        end_effector_deflection=deflection,
        split_coefficients=c,
    )


def deflected_poses(
    poses: NDArray[np.float64], deflection: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Poses moved by small end-effector displacements (translation, world rotation)."""
    from scipy.spatial.transform import Rotation

    R = Rotation.from_euler("XYZ", poses[:, 3:])
    R_new = Rotation.from_rotvec(deflection[:, 3:]) * R
    return np.hstack([poses[:, :3] + deflection[:, :3], R_new.as_euler("XYZ")])


def geometric_iteration(
    solve: Callable[[Trajectory], InverseDynamicsResult],
    trajectory: Trajectory,
    first: InverseDynamicsResult,
    tol: float = 1e-9,
    max_iter: int = 20,
) -> InverseDynamicsResult:
    """Re-solve at the deflected configuration until the forces settle.

    ``solve`` maps a trajectory to its compliant result (the mechanism's
    :meth:`~ski_pin.engine.mechanism.Mechanism.inverse_dynamics` with
    ``reaction_split="compliant"``, on whichever route runs).

    A fixed-point loop (the seed's Fig. 10): the end-effector pose is moved by the
    compliant deflection, the rigid and compliant dynamics are solved there,
    and the deflection is updated, until the actuator forces change by less
    than ``tol`` relative to their peak. The map is a contraction with a
    factor of order deflection / bar length (~1e-5 on the ski leg), so a plain fixed
    point converges in a few steps; ``least_squares`` would only add cost.
    """
    u0 = first.actuator_forces
    scale = np.maximum(np.abs(u0).max(axis=0), 1e-300)
    current, change = first, np.inf
    for it in range(1, max_iter + 1):
        if current.end_effector_deflection is None:
            raise InputError("geometric_iteration needs a compliant result")
        poses = deflected_poses(trajectory.pose, current.end_effector_deflection)
        moved = Trajectory(
            trajectory.time,
            poses,
            trajectory.twist,
            trajectory.accel,
            name=trajectory.name,
        )
        nxt = solve(moved)
        change = float(
            np.max(np.abs(nxt.actuator_forces - current.actuator_forces) / scale)
        )
        current = nxt
        if change < tol:
            correction = np.max(np.abs(current.actuator_forces - u0), axis=0) / scale
            return replace(
                current, geometric_iterations=it, force_correction=correction
            )
    raise ConvergenceError("geometric correction", max_iter, change, tol)
