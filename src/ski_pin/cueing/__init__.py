"""Motion cueing: classical washout, felt motion and fidelity.

The names below were ``ski_pin.cueing``'s before it became a package, and
stay importable from here.
"""

from ski_pin.cueing.fidelity import Fidelity, felt_motion, fidelity
from ski_pin.cueing.washout import (
    CueResult,
    SimulatedMotion,
    WashoutParameters,
    cue,
    rotational_washout,
    tilt_coordination,
    translational_washout,
    washout_from_toml,
)
from ski_pin.viz.plots import cue_plot

__all__ = [
    "CueResult",
    "Fidelity",
    "SimulatedMotion",
    "WashoutParameters",
    "cue",
    "cue_plot",
    "felt_motion",
    "fidelity",
    "rotational_washout",
    "tilt_coordination",
    "translational_washout",
    "washout_from_toml",
]
