"""The study file of ``ski-pin study --config study.toml``.

Example (``docs/formats.md``, "Study file")::

    [study]
    sampler = "latin_hypercube"   # grid | latin_hypercube | saltelli
    n = 64                        # designs (grid: levels per parameter;
                                  # saltelli: base samples, a power of 2)
    seed = 1
    metrics = ["coverage", "peak_force_N", "first_frequency_hz"]
    motions = ["carving_skier"]
    duration_s = 1.0              # of each motion [s]
    box_points = 5                # grid points per axis of the required box
    pareto = ["peak_force_N", "first_frequency_hz"]   # the two plotted

    [study.parameters]            # TOML key = [low, high], in its own unit
    "geometry.rod_length" = [0.70, 0.90]
    "geometry.rail_height" = [0.20, 0.30]

    [study.required_box]          # pose axis = [low, high] [m, rad]
    z = [0.80, 1.00]
    alpha = [-0.30, 0.30]
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tomllib

from ski_pin.exceptions import InputError
from ski_pin.studies.metrics import METRIC_GROUPS

__all__ = ["SAMPLERS", "StudyConfig", "parse_study", "read_study"]

SAMPLERS = ("grid", "latin_hypercube", "saltelli")
_KEYS = {
    "sampler", "n", "seed", "metrics", "motions", "duration_s", "box_points",
    "pareto", "parameters", "required_box",
}  # fmt: skip


@dataclass(frozen=True)
class StudyConfig:
    """A study file, checked."""

    parameters: dict[str, tuple[float, float]]
    sampler: str = "latin_hypercube"
    n: int = 64
    seed: int = 0
    metrics: tuple[str, ...] = ("coverage", "peak_force_N", "first_frequency_hz")
    motions: tuple[str, ...] = ("carving_skier",)
    duration_s: float = 1.0
    box_points: int = 5
    pareto: tuple[str, str] = ("peak_force_N", "first_frequency_hz")
    required_box: dict[str, tuple[float, float]] = field(default_factory=dict)
    source: str = "<study>"

    def to_json(self) -> dict[str, Any]:
        """The file's content, for the sidecar written beside the results."""
        return {
            "parameters": {k: list(v) for k, v in self.parameters.items()},
            "sampler": self.sampler,
            "n": self.n,
            "seed": self.seed,
            "metrics": list(self.metrics),
            "motions": list(self.motions),
            "duration_s": self.duration_s,
            "box_points": self.box_points,
            "pareto": list(self.pareto),
            "required_box": {k: list(v) for k, v in self.required_box.items()},
        }


def _pairs(table: Any, where: str) -> dict[str, tuple[float, float]]:
    if not isinstance(table, dict):
        raise InputError(f"{where} must be a table of KEY = [low, high]")
    out = {}
    for k, v in table.items():
        if (
            not isinstance(v, list)
            or len(v) != 2
            or not all(isinstance(x, (int, float)) for x in v)
        ):
            raise InputError(
                f"{where}.{k} must be [low, high] (two numbers), got {v!r}"
            )
        out[str(k)] = (float(v[0]), float(v[1]))
    return out


def parse_study(data: dict[str, Any], source: str = "<study>") -> StudyConfig:
    """Check a parsed study file; errors name the file and the key."""
    st = data.get("study")
    if not isinstance(st, dict):
        raise InputError(f"{source}: needs a [study] table")
    unknown = sorted(set(st) - _KEYS)
    if unknown:
        raise InputError(
            f"{source}: unknown key study.{unknown[0]}; known: {sorted(_KEYS)}"
        )
    if "parameters" not in st:
        raise InputError(f"{source}: needs [study.parameters] (KEY = [low, high])")
    where = f"{source}: study"
    sampler = st.get("sampler", "latin_hypercube")
    if sampler not in SAMPLERS:
        raise InputError(f"{where}.sampler = {sampler!r}; use one of {SAMPLERS}")
    metrics = tuple(st.get("metrics", StudyConfig.metrics))
    for m in metrics:
        if m not in METRIC_GROUPS:
            raise InputError(
                f"{where}.metrics: unknown {m!r}; known {sorted(METRIC_GROUPS)}"
            )
    pareto = tuple(st.get("pareto", metrics[:2]))
    if len(pareto) != 2 or any(m not in metrics for m in pareto):
        raise InputError(f"{where}.pareto must name two of the study's metrics")
    for key, kind in (("n", int), ("seed", int), ("box_points", int)):
        if key in st and not isinstance(st[key], kind):
            raise InputError(f"{where}.{key} must be an integer, got {st[key]!r}")
    return StudyConfig(
        parameters=_pairs(st["parameters"], f"{where}.parameters"),
        sampler=sampler,
        n=int(st.get("n", 64)),
        seed=int(st.get("seed", 0)),
        metrics=metrics,
        motions=tuple(st.get("motions", StudyConfig.motions)),
        duration_s=float(st.get("duration_s", 1.0)),
        box_points=int(st.get("box_points", 5)),
        pareto=(str(pareto[0]), str(pareto[1])),
        required_box=_pairs(st.get("required_box", {}), f"{where}.required_box"),
        source=source,
    )


def read_study(path: str | Path) -> StudyConfig:
    """Read and check a study file."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text())
    except FileNotFoundError as exc:
        raise InputError(f"{p}: no such study file") from exc
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{p}: not valid TOML: {exc}") from exc
    return parse_study(data, str(p))
