"""The package's layout holds: the subpackages follow the flow of a run, no module imports
in a circle, no module grows past its size, and the layout page names every module.

The imports are read from the sources (module level, ``TYPE_CHECKING`` blocks left out:
they never run), so a circle that only works because of an import order is found too.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "decm_fast"
KERNELS = ROOT / "kernels"

# the flow of a run: a subpackage imports only from its own level or those below
LEVELS = {"errors": 0, "threads": 0, "kernels": 0, "scene": 1, "mesh": 2, "model": 3,
          "solvers": 4, "contact": 5, "fracture": 5, "output": 6, "analysis": 7, "cli": 8,
          "": 8}
# about 500 lines a module (issue 27); these are the few just above it, each one thing:
# the changing model's one class, the paper's stabilisation cycles, one element's meshing
# with Triangle, the Cell Method kernels
MAX_LINES = 500
ABOVE = {"decm_fast/model/model.py": 560, "decm_fast/solvers/stabilisation.py": 530,
         "decm_fast/mesh/element.py": 520, "kernels/cell_method.py": 520}


def modules() -> dict[str, Path]:
    """Every module by its dotted name (the kernels as installed, decm_fast.kernels)."""
    out = {}
    for base, prefix in ((PACKAGE, ["decm_fast"]), (KERNELS, ["decm_fast", "kernels"])):
        for f in sorted(base.rglob("*.py")):
            parts = prefix + list(f.relative_to(base).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = f
    return out


def runtime_imports(name: str, path: Path, known: set) -> set:
    """The package modules ``name`` imports when it is imported (module level, also inside
    ``if``/``try``, but not under ``TYPE_CHECKING``)."""
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    out = set()

    def visit(nodes):
        for node in nodes:
            if isinstance(node, ast.If):
                if "TYPE_CHECKING" not in ast.dump(node.test):
                    visit(node.body)
                visit(node.orelse)
            elif isinstance(node, ast.Try):
                visit(node.body + node.orelse + node.finalbody)
                for h in node.handlers:
                    visit(h.body)
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package[:len(package) - node.level + 1]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                for alias in node.names:  # a submodule imported by name, or a name in it
                    sub = f"{target}.{alias.name}"
                    out.add(sub if sub in known else target)
            elif isinstance(node, ast.Import):
                out.update(a.name for a in node.names)

    visit(ast.parse(path.read_text(encoding="utf-8")).body)
    return {m for m in out if m in known and m != name}


def import_graph() -> dict[str, set]:
    mods = modules()
    known = set(mods)
    return {name: runtime_imports(name, path, known) for name, path in mods.items()}


def subpackage(name: str) -> str:
    parts = name.split(".")
    return parts[1] if len(parts) > 1 else ""


def cycles(graph: dict[str, set]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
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


def test_no_module_imports_in_a_circle():
    graph = import_graph()
    # a package's __init__ imports its modules, which may import names from the package:
    # that edge back to the package is no circle of modules
    graph = {m: {d for d in deps if not m.startswith(d + ".")} for m, deps in graph.items()}
    assert cycles(graph) == []


def test_the_cycle_finder_finds_a_circle():
    # so that the test above can fail
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_the_subpackages_follow_the_flow_of_a_run():
    wrong = []
    for name, deps in import_graph().items():
        here = subpackage(name)
        for dep in deps:
            there = subpackage(dep)
            if there != here and LEVELS[there] > LEVELS[here]:
                wrong.append(f"{name} imports {dep}")
    assert not wrong, "imports against the flow scene -> mesh -> model -> solvers -> " \
                      "contact -> output -> analysis:\n" + "\n".join(wrong)


def test_every_subpackage_has_a_level():
    assert {subpackage(m) for m in modules()} <= set(LEVELS)


@pytest.mark.parametrize("path", sorted(str(p.relative_to(ROOT)) for p in modules().values()))
def test_no_module_grows_past_its_size(path):
    lines = len((ROOT / path).read_text(encoding="utf-8").splitlines())
    assert lines <= ABOVE.get(path, MAX_LINES), f"{path}: {lines} lines"


def test_the_layout_page_names_every_module():
    # docs/explanation/layout.md lists each subpackage's modules: a module that is added,
    # moved or removed changes the page in the same commit
    page = (ROOT / "docs" / "explanation" / "layout.md").read_text(encoding="utf-8")
    named = set(re.findall(r"`((?:decm_fast|kernels)/[\w/]+\.py)`", page))
    have = {str(p.relative_to(ROOT)) for p in modules().values()}
    assert have - named == set(), f"not on the layout page: {sorted(have - named)}"
    assert named - have == set(), f"on the layout page, not in the package: {sorted(named - have)}"
