"""The compiled kernel (C++ on Pinocchio) and the route that runs.

``pip install`` compiles ``src/cpp/`` against the pin wheel's own
``libpinocchio`` (scikit-build-core + nanobind): the chain (``chain.cpp``),
the compliant split (``compliant.cpp``), the simulation (``sim.cpp``) and the
bindings (``module.cpp``). The kernel computes, per sample, what the numpy
route computes: the closed-loop state (Newton on the closures and the end-effector
placement, warm-started), the rigid inverse dynamics with the minimum-norm
multipliers, every joint's and closure's reaction, and the compliant split.
Tests hold the two routes equal to 1e-9.

The route is the kernel when the extension is built and loads against the
pin it was built with; else the numpy route, said once in a warning.
``SKI_PIN_KERNEL=0`` forces the numpy route. :func:`kernel_info` says which
route runs and why.

The forward-simulation step has its own class in the kernel
(:func:`ski_pin.engine.simulation.simulate` takes it for schedules and the
tracking controller). The compliant split of a mechanism with elastic members
runs in the batch route too (:func:`inverse_dynamics` with ``compliant``).
What stays on the numpy route: the closed-form IK of the ski leg (vectorised
numpy, fed to the kernel's batch route).
"""

from __future__ import annotations

import contextlib
import os
import warnings
from dataclasses import replace
from typing import Any, Iterator

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "available",
    "chain_kernel",
    "inverse_dynamics",
    "kernel_info",
    "numpy_route",
]

_STATE: tuple[Any, dict[str, Any]] | None = None
_WARNED = False


def _load() -> tuple[Any, dict[str, Any]]:
    global _STATE
    if _STATE is not None:
        return _STATE
    import pinocchio as pin

    info: dict[str, Any] = {
        "route": "numpy",
        "reason": "",
        "pin_built": None,
        "pin_runtime": pin.__version__,
    }
    module: Any = None
    if os.environ.get("SKI_PIN_KERNEL", "1").strip() == "0":
        info["reason"] = "SKI_PIN_KERNEL=0 forces the numpy route"
    else:
        try:
            from ski_pin.engine import _kernel as compiled  # type: ignore[attr-defined]

            module = compiled
        except ImportError as exc:
            info["reason"] = (
                f"the compiled kernel is not available ({exc}); reinstall with a C++ "
                "compiler (g++) present: pip install -e ."
            )
            module = None
        if module is not None:
            info["pin_built"] = module.PIN_VERSION
            if module.PIN_VERSION != pin.__version__:
                info["reason"] = (
                    f"the kernel was built against pin {module.PIN_VERSION} but pin "
                    f"{pin.__version__} is installed; reinstall ski_pin"
                )
                module = None
            else:
                info["route"] = "compiled"
                info["reason"] = (
                    f"the kernel is built and loaded (pin {pin.__version__})"
                )
    _STATE = (module, info)
    return _STATE


def kernel_info() -> dict[str, Any]:
    """Which route runs and why.

    ``{"route": "compiled" | "numpy", "reason": str, "pin_built": str | None,
    "pin_runtime": str}``.
    """
    return dict(_load()[1])


def available() -> bool:
    """Whether the compiled kernel runs (says once why not)."""
    global _WARNED
    module, info = _load()
    quiet = "SKI_PIN_KERNEL=0" in info["reason"] or "numpy_route()" in info["reason"]
    if module is None and not _WARNED and not quiet:
        _WARNED = True
        warnings.warn(
            f"ski_pin runs on its numpy route: {info['reason']}",
            RuntimeWarning,
            stacklevel=3,
        )
    return module is not None


@contextlib.contextmanager
def numpy_route() -> Iterator[None]:
    """Run the block on the numpy route (benchmarks and tests; no warning)."""
    global _STATE
    saved = _load()
    _STATE = (None, dict(saved[1], route="numpy", reason="forced by numpy_route()"))
    try:
        yield
    finally:
        _STATE = saved


def _reset_for_tests() -> None:
    """Forget the loaded route (tests that change ``SKI_PIN_KERNEL``)."""
    global _STATE, _WARNED
    _STATE, _WARNED = None, False


