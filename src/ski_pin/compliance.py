"""Bar compliance: the compatible split of the redundant reactions.

The rigid model fixes the actuator forces but leaves the closure multipliers
free in the 3-dimensional null space of ``J^T`` (per leg). The physical split
is the one whose member deformations fit together: by Menabrea's theorem it
minimises the complementary elastic energy

    U*(c) = sum over members of  integral  N^2/2EA + (Mx^2 + My^2)/2EI + T^2/2GJ  dx

over all statically admissible reactions ``lambda = lambda_min + N c``. The
internal forces are affine in ``c``, so ``U*`` is quadratic: ``c = -H^+ g``
(a compliance-weighted generalised inverse). Members are Euler-Bernoulli
beams (shear deformation neglected); joints and all other bodies are rigid.

Internal forces come from one end's reaction wrench plus the member's own
distributed gravity and d'Alembert inertia load, which is linear along the
bar, so every integral here has a closed form or is exact with 5-point
Gauss-Legendre quadrature (the integrands are polynomials of degree <= 6).

The ski-plate deflection follows from the unit-load method: a unit wrench at
E, carried with the actuators locked, gives a virtual internal-force field;
its work through the true member curvatures is the conjugate displacement.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ski_pin.batch import cross, rotate_back, to_frame, tree_batch
from ski_pin.dynamics import (
    FULL,
    InverseDynamicsResult,
    Terms,
    _variant,
    closure_wrenches,
    inverse_dynamics,
    plate_load_local,
    reactions_from,
    solve_actuation,
)
from ski_pin.exceptions import SingularConfigurationError
from ski_pin.parameters import MemberSection
from ski_pin.trajectory import Load

#: Gauss-Legendre points on [-1, 1] (exact for polynomials of degree <= 9).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(5)
#: Internal-force components, in the member frame: axial force N (tension
#: positive), shears Vx, Vy, bending moments Mx, My and torque T.
COMPONENTS: tuple[str, ...] = ("N", "Vx", "Vy", "Mx", "My", "T")


@dataclass(frozen=True)
class Stiffness:
    """Section stiffnesses of a straight bar.

    Attributes
    ----------
    EA
        Axial stiffness [N].
    EI
        Bending stiffness about either transverse axis [N m^2].
    GJ
        Torsional stiffness [N m^2].
    """

    EA: float
    EI: float
    GJ: float

    @classmethod
    def of(cls, section: MemberSection, E: float, G: float) -> Stiffness:
        """Stiffnesses of a circular (tube or solid) section [SI]."""
        return cls(
            E * section.area, E * section.second_moment, G * section.polar_moment
        )

    @property
    def compliance(self) -> NDArray[np.float64]:
        """Diagonal compliance per unit length for (N, Vx, Vy, Mx, My, T).

        Shear is rigid (Euler-Bernoulli), so its entries are zero.
        """
        return np.array([1 / self.EA, 0.0, 0.0, 1 / self.EI, 1 / self.EI, 1 / self.GJ])


@dataclass(frozen=True)
class Segment:
    """A straight beam segment along the z axis of a body frame.

    Attributes
    ----------
    name
        Member name (``pru_front_rod``, ``cylinder_barrel``, ``piston_rod``).
    z_start, z_end
        Extent along the body frame's z axis [m], ``z_start < z_end``.
    stiffness
        Section stiffnesses.
    known_end
        ``"start"`` or ``"end"``: the end whose wrench is given (the other
        end's follows from equilibrium).
    mass_start, mass_end, line_density
        The member's own mass, uniform [kg/m] over ``[mass_start, mass_end]``.
    """

    name: str
    z_start: float
    z_end: float
    stiffness: Stiffness
    known_end: str = "start"
    mass_start: float = 0.0
    mass_end: float = 0.0
    line_density: float = 0.0

    @property
    def length(self) -> float:
        """[m]."""
        return self.z_end - self.z_start

    def stations(self, n: int | None = None) -> NDArray[np.float64]:
        """Gauss-Legendre points (default) or ``n`` evenly spaced stations [m]."""
        if n is None:
            return self.z_start + 0.5 * self.length * (_GL_X + 1.0)
        return np.linspace(self.z_start, self.z_end, n)

    @property
    def weights(self) -> NDArray[np.float64]:
        """Quadrature weights of :meth:`stations` [m]."""
        return 0.5 * self.length * _GL_W


def _ez_cross(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """``e_z x v`` along the last axis."""
    out = np.zeros_like(v)
    out[..., 0], out[..., 1] = -v[..., 1], v[..., 0]
    return out


def internal_forces(
    seg: Segment,
    wrench: NDArray[np.float64],
    z_wrench: float,
    stations: NDArray[np.float64],
    load0: NDArray[np.float64] | None = None,
    load1: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """Internal forces (N, Vx, Vy, Mx, My, T) at ``stations``.

    Parameters
    ----------
    seg
        The segment.
    wrench
        ``(6,)`` or ``(K, 6)`` [force; moment] applied to the member at its
        known end, at the point ``z_wrench`` on the axis, in the body frame
        (K load cases at once).
    z_wrench
        Where ``wrench``'s moment is taken [m].
    stations
        ``(S,)`` positions along z [m], or ``(K, S)`` per case.
    load0, load1
        Distributed load per unit mass ``p(z) = load0 + z load1`` [N/kg] in
        body axes (gravity minus classical acceleration), ``(3,)`` for every
        case or ``(K, 3)`` per case; ``None`` for none.

    Returns
    -------
    ``(S, 6)`` or ``(K, S, 6)``.

    Notes
    -----
    The internal wrench at a section is the one the far part exerts on the
    known-end part: minus the resultant, about the section point, of the
    known-end wrench and the distributed load between the end and the
    section. ``N`` is positive in tension.
    """
    W = np.atleast_2d(wrench)
    s = np.asarray(stations, dtype=float)
    K = W.shape[0]
    s2 = np.broadcast_to(s, (K, s.shape[-1]))  # (K, S): per-case stations allowed
    f, m = W[:, None, :3], W[:, None, 3:]
    F = np.broadcast_to(f, (K, s2.shape[1], 3)).copy()
    M = m + (z_wrench - s2)[..., None] * _ez_cross(f)
    if load0 is not None and load1 is not None and seg.line_density > 0.0:
        if seg.known_end == "start":
            a = np.full(s2.shape, seg.mass_start)
            b = np.clip(s2, seg.mass_start, seg.mass_end)
        else:
            a = np.clip(s2, seg.mass_start, seg.mass_end)
            b = np.full(s2.shape, seg.mass_end)
        mu = seg.line_density
        i0, i1, i2 = b - a, 0.5 * (b * b - a * a), (b**3 - a**3) / 3.0
        # loads: (3,) for every case or (K, 3) per case
        L0 = np.atleast_2d(load0)[:, None, :]
        L1 = np.atleast_2d(load1)[:, None, :]
        F += mu * (i0[..., None] * L0 + i1[..., None] * L1)
        # moment about the section point: integral (z - s) ez x p(z) dz
        lever = (i1 - s2 * i0)[..., None] * L0 + (i2 - s2 * i1)[..., None] * L1
        M += mu * _ez_cross(lever)
    sign = 1.0 if seg.known_end == "start" else -1.0  # outward normal +z / -z
    out = -np.concatenate([sign * F[..., 2:3], F[..., :2], M], axis=-1)
    return out[0] if np.ndim(wrench) == 1 else out


def energy_inner(seg: Segment, a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    """``integral a^T C b dx`` over the segment for fields at the Gauss stations."""
    return float(np.sum(seg.weights[:, None] * seg.stiffness.compliance * a * b))


def end_deformation(seg: Segment, field: NDArray[np.float64]) -> NDArray[np.float64]:
    """Relative deformation of the far end ``(6,)`` from a field at Gauss stations.

    Returns (elongation dL [m], tip deflections dx, dy [m], rotations rx, ry
    [rad], twist [rad]) of the end opposite the known end, relative to it, in
    the body frame (Euler-Bernoulli, the known end clamped).
    """
    z, w = seg.stations(), seg.weights
    C = seg.stiffness.compliance
    eps = field[:, 0] * C[0]
    kx, ky = field[:, 3] * C[3], field[:, 4] * C[4]
    tw = field[:, 5] * C[5]
    far = seg.z_end if seg.known_end == "start" else seg.z_start
    lever = far - z  # signed distance from the station to the far end
    dL = np.sum(w * eps)
    # curvature about x bends the axis towards -y: dy = -kx * lever; about y: dx
    dx = np.sum(w * ky * lever)
    dy = -np.sum(w * kx * lever)
    return np.array([dL, dx, dy, np.sum(w * kx), np.sum(w * ky), np.sum(w * tw)])


def compatible_coefficients(
    segments: Sequence[Segment],
    base: Sequence[NDArray[np.float64]],
    directions: Sequence[Sequence[NDArray[np.float64]]],
    rcond: float = 1e-12,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Minimise the complementary energy over the redundant directions.

    Parameters
    ----------
    segments
        The members.
    base
        Per segment, the internal-force field ``(S, 6)`` of the particular
        (e.g. minimum-norm) solution at the Gauss stations.
    directions
        Per redundant direction i, per segment, the field of a unit move along
        that direction.
    rcond
        Directions that store no energy (``H`` singular) keep ``c = 0``.

    Returns
    -------
    c : ``(k,)`` coefficients, H : ``(k, k)`` energy matrix.
    """
    k = len(directions)
    H = np.zeros((k, k))
    g = np.zeros(k)
    for s, seg in enumerate(segments):
        for i in range(k):
            g[i] += energy_inner(seg, directions[i][s], base[s])
            for j in range(i, k):
                H[i, j] += energy_inner(seg, directions[i][s], directions[j][s])
    H = np.triu(H) + np.triu(H, 1).T
    c = -np.linalg.pinv(H, rcond=rcond) @ g
    return c, H


# ----------------------------------------------------------------- the leg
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


def leg_segments(leg, q: NDArray[np.float64]) -> list[tuple[Segment, str]]:
    """The compliant members of a leg at configuration ``q``: (segment, body joint).

    PRU rods and the cylinder barrel are known at their base (the joint that
    carries them); the piston rod's free length ``L2 - barrel`` is known at
    its top (C2), where the cylinder-top hinge holds it.
    """
    p = leg.params
    E, G = p.material.youngs_modulus, p.material.shear_modulus
    c = p.geometry.rod_length
    rod_k = Stiffness.of(p.member("pru_rod"), E, G)
    barrel = p.member("cylinder_barrel")
    barrel_len = barrel.length if barrel.length is not None else 0.45
    piston = p.member("piston_rod")
    L2 = float(q[leg.q_index("L2")])
    free = max(L2 - barrel_len, 1e-6)
    b_body, r_body = p.body("cylinder_barrel"), p.body("cylinder_rod")
    out = []
    for rod in ("pru_front_rod", "pru_rear_rod"):
        mass = p.body(rod).mass
        out.append(
            (
                Segment(rod, 0.0, c, rod_k, "start", 0.0, c, mass / c),
                rod.replace("_rod", "_hinge"),
            )
        )
    # Barrel mass spread uniformly over [0, 2 z_com] so that its resultant
    # and CoM are exact.
    zb = 2.0 * b_body.com[2]
    out.append(
        (
            Segment(
                "cylinder_barrel",
                0.0,
                barrel_len,
                Stiffness.of(barrel, E, G),
                "start",
                0.0,
                zb,
                b_body.mass / zb,
            ),
            "prpr_base_hinge",
        )
    )
    zr = 2.0 * r_body.com[2]  # negative: the rod hangs below C2
    out.append(
        (
            Segment(
                "piston_rod",
                -free,
                0.0,
                Stiffness.of(piston, E, G),
                "end",
                zr,
                0.0,
                r_body.mass / -zr,
            ),
            "L2",
        )
    )
    return out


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


def _gauss_stations(seg: Segment, z_start: NDArray[np.float64] | None):
    """Gauss stations and weights ``(N or 1, S)``; ``z_start`` per sample if moving."""
    if z_start is None:
        return seg.stations()[None], seg.weights[None]
    half = 0.5 * (seg.z_end - z_start)[:, None]
    return z_start[:, None] + half * (_GL_X + 1.0), half * _GL_W


def compliant_inverse_dynamics(
    leg,
    state,
    plate_poses,
    load: Load | None = None,
    terms: Terms = FULL,
    n_stations: int = 11,
    rigid: InverseDynamicsResult | None = None,
) -> InverseDynamicsResult:
    """Inverse dynamics with the compatible (compliant) reaction split.

    Returns the rigid result with ``reaction_split = "compliant"``, the
    compatible multipliers and reactions, ``members`` (internal-force
    diagrams at ``n_stations`` evenly spaced stations, end deformations),
    ``plate_deflection (N, 6)`` (translation [m], rotation [rad], world axes)
    and ``split_coefficients (N, k)``.

    Every step is batched over the samples: the static load cases (unit moves
    along the null space of ``J^T``, unit plate wrenches with the actuators
    locked) are linear in their loads, so their joint wrenches come from the
    same subtree sums as the reactions (:func:`ski_pin.dynamics.reactions_from`).
    """
    if rigid is None:
        rigid = inverse_dynamics(leg, state, leg.plate_frame, plate_poses, load, terms)
    if rigid.tree_wrenches is None or rigid.joint_placements is None:
        raise ValueError("the rigid result carries no tree wrenches to re-split")
    model = _variant(leg, terms).model
    n = state.q.shape[0]
    batch = tree_batch(leg)
    tree = state.tree
    if tree is None or tree.jacobian_rate is None:
        tree = batch.with_rates(batch.samples(state.q), state.q, state.v)
    plate_joint = leg.frame(leg.plate_frame).parentJoint
    v_dyn = (
        state.v
        if (terms.velocity_products and terms.inertia)
        else np.zeros_like(state.v)
    )
    a_dyn = state.a if terms.inertia else np.zeros_like(state.a)
    J = state.closure_jacobians
    if J is None:
        J = np.array([leg.closure_jacobian(q) for q in state.q])
    placements = rigid.joint_placements
    null = _null_basis(J)  # (N, nc, k)
    k_null = null.shape[2]
    # Unit plate wrenches (world axes), carried with the actuators locked.
    unit_local = np.array(
        [
            plate_load_local(
                leg,
                leg.plate_frame,
                plate_poses,
                Load(np.eye(6)[k, :3], np.eye(6)[k, 3:]),
            )
            for k in range(6)
        ]
    )  # (6, N, 6)
    unit_tree, unit_tau = zip(
        *(batch.external_wrenches(tree, plate_joint, unit_local[k]) for k in range(6))
    )
    unit_lam = solve_actuation(
        leg.selection,
        J,
        np.stack(unit_tau, axis=2),
        state.independent_rows,
        state.passive_inverse,
    )[1]  # (N, nc, 6)
    segs = leg_segments(leg, state.q[0])
    names = [j for _, j in segs]
    needed = sorted({*names, "prpr_top_hinge"}, key=leg.joint_id)
    col = {name: i for i, name in enumerate(needed)}
    idx = np.array([leg.joint_id(j) - 1 for j in needed])
    # Case wrenches at the needed joints, joint frames: (N, K, n_needed, 6).
    cases = [np.stack([rigid.reactions[j].joint for j in needed], axis=1)]
    zero_tree = np.zeros((n, len(needed), 6))
    frames = (tree.rotation, tree.position)
    for k in range(k_null):
        cases.append(
            closure_wrenches(leg, zero_tree, placements, null[:, :, k], idx, frames)
        )
    for k in range(6):
        cases.append(
            closure_wrenches(
                leg, unit_tree[k][:, idx], placements, unit_lam[:, :, k], idx, frames
            )
        )
    W_all = np.stack(cases, axis=1)
    K = W_all.shape[1]
    # The piston rod is known at its top, through the cylinder-top hinge: the
    # rod receives minus that reaction, rotated from the hinge's child frame
    # into the rod (L2) frame.
    j_top = leg.joint_id("prpr_top_hinge")
    R = tree.rotation
    R_top = np.einsum(
        "jin,jkn->nik", R[..., model.parents[j_top] - 1], R[..., j_top - 1]
    )
    L2 = state.q[:, leg.q_index("L2")]
    barrel_len = next(sg.length for sg, _ in segs if sg.name == "cylinder_barrel")
    free = np.maximum(L2 - barrel_len, 1e-6)
    ez = np.array([0.0, 0.0, 1.0])[:, None]
    g = model.gravity.linear[:, None]
    H = np.zeros((n, k_null, k_null))
    grad = np.zeros((n, k_null))
    fields = []
    for seg, joint in segs:
        jid = leg.joint_id(joint)
        moving = seg.known_end == "end"  # the piston rod's free length varies
        if moving:
            w = W_all[:, :, col["prpr_top_hinge"]]
            W = -np.concatenate(
                [
                    np.einsum("nij,nkj->nki", R_top, w[..., :3]),
                    np.einsum("nij,nkj->nki", R_top, w[..., 3:]),
                ],
                axis=2,
            )
            z_known = seg.z_end
        else:
            W = W_all[:, :, col[joint]]
            z_known = seg.z_start
        # The body's motion in its joint frame -> distributed load per kg.
        Rj, pj = R[..., jid - 1], tree.position[..., jid - 1]
        Vw = batch.body_motion(tree.jacobian, jid, v_dyn)
        Aw = batch.body_motion(tree.jacobian, jid, a_dyn)
        if np.any(v_dyn):
            Aw = Aw + batch.body_motion(tree.jacobian_rate, jid, v_dyn)
        Vl, Al = to_frame(Rj, pj, Vw), to_frame(Rj, pj, Aw)
        w_, al = Vl[3:], Al[3:]
        g_b = rotate_back(Rj, g)
        if terms.inertia:
            load0 = g_b - (Al[:3] + cross(w_, Vl[:3]))
            load1 = -(cross(al, ez) + cross(w_, cross(w_, ez)))
        else:
            load0, load1 = g_b, np.zeros((3, n))
        load0, load1 = load0.T, load1.T  # (N, 3)
        z_g, w_g = _gauss_stations(seg, -free if moving else None)
        s_g = np.broadcast_to(z_g, (n, z_g.shape[1]))
        F = internal_forces(
            seg, W.reshape(n * K, 6), z_known, np.repeat(s_g, K, axis=0)
        ).reshape(n, K, -1, 6)
        F[:, 0] = internal_forces(seg, W[:, 0], z_known, s_g, load0, load1)
        wc = w_g[..., None] * seg.stiffness.compliance  # (N or 1, S, 6)
        D = F[:, 1 : 1 + k_null]
        H += np.einsum("nisc,njsc->nij", D * wc[:, None], D)
        grad += np.einsum("nisc,nsc->ni", D * wc[:, None], F[:, 0])
        fields.append((seg, moving, F, W, z_known, load0, load1, z_g, w_g, wc))
    c = -np.einsum("nij,nj->ni", np.linalg.pinv(H, rcond=1e-12), grad)
    lam = rigid.multipliers + np.einsum("nrk,nk->nr", null, c)
    deflection = np.zeros((n, 6))
    members = {}
    for seg, moving, F, W, z_known, load0, load1, z_g, w_g, wc in fields:
        D = F[:, 1 : 1 + k_null]
        true = F[:, 0] + np.einsum("nk,nksc->nsc", c, D)
        deflection += np.einsum("nksc,nsc->nk", F[:, 1 + k_null :] * wc[:, None], true)
        W_true = W[:, 0] + np.einsum("nk,nkc->nc", c, W[:, 1 : 1 + k_null])
        if moving:
            st = np.linspace(-free, seg.z_end, n_stations, axis=1)  # (N, S)
        else:
            st = np.broadcast_to(seg.stations(n_stations), (n, n_stations))
        diag = internal_forces(seg, W_true, z_known, st, load0, load1)
        far = np.where(moving, -free, seg.z_end)
        members[seg.name] = MemberResult(
            seg.name, st[0].copy(), diag, _end_deformations(seg, z_g, w_g, far, true)
        )
    reactions = reactions_from(leg, rigid.tree_wrenches, placements, lam, frames)
    return replace(
        rigid,
        reactions=reactions,
        multipliers=lam,
        reaction_split="compliant",
        members=members,
        plate_deflection=deflection,
        split_coefficients=c,
    )


def _end_deformations(
    seg: Segment,
    z: NDArray[np.float64],
    w: NDArray[np.float64],
    far: NDArray[np.float64],
    field: NDArray[np.float64],
) -> NDArray[np.float64]:
    """:func:`end_deformation` of ``(N, S, 6)`` fields, stations ``z``, weights ``w``.

    ``far (N,)`` is the far end's position along the axis [m].
    """
    C = seg.stiffness.compliance
    eps, tw = field[..., 0] * C[0], field[..., 5] * C[5]
    kx, ky = field[..., 3] * C[3], field[..., 4] * C[4]
    lever = far[:, None] - z  # signed distance from the station to the far end
    return np.stack(
        [
            np.sum(w * eps, axis=1),
            np.sum(w * ky * lever, axis=1),
            -np.sum(w * kx * lever, axis=1),
            np.sum(w * kx, axis=1),
            np.sum(w * ky, axis=1),
            np.sum(w * tw, axis=1),
        ],
        axis=1,
    )


def deflected_poses(
    poses: NDArray[np.float64], deflection: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Poses moved by small plate displacements (translation, world rotation)."""
    from scipy.spatial.transform import Rotation

    R = Rotation.from_euler("XYZ", poses[:, 3:])
    R_new = Rotation.from_rotvec(deflection[:, 3:]) * R
    return np.hstack([poses[:, :3] + deflection[:, :3], R_new.as_euler("XYZ")])


def geometric_iteration(
    leg,
    trajectory,
    load: Load | None,
    terms: Terms,
    first: InverseDynamicsResult,
    tol: float = 1e-9,
    max_iter: int = 20,
) -> InverseDynamicsResult:
    """Re-solve at the deflected configuration until the forces settle.

    A fixed-point loop (the seed's Fig. 10): the plate pose is moved by the
    compliant deflection, the rigid and compliant dynamics are solved there,
    and the deflection is updated, until the actuator forces change by less
    than ``tol`` relative to their peak. The map is a contraction with a
    factor of order deflection / bar length (~1e-5 here), so a plain fixed
    point converges in a few steps; ``least_squares`` would only add cost.
    """
    from ski_pin.exceptions import ConvergenceError
    from ski_pin.trajectory import Trajectory

    u0 = first.actuator_forces
    scale = np.maximum(np.abs(u0).max(axis=0), 1e-300)
    current, change = first, np.inf
    for it in range(1, max_iter + 1):
        if current.plate_deflection is None:
            raise ValueError("geometric_iteration needs a compliant result")
        poses = deflected_poses(trajectory.pose, current.plate_deflection)
        moved = Trajectory(
            trajectory.time,
            poses,
            trajectory.twist,
            trajectory.accel,
            name=trajectory.name,
        )
        state = leg.kinematic_state(moved)
        rigid = inverse_dynamics(leg, state, leg.plate_frame, poses, load, terms)
        nxt = compliant_inverse_dynamics(leg, state, poses, load, terms, rigid=rigid)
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
