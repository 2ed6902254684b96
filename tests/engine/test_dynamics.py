import numpy as np
import pinocchio as pin
import pytest

import problems
from ski_pin import Leg, Load, Trajectory
from ski_pin.engine.reactions import closure_forces
from ski_pin.engine.trajectory import euler_rate_matrix, plate_velocity
from ski_pin.machines.ski.motions import carving, carving_skier, paper
from ski_pin.validation.metrics import ABLATIONS, ablation_study


def d4(x, h):
    """4th-order central difference (interior samples)."""
    return (x[:-4] - 8 * x[1:-3] + 8 * x[3:-1] - x[4:]) / (12 * h)


def test_mechanism_md_self_check():
    u = (
        problems.leg("left")
        .inverse_dynamics([0, 0.32, 0.92, 0, 0, 0])
        .actuator_forces[0]
    )
    np.testing.assert_allclose(u, [-179.90, 17.50, 179.90, 0, 0, 0], atol=0.005)


def _power_balance(leg, traj, load):
    res = leg.inverse_dynamics(traj, load=load)
    st = res.state
    model, data = leg.model, leg.model.createData()
    E = np.array(
        [
            pin.computeKineticEnergy(model, data, q, v)
            + pin.computePotentialEnergy(model, data, q)
            for q, v in zip(st.q, st.v)
        ]
    )
    h = traj.time[1] - traj.time[0]
    dE = d4(E, h)
    p_act = np.sum(res.actuator_forces * st.actuator_velocities, axis=1)
    p_load = 0.0 if load is None else load.power(plate_velocity(traj))
    lhs = (p_act + p_load)[2:-2]
    return np.max(np.abs(lhs - dE)) / np.max(np.abs(dE))


@pytest.mark.parametrize("side", ["left", "right"])
def test_power_balance_paper_fast(side):
    leg = problems.leg(side)
    assert _power_balance(leg, paper(0.01, 1000.0, side=side), None) < 1e-6


@pytest.mark.parametrize("side", ["left", "right"])
def test_power_balance_carving_with_skier_load(side):
    leg = problems.leg(side)
    traj = carving(1000.0, side=side)
    assert _power_balance(leg, traj, carving_skier(traj)) < 1e-6


def _pose_jacobian_of_ik(leg, pose, h=1e-6):
    """d q_act / d pose (6x6) by central differences of the closed-form IK."""
    J = np.zeros((6, 6))
    for k in range(6):
        e = np.zeros(6)
        e[k] = h
        J[:, k] = (
            leg.inverse_kinematics(pose + e) - leg.inverse_kinematics(pose - e)
        ) / (2 * h)
    return J


def test_virtual_work_at_random_static_poses():
    leg = problems.leg("left")
    data = leg.model.createData()
    h = 1e-6
    for pose in problems.poses("left", 20, seed=8):

        def V(p):
            return pin.computePotentialEnergy(
                leg.model, data, leg.closed_configuration(p)
            )

        dV = np.array(
            [(V(pose + h * e) - V(pose - h * e)) / (2 * h) for e in np.eye(6)]
        )
        u_vw = np.linalg.solve(_pose_jacobian_of_ik(leg, pose).T, dV)
        u = leg.inverse_dynamics(pose).actuator_forces[0]
        assert np.max(np.abs(u - u_vw)) / np.max(np.abs(u)) < 1e-6


def test_massless_links_map_the_plate_wrench_by_power_equivalence():
    p = problems.leg("left").params
    light = p.replace(
        bodies=tuple(
            type(b)(b.name, 1e-12, b.com, b.shape, b.dimensions) for b in p.bodies
        )
    )
    leg = Leg("left", light, gravity=0.0)
    rng = np.random.default_rng(9)
    for pose in problems.poses("left", 10, seed=3):
        w = rng.normal(0, 100, 6)
        u = leg.inverse_dynamics(pose, load=Load(w[:3], w[3:])).actuator_forces[0]
        # Plate twist (v_E, omega) = T dpose/dt, dpose = G dq_act; u . dq = -w . twist.
        T = np.eye(6)
        T[3:, 3:] = euler_rate_matrix(pose[None, 3:])[0]
        G = T @ np.linalg.inv(_pose_jacobian_of_ik(leg, pose))
        np.testing.assert_allclose(u, -G.T @ w, rtol=1e-6, atol=1e-6 * np.abs(w).max())


