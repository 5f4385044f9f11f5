"""No import cycle inside photohair/ (the brief: an import cycle is a sign that two jobs share a
room).

The graph is read from the source with :mod:`ast`, every module of the package a node:

- ``import a.b`` depends on ``a.b``; ``from a.b import name`` depends on ``a.b`` (its namespace is
  read) and also on ``a.b.name`` when that is a module.  Packages above a module are not edges
  (Python runs them before any of their modules, whoever imports it).
- Imports inside functions count: a lazy import only hides a cycle from the interpreter; the two
  modules still need each other, which is what the brief calls two jobs in one room.  (A lazy
  import that is no cycle, e.g. of an optional or heavy dependency, is fine.)
- Imports under ``if TYPE_CHECKING:`` do not count: nothing runs them.
"""

from __future__ import annotations

import ast
import textwrap
from pathlib import Path

import photohair

PACKAGE = Path(photohair.__file__).resolve().parent


def _modules(package_dir: Path) -> dict[str, tuple[Path, bool]]:
    """Dotted module name -> (file, is a package's __init__) of every module under a package."""
    mods = {}
    for f in sorted(package_dir.rglob("*.py")):
        parts = list(f.relative_to(package_dir.parent).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        mods[".".join(parts[:-1] if is_pkg else parts)] = (f, is_pkg)
    return mods


def _type_checking(node: ast.AST) -> bool:
    t = getattr(node, "test", None)
    return isinstance(node, ast.If) and (
        (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING")
        or (isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING"))


def import_graph(package_dir: Path) -> dict[str, dict[str, int]]:
    """module -> {module it imports: line of the first such import}, inside the package."""
    mods = _modules(package_dir)

    def known(name: str) -> str | None:
        while name and name not in mods:
            name = name.rpartition(".")[0]
        return name or None

    graph = {}
    for name, (path, is_pkg) in mods.items():
        edges: dict[str, int] = {}

        def add(target: str | None, line: int) -> None:
            if target is not None and target != name:
                edges.setdefault(target, line)

        def visit(node: ast.AST) -> None:
            for child in ast.iter_child_nodes(node):
                if _type_checking(child):
                    continue
                if isinstance(child, ast.Import):
                    for alias in child.names:
                        add(known(alias.name), child.lineno)
                elif isinstance(child, ast.ImportFrom):
                    if child.level:
                        base = name.split(".") if is_pkg else name.split(".")[:-1]
                        base = base[:len(base) - (child.level - 1)]
                        source = ".".join(base + ([child.module] if child.module else []))
                    else:
                        source = child.module or ""
                    add(known(source), child.lineno)
                    for alias in child.names:
                        if f"{source}.{alias.name}" in mods:
                            add(f"{source}.{alias.name}", child.lineno)
                visit(child)

        visit(ast.parse(path.read_text(encoding="utf-8"), filename=str(path)))
        graph[name] = edges
    return graph


def import_cycles(graph: dict[str, dict[str, int]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out = []

    def connect(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            connect(v)
    return out


def _describe(graph, cycle) -> str:
    inside = set(cycle)
    return "\n".join(f"  {a} imports {b} (line {line})" for a in cycle
                     for b, line in sorted(graph[a].items()) if b in inside)


def test_photohair_has_no_import_cycle():
    graph = import_graph(PACKAGE)
    assert len(graph) > 100 and "photohair.style.hairstyle" in graph
    assert "photohair.strand.statics" in graph["photohair.strand"]  # the graph sees imports
    cycles = import_cycles(graph)
    assert not cycles, "import cycles inside photohair/ (split the module that has two jobs, " \
                       "or move the shared piece to the module that owns it):\n" + \
        "\n".join(_describe(graph, c) for c in cycles)


def _package(tmp_path: Path, files: dict) -> Path:
    root = tmp_path / "pkg"
    for rel, text in files.items():
        f = root / rel
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(textwrap.dedent(text))
    return root


def test_the_check_finds_lazy_relative_and_package_cycles(tmp_path):
    root = _package(tmp_path, {
        "__init__.py": "",
        # a lazy import closing a cycle
        "a.py": "import pkg.b\n",
        "b.py": "def f():\n    from pkg.a import x\n",
        # a package whose __init__ imports a module that reads the package's namespace
        "sub/__init__.py": "from pkg.sub.c import y\n",
        "sub/c.py": "from pkg.sub import _k\n",
        "sub/_k.py": "",
        # a relative import closing a cycle
        "d.py": "from . import e\n",
        "e.py": "from .d import z\n",
        # neither: a submodule imported by its full name, and a TYPE_CHECKING import
        "sub2/__init__.py": "from pkg.sub2.f import w\n",
        "sub2/f.py": "import pkg.sub2._k as k\nfrom typing import TYPE_CHECKING\n"
                     "if TYPE_CHECKING:\n    from pkg.g import v\n",
        "sub2/_k.py": "",
        "g.py": "import pkg.sub2.f\n",
    })
    graph = import_graph(root)
    assert graph["pkg.sub.c"] == {"pkg.sub": 1, "pkg.sub._k": 1}
    assert sorted(import_cycles(graph)) == [["pkg.a", "pkg.b"], ["pkg.d", "pkg.e"],
                                    ["pkg.sub", "pkg.sub.c"]]
