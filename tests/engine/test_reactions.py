"""Joint and closure reactions: world axes from an independent placement."""

import numpy as np
import pinocchio as pin
import pytest

import problems
from ski_pin.engine.reactions import closure_forces
from ski_pin.machines.ski.motions import carving, carving_skier, paper

# Every test on both routes: the numpy reference is checked against physics.
pytestmark = pytest.mark.usefixtures("route")


def test_world_reactions_are_the_joint_reactions_rotated_by_each_joint():
    leg = problems.leg("left")
    traj = carving(40.0)  # 101 samples: the batch route
    res = leg.inverse_dynamics(traj, load=carving_skier(traj))
    data = leg.model.createData()
    for i in (0, 37, 100):
        pin.forwardKinematics(leg.model, data, res.state.q[i])
        for name in leg.joint_names:
            R = data.oMi[leg.joint_id(name)].rotation
            r = res.reaction(name)
            # world = blockdiag(R, R) joint: force and moment rotate alike
            # (the moment stays about the joint origin). A transposed R
            # would be off by up to 1 kN at these reactions.
            scale = 1e-9 * max(1.0, np.abs(r.joint[i]).max())
            np.testing.assert_allclose(
                r.world[i, :3], R @ r.joint[i, :3], rtol=0, atol=scale
            )
            np.testing.assert_allclose(
                r.world[i, 3:], R @ r.joint[i, 3:], rtol=0, atol=scale
            )
        for c in leg.closures:
            R = (data.oMi[c.parent_joint] * c.parent_placement).rotation
            r = res.reaction(c.name)
            np.testing.assert_allclose(
                r.world[i],
                np.concatenate([R @ r.joint[i, :3], R @ r.joint[i, 3:]]),
                rtol=0,
                atol=1e-9 * max(1.0, np.abs(r.joint[i]).max()),
            )


def test_per_sample_and_batch_routes_give_the_same_world_reactions():
    leg = problems.leg("right")
    traj = carving(40.0, side="right")
    load = carving_skier(traj)
    batch = leg.inverse_dynamics(traj, load=load)
    for i in (0, 50):
        one = leg.inverse_dynamics(
            traj.pose[i],
            traj.twist[i],
            traj.accel[i],
            load=type(load)(load.force_world[i], load.moment_world[i]),
        )
        for name in ("pru_front_hinge", "L2", "closure_rear_u"):
            np.testing.assert_allclose(
                one.reaction(name).world[0],
                batch.reaction(name).world[i],
                atol=1e-7,
            )


def test_reactions_satisfy_every_bodys_newton_euler_equation():
    leg = problems.leg("left")
    traj = carving(50.0)
    load = carving_skier(traj)
    res = leg.inverse_dynamics(traj, load=load)
    model, data = leg.model, leg.model.createData()
    g = np.array([0, 0, -leg.params.gravity])
    from ski_pin.engine.dynamics import end_effector_load

    f_load = end_effector_load(leg, leg.end_effector_frame, traj.pose, load)
    plate_joint = leg.frame(leg.end_effector_frame).parentJoint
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
