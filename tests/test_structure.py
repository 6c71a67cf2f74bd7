"""The package's structure: no import cycle among mpsflood modules, no private name imported across modules.

Both walk every ``import`` statement of ``mpsflood/**/*.py`` with ``ast`` (function-level imports included), with
relative imports resolved; ``from pkg import name`` counts as an import of ``pkg.name`` when that is a module.
"""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _modules(top: str) -> dict[str, Path]:
    mods = {}
    for path in sorted((ROOT / top).rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = path
    return mods


def _imports(name: str, path: Path, known) -> list[tuple[str, list[str], int]]:
    """(module imported, names taken from it, line) for every import in the file."""
    is_pkg = path.name == "__init__.py"
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(a.name, [], node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_pkg else name.split(".")[:-1]
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            names = [a.name for a in node.names]
            other = [n for n in names if f"{target}.{n}" not in known]
            if other:  # names the module defines (a submodule alone is an import of that submodule)
                out.append((target, other, node.lineno))
            out += [(f"{target}.{n}", [], node.lineno) for n in names if f"{target}.{n}" in known]
    return out


def _graph(top: str):
    mods = _modules(top)
    return mods, {m: {t for t, _, _ in _imports(m, p, mods) if t in mods and t != m} for m, p in mods.items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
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

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_walker_sees_function_level_and_relative_imports():
    mods, graph = _graph("mpsflood")
    assert "mpsflood.config" in mods and "mpsflood.bench" in mods
    # cli imports the runner inside a command function, relatively: the walker must see it
    assert "mpsflood.runner" in graph["mpsflood.cli"]
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycle_among_mpsflood_modules():
    _, graph = _graph("mpsflood")
    assert _cycles(graph) == []


def test_no_private_name_imported_across_modules():
    bad = []
    for top in ("mpsflood", "tests", "benchmarks"):
        mods = _modules(top) if (ROOT / top).is_dir() else {}
        known = set(mods) | set(_modules("mpsflood"))
        for name, path in mods.items():
            for target, names, line in _imports(name, path, known):
                if target in known and target != name:
                    bad += [f"{path.relative_to(ROOT)}:{line}: from {target} import {n}"
                            for n in names if n.startswith("_") and not n.startswith("__")]
    assert bad == []


# numba has no public way to name a dispatcher, and its cache keys on the name (mpsflood.kernels.jit.stable_uuid:
# without it no run finds its kernels in the cache)
PRIVATE_ALLOWED = {"mpsflood/kernels/jit.py: k._set_uuid"}


def test_no_private_attribute_of_another_module_object():
    """``sim._stop_signal``-style reads of another module's private state (a name bound by an import, or a
    ``Simulation`` the caller made) are spelled through public names (but for :data:`PRIVATE_ALLOWED`, each with
    its reason)."""
    bad = []
    for path in _modules("mpsflood").values():
        tree = ast.parse(path.read_text(), str(path))
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__")
                    and isinstance(node.value, ast.Name) and node.value.id not in ("self", "cls")):
                if f"{path.relative_to(ROOT)}: {node.value.id}.{node.attr}" not in PRIVATE_ALLOWED:
                    bad.append(f"{path.relative_to(ROOT)}:{node.lineno}: {node.value.id}.{node.attr}")
    assert bad == []
