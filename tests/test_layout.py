"""The house rules: imports point down the layers, no cycles, rooms of a size.

Every ``import`` in every module of the package is read (module level,
inside functions and under ``TYPE_CHECKING`` alike) and resolved to the
package module it names.
"""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "ski_pin"

#: Layers, lowest first: a module may import only from its own layer or below.
LAYERS = (
    ("leaves", ("ski_pin.exceptions", "ski_pin._tables", "ski_pin._outputs")),
    ("engine", ("ski_pin.engine",)),
    ("machines", ("ski_pin.machines",)),
    ("views", ("ski_pin.viz",)),
    (
        "studies",
        (
            "ski_pin.validation",
            "ski_pin.cueing",
            "ski_pin.studies",
            "ski_pin.identification",
        ),
    ),  # fmt: skip
    (
        "top",
        (
            "ski_pin.cli",
            "ski_pin.cli_parser",
            "ski_pin.cli_study",
            "ski_pin.cli_identify",
            "ski_pin.cli_views",
        ),
    ),
)
#: Modules nothing in the package may import.
UNIMPORTABLE = ("ski_pin.cli",)


def module_name(path: Path) -> str:
    parts = path.relative_to(SRC.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in SRC.rglob("*.py")}


def layer(name: str) -> int:
    if name == "ski_pin":
        return len(LAYERS) - 1  # the top-level re-exports
    for k, (_, prefixes) in enumerate(LAYERS):
        if any(name == p or name.startswith(p + ".") for p in prefixes):
            return k
    raise AssertionError(f"{name} belongs to no layer; add it to LAYERS")


def imports(source: str, name: str, known: set[str]) -> set[str]:
    """Package modules imported anywhere in ``source`` (module ``name``)."""
    out = set()
    package = name if name in known and _is_package(name, known) else name
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.split(".")[: len(package.split(".")) - node.level + 1]
                if not _is_package(name, known):
                    parent = name.split(".")[: -node.level]
                base = ".".join(parent + ([base] if base else []))
            # "from pkg import module" names a module; else the package itself
            targets = [
                f"{base}.{a.name}" if f"{base}.{a.name}" in known else base
                for a in node.names
            ]
        else:
            continue
        out.update(t for t in targets if t == "ski_pin" or t.startswith("ski_pin."))
    return out


def _is_package(name: str, known: set[str]) -> bool:
    return any(k.startswith(name + ".") for k in known)


def graph() -> dict[str, set[str]]:
    mods = modules()
    known = set(mods)
    return {n: imports(p.read_text(), n, known) - {n} for n, p in mods.items()}


def violations(edges: dict[str, set[str]]) -> list[str]:
    """Edges that point up the layers, into the top, or across machines."""
    bad = []
    for a, targets in sorted(edges.items()):
        for b in sorted(targets):
            if b in UNIMPORTABLE or b == "ski_pin":
                bad.append(f"{a} imports {b}: nothing may import it")
            elif layer(b) > layer(a):
                bad.append(
                    f"{a} ({LAYERS[layer(a)][0]}) imports {b} ({LAYERS[layer(b)][0]})"
                )
            elif a.startswith("ski_pin.machines.") and b.startswith(
                "ski_pin.machines."
            ):
                ma, mb = a.split(".")[2], b.split(".")[2]
                if ma != mb and ma != "catalog":
                    bad.append(f"{a} imports {b}: one machine imports another")
    return bad


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def test_every_module_belongs_to_a_layer():
    for name in modules():
        layer(name)


def test_imports_point_down_the_layers():
    assert violations(graph()) == []


def test_no_import_cycles():
    assert cycles(graph()) == []


def test_the_checks_catch_what_they_forbid():
    # A planted upward edge, a function-level import of cli and a cycle.
    src = (
        "from ski_pin.exceptions import SkiPinError\n"
        "def f():\n"
        "    from ski_pin.validation.report import run_validation\n"
        "    import ski_pin.cli\n"
        "if TYPE_CHECKING:\n"
        "    from ski_pin.machines.ski.leg import Leg\n"
    )
    known = set(modules())
    found = imports(src, "ski_pin.engine.dynamics", known)
    assert found == {
        "ski_pin.exceptions",
        "ski_pin.validation.report",
        "ski_pin.cli",
        "ski_pin.machines.ski.leg",
    }
    bad = violations({"ski_pin.engine.dynamics": found})
    assert len(bad) == 3
    loop = {"ski_pin.engine.model": {"ski_pin.engine.batch"}}
    loop["ski_pin.engine.batch"] = {"ski_pin.engine.model"}
    assert cycles(loop) == [["ski_pin.engine.batch", "ski_pin.engine.model"]]
    across = {"ski_pin.machines.ski.leg": {"ski_pin.machines.stewart.platform"}}
    assert len(violations(across)) == 1


#: "No module over about 600 lines; no class over about 300" (the layout issue).
MAX_MODULE_LINES = 600
MAX_CLASS_LINES = 300


@pytest.mark.parametrize("name", sorted(modules()))
def test_rooms_stay_small(name):
    path = modules()[name]
    text = path.read_text()
    assert len(text.splitlines()) <= MAX_MODULE_LINES, name
    for node in ast.parse(text).body:
        if isinstance(node, ast.ClassDef):
            size = node.end_lineno - node.lineno + 1
            assert size <= MAX_CLASS_LINES, f"{name}.{node.name}: {size} lines"