def chain_kernel(mech, terms=None):
    """The kernel of ``mech`` for ``terms`` (cached on the mechanism)."""
    from ski_pin.engine.dynamics import FULL, variant

    module, _ = _load()
    if module is None:
        raise RuntimeError("the compiled kernel is not available")
    terms = FULL if terms is None else terms
    cache = mech.__dict__.setdefault("_kernels", {})
    if terms not in cache:
        closures = [
            [c.parent_frame_id, c.child_frame_id, c.rows] for c in mech.closures
        ]
        cache[terms] = module.ChainKernel(
            mech.model,
            variant(mech, terms).model,
            closures,
            int(mech.frame_id(mech.end_effector_frame)),
            [int(i) for i in mech.actuated_v],
            [int(i) for i in mech.actuated_q],
            list(mech.actuator_names),
            np.asarray(mech.actuator_lower, dtype=float),
            np.asarray(mech.actuator_upper, dtype=float),
            bool(terms.velocity_products),
            bool(terms.inertia),
            mech.label or "",
        )
    return cache[terms]


def _member_rows(mech) -> list[list[float]]:
    """The members as the kernel's rows (see ``ChainKernel.set_members``)."""
    from ski_pin.engine.compliance import member_segment

    rows = []
    for m in mech.members:
        seg = member_segment(m)
        kid = mech.joint_id(m.loaded_by)
        start = m.known_end == "start"
        z_known = (
            0.0 if start else float(mech.model.jointPlacements[kid].translation[2])
        )
        free = -1 if m.free_length_joint is None else mech.q_index(m.free_length_joint)
        rows.append(
            [
                float(mech.joint_id(m.joint)),
                float(kid),
                1.0 if start else 0.0,
                seg.z_start,
                seg.z_end,
                seg.stiffness.EA,
                seg.stiffness.EI,
                seg.stiffness.GJ,
                seg.mass_start,
                seg.mass_end,
                seg.line_density,
                z_known,
                float(free),
                float(m.free_length_offset),
            ]
        )
    return rows


def _with_members(k, mech, n_stations: int):
    """The kernel with the mechanism's members set for ``n_stations``."""
    if not k.has_members or k.n_stations != n_stations:
        k.set_members(_member_rows(mech), int(n_stations))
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
    from ski_pin.engine.kinematics import KinematicState, _independent_rows
    from ski_pin.engine.reactions import JointReaction

    module, _ = _load()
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
    nc = mech.n_closure_rows
    Jc = out["closure_jacobians"]
    rows = None
    if nc:
        rows = _independent_rows(mech, Jc[0], nc + 6)[:-6]
    act_v = mech.actuated_v
    v, a = out["v"], out["a"]
    state = KinematicState(
        q,
        v,
        a,
        q[:, mech.actuated_q],
        v[:, act_v],
        a[:, act_v],
        out["closure_position_error"],
        out["closure_velocity_error"],
        out["closure_acceleration_error"],
        times,
        Jc,
        rows,
    )
    names = list(mech.joint_names) + [cl.name for cl in mech.closures]
    reactions = {
        name: JointReaction(
            name, out["reactions_joint"][:, i], out["reactions_world"][:, i]
        )
        for i, name in enumerate(names)
    }
    result = InverseDynamicsResult(
        out["u"],
        mech.actuator_names,
        reactions,
        out["lam"],
        "min_norm",
        out["residual"],
        state.closure_velocity_error,
        state.closure_acceleration_error,
        times,
        terms,
        state,
        tree_wrenches=out["f0"],
        joint_placements=out["placements"],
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
            name, out["reactions_joint_c"][:, i], out["reactions_world_c"][:, i]
        )
        for i, name in enumerate(names)
    }
    members = {
        m.name: MemberResult(
            m.name,
            out["member_stations"][0, i].copy(),
            out["member_forces"][:, i],
            out["member_end"][:, i],
        )
        for i, m in enumerate(mech.members)
    }
    return replace(
        rigid,
        reactions=reactions,
        multipliers=out["lam_c"],
        reaction_split="compliant",
        members=members,
        end_effector_deflection=out["deflection"],
        split_coefficients=out["coefficients"],
    )
