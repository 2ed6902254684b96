"""Shared fixtures of the identification tests (the plant is in the package)."""

from functools import lru_cache

import numpy as np

from ski_pin import Leg
from ski_pin.identification.excitation import excitation
from ski_pin.validation.plants import PLANT_FRICTION, plant_forces

#: The plant's friction as rows (viscous, Coulomb, offset) per actuator.
FRICTION = np.array([[f.viscous, f.coulomb, f.offset] for f in PLANT_FRICTION])


def measure(traj, noise=0.005, friction=True, seed=1):
    return plant_forces(traj, noise, friction, seed)


@lru_cache(maxsize=None)
def excitation_motion(duration=12.0):
    return excitation(Leg("left"), duration=duration, evaluations=40, seed=0)
