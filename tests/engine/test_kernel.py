"""The compiled kernel against the numpy route, on every output.

The numpy route (``kinematic_state`` + ``dynamics.inverse_dynamics``) is the
readable reference; the kernel is a second implementation of the same
definitions in C++ on Pinocchio. Each output is held to 1e-9 of its own
largest value, at random reachable poses with random rates and loads, for
every ``Terms`` variant, both legs, the 12-DOF real-time call and the Stewart
platform.
"""

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import problems
from ski_pin import Leg, Load, SkiSimulator, StewartPlatform, Trajectory, kernel_info
from ski_pin.engine import kernel
from ski_pin.engine.dynamics import FULL, Terms
from ski_pin.engine.dynamics import inverse_dynamics as numpy_inverse_dynamics
from ski_pin.exceptions import InputError, StrokeLimitError

ROOT = Path(__file__).resolve().parents[2]
BUILT = importlib.util.find_spec("ski_pin.engine._kernel") is not None
COMPILED = kernel_info()["route"] == "compiled"
needs_kernel = pytest.mark.skipif(not COMPILED, reason=kernel_info()["reason"])

VARIANTS = [
    FULL,
    Terms(velocity_products=False),
    Terms(end_effector_rotational_inertia=False),
    Terms(inertia=False),
]


def test_kernel_info_says_which_route_runs_and_why():
    info = kernel_info()
    assert set(info) == {"route", "reason", "pin_built", "pin_runtime"}
    assert info["route"] in ("compiled", "numpy") and info["reason"]
    if os.environ.get("SKI_PIN_KERNEL") == "0":
        assert info["route"] == "numpy" and "SKI_PIN_KERNEL=0" in info["reason"]
    elif BUILT:
        # Built by pip install: it must load, against the pin it was built on.
        assert info["route"] == "compiled", info["reason"]
        assert info["pin_built"] == info["pin_runtime"]


