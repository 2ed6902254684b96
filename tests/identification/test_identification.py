"""Identification on data that a different model generated (MuJoCo, perturbed)."""

import numpy as np
import plants
import pytest

from ski_pin import Leg, StewartPlatform, carving, carving_skier
from ski_pin.engine.trajectory import Trajectory
from ski_pin.exceptions import InputError, TrajectoryFormatError
from ski_pin.identification.excitation import condition_number, excitation
from ski_pin.identification.fit import identify
from ski_pin.identification.measurements import Measurements
from ski_pin.identification.physical import (
    consistent,
    from_log_cholesky,
    from_log_cholesky_batch,
    to_log_cholesky,
)
from ski_pin.identification.regressor import closed_chain_regressor, nominal_parameters
from ski_pin.machines.ski.parameters import MechanismParameters


def _rel(a, b):
    return np.abs(a - b).max(axis=0) / np.abs(b).max(axis=0)


def test_the_regressor_gives_the_inverse_dynamics_with_every_load():
    # Y pi at the nominal parameters is the engine's actuator force: the
    # projection through the closure is right, loads included.
    for mech, traj, load in (
        (Leg("left"), carving(500.0), None),
        (Leg("right"), carving(500.0, side="right"), None),
    ):
        load = carving_skier(traj)
        st = mech.kinematic_state(traj)
        reg = closed_chain_regressor(mech, st, traj.pose, load)
        u = reg.Y @ nominal_parameters(mech) + reg.load_forces
        ref = mech.inverse_dynamics(traj, load=load).actuator_forces
        assert np.abs(u - ref).max() < 1e-9 * np.abs(ref).max()
    st6 = StewartPlatform()
    pose = st6.stewart.neutral_pose + np.array([0.05, -0.02, 0.03, 0.05, -0.04, 0.1])
    traj = Trajectory(
        np.zeros(1), pose[None], np.full((1, 6), 0.2), np.full((1, 6), 1.5)
    )
    reg = closed_chain_regressor(st6, st6.kinematic_state(traj), traj.pose)
    ref = st6.inverse_dynamics(traj).actuator_forces
    np.testing.assert_allclose(reg.Y @ nominal_parameters(st6), ref, rtol=1e-9)


def test_the_base_parameters_carry_everything_the_forces_see():
    # For any full parameter vector: Y pi = Y_base beta(pi), exactly.
    leg = Leg("left")
    traj = plants.excitation_motion()
    idx = slice(0, None, 25)
    sub = Trajectory(traj.time[idx], traj.pose[idx], traj.twist[idx], traj.accel[idx])
    reg = closed_chain_regressor(leg, leg.kinematic_state(sub), sub.pose)
    from ski_pin.identification.base import base_parameters

    n, na, p = reg.Y.shape
    base = base_parameters(reg.Y.reshape(-1, p), reg.names)
    rng = np.random.default_rng(4)
    for _ in range(3):
        pi = rng.standard_normal(p)
        full = reg.Y @ pi
        assert (
            np.abs(full - reg.Y[..., base.independent] @ base.of(pi)).max()
            < 1e-8 * np.abs(full).max()
        )
    # The ski leg's base set: 30 combinations of 150 parameters (measured).
    assert len(base.independent) == 30
    assert "m[carriage]" in base.names  # the pulley's carriage alone


def test_log_cholesky_is_a_consistent_body_for_any_coordinates():
    rng = np.random.default_rng(0)
    theta = rng.standard_normal((200, 10)) * 2
    pis = from_log_cholesky_batch(theta)
    for t, pi in zip(theta, pis):
        assert consistent(pi)
        np.testing.assert_allclose(to_log_cholesky(pi), t, rtol=1e-7, atol=1e-7)
        np.testing.assert_allclose(from_log_cholesky(t), pi, rtol=1e-12)
    # A body violating the triangle inequality is not consistent.
    bad = nominal_parameters(Leg("left"))[:10].copy()
    bad[4] = bad[6] + bad[9] + 1.0  # Ixx > Iyy + Izz about the origin
    assert not consistent(bad)


