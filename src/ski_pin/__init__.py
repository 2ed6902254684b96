"""ski_pin: kinematics, dynamics and compliance of closed-chain parallel mechanisms."""

from ski_pin.exceptions import (
    ConvergenceError,
    ParameterError,
    SingularConfigurationError,
    SkiPinError,
    StrokeLimitError,
    TrajectoryFormatError,
    UnreachablePoseError,
)
from ski_pin.leg import Leg
from ski_pin.machine import SkiSimulator
from ski_pin.mechanism import Mechanism
from ski_pin.parameters import ACTUATOR_NAMES, MechanismParameters
from ski_pin.stewart import StewartParameters, StewartPlatform
from ski_pin.trajectory import Load, Trajectory

__version__ = "0.1.0"

__all__ = [
    "ACTUATOR_NAMES",
    "ConvergenceError",
    "Leg",
    "Load",
    "Mechanism",
    "MechanismParameters",
    "ParameterError",
    "SingularConfigurationError",
    "SkiPinError",
    "SkiSimulator",
    "StewartParameters",
    "StewartPlatform",
    "StrokeLimitError",
    "Trajectory",
    "TrajectoryFormatError",
    "UnreachablePoseError",
    "__version__",
]
