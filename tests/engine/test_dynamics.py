import numpy as np
import pinocchio as pin
import pytest

import problems
from ski_pin import Leg, Load
from ski_pin.engine.trajectory import end_effector_velocity, euler_rate_matrix
from ski_pin.machines.ski.motions import carving, carving_skier, paper
from ski_pin.validation.metrics import ABLATIONS, ablation_study

# Every test on both routes: the numpy reference is checked against physics.
pytestmark = pytest.mark.usefixtures("route")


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
    p_load = 0.0 if load is None else load.power(end_effector_velocity(traj))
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
            fid = comb.frame_id(f"{leg.side}_{leg.end_effector_frame}")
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
        # base pushes up by -axial (tension positive); the top joint takes
        # f_top from the rod.
        assert -axial[rod][0] == pytest.approx(
            f_top_world @ z_rod + weight_along, rel=1e-9
        )
    assert -axial["cylinder"][0] == pytest.approx(res.actuator_forces[0, 1], rel=1e-12)
