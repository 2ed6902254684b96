"""A scripted check of any closed-chain description (``ski-pin check``).

Loads a description (URDF with a sidecar or a ``robot.yaml``, or MJCF),
assembles it from the neutral configuration, classifies its freedoms, and
swings every motor about the assembled configuration. Its inverse dynamics
along that motion is then checked against Pinocchio's own
``constraintDynamics`` run forward with those forces, and against MuJoCo's
projected inverse dynamics of the model built from the mechanism. Agreement
checks the equations, not the description.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ski_pin.engine.mechanism import Mechanism
from ski_pin.engine.simulation import ConstraintForward
from ski_pin.exceptions import InputError
from ski_pin.validation.mujoco_generic import projected_actuator_forces

__all__ = [
    "DescriptionCheck",
    "check_description",
    "load_description",
    "motor_sweep",
    "name_of",
]


def name_of(path: str | Path) -> str:
    """A description's short name: its stem, or its folder's for ``robot.urdf``."""
    path = Path(path)
    return path.parent.name if path.stem == "robot" else path.stem


def load_description(
    path: str | Path,
    closures: str | Path | None = None,
    end_effector: str | None = None,
) -> Mechanism:
    """A mechanism from ``path``: MJCF (``.xml``) or URDF with its closures.

    For a URDF without ``closures``: ``NAME.closures.json`` beside it, else
    ``robot.yaml`` beside it.
    """
    path = Path(path)
    if path.suffix.lower() in (".xml", ".mjcf"):
        if closures is not None:
            raise InputError(f"{path}: an MJCF holds its closures; drop --closures")
        return Mechanism.from_mjcf(path, end_effector)
    if closures is None:
        for candidate in (
            path.with_suffix(".closures.json"),
            path.parent / "robot.yaml",
        ):
            if candidate.exists():
                closures = candidate
                break
        else:
            raise InputError(
                f"{path}: no closures given and neither {path.stem}.closures.json "
                "nor robot.yaml beside it; pass --closures FILE"
            )
    return Mechanism.from_urdf(str(path), closures, end_effector=end_effector)


@dataclass(frozen=True)
class DescriptionCheck:
    """What ``ski-pin check`` measured (every figure SI).

    Attributes
    ----------
    source
        The description's file.
    assembly_start, assembly_residual, assembly_iterations
        Which start closed the loops, the closure residual [m, rad] and the
        iterations.
    dof, redundant, actuated, idle, underactuated
        The freedoms at the assembled configuration.
    actuators, units, peak_forces
        Actuator names, their units and the peak |force| over the motion.
    equation_residual
        Largest residual of the actuation equation [N, N m].
    forward_error
        Largest |a - a_forward| of the actuated coordinates over their peak
        acceleration (Pinocchio's constraintDynamics with the forces).
    mujoco_error
        Largest actuator-force difference to MuJoCo's projected inverse
        dynamics over the peak force, or ``None`` when not run.
    """

    source: str
    assembly_start: str
    assembly_residual: float
    assembly_iterations: int
    dof: int
    redundant: int
    actuated: int
    idle: int
    underactuated: int
    actuators: tuple[str, ...]
    units: tuple[str, ...]
    peak_forces: tuple[float, ...]
    equation_residual: float
    forward_error: float
    mujoco_error: float | None

    def to_json(self) -> dict[str, Any]:
        """The figures as a JSON-ready mapping."""
        return asdict(self)

    def lines(self) -> list[str]:
        """The summary ``ski-pin check`` prints."""
        forces = ", ".join(
            f"{n} {f:.4g} {u.replace('*', '·')}"
            for n, u, f in zip(self.actuators, self.units, self.peak_forces)
        )
        mj = (
            "not run"
            if self.mujoco_error is None
            else f"{self.mujoco_error:.2e} of the peak force"
        )
        return [
            f"{self.source}: assembled from {self.assembly_start} in "
            f"{self.assembly_iterations} iterations, closure residual "
            f"{self.assembly_residual:.2e}",
            f"freedoms: dof {self.dof}, redundant closure rows {self.redundant}, "
            f"actuated {self.actuated}, idle {self.idle}, underactuated "
            f"{self.underactuated}",
            f"peak actuator forces over the motor sweep: {forces}",
            f"actuation equation residual {self.equation_residual:.2e}; "
            f"Pinocchio forward dynamics {self.forward_error:.2e} of the peak "
            f"acceleration; MuJoCo {mj}",
        ]


def motor_sweep(mech: Mechanism, q0, amplitude: float, duration: float, rate: float):
    """Every motor swings ``amplitude`` about ``q0`` at 1 Hz, phases apart."""
    n = max(2, int(round(duration * rate)) + 1)
    t = np.linspace(0.0, duration, n)
    w = 2 * np.pi
    arg = w * t[:, None] + np.arange(len(mech.actuated_joints))
    return t, (
        q0[mech.actuated_q] + amplitude * np.sin(arg),
        amplitude * w * np.cos(arg),
        -amplitude * w * w * np.sin(arg),
    )


def check_description(
    mech: Mechanism,
    amplitude: float = 0.1,
    duration: float = 1.0,
    rate: float = 100.0,
    mujoco: bool = True,
):
    """Run the check; returns ``(DescriptionCheck, state, result)``."""
    if not mech.actuated_joints:
        raise InputError(f"{mech.source}: no actuated joints to swing")
    for name, value in (("amplitude", amplitude), ("duration", duration)):
        if not (np.isfinite(value) and value > 0):
            raise InputError(f"{name} must be a finite number > 0, got {value}")
    if amplitude > 1.0:
        raise InputError(
            f"amplitude {amplitude} rad (or m) is more than 1: degrees for radians? "
            "give it in radians (or metres)"
        )
    assembled = mech.assemble()
    q0 = assembled.q
    r = mech.mobility(q0)
    t, drive = motor_sweep(mech, q0, amplitude, duration, rate)
    positions, rates, accels = drive
    state = mech.state_from_actuators(positions, rates, accels, q0, t)
    res = mech.inverse_dynamics(state)
    forward = ConstraintForward(mech)
    act = mech.actuated_v
    peak_a = max(float(np.abs(state.a[:, act]).max()), 1e-300)
    worst = max(
        float(np.abs(forward(q, v, u)[act] - a[act]).max()) / peak_a
        for q, v, a, u in zip(state.q, state.v, state.a, res.actuator_forces)
    )
    mj = None
    if mujoco:
        theirs = projected_actuator_forces(mech, state)
        peak = max(float(np.abs(res.actuator_forces).max()), 1e-300)
        mj = float(np.abs(theirs - res.actuator_forces).max()) / peak
    check = DescriptionCheck(
        mech.source, assembled.start, float(assembled.residual),
        int(assembled.iterations), r.dof, r.redundant, r.actuated, r.idle,
        r.underactuated, tuple(mech.actuator_names), tuple(mech.actuator_units),
        tuple(float(x) for x in np.abs(res.actuator_forces).max(axis=0)),
        float(res.equation_residual.max()), worst, mj,
    )  # fmt: skip
    return check, state, res