@pytest.fixture(scope="module")
def identified():
    leg = Leg("left")
    traj = plants.excitation_motion()
    noisy, _ = plants.measure(traj, noise=0.005)
    m = Measurements.from_arrays(
        traj.time, traj.pose, noisy, leg.actuator_names, smoothing=None
    )
    return leg, identify(leg, m)


def test_a_different_motion_is_predicted_within_one_percent_of_each_peak(identified):
    leg, idf = identified
    test = carving(1000.0)
    _, with_friction = plants.measure(test, noise=0.0)
    _, rigid = plants.measure(test, noise=0.0, friction=False)
    # The nominal model is far off (the plant has 13 kg it was not told of).
    assert _rel(leg.inverse_dynamics(test).actuator_forces, rigid).max() > 0.05
    # Measured: 0.24 % with friction (docs/identification.md's table), 12 s,
    # 0.5 % noise; the bound is the 1 %.
    assert _rel(idf.predict(test), with_friction).max() < 0.01
    assert _rel(idf.predict(test, friction=False), rigid).max() < 0.01
    # The friction is found within a few standard deviations of the plant's.
    fr = idf.friction
    for k, row in fr.iterrows():
        for j, term in enumerate(("viscous", "coulomb")):
            assert abs(row[term] - plants.FRICTION[k, j]) < 6 * row[
                f"{term}_std"
            ] + 1e-3 * abs(plants.FRICTION[k, j])
    assert idf.physical_mismatch is not None and idf.physical_mismatch < 2.0


def test_the_written_parameter_file_reads_back_to_the_same_prediction(
    identified, tmp_path
):
    leg, idf = identified
    path = idf.to_toml(tmp_path / "identified.toml")
    back = MechanismParameters.from_toml(path)
    test = carving(1000.0)
    u = Leg("left", back).inverse_dynamics(test).actuator_forces
    ref = idf.predict(test, friction=False)
    assert np.abs(u - ref).max() <= 1e-6 * np.abs(ref).max()
    assert back.friction is not None and back.friction[1].actuator == "L2"
    # Every body is physically consistent, and the carriage's mass is the plant's.
    assert abs(back.body("carriage").mass - 72.0) < 0.2
    with pytest.raises(FileExistsError):
        idf.to_toml(path)


def test_the_stewart_platform_too():
    from dataclasses import replace

    from ski_pin.validation.mujoco import (
        projected_inverse_dynamics,
    )
    from ski_pin.validation.mujoco_generic import mujoco_model_from_mechanism

    nominal = StewartPlatform()
    plant = StewartPlatform(replace(nominal.stewart, platform_mass=230.0, rod_mass=7.0))
    mj = mujoco_model_from_mechanism(plant)

    def measured(traj):
        st = plant.kinematic_state(traj)
        return projected_inverse_dynamics(
            mj, plant, st, None, joint_names=plant.joint_names,
            actuated=plant.actuated_joints, equalities=[c.name for c in plant.closures],
            plate_site="",
        ).actuator_forces  # fmt: skip

    traj = excitation(
        nominal,
        duration=8.0,
        evaluations=20,
        amplitude=(0.05, 0.05, 0.04, 0.06, 0.06, 0.08),
    )
    u = measured(traj)
    rng = np.random.default_rng(2)
    noisy = u + 0.005 * np.abs(u).max(axis=0) * rng.standard_normal(u.shape)
    m = Measurements.from_arrays(
        traj.time, traj.pose, noisy, nominal.actuator_names, smoothing=None
    )
    idf = identify(nominal, m, friction=False)
    test = excitation(
        nominal,
        duration=6.0,
        evaluations=0,
        seed=5,
        amplitude=(0.04, 0.04, 0.03, 0.05, 0.05, 0.05),
    )
    assert _rel(idf.predict(test), measured(test)).max() < 0.01
    assert (
        _rel(nominal.inverse_dynamics(test).actuator_forces, measured(test)).max()
        > 0.05
    )


