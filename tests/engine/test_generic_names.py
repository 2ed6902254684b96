"""The engine speaks of chains and end effectors, never of the ski machine.

Every public name the engine defines (modules, classes, functions, methods,
their parameters, dataclass fields and attributes) is read from the source;
none may contain one of the machine's words as a word of its own.
"""

import ast
import re
from pathlib import Path

ENGINE = Path(__file__).resolve().parents[2] / "src" / "ski_pin" / "engine"
MACHINE_WORDS = {"plate", "ski", "rod", "cylinder", "leg"}


def words(name: str) -> set[str]:
    """``end_effector_frame`` -> {end, effector, frame}; CamelCase split too."""
    spaced = re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "_", name)
    return {w.lower().rstrip("s") or w for w in spaced.split("_") if w}


def public_names(path: Path):
    tree = ast.parse(path.read_text())

    def visit(body, owner):
        for node in body:
            if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
                if node.name.startswith("_") and not node.name.startswith("__"):
                    continue
                yield f"{owner}{node.name}", node.name
                if isinstance(node, ast.ClassDef):
                    yield from visit(node.body, f"{owner}{node.name}.")
                    continue
                args = node.args
                for a in args.posonlyargs + args.args + args.kwonlyargs:
                    yield f"{owner}{node.name}({a.arg})", a.arg
                for sub in ast.walk(node):
                    if isinstance(sub, ast.Attribute) and isinstance(
                        sub.ctx, ast.Store
                    ):
                        if not sub.attr.startswith("_"):
                            yield f"{owner}{node.name}: .{sub.attr}", sub.attr
            elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
                if not node.target.id.startswith("_"):
                    yield f"{owner}{node.target.id}", node.target.id
            elif isinstance(node, ast.Assign):
                for t in node.targets:
                    if isinstance(t, ast.Name) and not t.id.startswith("_"):
                        yield f"{owner}{t.id}", t.id

    yield from visit(tree.body, "")


def test_engine_public_names_carry_no_machine_words():
    offenders = []
    for path in sorted(ENGINE.rglob("*.py")):
        if words(path.stem) & MACHINE_WORDS:
            offenders.append(f"module {path.stem}")
        for where, name in public_names(path):
            if words(name) & MACHINE_WORDS:
                offenders.append(f"{path.name}: {where}")
    assert offenders == []


def test_the_word_splitter_finds_machine_words_and_only_them():
    assert words("plate_frame") & MACHINE_WORDS == {"plate"}
    assert words("rodTilt") & MACHINE_WORDS == {"rod"}
    assert words("in_plate_frame") & MACHINE_WORDS == {"plate"}
    assert not words("velocity_products") & MACHINE_WORDS  # "rod" inside a word
    assert not words("end_effector_frame") & MACHINE_WORDS
