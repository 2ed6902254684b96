"""What a design study measures on one design of the ski leg.

Each metric has a unit in its name. They come in three groups, timed apart
(the ``seconds_*`` columns; a design's legs and motions are built once, by
the first group that needs them), and a design computes only the groups its
metrics need:

workspace
    ``coverage`` (fraction of a grid over the required pose box that is
    reachable within the strokes), ``worst_condition`` (the largest condition
    number of the scaled actuation Jacobian over the reachable box points).
dynamics
    Over the given motions, both legs, with their loads: ``peak_force_N``
    (linear actuators L1-L4), ``peak_torque_Nm`` (pitch, steer),
    ``peak_speed_m_per_s``, ``peak_rate_rad_per_s``, ``peak_power_W`` and,
    where the parameters give ratings, ``rating_margin`` (the smallest rated
    / peak ratio over force, speed and power; >= 1 is within).
compliance
    At the self-check pose (gravity off): ``compliance_max_um_per_N`` (the
    largest eigenvalue of the translational block), ``first_frequency_hz``
    (the plate on its elastic bars); over the first loaded motion:
    ``peak_deflection_mm`` and ``peak_rotation_mrad`` (gravity and load).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Mapping, Union

import numpy as np

from ski_pin.engine.structure import conditioning
from ski_pin.exceptions import InputError
from ski_pin.machines.ski.leg import Leg
from ski_pin.machines.ski.parameters import MechanismParameters
from ski_pin.machines.ski.workspace import POSE_AXES

__all__ = [
    "Evaluation",
    "METRIC_GROUPS",
    "MOTIONS",
    "SELF_CHECK_POSE",
    "box_poses",
    "evaluate",
]

#: Metric -> the group that computes it.
METRIC_GROUPS: dict[str, str] = {
    "coverage": "workspace",
    "worst_condition": "workspace",
    "peak_force_N": "dynamics",
    "peak_torque_Nm": "dynamics",
    "peak_speed_m_per_s": "dynamics",
    "peak_rate_rad_per_s": "dynamics",
    "peak_power_W": "dynamics",
    "rating_margin": "dynamics",
    "compliance_max_um_per_N": "compliance",
    "first_frequency_hz": "compliance",
    "peak_deflection_mm": "compliance",
    "peak_rotation_mrad": "compliance",
}
#: The motions a study may name (``ski_pin.validation.cases``).
MOTIONS: tuple[str, ...] = ("carving_skier", "paper_s0.01", "paper_s1")
#: The self-check pose of the left leg [m, rad] (docs/machine.md).
SELF_CHECK_POSE = (0.0, 0.32, 0.92, 0.0, 0.0, 0.0)
#: A user metric: parameters -> {name: value}.
CustomMetric = Callable[[MechanismParameters], Mapping[str, float]]


@dataclass(frozen=True)
class Evaluation:
    """How each design is evaluated (picklable: it travels to the workers).

    Attributes
    ----------
    metrics
        Names from :data:`METRIC_GROUPS`, or callables ``params -> {name:
        value}`` (module-level functions, so that they pickle).
    motions
        Names from :data:`MOTIONS`.
    duration_s
        Each motion's first ``duration_s`` seconds [s].
    required_box
        Pose axis (``x, y, z, alpha, beta, gamma``) -> ``(low, high)`` [m, rad];
        the other coordinates at ``box_centre``.
    box_points
        Grid points per axis of the box.
    box_centre
        ``(6,)`` the pose the box's other coordinates take [m, rad].
    """

    metrics: tuple[Union[str, CustomMetric], ...] = ("coverage", "peak_force_N")
    motions: tuple[str, ...] = ("carving_skier",)
    duration_s: float = 1.0
    required_box: Mapping[str, tuple[float, float]] = field(
        default_factory=lambda: {"z": (0.80, 1.00), "alpha": (-0.3, 0.3)}
    )
    box_points: int = 5
    box_centre: tuple[float, ...] = (0.0, 0.45, 0.90, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for m in self.metrics:
            if isinstance(m, str) and m not in METRIC_GROUPS:
                raise InputError(
                    f"unknown metric {m!r}; the metrics are {sorted(METRIC_GROUPS)}"
                )
            if not isinstance(m, str) and not callable(m):
                raise InputError(f"a metric is a name or a callable, got {m!r}")
        for name in self.motions:
            if name not in MOTIONS:
                raise InputError(f"unknown motion {name!r}; the motions are {MOTIONS}")
        for axis, bounds in self.required_box.items():
            if axis not in POSE_AXES:
                raise InputError(
                    f"required_box axis {axis!r} is not one of {POSE_AXES}"
                )
            lo, hi = (float(b) for b in bounds)
            if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
                raise InputError(
                    f"required_box {axis} = {bounds}: needs finite low <= high"
                )
        if not 2 <= int(self.box_points) <= 50:
            raise InputError(f"box_points must be 2..50, got {self.box_points}")
        if not self.duration_s > 0:
            raise InputError(f"duration_s must be > 0 s, got {self.duration_s}")
        if len(self.box_centre) != 6:
            raise InputError("box_centre needs 6 coordinates [m, rad]")

    @property
    def groups(self) -> set[str]:
        """The metric groups needed."""
        return {METRIC_GROUPS[m] for m in self.metrics if isinstance(m, str)}


def box_poses(ev: Evaluation) -> np.ndarray:
    """The grid ``(n, 6)`` over the required box (left leg)."""
    axes = [
        np.linspace(*ev.required_box[a], ev.box_points)
        if a in ev.required_box
        else np.array([ev.box_centre[k]])
        for k, a in enumerate(POSE_AXES)
    ]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 6)


class _Design:
    """One design's parameters, with its legs and motions built once.

    Every metric group of the design shares them (a leg is a generated URDF
    and a Pinocchio model); the first group that needs one pays for it.
    """

    def __init__(self, params: MechanismParameters, ev: Evaluation) -> None:
        self.params, self.ev = params, ev
        self._legs: dict[tuple[str, bool], Leg] = {}
        self._motions: list | None = None

    def leg(self, side: str, gravity: bool = True) -> Leg:
        """The design's leg (``gravity=False``: the same leg, gravity off)."""
        key = (side, gravity)
        if key not in self._legs:
            g = None if gravity else 0.0
            self._legs[key] = Leg(side, self.params, gravity=g)
        return self._legs[key]

    @property
    def motions(self) -> list:
        """``[(name, side, trajectory, load)]`` of the study's motions."""
        if self._motions is None:
            from ski_pin.validation.cases import default_motions, truncate

            self._motions = []
            for m in default_motions(gravity=self.params.gravity):
                if m.name in self.ev.motions:
                    for side in ("left", "right"):
                        traj = truncate(m.trajectory(side), self.ev.duration_s)
                        self._motions.append((m.name, side, traj, m.load(traj)))
        return self._motions


