"""The compiled kernel (C++ on Pinocchio) and the route that runs.

``pip install`` compiles ``src/cpp/`` against the pin wheel's own
``libpinocchio`` (scikit-build-core + nanobind): the chain (``chain.cpp``),
the compliant split (``compliant.cpp``), the simulation (``sim.cpp``) and the
bindings (``module.cpp``). The kernel computes, per sample, what the numpy
route computes: the closed-loop state (Newton on the closures and the end-effector
placement, warm-started), the rigid inverse dynamics with the minimum-norm
multipliers, every joint's and closure's reaction, and the compliant split.
Tests hold the two routes equal to 1e-9.

Which backend a chain's data runs on is chosen when the data is made
(:mod:`ski_pin.engine.backend`); the functions here are the compiled
backend's, and take the data that holds the kernels.

The forward-simulation step has its own class in the kernel
(:func:`ski_pin.engine.simulation.simulate` takes it for schedules and the
tracking controller). The compliant split of a mechanism with elastic members
runs in the batch route too (:func:`inverse_dynamics` with ``compliant``).
What stays on the numpy route: the closed-form IK of the ski leg (vectorised
numpy, fed to the kernel's batch route).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from ski_pin.engine.backend import compiled_module
from ski_pin.exceptions import SingularConfigurationError

__all__ = ["chain_kernel", "inverse_dynamics"]


def chain_kernel(mech, terms=None):
    """The kernel of ``mech`` for ``terms``, kept in the mechanism's data."""
    from ski_pin.engine.dynamics import FULL, variant

    data = mech.chain_data
    if not data.compiled:
        raise RuntimeError(
            f"{mech.source}: its data runs on the {data.backend} backend"
        )
    module = compiled_module()
    terms = FULL if terms is None else terms
    cache = data.kernels
    if terms not in cache:
        spec = module.ChainSpec()
        spec.closures = [
            module.ClosureSpec(c.parent_frame_id, c.child_frame_id, c.rows)
            for c in mech.closures
        ]
        spec.end_effector_frame = int(mech.frame_id(mech.end_effector_frame))
        spec.actuated_v = [int(i) for i in mech.actuated_v]
        spec.actuated_q = [int(i) for i in mech.actuated_q]
        spec.actuator_names = list(mech.actuator_names)
        spec.lower = np.asarray(mech.actuator_lower, dtype=float)
        spec.upper = np.asarray(mech.actuator_upper, dtype=float)
        spec.velocity_products = bool(terms.velocity_products)
        spec.inertia = bool(terms.inertia)
        spec.label = mech.label or ""
        cache[terms] = module.ChainKernel(mech.model, variant(mech, terms).model, spec)
    return cache[terms]


def _member_specs(mech) -> list:
    """The members as the kernel's ``MemberSpec`` objects."""
    from ski_pin.engine.compliance import member_segment

    module = compiled_module()
    specs = []
    for m in mech.members:
        seg = member_segment(m)
        kid = mech.joint_id(m.loaded_by)
        s = module.MemberSpec()
        s.joint, s.loaded_by = mech.joint_id(m.joint), kid
        s.known_start = m.known_end == "start"
        s.z_start, s.z_end = seg.z_start, seg.z_end
        s.z_known = (
            0.0
            if s.known_start
            else float(mech.model.jointPlacements[kid].translation[2])
        )
        s.EA, s.EI, s.GJ = seg.stiffness.EA, seg.stiffness.EI, seg.stiffness.GJ
        s.mass_start, s.mass_end = seg.mass_start, seg.mass_end
        s.line_density = seg.line_density
        free = m.free_length_joint
        s.free_q = -1 if free is None else mech.q_index(free)
        s.free_offset = float(m.free_length_offset)
        specs.append(s)
    return specs


def _with_members(k, mech, n_stations: int):
    """The kernel with the mechanism's members set for ``n_stations``."""
    if not k.has_members or k.n_stations != n_stations:
        k.set_members(_member_specs(mech), int(n_stations))
    return k


