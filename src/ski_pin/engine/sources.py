"""Where a mechanism's description comes from: URDF and sidecar, robot.yaml, MJCF.

The constructors of :class:`ski_pin.engine.mechanism.Mechanism` (each takes
the class it builds, ``cls``) and the readers behind them.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping, Sequence

from ski_pin.engine.mjcf import mjcf_description
from ski_pin.engine.robot_yaml import read_robot_yaml, rewrite_joints
from ski_pin.exceptions import ClosureFileError

__all__ = [
    "from_files",
    "from_mjcf",
    "from_urdf",
    "read_description",
    "read_sidecar",
]


def from_files(
    cls,
    urdf_path: str | Path,
    sidecar_path: str | Path | None = None,
    gravity: float = 9.81,
) -> Any:
    """Load a mechanism from a URDF and its ``.closures.json`` sidecar."""
    urdf_path = Path(urdf_path)
    if sidecar_path is None:
        sidecar_path = urdf_path.with_suffix(".closures.json")
    return cls(
        urdf_path.read_text(),
        read_sidecar(sidecar_path),
        gravity,
        source=str(urdf_path),
    )


def from_urdf(
    cls,
    urdf: str | Path,
    closures: str | Path | Mapping[str, Any],
    actuated: Sequence[str] | None = None,
    end_effector: str | None = None,
    gravity: float = 9.81,
) -> Any:
    """Any closed-chain machine: a URDF tree plus a closure sidecar.

    Parameters
    ----------
    urdf
        URDF file or XML text.
    closures
        The sidecar (file or parsed mapping; format in ``docs/formats.md``),
        or a ``robot.yaml`` of the example-parallel-robots convention.
    actuated
        Actuated joints, overriding the sidecar's.
    end_effector
        The frame whose pose is prescribed, overriding the sidecar's.
    gravity
        Along -z [m/s^2].
    """
    text, sidecar, source = read_description(urdf, closures, actuated, end_effector)
    return cls(text, sidecar, gravity, source=source)


def from_mjcf(cls, path: str | Path, end_effector: str | None = None) -> Any:
    """A closed chain from MJCF: its trees, equalities and joint actuators.

    Read through MuJoCo's compiler (:mod:`ski_pin.engine.mjcf`); gravity
    is the file's. ``end_effector`` names a body (its frame) or a closure
    frame whose pose drives the pose-driven queries.
    """
    text, sidecar, gravity = mjcf_description(path)
    if end_effector is not None:
        sidecar["end_effector_frames"] = [end_effector]
    return cls(text, sidecar, gravity, source=str(path))


def read_description(
    urdf: str | Path,
    closures: str | Path | Mapping[str, Any],
    actuated: Sequence[str] | None = None,
    end_effector: str | None = None,
) -> tuple[str, dict[str, Any], str]:
    """URDF text, sidecar and source name of a description (see ``from_urdf``).

    ``closures`` is a sidecar mapping, a ``.closures.json`` file, or a
    ``robot.yaml`` of the example-parallel-robots convention
    (:mod:`ski_pin.engine.robot_yaml`; its joint types rewrite the URDF). A
    relative file name not found from the working directory is looked for
    beside the URDF file.
    """
    text = str(urdf)
    source = "<urdf text>"
    if not text.lstrip().startswith("<"):
        source = text
        try:
            text = Path(urdf).read_text()
        except OSError as exc:
            raise ClosureFileError(f"{urdf}: cannot be read: {exc}") from exc
    if not isinstance(closures, Mapping):
        path = Path(closures)
        if not path.exists() and not path.is_absolute() and source != "<urdf text>":
            beside = Path(source).parent / path
            if not beside.exists():
                raise ClosureFileError(
                    f"{path}: no such file, neither from the working directory "
                    f"nor beside the URDF ({beside})"
                )
            path = beside
        if path.suffix in (".yaml", ".yml"):
            closures, changes = read_robot_yaml(path)
            text = rewrite_joints(text, changes, str(path))
        else:
            closures = read_sidecar(path)
    sidecar = dict(closures)  # type: ignore[arg-type]
    if actuated is not None:
        sidecar["actuated_joints"] = list(actuated)
        sidecar["actuator_names"] = list(actuated)
    if end_effector is not None:
        sidecar["end_effector_frames"] = [end_effector]
    return text, sidecar, source


def read_sidecar(path: str | Path) -> dict[str, Any]:
    """Parse a closure sidecar file; :class:`ClosureFileError` names the line."""
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except OSError as exc:
        raise ClosureFileError(f"{path}: cannot be read: {exc}") from exc
    except json.JSONDecodeError as exc:
        raise ClosureFileError(
            f"{path}, line {exc.lineno}, column {exc.colno}: not JSON: {exc.msg}"
        ) from exc
