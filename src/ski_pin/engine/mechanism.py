"""The mechanism: a closed chain with its kinematic and dynamic queries.

:class:`Mechanism` is the public face of the engine for any machine given
by a URDF tree and its closure sidecar: numeric inverse and forward
kinematics, the closed-loop kinematic state, inverse dynamics with every
joint's reaction (rigid or compliant split), and forward simulation. A
machine subclasses it to add what it knows about itself (a closed-form IK,
say); the engine never asks which machine it has.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ski_pin.engine import assembly, driving, freedoms, sources
from ski_pin.engine import kinematics as kin
from ski_pin.engine.compliance import compliant_inverse_dynamics, geometric_iteration
from ski_pin.engine.dynamics import (
    FULL,
    InverseDynamicsResult,
    Terms,
    check_balance,
    inverse_dynamics,
)
from ski_pin.engine.idle import check_route
from ski_pin.engine.kinematics import (
    BodyKinematics,
    KinematicState,
    body_kinematics,
    solve_state,
)
from ski_pin.engine.model import ChainModel
from ski_pin.engine.simulation import (
    ActuatorInput,
    SimulationResult,
    check_even_steps,
    held_load,
    simulate,
)
from ski_pin.engine.task import as_task
from ski_pin.engine.trajectory import (
    Load,
    Trajectory,
    end_effector_targets,
)
from ski_pin.exceptions import ConvergenceError, InputError, SingularConfigurationError

__all__ = ["Mechanism", "read_description", "read_sidecar"]

read_description = sources.read_description
read_sidecar = sources.read_sidecar


class Mechanism(ChainModel):
    """A closed chain with its queries (constructor: see :class:`ChainModel`).

    It implements every hook of :class:`~ski_pin.engine.hooks.MachineHooks`
    with the generic default (numeric IK and FK, no transmission angles); a
    machine subclass overrides what it knows better.
    """

    # ------------------------------------------------------------ construction
    #: Load from a URDF and its ``.closures.json`` (:func:`sources.from_files`).
    from_files = classmethod(sources.from_files)
    #: Any closed chain: a URDF and a sidecar or robot.yaml (``sources.from_urdf``).
    from_urdf = classmethod(sources.from_urdf)
    #: A closed chain from MJCF (:func:`sources.from_mjcf`).
    from_mjcf = classmethod(sources.from_mjcf)

    # ------------------------------------------------------------- assembly
    #: Close the loops with the actuators held (:func:`assembly.close_loops`).
    close_loops = assembly.close_loops
    #: Numeric inverse kinematics of one pose (:func:`assembly.solve_pose`).
    solve_pose = assembly.solve_pose
    #: Mobility and its idle and passive freedoms at ``q`` (:func:`freedoms.mobility`).
    mobility = freedoms.mobility
    #: Close the loops from anywhere, several starts (:func:`assembly.assemble`).
    assemble = assembly.assemble

    def closed_configuration(
        self, poses: ArrayLike, times=None, check_limits: bool = True
    ) -> NDArray[np.float64]:
        """Closed configurations of poses, by :meth:`solve_pose` with continuation.

        Each sample starts from the previous solution, the first from
        :attr:`q_guess` (set it to an assembled configuration near the first
        pose; default: the neutral configuration). Returns ``(nq,)`` for a
        pose, ``(N, nq)`` for a batch. ``check_limits`` checks the actuated
        joints against the model's position limits. A task's positions:
        :func:`ski_pin.engine.driving.closed_configuration`.
        """
        return driving.closed_configuration(self, poses, times, check_limits)

    def inverse_kinematics(
        self, poses: ArrayLike, times=None, check_limits: bool = True
    ) -> NDArray[np.float64]:
        """Actuator coordinates of poses (numeric route; the Leg has a closed form)."""
        q = np.atleast_2d(self.closed_configuration(poses, times, check_limits))
        act = q[:, self.actuated_q]
        return act[0] if np.ndim(poses) == 1 else act

    def forward_kinematics(
        self, actuators: ArrayLike, q_guess: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """End-effector pose for actuator coordinates, by Newton on the closures.

        Starts from ``q_guess`` (default :attr:`q_guess`, else neutral): the
        assembly mode found is the one nearest the guess. Where Newton fails
        (an idle freedom, a far guess) :meth:`assemble` closes the loops.
        """
        guess = q_guess if q_guess is not None else self.q_guess
        q0 = self.neutral() if guess is None else np.asarray(guess, dtype=float)
        act = np.asarray(actuators, dtype=float)
        try:
            q = self.close_loops(q0, act)
        except (SingularConfigurationError, ConvergenceError):
            q = self.assemble(q0, act).q
        return self.end_effector_pose(q)

    #: Closed-loop state from actuator trajectories (``driving.state_from_actuators``).
    state_from_actuators = driving.state_from_actuators
    #: Closed-loop state driven by named joints (:func:`driving.state_from_joints`).
    state_from_joints = driving.state_from_joints

    def state_inverse_dynamics(
        self, state: KinematicState, terms: Terms = FULL
    ) -> InverseDynamicsResult:
        """Inverse dynamics at a given kinematic state (no external load)."""
        return self.inverse_dynamics(state, terms=terms)

    def joint_inverse_dynamics(
        self, q: ArrayLike, v: ArrayLike, a: ArrayLike, terms: Terms = FULL
    ) -> InverseDynamicsResult:
        """Inverse dynamics from joint trajectories ``(N, nv)`` (no pose needed).

        For trees (no closures) with every joint actuated this is RNEA.
        """
        state = kin.joint_state(self, q, v, a)
        return self.state_inverse_dynamics(state, terms)

    # ------------------------------------------------------------ kinematics
    def kinematic_state(
        self,
        pose: ArrayLike | Trajectory,
        twist: ArrayLike | None = None,
        accel: ArrayLike | None = None,
        task: str | None = None,
    ) -> KinematicState:
        """Joint positions, velocities and accelerations of the whole tree.

        Parameters
        ----------
        pose
            ``(6,)`` or ``(N, 6)`` end-effector pose, or a :class:`Trajectory`
            (then ``twist`` and ``accel`` come from it); with a ``task``,
            ``(N, k)`` of its k components.
        twist, accel
            First and second time derivatives of the pose vector
            [m/s, rad/s; m/s^2, rad/s^2] (or of the task's components); zero
            if omitted.
        task
            ``None`` for the whole pose, or the prescribed components
            (``"xy"``, ``"xyz"``, ``"xyz+yaw"``: :mod:`ski_pin.engine.task`).

        Returns
        -------
        KinematicState with ``J v = 0`` and ``J a + Jdot v = 0``.
        """
        return driving.kinematic_state(self, pose, twist, accel, task)

    def body_kinematics(
        self,
        pose: ArrayLike | Trajectory | KinematicState,
        twist: ArrayLike | None = None,
        accel: ArrayLike | None = None,
    ) -> dict[str, BodyKinematics]:
        """World-frame CoM velocity and acceleration of every body, by name.

        Accepts the same inputs as :meth:`kinematic_state`, or its result.
        """
        state = (
            pose
            if isinstance(pose, KinematicState)
            else self.kinematic_state(pose, twist, accel)
        )
        return body_kinematics(self, state)

    # -------------------------------------------------------------- dynamics
    def inverse_dynamics(
        self,
        trajectory: Trajectory | KinematicState | ArrayLike,
        twist: ArrayLike | None = None,
        accel: ArrayLike | None = None,
        load: Load | None = None,
        terms: Terms = FULL,
        reaction_split: str = "min_norm",
        geometric_correction: bool = False,
        task: str | None = None,
        least_squares: bool = False,
    ) -> InverseDynamicsResult:
        """Actuator forces and every joint's reaction wrench.

        Parameters
        ----------
        trajectory
            A :class:`Trajectory`; a pose ``(6,)``/``(N, 6)`` with ``twist``
            and ``accel`` (zero if omitted); a task's components ``(N, k)``
            with their derivatives (``task``); or a :class:`KinematicState`
            (from :meth:`state_from_actuators`, :meth:`state_from_joints` ...).
        load
            External load on the end-effector frame, or ``None``.
        terms
            Terms of the model to keep (see :class:`ski_pin.engine.dynamics.Terms`).
        reaction_split
            ``"min_norm"`` (rigid model: minimum-norm closure multipliers) or
            ``"compliant"`` (the compatible split of the elastic bars, with
            member forces, deformations and the end-effector deflection; see
            :mod:`ski_pin.engine.compliance`).
        geometric_correction
            With ``"compliant"``: re-solve at the deflected end-effector pose until
            the forces change by less than 1e-9 (the seed's Fig. 10).
        task
            The prescribed components of the end effector's motion (``"xy"``,
            ``"xyz+yaw"``: :mod:`ski_pin.engine.task`), ``None`` for the pose.
        least_squares
            Return the least-squares forces (``equation_residual`` says how far
            they are from balancing) where the motion asks for forces along
            freedoms no actuator drives; by default that raises
            :class:`~ski_pin.exceptions.UnderactuatedError` naming them.

        Returns an InverseDynamicsResult (forces [N, N m], reactions by name);
        its rigid part runs on the compiled kernel where available.
        """
        _check_split(self, reaction_split, geometric_correction)
        compliant = reaction_split == "compliant"
        partial = task is not None and not as_task(task).full
        if isinstance(trajectory, KinematicState) or partial:
            if geometric_correction:
                raise InputError(
                    "geometric_correction re-solves at deflected poses, so it "
                    "needs a whole-pose trajectory, not a state or a task"
                )
            if isinstance(trajectory, KinematicState):
                if twist is not None or accel is not None:
                    raise InputError("pass either a KinematicState or pose arrays")
                state = trajectory
            else:
                state = self.kinematic_state(trajectory, twist, accel, task)
            out = _from_state(self, state, load, terms, compliant)
        else:
            traj = driving.as_trajectory(trajectory, twist, accel)
            times = traj.time if isinstance(trajectory, Trajectory) else None
            _, rigid, comp = _solve(self, traj, times, load, terms, compliant)
            out = comp if compliant else rigid
            if geometric_correction:
                out = geometric_iteration(
                    lambda moved: _solve(self, moved, times, load, terms, True)[2],
                    traj,
                    comp,
                )
        if not least_squares:
            check_balance(self, out, terms)
        return out

    def realtime(self, terms: Terms = FULL):
        """Real-time inverse dynamics, ``rt.inverse_dynamics(pose, twist, accel)``."""
        from ski_pin.engine.realtime import realtime

        return realtime([self], True, terms)

    def simulate(
        self,
        trajectory: Trajectory,
        actuator_input: ActuatorInput | NDArray[np.float64] | None = None,
        load: Load | None = None,
        **options,
    ) -> SimulationResult:
        """Forward-simulate from the trajectory's first state.

        Parameters
        ----------
        trajectory
            Gives the initial state and the step: its samples must be evenly
            spaced; the simulation runs over its whole duration.
        actuator_input
            ``(N, n_act)`` force schedule, a callable ``u(t, q, v)``, or ``None``
            for the trajectory's own inverse-dynamics forces (open loop).
        load
            Load on the end effector, sampled at the trajectory's times (held within
            a step).
        **options
            Passed to :func:`ski_pin.engine.simulation.simulate` (Baumgarte gains,
            ``mu``, ``integrator``, ``progress``).
        """
        dt = check_even_steps(trajectory)
        state0 = self.kinematic_state(
            trajectory.pose[0], trajectory.twist[0], trajectory.accel[0]
        )
        check_route(self, state0.q[0])
        if actuator_input is None:
            actuator_input = self.inverse_dynamics(
                trajectory, load=load
            ).actuator_forces
        return simulate(
            self,
            state0.q[0],
            state0.v[0],
            actuator_input,
            dt,
            len(trajectory) - 1,
            end_effector_frame=self.end_effector_frame,
            load_fn=None if load is None else held_load(load, trajectory),
            t0=float(trajectory.time[0]),
            **options,
        )

    def transmission(
        self, pose: NDArray[np.float64], q: NDArray[np.float64]
    ) -> tuple[dict[str, float], str] | None:
        """The machine's transmission angles at a closed configuration.

        Returns ``({name: angle [rad]}, reason)``, with a non-empty ``reason``
        when an angle is near singular, or ``None`` (the default) for a machine
        that reports none. Used by :func:`ski_pin.engine.structure.conditioning`.
        """
        return None


def _from_state(
    mech: Mechanism, state: KinematicState, load, terms, compliant: bool
) -> InverseDynamicsResult:
    """Inverse dynamics at a state (numpy route), rigid or compliant split.

    The end effector's poses are computed only where they are used: to turn
    a load, and by the compliant split.
    """
    poses = np.zeros((state.q.shape[0], 6))
    if mech.end_effector_frames:
        frame = mech.end_effector_frame
        if load is not None or compliant:
            poses = np.array([mech.end_effector_pose(q) for q in state.q])
    elif load is not None:
        raise InputError(
            f"{mech.source}: a load needs an end-effector frame, and the "
            "description names none"
        )
    else:
        frame = "universe"
    rigid = inverse_dynamics(mech, state, frame, poses, load, terms)
    if not compliant:
        return rigid
    return compliant_inverse_dynamics(mech, state, poses, load, terms, rigid=rigid)


def _solve(mech: Mechanism, traj: Trajectory, times, load, terms, compliant: bool):
    """The kinematic state, the rigid result and the compliant one.

    The compliant one (the compatible split) only with ``compliant``, else
    ``None``; on the kernel where it runs, else on numpy.
    """
    from ski_pin.engine import kernel

    q = np.atleast_2d(mech.closed_configuration(traj.pose, times))
    check_route(mech, q[0])
    if mech.chain_data.compiled:
        return kernel.inverse_dynamics(mech, q, traj, load, terms, times, compliant)
    vel, acc = end_effector_targets(traj.pose, traj.twist, traj.accel)
    state = solve_state(mech, q, mech.end_effector_frame, vel, acc, times)
    rigid = inverse_dynamics(
        mech, state, mech.end_effector_frame, traj.pose, load, terms
    )
    if not compliant:
        return state, rigid, None
    comp = compliant_inverse_dynamics(mech, state, traj.pose, load, terms, rigid=rigid)
    return state, rigid, comp


def _check_split(
    mech: Mechanism, reaction_split: str, geometric_correction: bool
) -> None:
    """Refuse an unknown split, or a compliant one without members."""
    if reaction_split not in ("min_norm", "compliant"):
        raise InputError(
            f"unknown reaction_split {reaction_split!r}; expected "
            "'min_norm' or 'compliant'"
        )
    if geometric_correction and reaction_split != "compliant":
        raise InputError("geometric_correction needs reaction_split='compliant'")
    if reaction_split == "compliant" and not mech.members:
        raise InputError(
            f"{mech.source}: the compliant split needs elastic members, and "
            "this mechanism's description declares none (see the sidecar's "
            "'members' in docs/formats.md)"
        )
