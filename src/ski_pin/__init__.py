"""ski_pin: kinematics, dynamics and compliance of closed-chain parallel mechanisms."""

from ski_pin.engine.backend import kernel_info
from ski_pin.engine.mechanism import Mechanism
from ski_pin.engine.trajectory import Load, Trajectory
from ski_pin.exceptions import (
    ClosureFileError,
    ConvergenceError,
    InputError,
    ParameterError,
    SimulationDivergedError,
    SingularConfigurationError,
    SkiPinError,
    StrokeLimitError,
    TrajectoryFormatError,
    UnknownNameError,
    UnreachablePoseError,
)
from ski_pin.machines.ski.leg import Leg
from ski_pin.machines.ski.machine import SkiSimulator
from ski_pin.machines.ski.motions import carving, carving_skier, paper
from ski_pin.machines.ski.parameters import ACTUATOR_NAMES, MechanismParameters
from ski_pin.machines.stewart.platform import StewartParameters, StewartPlatform

__version__ = "0.2.0"

__all__ = [
    "ACTUATOR_NAMES",
    "ClosureFileError",
    "ConvergenceError",
    "InputError",
    "Leg",
    "Load",
    "Mechanism",
    "MechanismParameters",
    "ParameterError",
    "SimulationDivergedError",
    "SingularConfigurationError",
    "SkiPinError",
    "SkiSimulator",
    "StewartParameters",
    "StewartPlatform",
    "StrokeLimitError",
    "Trajectory",
    "TrajectoryFormatError",
    "UnknownNameError",
    "UnreachablePoseError",
    "__version__",
    "carving",
    "carving_skier",
    "kernel_info",
    "paper",
]
