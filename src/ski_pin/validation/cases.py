"""The motions of the validation study: the reference motions and a user's CSV."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from ski_pin.engine.trajectory import Load, Trajectory
from ski_pin.machines.ski.motions import carving, carving_skier, for_right_leg, paper

__all__ = ["Motion", "csv_motion", "default_motions", "truncate"]


@dataclass(frozen=True)
class Motion:
    """One motion of the study.

    Attributes
    ----------
    name
        File-safe name, e.g. ``paper_s0.01``.
    trajectory
        ``side -> Trajectory``.
    load
        ``Trajectory -> Load | None``.
    simulate
        Whether to forward-simulate it (both engines).
    kp, kd
        PD gains of the co-simulation [N/m or N m/rad, N s/m or N m s/rad].
    """

    name: str
    trajectory: Callable[[str], Trajectory]
    load: Callable[[Trajectory], Load | None] = lambda traj: None
    simulate: bool = False
    kp: float = 2000.0
    kd: float = 100.0
    note: str = ""
    title: str = ""
    compliance: bool = False

    @property
    def label(self) -> str:
        """Human title: motion, time scale and load."""
        return self.title or self.name


def truncate(traj: Trajectory, duration: float) -> Trajectory:
    """The first ``duration`` seconds of ``traj`` (at least two samples)."""
    k = int(np.searchsorted(traj.time, traj.time[0] + duration, side="right"))
    k = max(k, 2)
    return Trajectory(
        traj.time[:k], traj.pose[:k], traj.twist[:k], traj.accel[:k], name=traj.name
    )


def default_motions(quick: bool = False, gravity: float = 9.81) -> list[Motion]:
    """``paper`` at s = 1 and 0.01, and ``carving`` with the skier load.

    ``quick`` shortens every motion to its first 0.3 s (for tests).
    """

    def shorten(fn):
        if not quick:
            return fn
        return lambda side: truncate(fn(side), 0.3)

    rate = 1000.0  # the co-simulation step: the 2e4 PD needs <= 1 ms
    return [
        Motion(
            "paper_s1",
            shorten(lambda side: paper(1.0, 100.0, side=side)),
            note="quasi-static (200 s at 100 Hz); no co-simulation",
            title="paper, time scale s = 1, no load",
        ),
        Motion(
            "paper_s0.01",
            shorten(lambda side: paper(0.01, rate, side=side)),
            simulate=True,
            compliance=True,
            kp=2000.0,
            kd=100.0,
            note="dynamic (periods 2 s and 1.2 s); light PD 2000 / 100",
            title="paper, time scale s = 0.01, no load",
        ),
        Motion(
            "carving_skier",
            shorten(lambda side: carving(rate, side=side)),
            load=lambda traj: carving_skier(traj, gravity),
            simulate=True,
            compliance=True,
            kp=2.0e4,
            kd=300.0,
            note="skier load; PD 2e4 / 300 (the light 2000 / 100 PD is unstable "
            "under the 392 N load in both engines)",
            title="carving (T = 2.5 s), skier load 40 kg per ski",
        ),
    ]


def csv_motion(path: str | Path) -> Motion:
    """A motion from a trajectory CSV (left leg; the right leg mirrors it)."""
    left = Trajectory.from_csv(path)

    def traj(side: str) -> Trajectory:
        return left if side == "left" else for_right_leg(left)

    dt = np.diff(left.time)
    even = bool(np.allclose(dt, dt[0], rtol=1e-9)) and left.duration <= 10.0
    return Motion(
        Path(path).stem,
        traj,
        simulate=even,
        note=f"from {path}",
        title=f"{Path(path).name}, no load",
    )