def test_constraint_dynamics_returns_the_prescribed_accelerations():
    leg = problems.leg("left")
    traj = carving(100.0)
    load = carving_skier(traj)
    res = leg.inverse_dynamics(traj, load=load)
    model, data = leg.model, leg.model.createData()
    cms = pin.StdVec_RigidConstraintModel()
    for cm in leg.constraint_models:
        cms.append(cm)
    cds = pin.StdVec_RigidConstraintData()
    for cm in cms:
        cds.append(cm.createData())
    pin.initConstraintDynamics(model, data, cms, cds)
    fid = leg.frame_id(leg.plate_frame)
    f, m = load.samples(len(traj))
    for i in range(0, len(traj), 10):
        q, v = res.state.q[i], res.state.v[i]
        pin.computeJointJacobians(model, data, q)
        JE = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        tau = leg.selection @ res.actuator_forces[i] + JE.T @ np.concatenate(
            [f[i], m[i]]
        )
        a = pin.constraintDynamics(
            model, data, q, v, tau, cms, cds, pin.ProximalSettings(1e-14, 1e-9, 50)
        )
        np.testing.assert_allclose(a, res.state.a[i], atol=1e-8)


def test_reactions_satisfy_every_bodys_newton_euler_equation():
    leg = problems.leg("left")
    traj = carving(50.0)
    load = carving_skier(traj)
    res = leg.inverse_dynamics(traj, load=load)
    model, data = leg.model, leg.model.createData()
    g = np.array([0, 0, -leg.params.gravity])
    from ski_pin.engine.dynamics import plate_load_local

    f_load = plate_load_local(leg, leg.plate_frame, traj.pose, load)
    plate_joint = leg.frame(leg.plate_frame).parentJoint
    worst = 0.0
    for i in range(len(traj)):
        q, v, a = res.state.q[i], res.state.v[i], res.state.a[i]
        pin.forwardKinematics(model, data, q, v, a)
        ext = {j: pin.Force.Zero() for j in range(model.njoints)}
        for cj, fc, pj, fp in closure_forces(leg, data, res.multipliers[i]):
            ext[cj] += fc
            ext[pj] += fp
        ext[plate_joint] += pin.Force(f_load[i])
        for body in leg.params.bodies:
            j = leg.frame(body.name).parentJoint
            # Inertia from the parameters, not from the model.
            I = pin.Inertia(body.mass, np.array(body.com), body.inertia())
            R = data.oMi[j].rotation
            f_grav = I * pin.Motion(R.T @ g, np.zeros(3))  # m g at the CoM, joint axes
            inertial = I * data.a[j] + data.v[j].cross(I * data.v[j])
            net = pin.Force(res.reactions[model.names[j]].joint[i]) + ext[j] + f_grav
            for c in range(1, model.njoints):
                if model.parents[c] == j:
                    net -= data.liMi[c].act(
                        pin.Force(res.reactions[model.names[c]].joint[i])
                    )
            worst = max(worst, np.max(np.abs((net - inertial).vector)))
    assert worst < 1e-9


def test_actuated_joint_reaction_along_the_axis_is_the_actuator_force():
    leg = problems.leg("left")
    res = leg.inverse_dynamics(paper(0.01, 200.0))
    data = leg.model.createData()
    pin.computeJointJacobians(leg.model, data, res.state.q[0])
    for k, name in enumerate(leg.actuated_joints):
        # The joint's own column of its LOCAL Jacobian is its motion subspace.
        axis = pin.getJointJacobian(leg.model, data, leg.joint_id(name), pin.LOCAL)[
            :, leg.v_index(name)
        ]
        along = res.reactions[name].joint @ axis
        np.testing.assert_allclose(along, res.actuator_forces[:, k], atol=1e-9)