def _load_rows(load, n: int) -> NDArray[np.float64]:
    """The end-effector load ``(N, 6)`` (world force, moment at E), or ``(0, 6)``."""
    if load is None:
        return np.zeros((0, 6))
    f, m = load.samples(n)
    return np.ascontiguousarray(np.hstack([f, m]), dtype=float)


def inverse_dynamics(mech, q, traj, load, terms, times, compliant=False, n_stations=11):
    """The kinematic state, the rigid result and the compliant one on the kernel.

    ``q (N, nq)`` are the closed configurations (the machine's closed form or
    Newton); the kernel gives everything else, in the numpy route's
    dataclasses. With ``compliant`` the third value is the compatible split
    (:func:`ski_pin.engine.compliance.compliant_inverse_dynamics`), else
    ``None``.
    """
    from ski_pin.engine.dynamics import InverseDynamicsResult
    from ski_pin.engine.kinematics import KinematicState
    from ski_pin.engine.reactions import JointReaction
    from ski_pin.engine.state_solve import independent_rows

    module = compiled_module()
    k = chain_kernel(mech, terms)
    if compliant:
        k = _with_members(k, mech, n_stations)
    n = q.shape[0]
    c = np.ascontiguousarray
    out = module.batch(
        k,
        c(q, dtype=float),
        c(traj.pose, dtype=float),
        c(traj.twist, dtype=float),
        c(traj.accel, dtype=float),
        _load_rows(load, n),
        compliant=bool(compliant),
    )
    if not np.all(np.isfinite(out.u)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(out.u), axis=1))[0])
        raise SingularConfigurationError(
            f"{mech.source}: the compiled inverse dynamics found no finite "
            f"actuator forces at sample {bad}"
            + ("" if times is None else f" (t = {float(times[bad]):.6g} s)")
            + ": a singular configuration, or freedoms the kernel does not resolve"
        )
    nc = mech.n_closure_rows
    Jc = out.closure_jacobians
    rows = None
    if nc:
        rows = independent_rows(mech, Jc[0], nc + 6)[:-6]
    act_v = mech.actuated_v
    v, a = out.v, out.a
    state = KinematicState(
        q,
        v,
        a,
        q[:, mech.actuated_q],
        v[:, act_v],
        a[:, act_v],
        out.closure_position_error,
        out.closure_velocity_error,
        out.closure_acceleration_error,
        times,
        Jc,
        rows,
    )
    names = list(mech.joint_names) + [cl.name for cl in mech.closures]
    reactions = {
        name: JointReaction(name, out.reactions_joint[:, i], out.reactions_world[:, i])
        for i, name in enumerate(names)
    }
    result = InverseDynamicsResult(
        out.u,
        mech.actuator_names,
        reactions,
        out.lam,
        "min_norm",
        out.residual,
        state.closure_velocity_error,
        state.closure_acceleration_error,
        times,
        terms,
        state,
        tree_wrenches=out.f0,
        joint_placements=out.placements,
        actuator_units=mech.actuator_units,
    )
    if not compliant:
        return state, result, None
    return state, result, _compliant_result(mech, names, result, out)


def _compliant_result(mech, names, rigid, out):
    """The rigid result with the kernel's compatible split."""
    from ski_pin.engine.compliance import MemberResult
    from ski_pin.engine.reactions import JointReaction

    reactions = {
        name: JointReaction(
            name, out.reactions_joint_c[:, i], out.reactions_world_c[:, i]
        )
        for i, name in enumerate(names)
    }
    members = {
        m.name: MemberResult(
            m.name,
            out.member_stations[0, i].copy(),
            out.member_forces[:, i],
            out.member_end[:, i],
        )
        for i, m in enumerate(mech.members)
    }
    return replace(
        rigid,
        reactions=reactions,
        multipliers=out.lam_c,
        reaction_split="compliant",
        members=members,
        end_effector_deflection=out.deflection,
        split_coefficients=out.coefficients,
    )
