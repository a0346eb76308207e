"""The tree's layers, read from the source: arrows point down, no cycles, small modules.

aira_drake/ (the numpy core) never imports systems/ (Drake LeafSystems and whatever runs
episodes) nor Meshcat; no two project modules import each other, directly or through
others, function-local imports included; scripts import the installed package instead
of editing sys.path.
"""

import ast
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
PACKAGES = ("aira_drake", "systems")
MAX_MODULE_LINES = 500  # past ~500 lines a module usually holds two concepts


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(REPO).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def project_modules() -> dict[str, Path]:
    return {_module_name(p): p for package in PACKAGES
            for p in sorted((REPO / package).rglob("*.py"))}


def imported_names(path: Path, module: str) -> set[str]:
    """Every module name `path` imports, at any depth of its code."""
    names = set()
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            names.add(base)
            names.update(f"{base}.{alias.name}" for alias in node.names)
    return names


def project_imports() -> dict[str, set[str]]:
    """module -> the project modules it imports (a package counts as its __init__)."""
    modules = project_modules()
    return {name: {n for n in imported_names(path, name) if n in modules and n != name}
            for name, path in modules.items()}


def test_the_core_never_imports_systems_or_meshcat():
    offenders = []
    for name, path in project_modules().items():
        if not name.startswith("aira_drake"):
            continue
        for imported in imported_names(path, name):
            if imported.split(".")[0] == "systems" or "meshcat" in imported.lower():
                offenders.append(f"{name} imports {imported}")
    assert not offenders, offenders


def _cycle_from(start: str, graph: dict[str, set[str]]) -> list[str] | None:
    """A path start -> ... -> start through the graph, if there is one."""
    stack, seen = [(start, [start])], set()
    while stack:
        node, path = stack.pop()
        for nxt in sorted(graph.get(node, ())):
            if nxt == start:
                return path + [start]
            if nxt not in seen:
                seen.add(nxt)
                stack.append((nxt, path + [nxt]))
    return None


def test_no_import_cycles_among_project_modules():
    graph = project_imports()
    # A package's empty __init__ imports nothing; importing `a.b` from `a` is not a cycle.
    cycles = [c for c in (_cycle_from(m, graph) for m in graph) if c]
    assert not cycles, cycles[0]


def test_cycle_detection_finds_a_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycle_from("a", graph) == ["a", "b", "c", "a"]
    assert _cycle_from("d", graph) is None


def test_relative_imports_are_resolved_to_project_modules(tmp_path):
    source = tmp_path / "m.py"
    source.write_text("from .geometry import SceneGeometry\nfrom .. import frames\n")
    names = imported_names(source, "aira_drake.scene.m")
    assert {"aira_drake.scene.geometry", "aira_drake.frames"} <= names


def test_no_module_is_over_the_size_of_one_concept():
    long = {name: n for name, path in project_modules().items()
            if (n := len(path.read_text().splitlines())) > MAX_MODULE_LINES}
    assert not long, long


def test_scripts_do_not_edit_sys_path():
    offenders = [p.name for p in sorted((REPO / "scripts").glob("*.py"))
                 if "sys.path" in p.read_text()]
    assert not offenders, offenders
