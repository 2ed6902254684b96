"""'Measured' data from plants the identification is not told about.

For testing :mod:`ski_pin.identification` on data a different model made:
MuJoCo built from parameters ski_pin's model does not have (a payload on the
ski plate, a heavier yoke and carriage), its own inverse dynamics
(:func:`ski_pin.validation.mujoco.mujoco_inverse_dynamics`, its own model
writer), plus actuator friction and Gaussian force noise.
"""

from __future__ import annotations

from dataclasses import replace
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from ski_pin.engine.trajectory import Trajectory
from ski_pin.machines.ski.friction import Friction, friction_forces
from ski_pin.machines.ski.leg import Leg
from ski_pin.machines.ski.parameters import MechanismParameters
from ski_pin.validation.mujoco import build_mujoco_model, mujoco_inverse_dynamics

__all__ = ["PLANT_FRICTION", "plant_forces", "plant_parameters"]

#: The plant's drive friction: viscous, Coulomb, offset per actuator [SI].
PLANT_FRICTION: tuple[Friction, ...] = tuple(
    Friction(a, v, c, o)
    for a, (v, c, o) in zip(
        ("L1", "L2", "L3", "L4", "pitch", "steer"),
        ((200, 15, 3), (300, 20, -5), (200, 15, 2), (100, 10, 1), (2, 0.3, 0.05),
         (0.5, 0.05, 0.01)),
    )
)  # fmt: skip


def plant_parameters() -> MechanismParameters:
    """The default machine, heavier where the model is not told.

    A 5 kg payload on the ski plate, the yoke 30 % and the carriage 20 %
    heavier.
    """
    p = MechanismParameters.default()
    b = {x.name: x for x in p.bodies}
    b["ski_plate"] = replace(b["ski_plate"], mass=b["ski_plate"].mass + 5.0)
    b["pitch_yoke"] = replace(b["pitch_yoke"], mass=b["pitch_yoke"].mass * 1.3)
    b["carriage"] = replace(b["carriage"], mass=b["carriage"].mass * 1.2)
    return replace(p, bodies=tuple(b[x.name] for x in p.bodies))


@lru_cache(maxsize=2)
def _plant(side: str):
    params = plant_parameters()
    return Leg(side, params), build_mujoco_model(params, side)


def plant_forces(
    trajectory: Trajectory,
    noise: float = 0.005,
    friction: bool = True,
    seed: int = 1,
    side: str = "left",
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The plant's actuator forces on ``trajectory``: (noisy, clean) [N, N m].

    ``noise`` is the standard deviation as a fraction of each actuator's
    peak force.
    """
    leg, mj = _plant(side)
    st = leg.kinematic_state(trajectory)
    u = mujoco_inverse_dynamics(mj, trajectory, leg=leg, state=st).actuator_forces
    if friction:
        u = u + friction_forces(PLANT_FRICTION, st.actuator_velocities)
    rng = np.random.default_rng(seed)
    return u + noise * np.abs(u).max(axis=0) * rng.standard_normal(u.shape), u