def _workspace(design: _Design) -> dict[str, float]:
    leg = design.leg("left")
    poses = box_poses(design.ev)
    act, limiting = leg.reachability(poses)
    ok = ~np.isnan(act).any(axis=1) & ~np.array(
        [str(s).startswith("stroke") for s in limiting]
    )
    worst = 0.0
    for pose in poses[ok]:
        worst = max(worst, float(conditioning(leg, pose).condition_number))
    return {
        "coverage": float(ok.mean()),
        "worst_condition": worst if ok.any() else float("inf"),
    }


def _dynamics(design: _Design) -> dict[str, float]:
    force = torque = speed = rate = power = 0.0
    margin = np.inf
    ratings = design.params.ratings
    for _, side, traj, load in design.motions:
        res = design.leg(side).inverse_dynamics(traj, load=load)
        u = res.actuator_forces
        v = res.state.actuator_velocities
        force = max(force, float(np.abs(u[:, :4]).max()))
        torque = max(torque, float(np.abs(u[:, 4:]).max()))
        speed = max(speed, float(np.abs(v[:, :4]).max()))
        rate = max(rate, float(np.abs(v[:, 4:]).max()))
        power = max(power, float(np.abs(u * v).max()))
        if ratings is not None:
            for k, r in enumerate(ratings):
                for rated, peak in (
                    (r.force, np.abs(u[:, k]).max()),
                    (r.speed, np.abs(v[:, k]).max()),
                    (r.power, np.abs(u[:, k] * v[:, k]).max()),
                ):
                    if peak > 0:
                        margin = min(margin, float(rated / peak))
    out = {
        "peak_force_N": force,
        "peak_torque_Nm": torque,
        "peak_speed_m_per_s": speed,
        "peak_rate_rad_per_s": rate,
        "peak_power_W": power,
    }
    if ratings is not None:
        out["rating_margin"] = float(margin)
    return out


def _compliance(d: _Design) -> dict[str, float]:
    from ski_pin.validation import design

    pose = np.array(SELF_CHECK_POSE)
    leg = d.leg("left")
    stiff = design.plate_stiffness(d.leg("left", gravity=False), pose)
    M = design.end_effector_inertia(leg, leg.closed_configuration(pose))
    freqs = design.natural_frequencies(stiff, M)
    out = {
        "compliance_max_um_per_N": float(
            1e6 * np.linalg.eigvalsh(stiff.compliance[:3, :3]).max()
        ),
        "first_frequency_hz": float(freqs[0]),
    }
    runs = [m for m in d.motions if m[3] is not None] or d.motions
    trans = rot = 0.0
    for _, side, traj, load in runs:
        res = d.leg(side).inverse_dynamics(traj, load=load, reaction_split="compliant")
        defl = res.end_effector_deflection
        if defl is None:  # pragma: no cover - the compliant split always sets it
            raise InputError("the compliant split gave no plate deflection")
        trans = max(trans, float(1e3 * np.linalg.norm(defl[:, :3], axis=1).max()))
        rot = max(rot, float(1e3 * np.linalg.norm(defl[:, 3:], axis=1).max()))
    out["peak_deflection_mm"] = trans
    out["peak_rotation_mrad"] = rot
    return out


_GROUPS = {"workspace": _workspace, "dynamics": _dynamics, "compliance": _compliance}


def evaluate(params: MechanismParameters, ev: Evaluation) -> dict[str, float]:
    """The metrics of one design, and the seconds each group took."""
    out: dict[str, float] = {}
    design = _Design(params, ev)
    for group in ("workspace", "dynamics", "compliance"):
        if group in ev.groups:
            t0 = time.perf_counter()
            values = _GROUPS[group](design)
            out.update({k: v for k, v in values.items() if k in ev.metrics})
            out[f"seconds_{group}"] = time.perf_counter() - t0
    for m in ev.metrics:
        if not isinstance(m, str):
            t0 = time.perf_counter()
            values = dict(m(params))
            for k, v in values.items():
                out[str(k)] = float(v)
            out["seconds_custom"] = out.get("seconds_custom", 0.0) + (
                time.perf_counter() - t0
            )
    return out