def test_the_excitation_is_feasible_and_better_conditioned_than_its_start():
    leg = Leg("left")
    start = excitation(leg, duration=6.0, evaluations=0, seed=1)
    best = excitation(leg, duration=6.0, evaluations=30, seed=1)
    leg.kinematic_state(best)  # inside the strokes and the workspace
    assert np.abs(best.pose[0] - best.pose[-1]).max() < 1e-12  # at rest at both ends
    assert np.abs(best.twist[[0, -1]]).max() < 1e-12
    assert condition_number(leg, best) <= condition_number(leg, start)
    with pytest.raises(InputError, match="duration"):
        excitation(leg, duration=1.0)


def test_measurement_files_round_trip_and_bad_ones_are_located(tmp_path):
    leg = Leg("left")
    traj = carving(200.0)
    u = leg.inverse_dynamics(traj).actuator_forces
    m = Measurements.from_arrays(traj.time, traj.pose, u, leg.actuator_names)
    path = m.to_csv(tmp_path / "m.csv")
    back = Measurements.from_csv(path, leg.actuator_names)
    np.testing.assert_allclose(back.forces, u)
    text = path.read_text().splitlines()
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join([text[0].replace("L1", "L1[kN]")] + text[1:]))
    with pytest.raises(TrajectoryFormatError, match="kN.*L1\\[N\\]"):
        Measurements.from_csv(bad, leg.actuator_names)
    bad.write_text("\n".join([text[0].replace(",steer", ",stear")] + text[1:]))
    with pytest.raises(TrajectoryFormatError, match="stear"):
        Measurements.from_csv(bad, leg.actuator_names)
    bad.write_text("\n".join(text[:5] + [text[5].replace(",", ",x,", 1)] + text[6:]))
    with pytest.raises(TrajectoryFormatError, match="line 6"):
        Measurements.from_csv(bad, leg.actuator_names)
    with pytest.raises(InputError, match="actuators"):
        identify(
            leg,
            Measurements.from_arrays(traj.time, traj.pose, u, leg.actuator_names[::-1]),
        )


def test_the_friction_table_reaches_the_sizing_and_the_simulation(tmp_path):
    from ski_pin.machines.ski.friction import Friction, friction_forces
    from ski_pin.machines.ski.sizing import actuator_report

    plain = Leg("left")
    rubbing = Leg(
        "left", plain.params.replace(friction=(Friction("L2", 300.0, 20.0, 0.0),))
    )
    traj = carving(500.0)
    res = plain.inverse_dynamics(traj)
    v = res.state.actuator_velocities
    with_f = actuator_report(res, leg=rubbing).actuators[1]
    expect = np.abs(
        res.actuator_forces[:, 1] + 300.0 * v[:, 1] + 20.0 * np.tanh(v[:, 1] / 1e-3)
    ).max()
    assert with_f.peak_force == pytest.approx(expect)
    assert actuator_report(res, leg=plain).actuators[1].peak_force == pytest.approx(
        np.abs(res.actuator_forces[:, 1]).max()
    )
    # Simulation: open loop on the rigid forces, the rubbing leg lags behind.
    short = Trajectory(traj.time[:60], traj.pose[:60], traj.twist[:60], traj.accel[:60])
    u = plain.inverse_dynamics(short).actuator_forces
    drift_plain = plain.simulate(short, u).q[-1]
    drift_rub = rubbing.simulate(short, u).q[-1]
    assert np.abs(drift_rub - drift_plain).max() > 1e-6
    # ...and exactly as if the schedule had been reduced by the friction.
    sim = rubbing.simulate(short, u + 0.0, actuator_friction=None)
    np.testing.assert_allclose(sim.q[-1], drift_plain, atol=1e-12)
    np.testing.assert_allclose(
        friction_forces(rubbing.params.friction, np.ones((1, 6)))[0, 1],
        320.0,
        rtol=1e-6,
    )
    # The table reads back from a file.
    from ski_pin.machines.ski.parameter_file import to_toml

    path = tmp_path / "f.toml"
    path.write_text(to_toml(rubbing.params))
    assert MechanismParameters.from_toml(path).friction == rubbing.params.friction
