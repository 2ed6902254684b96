"""Discretised flexible reference model.

It verifies :mod:`ski_pin.engine.compliance`.

Each compliant bar is cut into ``n`` elements of length ``l``; each element's
flexibility is lumped into one elastic joint at its midpoint (axial slider
``EA/l``, two bending hinges ``EI/l``, a torsion hinge ``GJ/l``; shear stays
rigid, as in Euler-Bernoulli), joining rigid pieces that carry the bar's
mass. The midpoint rule makes the stored energy converge as O(1/n^2).

:func:`static_equilibrium` solves the static equilibrium of the flexible
leg under gravity and a plate load, with the actuators locked, by Newton on
the KKT system (energy gradient + closure Jacobian^T multipliers = 0,
closures = 0). This is an independent route to the reactions and the plate
deflection: a stiffness method on a different model, against the force
method (complementary energy) of the compliance module.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ski_pin.engine.beams import Stiffness
from ski_pin.engine.description import (
    JointSpec,
    LinkSpec,
    TreeSpec,
    sidecar_text,
    urdf_text,
)
from ski_pin.engine.mechanism import Mechanism
from ski_pin.engine.trajectory import Load
from ski_pin.exceptions import InputError
from ski_pin.machines.ski.description import side_spec
from ski_pin.machines.ski.parameters import BodyParameters

__all__ = [
    "FlexibleEquilibrium",
    "FlexibleModes",
    "flexible_modes",
    "flexible_spec",
    "static_equilibrium",
]

_FLEX_AXES = (
    ("ax", "prismatic", (0.0, 0.0, 1.0)),
    ("bx", "revolute", (1.0, 0.0, 0.0)),
    ("by", "revolute", (0.0, 1.0, 0.0)),
    ("tz", "revolute", (0.0, 0.0, 1.0)),
)


def _piece(
    name: str,
    mass: float,
    z0: float,
    z1: float,
    od: float,
    idia: float,
    extra: LinkSpec | None = None,
) -> LinkSpec:
    """A rigid piece of a bar spanning [z0, z1] in its own frame."""
    length = z1 - z0
    if mass <= 0.0 or length <= 0.0:
        return LinkSpec(name)
    if idia > 0:
        bp = BodyParameters(
            name, mass, (0.0, 0.0, 0.5 * (z0 + z1)), "tube", (od, idia, length)
        )
    else:
        bp = BodyParameters(
            name, mass, (0.0, 0.0, 0.5 * (z0 + z1)), "cylinder", (od / 2, length)
        )
    return LinkSpec(name, mass, bp.com, tuple(bp.inertia().ravel()))


@dataclass(frozen=True)
class _Bar:
    """How one bar of the leg is discretised."""

    name: str  # member name
    link: str  # the rigid link it replaces
    z0: float  # bar start in the link frame
    z1: float  # bar end
    mass_z0: float  # uniform mass over [mass_z0, mass_z1]
    mass_z1: float
    mass: float
    od: float
    idia: float
    stiffness: Stiffness


def _chain(
    bar: _Bar, n: int, stiff: dict[str, float]
) -> tuple[list[LinkSpec], list[JointSpec], str, float]:
    """Rigid pieces and elastic joints of one bar.

    Piece 0 keeps the bar's link name and frame; piece k >= 1 has its frame
    at the k-th spring. Returns (links, joints, last piece, its frame z).
    """
    ell = (bar.z1 - bar.z0) / n
    zs = [bar.z0 + (k + 0.5) * ell for k in range(n)]
    starts, ends = [bar.z0] + zs, zs + [bar.z1]
    starts[0] = min(starts[0], bar.mass_z0)  # mass beyond the bar ends stays rigid
    ends[-1] = max(ends[-1], bar.mass_z1)
    frame_z = [0.0] + zs
    mu = bar.mass / (bar.mass_z1 - bar.mass_z0)

    def name(k: int) -> str:
        return bar.link if k == 0 else f"{bar.name}_piece_{k}"

    links, joints = [], []
    for k in range(n + 1):
        lo, hi = max(starts[k], bar.mass_z0), min(ends[k], bar.mass_z1)
        m = mu * max(hi - lo, 0.0)
        links.append(
            _piece(name(k), m, lo - frame_z[k], hi - frame_z[k], bar.od, bar.idia)
        )
    el = {
        "ax": bar.stiffness.EA,
        "bx": bar.stiffness.EI,
        "by": bar.stiffness.EI,
        "tz": bar.stiffness.GJ,
    }
    for k in range(n):
        parent = name(k)
        for a, (tag, kind, axis) in enumerate(_FLEX_AXES):
            jname = f"{bar.name}_flex_{k}_{tag}"
            last = a == len(_FLEX_AXES) - 1
            child = name(k + 1) if last else f"{jname}_link"
            xyz = (0.0, 0.0, zs[k] - frame_z[k]) if a == 0 else (0.0, 0.0, 0.0)
            joints.append(JointSpec(jname, kind, parent, child, xyz, axis, -1.0, 1.0))
            if not last:
                links.append(LinkSpec(child))
            stiff[jname] = el[tag] / ell
            parent = child
    return links, joints, name(n), frame_z[n]


def flexible_spec(leg, q: NDArray[np.float64], n: int) -> tuple[TreeSpec, dict]:
    """The left leg with its four compliant bars cut into ``n`` elements each.

    The piston rod's free length is that of configuration ``q``. Returns the
    tree spec and every elastic joint's stiffness [N/m or N m/rad].
    """
    if leg.side != "left":
        raise InputError(
            "the flexible reference is built for the left leg; pass Leg('left')"
        )
    p = leg.params
    E, G = p.material.youngs_modulus, p.material.shear_modulus
    c = p.geometry.rod_length
    rod, barrel, piston = (
        p.member("pru_rod"),
        p.member("cylinder_barrel"),
        p.member("piston_rod"),
    )
    blen = barrel.length if barrel.length is not None else 0.45
    free = float(q[leg.q_index("L2")]) - blen
    bb, rb = p.body("cylinder_barrel"), p.body("cylinder_rod")
    rod_len = -2.0 * rb.com[2]
    bars = [
        _Bar(
            r,
            r,
            0.0,
            c,
            0.0,
            c,
            p.body(r).mass,
            rod.outer_diameter,
            rod.inner_diameter,
            Stiffness.of(rod, E, G),
        )
        for r in ("pru_front_rod", "pru_rear_rod")
    ] + [
        # barrel mass uniform over [0, 2 z_com] (as in the compliance module)
        _Bar(
            "cylinder_barrel",
            "cylinder_barrel",
            0.0,
            blen,
            0.0,
            2 * bb.com[2],
            bb.mass,
            barrel.outer_diameter,
            barrel.inner_diameter,
            Stiffness.of(barrel, E, G),
        ),
        # piston rod: frame at the barrel top, free part [0, free] flexes; its
        # inner part [-(rod_len - free), 0] rides rigidly with the first piece
        _Bar(
            "piston_rod",
            "cylinder_rod",
            0.0,
            free,
            free - rod_len,
            free,
            rb.mass,
            piston.outer_diameter,
            0.0,
            Stiffness.of(piston, E, G),
        ),
    ]
    spec = side_spec(p, "left")
    stiff: dict[str, float] = {}
    replaced = {b.link for b in bars}
    links = [ln for ln in spec.links if ln.name not in replaced]
    joints: list[JointSpec] = []
    last: dict[str, tuple[str, float]] = {}
    for bar in bars:
        ls, js, tail, z_tail = _chain(bar, n, stiff)
        links += ls
        joints += js
        last[bar.link] = (tail, z_tail)
    for j in spec.joints:
        if j.name == "L2":  # rod base at the barrel top: D + (q_L2 - free)
            tail, z_tail = last["cylinder_barrel"]
            j = replace(j, parent=tail, xyz=(0.0, 0.0, -free - z_tail))
        elif j.parent == "cylinder_rod":  # cylinder-top hinge at C2
            tail, z_tail = last["cylinder_rod"]
            j = replace(j, parent=tail, xyz=(0.0, 0.0, free - z_tail))
        elif j.parent in last:
            tail, z_tail = last[j.parent]
            x, y, z = j.xyz
            j = replace(j, parent=tail, xyz=(x, y, z - z_tail))
        joints.append(j)
    # Its bars are discretised into springs here, so it declares no members.
    return replace(
        spec,
        name="left_leg_flexible",
        links=tuple(links),
        joints=tuple(joints),
        members=(),
    ), stiff


@dataclass(frozen=True)
class FlexibleEquilibrium:
    """Static equilibrium of the flexible leg.

    Attributes
    ----------
    q
        Equilibrium configuration of the flexible model.
    multipliers
        ``(12,)`` weld wrenches (parent on child, c1 axes), as in the rigid model.
    end_effector_deflection
        ``(6,)`` plate displacement from the rigid pose: translation [m],
        rotation [rad], world axes.
    iterations
        Newton iterations.
    """

    q: NDArray[np.float64]
    multipliers: NDArray[np.float64]
    end_effector_deflection: NDArray[np.float64]
    iterations: int
    mechanism: Mechanism


def static_equilibrium(
    leg,
    pose: NDArray[np.float64],
    load: Load | None,
    n: int,
    tol: float = 1e-9,
    max_iter: int = 30,
) -> FlexibleEquilibrium:
    """Static equilibrium of the ``n``-element flexible leg at a pose, actuators locked.

    Newton on the KKT system in (free coordinates, closure multipliers):
    ``tau_static(q) + K q_el - J^T lambda = 0`` (the tree's static joint
    torques, the springs and the welds) and ``log6(closures) = 0``. The
    Jacobian of the first block comes from central finite differences.
    """
    q_rigid = leg.closed_configuration(pose)
    mech, q, K = _flexible(leg, q_rigid, n, leg.params.gravity)
    model = mech.model
    data = model.createData()
    free = np.array(sorted(set(range(model.nv)) - set(mech.actuated_v)))
    fid = mech.frame_id(leg.end_effector_frame)
    plate_joint = mech.frame(leg.end_effector_frame).parentJoint
    w = np.zeros(6) if load is None else np.concatenate([f[0] for f in load.samples(1)])
    zero = np.zeros(model.nv)

    def tau(qc):
        # Static generalised force of gravity and the plate load, plus springs.
        pin.forwardKinematics(model, data, qc)
        pin.updateFramePlacements(model, data)
        R = data.oMf[fid].rotation
        f_plate = pin.Force(R.T @ w[:3], R.T @ w[3:])
        fext = pin.StdVec_Force()
        for k in range(model.njoints):
            fext.append(pin.Force.Zero())
        fext[plate_joint] = model.frames[fid].placement.act(f_plate)
        return pin.rnea(model, data, qc, zero, zero, fext) + K * qc

    nl = mech.n_closure_rows
    lam = np.zeros(nl)
    it = 0
    for it in range(1, max_iter + 1):
        J = mech.closure_jacobian(q)
        r = mech.closure_residual(q)
        F = np.concatenate([(tau(q) - J.T @ lam)[free], r])
        if np.max(np.abs(F)) < tol * max(1.0, np.max(np.abs(w)), 100.0):
            break
        h = 1e-7
        A = np.zeros((free.size, free.size))
        for col, idx in enumerate(free):
            e = np.zeros(model.nv)
            e[idx] = h
            A[:, col] = (
                (tau(q + e) - mech.closure_jacobian(q + e).T @ lam)
                - (tau(q - e) - mech.closure_jacobian(q - e).T @ lam)
            )[free] / (2 * h)
        Jf = J[:, free]
        KKT = np.block([[A, -Jf.T], [Jf, np.zeros((nl, nl))]])
        step = np.linalg.solve(KKT, -F)
        q[free] += step[: free.size]
        lam += step[free.size :]
    pose_flex = mech.frame_placement(q, leg.end_effector_frame)
    pose_rigid = leg.frame_placement(q_rigid, leg.end_effector_frame)
    dpos = pose_flex.translation - pose_rigid.translation
    drot = pin.log3(pose_flex.rotation @ pose_rigid.rotation.T)
    return FlexibleEquilibrium(q, lam, np.concatenate([dpos, drot]), it, mech)


def _flexible(leg, q_rigid, n: int, gravity: float):
    """The flexible leg's mechanism, q at ``q_rigid`` and the springs ``(nv,)``.

    The elastic joints start unstrained (zero); the stiffness is per
    coordinate [N/m or N m/rad], zero on the rigid joints.
    """
    spec, stiff = flexible_spec(leg, q_rigid, n)
    mech = Mechanism(
        urdf_text(spec),
        json.loads(sidecar_text(spec, spec.name)),
        gravity=gravity,
        source=f"flexible leg n={n}",
    )
    q = np.zeros(mech.model.nq)
    for name in leg.joint_names:
        q[mech.q_index(name)] = q_rigid[leg.q_index(name)]
    K = np.zeros(mech.model.nv)
    for name, k in stiff.items():
        K[mech.v_index(name)] = k
    return mech, q, K


@dataclass(frozen=True)
class FlexibleModes:
    """Small vibrations of the flexible leg about a pose, actuators locked.

    Attributes
    ----------
    frequencies_hz
        Ascending natural frequencies [Hz] of every mode of the discretised
        model (the rigid bodies, the bars' pieces and the elastic joints).
    plate_participation
        ``(k, 6)`` each mode's share of the plate's kinetic energy in it,
        per plate direction (x, y, z, rx, ry, rz at E, world axes): which
        modes move the plate.
    elements
        Elements per bar.
    """

    frequencies_hz: NDArray[np.float64]
    plate_participation: NDArray[np.float64]
    elements: int


def flexible_modes(leg, pose: NDArray[np.float64], n: int = 4) -> FlexibleModes:
    """Natural frequencies of the ``n``-element flexible leg at ``pose``.

    Gravity and load off (no geometric stiffness), actuators locked, every
    body's mass and the bars' own: the generalised eigenproblem
    ``N^T K N phi = w^2 N^T M N phi`` on the null space ``N`` of the closure
    Jacobian over the free coordinates (``M`` from CRBA, ``K`` the lumped
    springs of :func:`flexible_spec`).
    """
    import scipy.linalg

    q_rigid = leg.closed_configuration(np.asarray(pose, dtype=float))
    mech, q, K = _flexible(leg, q_rigid, n, 0.0)
    model = mech.model
    free = np.array(sorted(set(range(model.nv)) - set(mech.actuated_v)))
    J = mech.closure_jacobian(q)[:, free]
    _, s, vt = np.linalg.svd(J)
    rank = int(np.sum(s > 1e-10 * s[0]))
    N = vt[rank:].T  # admissible motions of the free coordinates
    M = pin.crba(model, model.createData(), q)
    M = 0.5 * (M + M.T)[np.ix_(free, free)]
    Kr = N.T @ np.diag(K[free]) @ N
    Mr = N.T @ M @ N
    w2, phi = scipy.linalg.eigh(0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T))
    # The plate's twist in each mode: frame Jacobian at E (world axes).
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    Jp = (
        pin.getFrameJacobian(
            model, data, mech.frame_id(leg.end_effector_frame), pin.LOCAL_WORLD_ALIGNED
        )[:, free]
        @ N
    )
    twist = Jp @ phi  # (6, k), each column mass-normalised
    energy = twist**2
    total = np.maximum(energy.sum(axis=0, keepdims=True), 1e-300)
    return FlexibleModes(
        np.sqrt(np.maximum(w2, 0.0)) / (2.0 * np.pi), (energy / total).T, n
    )