def test_actuator_forces_do_not_depend_on_the_reaction_split():
    leg = problems.leg("left")
    traj = carving(20.0)
    res = leg.inverse_dynamics(traj, load=carving_skier(traj))
    rng = np.random.default_rng(1)
    assert res.reaction_split == "min_norm"
    for i in range(len(traj)):
        J = leg.closure_jacobian(res.state.q[i])
        A = np.hstack([leg.selection, J.T])
        x = np.concatenate([res.actuator_forces[i], res.multipliers[i]])
        tau = A @ x
        # Every solution of [S, J^T] x = tau differs from ours by a null vector
        # of A; all of them have zero actuator part, so u is unique.
        _, s, Vt = np.linalg.svd(A)
        rank = int(np.sum(s > 1e-9 * s[0]))
        assert rank == 6 + np.linalg.matrix_rank(J) == 15
        null = Vt[rank:]
        assert null.shape[0] == 3 and np.max(np.abs(null[:, :6])) < 1e-12
        # Another split (a random null-space move, as large as lambda itself)
        # satisfies the same equation with the same u.
        other = x + (rng.standard_normal(3) @ null) * np.linalg.norm(x)
        np.testing.assert_allclose(A @ other, tau, atol=1e-9 * np.abs(tau).max())
        assert np.max(np.abs(other[:6] - x[:6])) < 1e-9 * np.abs(x[:6]).max()
        # An independent solve (SVD least squares of the same equation) gives
        # the same actuator forces.
        x_svd = np.linalg.lstsq(A, tau, rcond=None)[0]
        np.testing.assert_allclose(x_svd[:6], x[:6], atol=1e-9 * np.abs(x[:6]).max())
        # Min-norm: lambda has no component in the null space of J^T.
        assert np.max(np.abs(null[:, 6:] @ res.multipliers[i])) < 1e-9 * np.abs(x).max()


