"""The dependency rules of the layout (``docs/architecture.md``), checked statically.

Every ``import`` / ``from ... import`` statement of every module of ``simulator``,
``envs`` and ``agents`` is read from the source (ast), wherever it stands: at module
level or inside a function (lazy imports count: a circle of lazy imports is still a
circle, it only fails later). Relative imports are resolved against the module's
package; ``from pkg import name`` is an edge to the module ``pkg.name`` when that is a
module, else to ``pkg``. The definition checked: the directed graph of these edges has
no cycle (Tarjan's strongly connected components are all single modules without a
self-edge), and the layers point one way: ``simulator`` imports none of gymnasium,
torch, stable-baselines3, ``envs`` or ``agents``; ``envs`` imports nothing of ``agents``.
"""

from __future__ import annotations

import ast
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("simulator", "envs", "agents")
FORBIDDEN = {
    "simulator": {"gymnasium", "torch", "stable_baselines3", "sb3_contrib", "envs", "agents"},
    "envs": {"agents"},
}


def module_files(root: Path, packages) -> dict[str, Path]:
    """Dotted module name -> source file, for every ``*.py`` under the packages."""
    mods = {}
    for pkg in packages:
        for d, dirs, files in os.walk(root / pkg):
            dirs[:] = [x for x in dirs if x != "__pycache__"]
            for f in files:
                if f.endswith(".py"):
                    rel = (Path(d) / f).relative_to(root).with_suffix("")
                    parts = list(rel.parts)
                    if parts[-1] == "__init__":
                        parts = parts[:-1]
                    mods[".".join(parts)] = Path(d) / f
    return mods


def imports_of(name: str, path: Path, known: set[str]) -> set[str]:
    """Every module ``name`` imports (project modules resolved; others by their name)."""
    is_pkg = path.name == "__init__.py"
    package = name if is_pkg else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module
            for a in node.names:
                sub = f"{mod}.{a.name}"
                out.add(sub if sub in known else mod)
    return out


def import_graph(root: Path, packages) -> dict[str, set[str]]:
    mods = module_files(root, packages)
    known = set(mods)
    return {m: imports_of(m, p, known) for m, p in mods.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module, or with a self-edge
    (Tarjan 1972), restricted to the graph's own nodes."""
    index, low, stack, on, comps = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in graph:
                continue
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
            if len(comp) > 1 or v in graph[v]:
                comps.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return comps


def test_the_walker_finds_a_lazy_relative_circle(tmp_path):
    """The check itself: a circle closed only by a relative import inside a function
    (the shape ``cycle.py`` <-> ``reynolds_loop.py`` had) is found, and a chain is not."""
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "a.py").write_text("from . import b\n")
    (pkg / "sub" / "b.py").write_text("def f():\n    from ..sub.a import x\n")
    (pkg / "c.py").write_text("from pkg.sub import a\n")
    g = import_graph(tmp_path, ("pkg",))
    assert g["pkg.sub.a"] == {"pkg.sub.b"} and g["pkg.sub.b"] == {"pkg.sub.a"}
    assert cycles(g) == [["pkg.sub.a", "pkg.sub.b"]]
    (pkg / "sub" / "b.py").write_text("def f():\n    import numpy\n")
    assert cycles(import_graph(tmp_path, ("pkg",))) == []


def test_no_import_circle_in_the_three_packages():
    graph = import_graph(ROOT, PACKAGES)
    assert len(graph) > 40  # every module was read
    assert cycles(graph) == []


@pytest.mark.parametrize("layer", sorted(FORBIDDEN))
def test_layers_point_one_way(layer):
    bad = {
        (m, dep)
        for m, deps in import_graph(ROOT, PACKAGES).items()
        if m.split(".")[0] == layer
        for dep in deps
        if dep.split(".")[0] in FORBIDDEN[layer]
    }
    assert bad == set()
