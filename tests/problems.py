"""Shared fixtures: the reference legs and reproducible random reachable poses."""

from functools import lru_cache

import numpy as np

from ski_pin import Leg, SkiSimulator
from ski_pin.machines.ski.workspace import random_reachable_poses


@lru_cache(maxsize=None)
def leg(side: str = "left") -> Leg:
    return Leg(side)


@lru_cache(maxsize=None)
def machine() -> SkiSimulator:
    return SkiSimulator()


@lru_cache(maxsize=None)
def _poses(side: str, n: int, seed: int) -> np.ndarray:
    return random_reachable_poses(leg(side), n, np.random.default_rng(seed))


def poses(side: str = "left", n: int = 100, seed: int = 1) -> np.ndarray:
    """``n`` random reachable poses of one leg (a fresh copy)."""
    return _poses(side, n, seed).copy()
