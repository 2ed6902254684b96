"""Writing the parameters in use as a TOML file that reads back the same.

:func:`to_toml` writes the layout of ``data/default.toml``
(``docs/formats.md``), every mass explicit, every float with its full
precision, so that ``MechanismParameters.from_toml_string(to_toml(p)) == p``.
"""

from __future__ import annotations

from ski_pin.machines.ski.parameters import ACTUATOR_NAMES, MechanismParameters

__all__ = ["to_toml"]

#: The dimension keys of each body shape, in the order of ``dimensions``.
_DIMENSION_KEYS = {
    "tube": ("outer_diameter", "inner_diameter", "length"),
    "cylinder": ("radius", "length"),
}


def _num(x: float) -> str:
    return repr(float(x))


def _list(xs) -> str:
    return "[" + ", ".join(_num(x) for x in xs) + "]"


def to_toml(p: MechanismParameters, source: str = "") -> str:
    """The TOML text of ``p`` (SI units: m, kg, s, rad, N, Pa)."""
    g, m = p.geometry, p.material
    lines = [
        "# ski_pin mechanism parameters (SI units: m, kg, s, rad, N, Pa); the",
        "# layout is that of docs/formats.md."
        + (f" Written from {source}." if source else ""),
        "",
        "[geometry]",
        *(f"{k} = {_num(getattr(g, k))}" for k in g.__dataclass_fields__),
        "",
        "[strokes]                      # [lower, upper] in m or rad",
        *(
            f"{n} = {_list((getattr(p.strokes, n).lower, getattr(p.strokes, n).upper))}"
            for n in ACTUATOR_NAMES
        ),
        "",
        "[material]",
        *(f"{k} = {_num(getattr(m, k))}" for k in m.__dataclass_fields__),
        "",
        "[environment]",
        f"gravity = {_num(p.gravity)}",
    ]
    for b in p.bodies:
        lines += ["", f"[bodies.{b.name}]", f"mass = {_num(b.mass)}"]
        lines += [f"com = {_list(b.com)}", f'shape = "{b.shape}"']
        if b.shape == "box":
            lines.append(f"size = {_list(b.dimensions)}")
        else:
            keys = _DIMENSION_KEYS[b.shape]
            lines += [f"{k} = {_num(v)}" for k, v in zip(keys, b.dimensions)]
        if b.inertia_com is not None:
            lines.append(
                f"inertia = {_list(b.inertia_com)}  # Ixx, Iyy, Izz, Ixy, Ixz, Iyz "
                "[kg m^2] about the CoM, body axes"
            )
    for mem in p.members:
        lines += [
            "",
            f"[members.{mem.name}]",
            f"outer_diameter = {_num(mem.outer_diameter)}",
            f"inner_diameter = {_num(mem.inner_diameter)}",
        ]
        if mem.length is not None:
            lines.append(f"length = {_num(mem.length)}")
    lines += ["", "[drives]", f"pitch_gear_ratio = {_num(p.pitch_gear_ratio)}"]
    for f in p.friction or ():
        lines += ["", f"[friction.{f.actuator}]"]
        lines += [
            f"{k} = {_num(getattr(f, k))}" for k in ("viscous", "coulomb", "offset")
        ]
    for r in p.ratings or ():
        lines += ["", f"[ratings.{r.actuator}]"]
        lines += [f"{k} = {_num(getattr(r, k))}" for k in ("force", "speed", "power")]
        if r.continuous_force is not None:
            lines.append(f"continuous_force = {_num(r.continuous_force)}")
    return "\n".join(lines) + "\n"
