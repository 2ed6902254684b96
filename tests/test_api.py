"""The public API: top-level names, the module paths, the 0.1 paths removed."""

import importlib
import re
from pathlib import Path

import pytest

import ski_pin

ROOT = Path(__file__).resolve().parents[1]

OLD_PATHS = {
    "analysis": "conditioning",
    "batch": "tree_batch",
    "compliance": "compliant_inverse_dynamics",
    "crosscheck": "build_mujoco_model",
    "dynamics": "inverse_dynamics",
    "flexible": "static_equilibrium",
    "kinematics": "KinematicState",
    "leg": "Leg",
    "machine": "SkiSimulator",
    "mechanism": "Mechanism",
    "parameters": "MechanismParameters",
    "plots": "engine_comparison",
    "replay": "record_html",
    "report": "run_validation",
    "stewart": "StewartPlatform",
    "trajectory": "Trajectory",
    "urdf": "write_urdf",
}


def test_every_public_name_imports():
    assert ski_pin.__all__ == sorted(ski_pin.__all__, key=str)
    for name in ski_pin.__all__:
        assert hasattr(ski_pin, name), name
    assert issubclass(ski_pin.ClosureFileError, ski_pin.SkiPinError)


@pytest.mark.parametrize("old", sorted(OLD_PATHS))
def test_the_0_1_module_paths_are_gone_and_the_changelog_names_their_home(old):
    assert ski_pin.__version__ == "0.2.0"
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module(f"ski_pin.{old}")
    # The CHANGELOG row of the removed path names modules that hold the name.
    log = (ROOT / "CHANGELOG.md").read_text()
    row = next(line for line in log.splitlines() if f"| `ski_pin.{old}` |" in line)
    homes = re.findall(r"`(ski_pin(?:\.[a-z_]+)+)`", row.split("|")[2])
    assert homes, row
    assert any(hasattr(importlib.import_module(h), OLD_PATHS[old]) for h in homes)


def test_no_docstring_or_doc_names_a_removed_module_path():
    removed = "|".join(sorted(OLD_PATHS))
    pattern = re.compile(rf"ski_pin\.({removed})\b")
    offenders = []
    for path in [*(ROOT / "src").rglob("*.py"), *(ROOT / "docs").glob("*.md")]:
        for n, line in enumerate(path.read_text().splitlines(), 1):
            if pattern.search(line):
                offenders.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    readme = (ROOT / "README.md").read_text()
    offenders += [m.group(0) for m in pattern.finditer(readme)]
    assert offenders == []


def test_the_module_paths_the_readme_documents_import():
    text = (ROOT / "README.md").read_text()
    paths = set(re.findall(r"`(ski_pin(?:\.[a-z_]+)+)`", text))
    assert len(paths) > 15
    for path in sorted(paths):
        try:
            importlib.import_module(path)
        except ModuleNotFoundError:
            # ``ski_pin.module.attribute``: the module imports, the name exists.
            module, _, attr = path.rpartition(".")
            assert hasattr(importlib.import_module(module), attr), path


def _public_modules():
    src = ROOT / "src" / "ski_pin"
    for path in sorted(src.rglob("*.py")):
        if path.name.startswith("_") and path.name != "__init__.py":
            continue
        parts = path.relative_to(src.parent).with_suffix("").parts
        yield ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


@pytest.mark.parametrize("name", list(_public_modules()))
def test_every_public_module_says_what_it_exports(name):
    import ast
    import inspect

    mod = importlib.import_module(name)
    assert isinstance(getattr(mod, "__all__", None), list), f"{name}: no __all__"
    for exported in mod.__all__:
        assert hasattr(mod, exported), f"{name}.__all__ names missing {exported!r}"
    # Every public class and function the module defines is exported.
    tree = ast.parse(inspect.getsource(mod))
    defined = {
        n.name
        for n in tree.body
        if isinstance(n, (ast.FunctionDef, ast.ClassDef)) and not n.name.startswith("_")
    }
    assert defined <= set(mod.__all__), (
        f"{name}: not exported {defined - set(mod.__all__)}"
    )
