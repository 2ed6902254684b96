import numpy as np
import pinocchio as pin
import pytest

import problems
from ski_pin import Load, Mechanism, StrokeLimitError, Trajectory
from ski_pin.engine.structure import mobility
from ski_pin.machines.catalog import default_urdf_dir
from ski_pin.machines.stewart.platform import StewartParameters, StewartPlatform


@pytest.fixture(scope="module")
def stewart():
    return StewartPlatform()


def _poses(n, seed=0):
    rng = np.random.default_rng(seed)
    box = np.array(
        [
            [-0.08, 0.08],
            [-0.08, 0.08],
            [0.93, 1.07],
            [-0.08, 0.08],
            [-0.08, 0.08],
            [-0.15, 0.15],
        ]
    )
    return box[:, 0] + (box[:, 1] - box[:, 0]) * rng.random((n, 6))


def test_parameters_and_geometry():
    p = StewartParameters.default()
    assert (p.base_radius, p.platform_radius, p.stroke) == (1.2, 0.8, 0.4)
    b = p.base_points()
    np.testing.assert_allclose(np.linalg.norm(b[:, :2], axis=1), 1.2)
    L = p.leg_lengths(p.neutral_pose)[0]
    np.testing.assert_allclose(L, L[0])  # symmetric neutral pose


def test_mobility_is_six_with_no_redundancy(stewart):
    for pose in _poses(10):
        r = mobility(stewart, stewart.closed_configuration(pose), platform=False)
        assert (r.closure_rows, r.rank, r.dof, r.redundant) == (15, 15, 6, 0)


def test_closed_form_matches_numeric_ik_and_fk(stewart):
    generic = Mechanism.from_files(default_urdf_dir() / "stewart.urdf")
    q_prev = stewart.closed_configuration(stewart.stewart.neutral_pose)
    for pose in _poses(20, seed=1):
        q = stewart.closed_configuration(pose)
        assert np.max(np.abs(stewart.closure_residual(q))) < 1e-12
        np.testing.assert_allclose(stewart.end_effector_pose(q), pose, atol=1e-12)
        q_num = generic.solve_pose(pose, q_prev)
        np.testing.assert_allclose(q_num, q, atol=1e-10)
        np.testing.assert_allclose(
            stewart.forward_kinematics(stewart.inverse_kinematics(pose)),
            pose,
            atol=1e-10,
        )
        q_prev = q_num


def test_stroke_limits_are_refused(stewart):
    with pytest.raises(StrokeLimitError, match="leg"):
        stewart.inverse_kinematics([0, 0, 1.4, 0, 0, 0])


def _heave_pitch(rate=500.0, T=2.0):
    t = np.arange(int(T * rate) + 1) / rate
    w = 2 * np.pi / T
    pose = np.zeros((t.size, 6))
    twist, accel = np.zeros_like(pose), np.zeros_like(pose)
    pose[:, 2] = 1.0 + 0.05 * np.sin(w * t)
    twist[:, 2] = 0.05 * w * np.cos(w * t)
    accel[:, 2] = -0.05 * w * w * np.sin(w * t)
    pose[:, 4] = 0.08 * np.sin(2 * w * t)
    twist[:, 4] = 0.16 * w * np.cos(2 * w * t)
    accel[:, 4] = -0.32 * w * w * np.sin(2 * w * t)
    pose[:, 0] = 0.04 * np.sin(w * t)
    twist[:, 0] = 0.04 * w * np.cos(w * t)
    accel[:, 0] = -0.04 * w * w * np.sin(w * t)
    return Trajectory(t, pose, twist, accel, name="heave+pitch")


def test_power_balance(stewart):
    traj = _heave_pitch()
    load = Load(np.array([0.0, 300.0, -500.0]), np.array([20.0, 0.0, 5.0]))
    res = stewart.inverse_dynamics(traj, load=load)
    st = res.state
    assert st.max_closure_error < 1e-9
    data = stewart.model.createData()
    E = np.array(
        [
            pin.computeKineticEnergy(stewart.model, data, q, v)
            + pin.computePotentialEnergy(stewart.model, data, q)
            for q, v in zip(st.q, st.v)
        ]
    )
    h = traj.time[1] - traj.time[0]
    dE = (E[:-4] - 8 * E[1:-3] + 8 * E[3:-1] - E[4:]) / (12 * h)
    from ski_pin.engine.trajectory import end_effector_velocity

    power = (
        np.sum(res.actuator_forces * st.actuator_velocities, axis=1)
        + load.power(end_effector_velocity(traj))
    )[2:-2]
    assert np.max(np.abs(power - dE)) / np.max(np.abs(dE)) < 1e-6


def test_virtual_work_at_static_poses(stewart):
    data = stewart.model.createData()
    h = 1e-6
    for pose in _poses(10, seed=3):

        def V(p):
            return pin.computePotentialEnergy(
                stewart.model, data, stewart.closed_configuration(p)
            )

        dV = np.array(
            [(V(pose + h * e) - V(pose - h * e)) / (2 * h) for e in np.eye(6)]
        )
        G = np.array(
            [
                (
                    stewart.inverse_kinematics(pose + h * e)
                    - stewart.inverse_kinematics(pose - h * e)
                )
                / (2 * h)
                for e in np.eye(6)
            ]
        ).T
        u_vw = np.linalg.solve(G.T, dV)
        u = stewart.inverse_dynamics(pose).actuator_forces[0]
        assert np.max(np.abs(u - u_vw)) / np.max(np.abs(u)) < 1e-6


