"""The machines that ship with ski_pin, and the files generated from them.

``urdf/`` in a source checkout holds :func:`generate`'s output for the default
parameters (a test fails if it is stale); ``ski-pin urdf --out DIR`` and
``scripts/generate_urdf.py`` write it.
"""

from __future__ import annotations

from pathlib import Path

from ski_pin.engine.description import sidecar_text, urdf_text
from ski_pin.machines.ski.description import FILE_STEMS, machine_spec, side_spec
from ski_pin.machines.ski.parameters import MechanismParameters
from ski_pin.machines.stewart.platform import StewartParameters, stewart_spec

__all__ = ["default_urdf_dir", "generate", "write_urdf"]


def generate(params: MechanismParameters | None = None) -> dict[str, str]:
    """All generated files: file name -> text (URDF and sidecar per description)."""
    params = MechanismParameters.default() if params is None else params
    specs = {
        "left": side_spec(params, "left"),
        "right": side_spec(params, "right"),
        "machine": machine_spec(params),
    }
    files = {}
    for key, spec in specs.items():
        stem = FILE_STEMS[key]
        files[f"{stem}.urdf"] = urdf_text(spec)
        files[f"{stem}.closures.json"] = sidecar_text(spec, f"{stem}.urdf")
    # The second machine, from its own default parameters.
    spec = stewart_spec(StewartParameters.default())
    files["stewart.urdf"] = urdf_text(spec)
    files["stewart.closures.json"] = sidecar_text(spec, "stewart.urdf")
    return files


def write_urdf(
    out_dir: str | Path,
    params: MechanismParameters | None = None,
    overwrite: bool = True,
) -> list[Path]:
    """Write the generated files into ``out_dir``; return the paths written.

    With ``overwrite=False`` an existing file that differs raises
    ``FileExistsError`` instead of being replaced.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in generate(params).items():
        path = out / name
        if path.exists() and not overwrite and path.read_text() != text:
            raise FileExistsError(f"{path} exists and differs; refusing to overwrite")
        path.write_text(text)
        written.append(path)
    return written


def default_urdf_dir() -> Path:
    """The ``urdf/`` folder of a source checkout (generated from the defaults)."""
    return Path(__file__).resolve().parents[3] / "urdf"
