"""Joint and closure reactions: world axes from an independent placement."""

import numpy as np
import pinocchio as pin

import problems
from ski_pin.machines.ski.motions import carving, carving_skier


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
