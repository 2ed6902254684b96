"""Shared fixtures: the reference legs and reproducible random reachable poses."""

from functools import lru_cache

import numpy as np

from ski_pin import Leg, SkiSimulator
from ski_pin.engine import backend
from ski_pin.machines.ski.workspace import random_reachable_poses


def _backend() -> str:
    """The backend new data gets now (numpy inside ``numpy_route()``)."""
    return "compiled" if backend.available(warn=False) else "reference"


def leg(side: str = "left") -> Leg:
    """The reference leg of ``side``, on the backend new data gets now."""
    return _leg(side, _backend())


@lru_cache(maxsize=None)
def _leg(side: str, on: str) -> Leg:
    return Leg(side).replace(backend=on)


def machine() -> SkiSimulator:
    """The reference machine, on the backend new data gets now."""
    return _machine(_backend())


@lru_cache(maxsize=None)
def _machine(on: str) -> SkiSimulator:
    machine = SkiSimulator()
    assert all(m.backend == on for m in machine.legs), "made inside the route"
    return machine


@lru_cache(maxsize=None)
def _poses(side: str, n: int, seed: int) -> np.ndarray:
    return random_reachable_poses(leg(side), n, np.random.default_rng(seed))


def poses(side: str = "left", n: int = 100, seed: int = 1) -> np.ndarray:
    """``n`` random reachable poses of one leg (a fresh copy)."""
    return _poses(side, n, seed).copy()


def replay_scene(path) -> list[dict]:
    """The meshcat commands a recorded replay page replays, decoded."""
    import base64
    import re

    import umsgpack

    html = open(path).read()
    blobs = re.findall(r'handle_command_bytearray\(b64\("([^"]+)"\)\)', html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def animated_positions(scene: list[dict], node: str) -> np.ndarray:
    """Keyframe positions ``(K, 3)`` of the animation clip of ``node``."""
    (anim,) = [c for c in scene if c["type"] == "set_animation"]
    (clip,) = [a["clip"] for a in anim["animations"] if a["path"].endswith(node)]
    (track,) = [t for t in clip["tracks"] if t["name"] == ".position"]
    return np.array([k["value"] for k in track["keys"]], dtype=float)


def paper_motion(side: str = "left", n: int = 100):
    """The first ``n`` samples of the paper's motion at 1 kHz, time scale 0.01."""
    from ski_pin import Trajectory, paper

    t = paper(0.01, 1000.0, side=side)
    return Trajectory(t.time[:n], t.pose[:n], t.twist[:n], t.accel[:n], name=t.name)