def test_machine_inverse_dynamics_matches_the_combined_model():
    sim = problems.machine()
    left, right = carving(50.0), carving(50.0, side="right")
    loads = (carving_skier(left), carving_skier(right))
    res = sim.inverse_dynamics(left, right, loads)
    comb = sim.combined()
    data = comb.model.createData()
    for i in range(0, len(left), 5):
        q, v, a = (np.zeros(comb.model.nv) for _ in range(3))
        tau_load = np.zeros(comb.model.nv)
        for leg, r, ld in zip(sim.legs, (res["left"], res["right"]), loads):
            for name in leg.joint_names:
                k, kk = comb.v_index(f"{leg.side}_{name}"), leg.v_index(name)
                q[k], v[k], a[k] = r.state.q[i, kk], r.state.v[i, kk], r.state.a[i, kk]
        pin.computeJointJacobians(comb.model, data, q)
        for leg, ld in zip(sim.legs, loads):
            fid = comb.frame_id(f"{leg.side}_{leg.plate_frame}")
            JE = pin.getFrameJacobian(comb.model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            f, m = ld.samples(len(left))
            tau_load += JE.T @ np.concatenate([f[i], m[i]])
        tau = pin.rnea(comb.model, data, q, v, a) - tau_load
        A = np.hstack([comb.selection, comb.closure_jacobian(q).T])
        x = np.linalg.lstsq(A, tau, rcond=None)[0]
        u = np.concatenate(
            [res["left"].actuator_forces[i], res["right"].actuator_forces[i]]
        )
        np.testing.assert_allclose(x[:12], u, atol=1e-8)


def test_forward_simulation_drift_and_tracking():
    from ski_pin.engine.simulation import tracking_controller

    leg = problems.leg("left")
    traj = paper(0.01, 1000.0)
    ref = leg.inverse_dynamics(traj)
    # Light PD (2000 N/m, 100 N s/m; same in N m/rad for the motors).
    sim = leg.simulate(traj, tracking_controller(leg, ref, kp=2000.0, kd=100.0))
    assert sim.closure_error.max() < 1e-6
    poses = np.array([leg.plate_pose(q) for q in sim.q])
    assert np.max(np.abs(poses[:, :3] - traj.pose[:, :3])) < 1e-4  # 0.1 mm
    assert (
        np.degrees(np.max(np.abs(poses[:, 3:] - traj.pose[:, 3:]))) < 0.01
    )  # 0.01 deg


def test_open_loop_replay_follows_the_reference_at_first():
    # Without feedback the replay is unstable in the long run, but over the
    # first 0.2 s the inverse-dynamics forces alone must reproduce the motion.
    leg = problems.leg("left")
    full = paper(0.01, 1000.0)
    traj = Trajectory(
        full.time[:201], full.pose[:201], full.twist[:201], full.accel[:201]
    )
    sim = leg.simulate(traj)
    poses = np.array([leg.plate_pose(q) for q in sim.q])
    assert np.max(np.abs(poses[:, :3] - traj.pose[:, :3])) < 1e-6


def test_simulate_rejects_a_bad_schedule():
    leg = problems.leg("left")
    traj = paper(0.01, 1000.0)
    with pytest.raises(ValueError, match="schedule must have shape"):
        leg.simulate(traj, np.zeros((3, 6)))


def test_ablation_study_shapes_and_physics():
    leg = problems.leg("left")
    study = ablation_study(leg)
    assert [c.trajectory for c in study.cases] == [
        "paper s=1",
        "paper s=0.01",
        "carving + skier",
    ]
    slow, fast, carve = study.cases
    assert set(slow.errors) == set(ABLATIONS)
    # Quasi-static motion (peak accel ~2e-4 m/s^2): inertia barely matters for
    # the gravity-loaded actuators L1, L2, L3, pitch. (L4 and steer carry no
    # gravity load: their force is inertial only, so dropping it is a 100% error.)
    loaded = [0, 1, 2, 4]
    assert max(e[loaded].max() for e in slow.errors.values()) < 1e-3
    assert slow.errors["quasi_static"][[3, 5]] == pytest.approx([1.0, 1.0])
    # The fast motion needs inertia: dropping it costs far more than at s = 1.
    assert (
        fast.errors["quasi_static"][loaded].min()
        > 100 * slow.errors["quasi_static"][loaded].max()
    )
    assert "9.25%" in study.table()
    # Each label carries its own physics. Without the end-effector subsystem's
    # rotational inertia the unloaded steer motor has nothing to drive (the
    # ski plate's centre of mass lies on the steer axis): a 100 % error. The
    # velocity products alone are a small part of it on the fast motion.
    steer = 5
    assert fast.errors["no_end_effector_rotation"][steer] == pytest.approx(
        1.0, abs=1e-12
    )
    assert fast.errors["quasi_static"][steer] == pytest.approx(1.0, abs=1e-12)
    assert 0 < fast.errors["no_velocity_products"][steer] < 0.1
    # Velocity products scale with v^2 against a gravity load that does not:
    # 100 times slower leaves ~1e-4 of their error on the loaded actuators.
    vp = "no_velocity_products"
    assert np.all(slow.errors[vp][loaded] < 1e-3 * fast.errors[vp][loaded])
    # The steer torque is inertial only, so its relative error is the same at
    # both speeds.
    assert slow.errors[vp][steer] == pytest.approx(fast.errors[vp][steer], rel=1e-3)


def test_cli_dynamics_writes_forces_and_reactions(tmp_path):
    import subprocess
    import sys

    out = tmp_path / "forces.csv"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "ski_pin.cli",
            "dynamics",
            "--trajectory",
            "carving",
            "--load",
            "skier",
            "--reactions",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "left leg: peak |u|" in run.stdout
    header = out.read_text().splitlines()[0].split(",")
    assert header[:3] == ["t[s]", "left_L1[N]", "left_L2[N]"]
    assert "left_pru_front_hinge_Fz_world[N]" in header
    assert "left_closure_rear_u_Mx_joint[N*m]" in header
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    traj = carving()
    ref = problems.leg("left").inverse_dynamics(traj, load=carving_skier(traj))
    np.testing.assert_allclose(data[:, 1:7], ref.actuator_forces, rtol=1e-10, atol=1e-9)
    col = header.index("left_pru_front_hinge_Fz_world[N]")
    np.testing.assert_allclose(
        data[:, col],
        ref.reaction("pru_front_hinge").force_world[:, 2],
        rtol=1e-10,
        atol=1e-9,
    )


def test_member_axial_forces_balance_the_rod_statics():
    # Independent route at a static pose: a two-force-like rod check. The axial
    # force at the rod base minus the one at its top equals the rod's weight
    # component along the rod (the U joint and the hinge carry no moment about
    # the hinge axis, so the rod's axial equilibrium is exact).
    from ski_pin.machines.ski.members import member_axial_forces

    leg = problems.leg("left")
    pose = problems.poses("left", 1, seed=5)[0]
    res = leg.inverse_dynamics(pose)
    axial = member_axial_forces(res)
    data = leg.model.createData()
    pin.forwardKinematics(leg.model, data, res.state.q[0])
    for rod, top in (
        ("pru_front_rod", "pru_front_u_y"),
        ("pru_rear_rod", "pru_rear_u_y"),
    ):
        j = leg.joint_id(top)
        z_rod = data.oMi[leg.joint_id(rod.replace("rod", "hinge"))].rotation[:, 2]
        f_top_world = data.oMi[j].rotation @ res.reaction(top).joint[0, :3]
        weight_along = leg.params.body(rod).mass * leg.params.gravity * z_rod[2]
        # base pushes up by axial; the top joint takes f_top from the rod.
        assert axial[rod][0] == pytest.approx(
            f_top_world @ z_rod + weight_along, rel=1e-9
        )
    assert axial["cylinder"][0] == pytest.approx(res.actuator_forces[0, 1], rel=1e-12)


@pytest.mark.parametrize("integrator, order", [("euler", 1), ("midpoint", 2)])
def test_cheaper_integrators_converge_to_rk4_at_their_order(integrator, order):
    # Open loop over 0.1 s from the reference forces: the error against RK4
    # at the same step must fall by 2**order when the step halves.
    from ski_pin.engine.simulation import simulate

    leg = problems.leg("left")
    errors = []
    for rate in (1000.0, 2000.0, 4000.0):
        full = paper(0.01, rate)
        n = int(round(0.1 * rate)) + 1
        traj = Trajectory(full.time[:n], full.pose[:n], full.twist[:n], full.accel[:n])
        u = leg.inverse_dynamics(traj).actuator_forces
        st = leg.kinematic_state(traj.pose[0], traj.twist[0], traj.accel[0])
        runs = [
            simulate(leg, st.q[0], st.v[0], u, 1.0 / rate, n - 1, integrator=i)
            for i in ("rk4", integrator)
        ]
        errors.append(np.abs(runs[0].q[-1] - runs[1].q[-1]).max())
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert errors[0] > 1e-12  # the scheme is not RK4
    np.testing.assert_allclose(ratios, 2.0**order, rtol=0.2)


def test_simulate_rejects_an_unknown_integrator():
    leg = problems.leg("left")
    traj = paper(0.01, 1000.0)
    with pytest.raises(ValueError, match="unknown integrator 'verlet'"):
        leg.simulate(traj, integrator="verlet")


def test_machine_simulation_in_one_model_equals_each_legs_own():
    # The legs share only the fixed base: simulating the 12-DOF model must
    # give each leg's own simulation (same PD, same loads, same steps).
    from ski_pin.engine.simulation import tracking_controller

    sim = problems.machine()
    trajs, loads = [], []
    for side in ("left", "right"):
        full = carving(1000.0, side=side)
        t = Trajectory(full.time[:81], full.pose[:81], full.twist[:81], full.accel[:81])
        trajs.append(t)
        loads.append(carving_skier(t))
    both = sim.simulate(*trajs, loads=tuple(loads), kp=2e4, kd=300.0, one_model=True)
    legs = sim.simulate(*trajs, loads=tuple(loads), kp=2e4, kd=300.0)
    for leg, traj, load in zip(sim.legs, trajs, loads):
        ref = leg.inverse_dynamics(traj, load=load)
        own = leg.simulate(traj, tracking_controller(leg, ref, 2e4, 300.0), load=load)
        # The per-leg run tracks its reference: the actuated joints stay on the
        # inverse-kinematics path (the feed-forward forces do the work, the PD
        # only corrects: 0.1 mm / 1 mrad over these 80 ms).
        act = legs[leg.side].q[:, leg.actuated_q]
        assert np.abs(act - ref.state.actuators).max() < 1e-4
        mine = both[leg.side]
        assert mine.q.shape == own.q.shape
        np.testing.assert_allclose(mine.q, own.q, atol=1e-10)
        np.testing.assert_allclose(mine.actuator_forces, own.actuator_forces, atol=1e-6)
        assert mine.closure_error.max() < 1e-9
        moved = np.abs(mine.q[-1] - mine.q[0]).max()
        assert moved > 1e-3  # the comparison is between moving legs


def test_machine_simulation_rejects_mismatched_times():
    sim = problems.machine()
    left = paper(0.01, 1000.0)
    right = paper(0.01, 500.0, side="right")
    with pytest.raises(ValueError, match="same times"):
        sim.simulate(left, right)


def test_five_solver_iterations_give_the_motion_of_twenty():
    # The default proximal iteration count must not change the physics: the
    # carving motion under the skier load, RK4, against 20 iterations.
    from ski_pin.engine.simulation import tracking_controller

    leg = problems.leg("right")
    full = carving(1000.0, side="right")
    traj = Trajectory(
        full.time[:301], full.pose[:301], full.twist[:301], full.accel[:301]
    )
    load = carving_skier(traj)
    ctl = tracking_controller(leg, leg.inverse_dynamics(traj, load=load), 2e4, 300.0)
    runs = [leg.simulate(traj, ctl, load=load, solver_iterations=k) for k in (5, 20)]
    moved = np.abs(runs[1].q[-1] - runs[1].q[0]).max()
    assert moved > 1e-2
    np.testing.assert_allclose(runs[0].q, runs[1].q, atol=1e-12)
    np.testing.assert_allclose(runs[0].a, runs[1].a, atol=1e-8)
    with pytest.raises(ValueError, match="solver_iterations must be >= 1"):
        leg.simulate(traj, ctl, solver_iterations=0)
