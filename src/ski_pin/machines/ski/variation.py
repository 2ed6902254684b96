"""Varied designs of the ski leg: change TOML keys, and what follows them.

A design study varies keys of the parameter file (``docs/formats.md``),
``"geometry.rod_length"``, ``"members.piston_rod.outer_diameter"``,
``"strokes.L2.1"`` (the upper end of a stroke) and so on. Changing one key
alone would often leave an inconsistent machine: a longer rod must also be a
longer, heavier body. :func:`vary` sets the keys and then makes the bodies
that depend on them follow:

- ``geometry.rod_length`` -> both PRU rod bodies: length, centre of mass
  (scaled with the length) and mass (with the volume);
- ``geometry.platform_half_size`` -> the platform's x size, centre of mass
  and mass;
- ``members.pru_rod.*_diameter`` -> both PRU rod bodies' diameters and mass;
- ``members.cylinder_barrel.*`` -> the barrel body's radius, length, centre
  of mass and mass;
- ``members.piston_rod.outer_diameter`` -> the piston rod body's radius and
  mass.

A key the user varies is never overwritten by a rule. Joint positions follow
by themselves: the URDF is generated from the geometry. The result is read
back by the TOML reader, so a design is validated exactly as a file would be.
"""

from __future__ import annotations

import copy
import math
from typing import Any, Mapping

import tomllib

from ski_pin.exceptions import ParameterError
from ski_pin.machines.ski.parameter_file import to_toml
from ski_pin.machines.ski.parameters import MechanismParameters
from ski_pin.machines.ski.parameters import _from_mapping as from_mapping

__all__ = ["get_key", "to_mapping", "vary"]

_ROD_BODIES = ("pru_front_rod", "pru_rear_rod")


def to_mapping(params: MechanismParameters) -> dict[str, Any]:
    """The parameters as the nested mapping of their TOML file."""
    return tomllib.loads(to_toml(params))


def _split(key: str) -> list[str]:
    parts = key.split(".")
    if len(parts) < 2 or not all(parts):
        raise ParameterError(key, None, "a design key is a dotted TOML path")
    return parts


def get_key(mapping: Mapping[str, Any], key: str) -> Any:
    """The value at a dotted TOML ``key`` (a trailing integer indexes a list)."""
    node: Any = mapping
    for part in _split(key):
        if isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        elif isinstance(node, Mapping) and part in node:
            node = node[part]
        else:
            raise ParameterError(key, None, f"no such key in the parameters ({part!r})")
    return node


def _set_key(mapping: dict[str, Any], key: str, value: float) -> None:
    parts = _split(key)
    node: Any = mapping
    for part in parts[:-1]:
        node = node[int(part)] if isinstance(node, list) else node[part]
    last = parts[-1]
    if isinstance(node, list):
        node[int(last)] = float(value)
    else:
        old = node[last]
        if isinstance(old, (list, dict)):
            raise ParameterError(
                key, value, "names a table or a list; give one number's key"
            )
        node[last] = float(value)


def _scale_body(body: dict[str, Any], factor: float) -> None:
    if "mass" in body:
        body["mass"] = float(body["mass"]) * factor


def _follow(m: dict[str, Any], old: dict[str, Any], varied: set[str]) -> None:
    """Make the dependent bodies follow the varied keys (see the module doc)."""
    bodies, members, geometry = m["bodies"], m["members"], m["geometry"]
    obodies = old["bodies"]

    def free(key: str) -> bool:
        return key not in varied

    c, c0 = geometry["rod_length"], old["geometry"]["rod_length"]
    if c != c0:
        for name in _ROD_BODIES:
            b, b0 = bodies[name], obodies[name]
            if free(f"bodies.{name}.length"):
                b["length"] = c
            if free(f"bodies.{name}.com"):
                b["com"] = [b0["com"][0], b0["com"][1], b0["com"][2] * c / c0]
            if free(f"bodies.{name}.mass"):
                _scale_body(b, b["length"] / b0["length"])
    hb, hb0 = geometry["platform_half_size"], old["geometry"]["platform_half_size"]
    if hb != hb0:
        b, b0 = bodies["platform"], obodies["platform"]
        r = hb / hb0
        if free("bodies.platform.size"):
            b["size"] = [b0["size"][0] * r, b0["size"][1], b0["size"][2]]
        if free("bodies.platform.com"):
            b["com"] = [b0["com"][0] * r, b0["com"][1], b0["com"][2]]
        if free("bodies.platform.mass"):
            _scale_body(b, r)
    rod, rod0 = members["pru_rod"], old["members"]["pru_rod"]
    if rod != rod0:
        area = rod["outer_diameter"] ** 2 - rod["inner_diameter"] ** 2
        area0 = rod0["outer_diameter"] ** 2 - rod0["inner_diameter"] ** 2
        for name in _ROD_BODIES:
            b = bodies[name]
            for d in ("outer_diameter", "inner_diameter"):
                if free(f"bodies.{name}.{d}"):
                    b[d] = rod[d]
            if free(f"bodies.{name}.mass"):
                _scale_body(b, area / area0)
    bar, bar0 = members["cylinder_barrel"], old["members"]["cylinder_barrel"]
    if bar != bar0:
        b, b0 = bodies["cylinder_barrel"], obodies["cylinder_barrel"]
        factor = 1.0
        if "length" in bar and "length" in bar0 and bar["length"] != bar0["length"]:
            r = bar["length"] / bar0["length"]
            if free("bodies.cylinder_barrel.length"):
                b["length"] = b0["length"] * r
            if free("bodies.cylinder_barrel.com"):
                b["com"] = [b0["com"][0], b0["com"][1], b0["com"][2] * r]
            factor *= r
        if free("bodies.cylinder_barrel.radius") and "radius" in b:
            b["radius"] = 0.5 * bar["outer_diameter"]
        area = bar["outer_diameter"] ** 2 - bar["inner_diameter"] ** 2
        area0 = bar0["outer_diameter"] ** 2 - bar0["inner_diameter"] ** 2
        if free("bodies.cylinder_barrel.mass"):
            _scale_body(b, factor * area / area0)
    pis, pis0 = members["piston_rod"], old["members"]["piston_rod"]
    if pis != pis0:
        b = bodies["cylinder_rod"]
        if free("bodies.cylinder_rod.radius") and "radius" in b:
            b["radius"] = 0.5 * pis["outer_diameter"]
        area = pis["outer_diameter"] ** 2 - pis["inner_diameter"] ** 2
        area0 = pis0["outer_diameter"] ** 2 - pis0["inner_diameter"] ** 2
        if free("bodies.cylinder_rod.mass"):
            _scale_body(b, area / area0)


def vary(
    params: MechanismParameters, changes: Mapping[str, float]
) -> MechanismParameters:
    """``params`` with the TOML ``changes`` applied and their dependents following.

    Raises
    ------
    ParameterError
        For an unknown key, a non-finite value, or a design that the TOML
        reader rejects (its message names the key and the limit).
    """
    base = to_mapping(params)
    mapping = copy.deepcopy(base)
    for key, value in changes.items():
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ParameterError(key, value, "a design value must be a finite number")
        get_key(base, key)  # names an unknown key
        _set_key(mapping, key, value)
    _follow(mapping, base, set(changes))
    return from_mapping(mapping)