def _rel(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def _random_motion(mech, poses, seed):
    rng = np.random.default_rng(seed)
    n = poses.shape[0]
    traj = Trajectory(
        np.arange(n, dtype=float),
        poses,
        rng.normal(scale=0.3, size=(n, 6)),
        rng.normal(scale=2.0, size=(n, 6)),
    )
    load = Load(
        rng.normal(scale=300.0, size=(n, 3)), rng.normal(scale=30.0, size=(n, 3))
    )
    return traj, load


def _assert_routes_agree(mech, traj, load, terms, tol=1e-9):
    q = np.atleast_2d(mech.closed_configuration(traj.pose))
    state, res, _ = kernel.inverse_dynamics(mech, q, traj, load, terms, None)
    ref_state = mech.kinematic_state(traj)
    ref = numpy_inverse_dynamics(
        mech, ref_state, mech.end_effector_frame, traj.pose, load, terms
    )
    assert _rel(state.v, ref_state.v) < tol
    assert _rel(state.a, ref_state.a) < tol
    assert _rel(res.actuator_forces, ref.actuator_forces) < tol
    assert _rel(res.multipliers, ref.multipliers) < tol
    assert _rel(res.tree_wrenches, ref.tree_wrenches) < tol
    assert _rel(res.joint_placements, ref.joint_placements) < tol
    assert set(res.reactions) == set(ref.reactions)
    scale = max(np.abs(r.world).max() for r in ref.reactions.values())
    for name, r in ref.reactions.items():
        got = res.reactions[name]
        assert np.abs(got.world - r.world).max() < tol * scale, name
        assert np.abs(got.joint - r.joint).max() < tol * scale, name
    assert res.equation_residual.max() < 1e-8 * (1 + np.abs(res.actuator_forces).max())
    assert state.closure_velocity_error.max() < 1e-10
    return res


@needs_kernel
@pytest.mark.parametrize("terms", VARIANTS, ids=lambda t: t.label)
@pytest.mark.parametrize("side", ["left", "right"])
def test_the_kernel_equals_the_numpy_route(side, terms):
    leg = problems.leg(side)
    traj, load = _random_motion(leg, problems.poses(side, 25, seed=7), seed=3)
    _assert_routes_agree(leg, traj, load, terms)
    _assert_routes_agree(leg, traj, None, terms)


@needs_kernel
def test_the_kernel_equals_the_numpy_route_on_the_stewart_platform():
    plat = StewartPlatform()
    rng = np.random.default_rng(11)
    base = plat.stewart.neutral_pose
    poses = base + rng.uniform(-1, 1, size=(20, 6)) * [
        0.03,
        0.03,
        0.03,
        0.05,
        0.05,
        0.05,
    ]
    traj, load = _random_motion(plat, poses, seed=5)
    _assert_routes_agree(plat, traj, load, FULL)


@needs_kernel
def test_the_regular_api_runs_on_the_kernel_and_keeps_its_dataclasses():
    leg = Leg("left")
    traj, load = _random_motion(leg, problems.poses("left", 10, seed=2), seed=1)
    res = leg.inverse_dynamics(traj, load=load)
    ref = numpy_inverse_dynamics(
        leg, leg.kinematic_state(traj), leg.end_effector_frame, traj.pose, load
    )
    assert _rel(res.actuator_forces, ref.actuator_forces) < 1e-9
    comp = leg.inverse_dynamics(traj, load=load, reaction_split="compliant")
    assert (
        comp.reaction_split == "compliant" and comp.end_effector_deflection is not None
    )


def _assert_compliant_agree(got, ref, tol=1e-9):
    """Every output of the compatible split, against the numpy route."""
    assert got.reaction_split == ref.reaction_split == "compliant"
    assert _rel(got.actuator_forces, ref.actuator_forces) < tol
    assert _rel(got.multipliers, ref.multipliers) < tol
    assert _rel(got.end_effector_deflection, ref.end_effector_deflection) < tol
    # The null-space basis is each route's own (defined up to a rotation), so
    # the coefficients agree in norm; the multipliers above carry the move.
    assert (
        _rel(
            np.linalg.norm(got.split_coefficients, axis=1),
            np.linalg.norm(ref.split_coefficients, axis=1),
        )
        < tol
    )
    scale = max(np.abs(r.world).max() for r in ref.reactions.values())
    for name, r in ref.reactions.items():
        assert np.abs(got.reactions[name].world - r.world).max() < tol * scale, name
        assert np.abs(got.reactions[name].joint - r.joint).max() < tol * scale, name
    assert list(got.members) == list(ref.members)
    for name, m in ref.members.items():
        g = got.members[name]
        assert np.array_equal(g.stations.shape, m.stations.shape), name
        assert _rel(g.stations, m.stations) < 1e-12, name
        assert _rel(g.internal_forces, m.internal_forces) < tol, name
        assert _rel(g.end_deformation, m.end_deformation) < tol, name


@needs_kernel
@pytest.mark.parametrize("terms", VARIANTS, ids=lambda t: t.label)
@pytest.mark.parametrize("side", ["left", "right"])
def test_the_compliant_split_in_the_kernel_equals_the_numpy_route(side, terms):
    leg = problems.leg(side)
    traj, load = _random_motion(leg, problems.poses(side, 20, seed=13), seed=4)
    got = leg.inverse_dynamics(traj, load=load, terms=terms, reaction_split="compliant")
    ref = leg.replace(backend="reference").inverse_dynamics(
        traj, load=load, terms=terms, reaction_split="compliant"
    )
    _assert_compliant_agree(got, ref)


@needs_kernel
def test_the_geometric_correction_runs_on_the_kernel():
    from ski_pin import carving, carving_skier

    leg = Leg("left")
    traj = carving(200.0)
    load = carving_skier(traj)
    got = leg.inverse_dynamics(
        traj, load=load, reaction_split="compliant", geometric_correction=True
    )
    ref = leg.replace(backend="reference").inverse_dynamics(
        traj, load=load, reaction_split="compliant", geometric_correction=True
    )
    assert got.geometric_iterations == ref.geometric_iterations
    _assert_compliant_agree(got, ref)
    # A difference of nearly equal forces (~1e-5 to 3e-2 of the peak): 5e-13 measured.
    assert _rel(got.force_correction, ref.force_correction) < 1e-9


@needs_kernel
def test_the_real_time_call_follows_a_motion_sample_by_sample():
    # Warm-started Newton from sample to sample, against the numpy route.
    from ski_pin import carving, carving_skier

    sim = SkiSimulator()
    rt = sim.realtime()
    trajs = [carving(1000.0, side=leg.side) for leg in sim.legs]
    loads = [carving_skier(t, sim.params.gravity) for t in trajs]
    refs = [
        leg.inverse_dynamics(t, load=ld) for leg, t, ld in zip(sim.legs, trajs, loads)
    ]
    W = [np.hstack(ld.samples(len(t.time))) for ld, t in zip(loads, trajs)]
    names = list(refs[0].reactions)
    assert rt.reaction_names == names
    for i in range(0, 400, 7):
        P = np.stack([t.pose[i] for t in trajs])
        T = np.stack([t.twist[i] for t in trajs])
        A = np.stack([t.accel[i] for t in trajs])
        u = rt.inverse_dynamics(P, T, A, np.stack([w[i] for w in W]))
        assert u.shape == (2, 6)
        for j, ref in enumerate(refs):
            f = ref.actuator_forces[i]
            assert np.abs(u[j] - f).max() < 1e-9 * np.abs(f).max()
            assert _rel(rt.multipliers[j], ref.multipliers[i]) < 1e-9
            world = np.array([ref.reactions[n].world[i] for n in names])
            assert np.abs(rt.reactions[j] - world).max() < 1e-9 * np.abs(world).max()
    assert rt.reactions.shape == (2, len(names), 6) and rt.multipliers.shape == (2, 12)


@needs_kernel
def test_the_real_time_predictor_survives_jumps_and_reversals():
    # Every tick of a 1 kHz motion, with a jump ahead, a reversal and a jump
    # back: the predictor (extrapolating the last two configurations) runs on
    # the smooth stretches only, and every sample equals the batch route.
    from ski_pin import carving

    leg = Leg("left")
    rt = leg.realtime()
    k = kernel.chain_kernel(leg)
    traj = carving(1000.0)
    ref = leg.inverse_dynamics(traj)
    order = [*range(0, 150), *range(600, 680), *range(680, 620, -1), *range(100, 160)]
    iterations = []
    for i in order:
        u = rt.inverse_dynamics(traj.pose[i], traj.twist[i], traj.accel[i])
        f = ref.actuator_forces[i]
        assert np.abs(u - f).max() < 1e-9 * np.abs(f).max(), i
        assert _rel(rt.multipliers, ref.multipliers[i]) < 1e-9, i
        iterations.append(k.newton_iterations)
    # On the smooth stretches two chord steps suffice (three without the
    # predictor, as at each stretch's first samples).
    assert np.median(iterations) <= 2
    assert max(iterations[1:4]) == 3


@needs_kernel
def test_one_leg_real_time_takes_and_returns_six_vectors_and_names_bad_input():
    leg = Leg("left")
    rt = leg.realtime()
    pose = np.array([0.0, 0.32, 0.92, 0.0, 0.0, 0.0])
    u = rt.inverse_dynamics(pose, np.zeros(6), np.zeros(6))
    assert u.shape == (6,)
    np.testing.assert_allclose(u[:3], [-179.90, 17.50, 179.90], atol=0.01)
    # The same array each call (no allocation): copy it to keep it.
    assert rt.inverse_dynamics(pose, np.zeros(6), np.zeros(6)) is u
    rt.set_load([0.0, 0.0, -392.4])
    loaded = rt.inverse_dynamics(pose, np.zeros(6), np.zeros(6)).copy()
    ref = leg.inverse_dynamics(pose, load=Load([0.0, 0.0, -392.4])).actuator_forces[0]
    assert np.abs(loaded - ref).max() < 1e-9 * np.abs(ref).max()
    with pytest.raises(StrokeLimitError, match="pitch"):
        rt.inverse_dynamics([0.0, 0.32, 0.92, 0.0, 0.7, 0.0], np.zeros(6), np.zeros(6))
    with pytest.raises(InputError, match=r"\(6,\) or \(1, 6\)"):
        rt.inverse_dynamics(np.zeros(5), np.zeros(6), np.zeros(6))
    with pytest.raises(InputError, match="finite"):
        rt.inverse_dynamics(
            [0.0, 0.32, np.nan, 0.0, 0.0, 0.0], np.zeros(6), np.zeros(6)
        )
    with pytest.raises(InputError, match=r"force \[N\] must be \(3,\)"):
        rt.set_load([1.0, 2.0])
    # After the errors the call works again.
    assert np.abs(rt.inverse_dynamics(pose, np.zeros(6), np.zeros(6)) - ref).max() > 1


def test_the_numpy_real_time_fallback_gives_the_same_forces():
    from ski_pin.engine.realtime import NumpyRealTime

    leg = Leg("left")
    rt = NumpyRealTime([leg], True, FULL)
    pose = np.array([0.05, 0.4, 0.9, 0.1, -0.1, 0.3])
    u = rt.inverse_dynamics(pose, np.full(6, 0.1), np.full(6, 0.5))
    ref = leg.inverse_dynamics(pose, np.full(6, 0.1), np.full(6, 0.5)).actuator_forces[
        0
    ]
    np.testing.assert_allclose(u, ref, rtol=1e-12)
    assert rt.reactions.shape == (len(rt.reaction_names), 6)


@pytest.mark.slow
@needs_kernel
def test_the_core_suite_passes_on_the_numpy_route():
    # SKI_PIN_KERNEL=0 forces the numpy route: the engine's tests must pass
    # there too (the numpy route is the reference and the fallback).
    env = dict(os.environ, SKI_PIN_KERNEL="0")
    run = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
         "tests/engine", "tests/test_api.py", "-x"],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=900,
    )  # fmt: skip
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-2000:]
    assert " passed" in run.stdout


