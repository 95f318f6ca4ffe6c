"""The harness's layout: no import cycle between its modules, no module past the size a reader
takes in at once (unless allow-listed with a reason), and the one registry of models used."""
from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HARNESS = ROOT / "harness"
MAX_LINES = 500
# modules allowed past MAX_LINES, each with the reason it is one coherent thing
LONG_MODULES = {
    "harness/emulate.py": "one virtual Arduino: the pseudo-terminal, the sketch's byte stream and its injected faults",
}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(HARNESS.rglob("*.py"))}


def imports(name: str, path: Path, known: set[str]) -> set[str]:
    """The harness modules `name` imports anywhere in its file (functions included: an import
    hidden in a function to dodge a cycle is still a cycle)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
        else:
            continue
        for t in targets:
            # a submodule import also runs its packages' __init__
            while t and t not in known:
                t = t.rpartition(".")[0]
            if t and t != name:
                out.add(t)
    return out


def find_cycle(graph: dict[str, set[str]]) -> list[str]:
    """One import cycle as a list of modules (first == last), or [] when the graph is acyclic."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> list[str]:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state:
                found = visit(m)
                if found:
                    return found
        stack.pop()
        state[n] = 2
        return []

    for n in sorted(graph):
        if n not in state:
            found = visit(n)
            if found:
                return found
    return []


def graph() -> dict[str, set[str]]:
    mods = modules()
    known = set(mods)
    g = {}
    for name, path in mods.items():
        deps = imports(name, path, known)
        # `import harness.x` inside harness/x/... names its own package: not an edge to itself
        g[name] = {d for d in deps if not name.startswith(d + ".")}
    return g


def test_the_cycle_finder_finds_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) == []


def test_the_graph_sees_relative_and_nested_imports():
    g = graph()
    assert "harness.chain" in g["harness.scenario"]  # from . import chain
    assert "harness.paper.study" in g["harness.paper.report"]  # from .study import Study
    assert "harness.compare" in g["harness.paper.study"]  # from .. import compare
    assert "harness.paper.figures" in g["harness.verbs.paper"]  # inside run()


def test_no_import_cycle_in_the_harness():
    cycle = find_cycle(graph())
    assert not cycle, "import cycle: " + " -> ".join(cycle)


def test_no_harness_module_is_too_long():
    too_long = {}
    for name, path in modules().items():
        rel = path.relative_to(ROOT).as_posix()
        n = len(path.read_text(encoding="utf-8").splitlines())
        if n > MAX_LINES and rel not in LONG_MODULES:
            too_long[rel] = n
    assert not too_long, f"over {MAX_LINES} lines (split them, or allow-list one with its reason): {too_long}"
    for rel in LONG_MODULES:
        assert (ROOT / rel).exists(), f"{rel} is allow-listed but does not exist"


def test_one_home_for_g_n_and_the_axes():
    """G_N and AXES are defined once (fmu_src/common/variables.py) and imported everywhere else."""
    from fmu_src.common.variables import AXES, G_N

    assert G_N == 9.80665  # standard gravity (3rd CGPM, 1901), the g of every datasheet
    assert AXES == ("x", "y", "z")
    home = ROOT / "fmu_src" / "common" / "variables.py"
    copies = []
    for folder in ("harness", "tests", "tools", "fmu_src"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            if path == home:
                continue
            for node in ast.parse(path.read_text(encoding="utf-8")).body:
                if isinstance(node, ast.Assign):
                    targets = node.targets
                else:
                    targets = [node.target] if isinstance(node, ast.AnnAssign) else []
                for t in targets:
                    if isinstance(t, ast.Name) and t.id in ("G_N", "AXES"):
                        copies.append(f"{path.relative_to(ROOT)}:{node.lineno} {t.id}")
    assert not copies, f"defined again (import it from fmu_src.common.variables): {copies}"
