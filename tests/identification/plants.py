"""'Measured' data from plants the identification was not told about.

The plant is MuJoCo built from parameters ski_pin's model does not have
(a payload on the ski plate, a heavier yoke and carriage), its own inverse
dynamics (``ski_pin.validation.mujoco``, its own model writer), plus
actuator friction and Gaussian force noise.
"""

from dataclasses import replace
from functools import lru_cache

import numpy as np

from ski_pin import Leg
from ski_pin.identification.excitation import excitation
from ski_pin.identification.identify import friction_columns
from ski_pin.machines.ski.parameters import MechanismParameters
from ski_pin.validation.mujoco import build_mujoco_model, mujoco_inverse_dynamics

#: Plant friction per actuator: viscous, Coulomb, offset [SI].
FRICTION = np.array(
    [[200, 15, 3], [300, 20, -5], [200, 15, 2], [100, 10, 1], [2, 0.3, 0.05],
     [0.5, 0.05, 0.01]], dtype=float,
)  # fmt: skip


def plant_parameters() -> MechanismParameters:
    p = MechanismParameters.default()
    b = {x.name: x for x in p.bodies}
    b["ski_plate"] = replace(b["ski_plate"], mass=b["ski_plate"].mass + 5.0)
    b["pitch_yoke"] = replace(b["pitch_yoke"], mass=b["pitch_yoke"].mass * 1.3)
    b["carriage"] = replace(b["carriage"], mass=b["carriage"].mass * 1.2)
    return replace(p, bodies=tuple(b[x.name] for x in p.bodies))


@lru_cache(maxsize=None)
def plant():
    params = plant_parameters()
    return Leg("left", params), build_mujoco_model(params, "left")


def measure(traj, noise=0.005, friction=True, seed=1):
    """The plant's actuator forces on ``traj`` [N, N m]: (noisy, clean)."""
    leg, mj = plant()
    st = leg.kinematic_state(traj)
    u = mujoco_inverse_dynamics(mj, traj, leg=leg, state=st).actuator_forces
    if friction:
        u = u + friction_columns(st.actuator_velocities) @ FRICTION.ravel()
    rng = np.random.default_rng(seed)
    return u + noise * np.abs(u).max(axis=0) * rng.standard_normal(u.shape), u


@lru_cache(maxsize=None)
def excitation_motion(duration=12.0):
    return excitation(Leg("left"), duration=duration, evaluations=40, seed=0)