def test_mujoco_agreement_through_the_generic_converter(stewart):
    import mujoco

    from ski_pin.validation.metrics import peak_normalised_error
    from ski_pin.validation.mujoco import (
        joint_map,
        mass_matrix,
        projected_inverse_dynamics,
    )
    from ski_pin.validation.mujoco_generic import mujoco_model_from_mechanism

    model = mujoco_model_from_mechanism(stewart)
    jm = joint_map(model, stewart.joint_names, stewart.actuated_joints)
    data = mujoco.MjData(model)
    for pose in _poses(5, seed=9):
        q = stewart.closed_configuration(pose)
        qpos = np.zeros(model.nq)
        qpos[jm.qpos] = q
        M = mass_matrix(model, data, qpos)[np.ix_(jm.dof, jm.dof)]
        Mp = pin.crba(stewart.model, stewart.data, q)
        np.testing.assert_allclose(M, np.triu(Mp) + np.triu(Mp, 1).T, atol=1e-10)
    traj = _heave_pitch(200.0)
    load = Load(np.array([0.0, 300.0, -500.0]), np.array([20.0, 0.0, 5.0]))
    ours = stewart.inverse_dynamics(traj, load=load)
    theirs = projected_inverse_dynamics(
        model,
        stewart,
        ours.state,
        load,
        joint_names=stewart.joint_names,
        actuated=stewart.actuated_joints,
        equalities=[c.name for c in stewart.closures],
        plate_site="site_platform_center",
    )
    assert (
        peak_normalised_error(ours.actuator_forces, theirs.actuator_forces).max() < 1e-6
    )


def test_forward_simulation_tracks_the_test_motion(stewart):
    from ski_pin.engine.simulation import tracking_controller
    from ski_pin.machines.stewart.platform import surge_pitch_step

    traj = surge_pitch_step(rate_hz=1000.0, duration=1.0)
    ref = stewart.inverse_dynamics(traj)
    # Light PD per leg (2e4 N/m, 500 N s/m) on a 200 kg platform.
    sim = stewart.simulate(traj, tracking_controller(stewart, ref, kp=2e4, kd=500.0))
    assert sim.closure_error.max() < 1e-6
    poses = np.array([stewart.end_effector_pose(q) for q in sim.q])
    assert np.max(np.abs(poses[:, :3] - traj.pose[:, :3])) < 1e-4
    assert np.degrees(np.max(np.abs(poses[:, 3:] - traj.pose[:, 3:]))) < 0.01


def test_validate_and_replay_the_stewart_platform(tmp_path):
    import json
    import subprocess
    import sys

    out = tmp_path / "v"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "ski_pin.cli",
            "validate",
            "--machine",
            "stewart",
            "--quick",
            "--no-progress",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "report:" in run.stdout
    s = json.loads((out / "summary.json").read_text())
    # Errors in percent, as the command line prints them (not fractions).
    report = (out / "report.md").read_text()
    worst = max(s["pinocchio_vs_mujoco"]["peak_normalised_error"].values())
    assert "error vs MuJoCo [%]" in report
    assert f"{100 * worst:.2e} %" in report or f"{100 * worst:.2e}" in run.stdout
    assert "power balance" in run.stdout and " %" in run.stdout
    assert max(s["pinocchio_vs_mujoco"]["peak_normalised_error"].values()) < 1e-6
    assert s["power_balance_relative_error"] < 1e-5
    assert {
        "report.md",
        "stewart_forces.png",
        "stewart_forces.csv",
        "stewart_replay.html",
    } <= {p.name for p in out.iterdir()}
    html = tmp_path / "r.html"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "ski_pin.cli",
            "replay",
            "--machine",
            "stewart",
            "--out",
            str(html),
        ],
        check=True,
        capture_output=True,
    )
    scene = problems.replay_scene(html)
    objects = {c["path"].split("/")[-2] for c in scene if c["type"] == "set_object"}
    assert {f"leg{k}_rod" for k in range(6)} | {"platform"} <= objects
    # The platform follows the surge + pitch step (100 Hz, 4 s): it starts at
    # the neutral height and ends surged forward by the step's 8 cm.
    from ski_pin.machines.stewart.platform import surge_pitch_step

    traj = surge_pitch_step(rate_hz=100.0)
    keys = problems.animated_positions(scene, "machine/platform")
    plat = StewartPlatform()
    for k, sample in ((0, 0), (-1, -1)):
        q = plat.closed_configuration(traj.pose[sample])
        np.testing.assert_allclose(
            keys[k], plat.frame_placement(q, "platform").translation, atol=1e-6
        )
    assert keys[-1][0] - keys[0][0] == pytest.approx(0.08, abs=0.01)


def test_generic_conditioning(stewart):
    from ski_pin.engine.structure import conditioning

    c = conditioning(stewart, stewart.stewart.neutral_pose)
    assert c.status == "regular" and 1 <= c.condition_number < 100
    np.testing.assert_allclose(c.stroke_margin, stewart.stewart.stroke / 2, rtol=1e-9)
    # Independent: at the neutral pose every leg is at mid-stroke, and the
    # actuation Jacobian's rows are the legs' unit vectors (u . v + ...).
    far = conditioning(stewart, [0, 0, 1.35, 0, 0, 0])
    assert far.status == "unreachable" and "leg" in far.reason
