"""The two-leg ski simulator: ``left`` and ``right`` legs, and the one-model form."""

from __future__ import annotations

import json

import numpy as np

from ski_pin.dynamics import FULL, InverseDynamicsResult, Terms
from ski_pin.leg import Leg
from ski_pin.mechanism import Mechanism
from ski_pin.parameters import MechanismParameters
from ski_pin.trajectory import Load, Trajectory
from ski_pin.urdf import machine_spec, sidecar_text, urdf_text


class SkiSimulator:
    """The 12-DOF machine: two mirror-image legs on one fixed base.

    Parameters
    ----------
    params
        Parameters of the left leg (the right leg is its mirror image).

    Attributes
    ----------
    left, right : Leg
    """

    def __init__(self, params: MechanismParameters | None = None) -> None:
        self.params = MechanismParameters.default() if params is None else params
        self.left = Leg("left", self.params)
        self.right = Leg("right", self.params)
        self._combined: Mechanism | None = None

    @property
    def legs(self) -> tuple[Leg, Leg]:
        """``(left, right)``."""
        return (self.left, self.right)

    def combined(self) -> Mechanism:
        """Both legs as one model (``ski_simulator.urdf``), joints ``left_*`` etc."""
        if self._combined is None:
            spec = machine_spec(self.params)
            self._combined = Mechanism(
                urdf_text(spec),
                json.loads(sidecar_text(spec, spec.name)),
                gravity=self.params.gravity,
                source="ski simulator",
            )
        return self._combined

    def inverse_dynamics(
        self,
        left: Trajectory,
        right: Trajectory,
        loads: tuple[Load | None, Load | None] | None = None,
        terms: Terms = FULL,
    ) -> dict[str, InverseDynamicsResult]:
        """Both legs' inverse dynamics: ``{"left": ..., "right": ...}``.

        Parameters
        ----------
        left, right
            Each leg's ski-plate trajectory (world frame), e.g.
            ``Trajectory.paper(side="right")``.
        loads
            ``(left_load, right_load)``; ``None`` for no load.
        """
        loads = (None, None) if loads is None else loads
        return {
            leg.side: leg.inverse_dynamics(traj, load=load, terms=terms)
            for leg, traj, load in zip(self.legs, (left, right), loads)
        }

    def closed_configuration(self, pose_left, pose_right) -> "np.ndarray":
        """Configuration ``(30,)`` of :meth:`combined` for one pose per leg.

        Poses are world-frame ski-plate poses ``(6,)`` of each leg.
        """
        combined = self.combined()
        q = np.zeros(combined.model.nq)
        for leg, pose in ((self.left, pose_left), (self.right, pose_right)):
            q_leg = leg.closed_configuration(pose)
            for name in leg.joint_names:
                q[combined.q_index(f"{leg.side}_{name}")] = q_leg[leg.q_index(name)]
        return q