def test_the_control_loop_example_runs_for_a_fifth_of_a_second(tmp_path):
    out = tmp_path / "loop.json"
    run = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "control_loop.py"),
         "--duration", "0.2", "--json", str(out)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    import json

    r = json.loads(out.read_text())
    assert r["ticks"] == 200 and r["route"] == kernel_info()["route"]
    assert 0 < r["plate_tracking_error_max_mm"] < 5.0  # tracks under the PD
    c = r["feedforward_call_us"]
    assert 0 < c["p50"] <= c["p99"] <= c["max"]
    assert "p99" in run.stdout


@needs_kernel
@pytest.mark.parametrize("side", ["left", "right"])
def test_the_simulation_step_equals_the_numpy_rk4_over_100_steps(side):
    from ski_pin import carving, carving_skier
    from ski_pin.engine.simulation import tracking_controller
    from ski_pin.validation.cases import truncate

    leg = problems.leg(side)
    traj = truncate(carving(1000.0, side=side), 0.1)  # 101 samples, 100 steps
    load = carving_skier(traj, 9.81)
    ref = leg.inverse_dynamics(traj, load=load)
    for inp in (None, tracking_controller(leg, ref, 2e4, 300)):
        for integrator in ("rk4", "midpoint"):
            if integrator == "midpoint" and inp is not None:
                continue  # the stiff PD is unstable at 1 ms with midpoint (both routes)
            got = leg.simulate(traj, inp, load=load, integrator=integrator)
            reference = leg.replace(backend="reference")
            want = reference.simulate(traj, inp, load=load, integrator=integrator)
            assert len(got.time) == 101
            assert np.abs(got.q - want.q).max() < 1e-12  # [m, rad]
            assert np.abs(got.v - want.v).max() < 1e-9
            np.testing.assert_allclose(
                got.actuator_forces, want.actuator_forces, rtol=0, atol=1e-8
            )
            np.testing.assert_allclose(
                got.closure_error, want.closure_error, atol=1e-12
            )
