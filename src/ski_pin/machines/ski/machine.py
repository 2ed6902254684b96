"""The two-leg ski simulator: ``left`` and ``right`` legs, and the one-model form."""

from __future__ import annotations

import json

import numpy as np

from ski_pin.engine.description import sidecar_text, urdf_text
from ski_pin.engine.dynamics import FULL, InverseDynamicsResult, Terms
from ski_pin.engine.mechanism import Mechanism
from ski_pin.engine.simulation import (
    SimulationResult,
    held_load,
    simulate,
    tracking_controller,
    tracking_controller_from,
)
from ski_pin.engine.trajectory import Load, Trajectory
from ski_pin.exceptions import InputError
from ski_pin.machines.ski.description import machine_spec
from ski_pin.machines.ski.leg import Leg
from ski_pin.machines.ski.parameters import MechanismParameters

__all__ = ["SkiSimulator"]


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

    def realtime(self):
        """The 12-DOF real-time inverse dynamics (:mod:`ski_pin.engine.realtime`).

        ``rt.inverse_dynamics(pose, twist, accel)`` takes ``(2, 6)`` rows
        (left, right) and returns the ``(2, 6)`` actuator forces [N, N m];
        ``rt.reactions (2, n, 6)`` world wrenches, ``rt.multipliers (2, 12)``.
        """
        from ski_pin.engine.realtime import realtime

        return realtime(self.legs, squeeze=False)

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
            ``ski_pin.machines.ski.motions.paper(side="right")``.
        loads
            ``(left_load, right_load)``; ``None`` for no load.
        """
        loads = (None, None) if loads is None else loads
        return {
            leg.side: leg.inverse_dynamics(traj, load=load, terms=terms)
            for leg, traj, load in zip(self.legs, (left, right), loads)
        }

    def simulate(
        self,
        left: Trajectory,
        right: Trajectory,
        loads: tuple[Load | None, Load | None] | None = None,
        *,
        kp: float = 2000.0,
        kd: float = 100.0,
        one_model: bool = False,
        **options,
    ) -> dict[str, SimulationResult]:
        """Forward-simulate the whole machine.

        Each leg tracks its trajectory with its inverse-dynamics forces plus
        a PD on its actuators (``kp`` [N/m or N m/rad], ``kd`` [N s/m or
        N m s/rad]; zero gains replay the forces open loop), from the
        trajectories' first states. The legs share only the fixed base, so by
        default each is integrated on its own model; ``one_model=True``
        integrates the 12-DOF model (:meth:`combined`) instead: the same
        motion, but slower (one constrained solve on 30 joints costs more
        than two on 15).

        Parameters
        ----------
        left, right
            Ski-plate trajectories on the same evenly spaced times, which give
            the step.
        loads
            ``(left_load, right_load)`` on the plates (held within a step).
        **options
            Passed to :func:`ski_pin.engine.simulation.simulate` (``integrator``,
            Baumgarte gains, ``mu``, ``progress``).

        Returns
        -------
        ``{"left": ..., "right": ...}``, each leg's columns of the run.
        """
        if left.time.shape != right.time.shape or not np.allclose(
            left.time, right.time, rtol=0, atol=1e-12
        ):
            raise InputError("the left and right trajectories need the same times")
        dt = np.diff(left.time)
        if dt.size == 0 or not np.allclose(dt, dt[0], rtol=1e-9, atol=0):
            raise InputError("simulate needs evenly spaced trajectory samples")
        loads = (None, None) if loads is None else loads
        refs = self.inverse_dynamics(left, right, loads)
        if not one_model:
            return {
                leg.side: leg.simulate(
                    traj,
                    tracking_controller(leg, refs[leg.side], kp, kd),
                    load=load,
                    **options,
                )
                for leg, traj, load in zip(self.legs, (left, right), loads)
            }
        comb = self.combined()
        q0, v0 = np.zeros(comb.model.nq), np.zeros(comb.model.nv)
        frame_loads = {}
        for leg, traj, load in zip(self.legs, (left, right), loads):
            st = refs[leg.side].state
            for name in leg.joint_names:
                q0[comb.q_index(f"{leg.side}_{name}")] = st.q[0, leg.q_index(name)]
                v0[comb.v_index(f"{leg.side}_{name}")] = st.v[0, leg.v_index(name)]
            if load is not None:
                frame_loads[f"{leg.side}_{leg.end_effector_frame}"] = held_load(
                    load, traj
                )
        ctl = tracking_controller_from(
            comb,
            left.time,
            np.hstack([refs[s].actuator_forces for s in ("left", "right")]),
            np.hstack([refs[s].state.actuators for s in ("left", "right")]),
            np.hstack([refs[s].state.actuator_velocities for s in ("left", "right")]),
            kp,
            kd,
        )
        run = simulate(
            comb,
            q0,
            v0,
            ctl,
            float(dt[0]),
            len(left) - 1,
            frame_loads=frame_loads,
            t0=float(left.time[0]),
            **options,
        )
        out = {}
        na = len(self.left.actuated_joints)
        for k, leg in enumerate(self.legs):
            qi = [comb.q_index(f"{leg.side}_{n}") for n in leg.joint_names]
            vi = [comb.v_index(f"{leg.side}_{n}") for n in leg.joint_names]
            q = run.q[:, qi]
            out[leg.side] = SimulationResult(
                run.time,
                q,
                run.v[:, vi],
                run.a[:, vi],
                run.actuator_forces[:, k * na : (k + 1) * na],
                _leg_closure_errors(leg, q),
            )
        return out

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


def _leg_closure_errors(leg: Leg, q: np.ndarray) -> np.ndarray:
    from ski_pin.engine.simulation import closure_errors

    return closure_errors(leg, q)
