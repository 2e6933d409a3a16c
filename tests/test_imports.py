"""Import structure: no cycles, and imports point down the pipeline (DESIGN.md section 2).

Every ``import`` in ``linkc/`` (module level or inside functions, ``TYPE_CHECKING`` blocks
excepted) is an edge between two linkc modules. The test fails naming the offending edge.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "linkc"

#: layer of each top-level part; a module may import its own layer's modules (within its
#: package) and lower layers, never higher ones
LAYERS: dict[str, int] = {
    "errors": 0,
    "files": 0,  # reading regular files without blocking (issue 15): stdlib only
    "budgets": 1,  # resource budgets (issue 15): errors only
    "source": 1,
    "expr": 1,
    "colors": 1,
    "joint_types": 1,  # the joint-type registry: errors only (numpy/sympy lazily)
    "schema": 2,
    "literals": 2,  # plain numeric literals read without sympy (the parser for the rest)
    "csv_input": 3,  # CSV tables of the command line (pose --sets, synth --points)
    "interop": 3,
    "compiler": 3,
    "geometry": 4,
    "numeric": 5,
    "symbolic": 6,
    "export": 7,
    "design": 8,
    "serve": 8,
    "check": 9,
    "api": 9,
    "cli": 10,
    "__main__": 11,
    "__init__": 11,
}

#: edges allowed although they cross layers upwards or sideways (with the reason)
ALLOWED: dict[tuple[str, str], str] = {
    # the one Newton/LM core depends on numpy only; the compiler assembles with it
    ("compiler", "numeric.core"): "numeric.core is a leaf: numpy and errors only",
    ("compiler", "numeric.blocks"): "numeric.blocks is a leaf: numpy, numeric.core and "
                                    "numeric.small only",
}

#: parts that must never import each other, in either direction, whatever the layers say
FORBIDDEN: dict[str, set[str]] = {
    "interop": {"compiler", "geometry", "numeric", "symbolic", "export", "design", "serve"},
    "numeric": {"symbolic", "export"},
    "compiler": {"geometry"},
}

#: parts below which ``source`` and ``schema`` are never imported (the resolved stage is the
#: end of parsing)
NO_PARSING = {"numeric", "symbolic", "export", "geometry", "design", "serve"}


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _is_type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING")


def _imports(path: Path) -> list[tuple[str, int]]:
    """(imported linkc module, line) of every runtime import in ``path``."""
    module = _module_name(path)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    tree = ast.parse(path.read_text(), str(path))
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and _is_type_checking(node):
            for sub in node.body:
                for inner in ast.walk(sub):
                    skip.add(id(inner))
    out = []
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names if a.name.split(".")[0] == "linkc"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "linkc":
                continue
            if node.module is None or target in _packages():
                # ``from linkc.x import y`` may import a submodule y
                for a in node.names:
                    sub = f"{target}.{a.name}"
                    out.append((sub if sub in _modules() else target, node.lineno))
            else:
                out.append((target, node.lineno))
    return out


def _all_files() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def _modules() -> set[str]:
    return {_module_name(p) for p in _all_files()}


def _packages() -> set[str]:
    return {_module_name(p) for p in _all_files() if p.name == "__init__.py"}


def _part(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _subpart(module: str) -> str:
    return ".".join(module.split(".")[1:3])


@functools.cache
def _edges() -> tuple[tuple[str, str, str], ...]:
    """(importer, imported, "file:line") for every linkc -> linkc import (parsed once)."""
    out = []
    for path in _all_files():
        src = _module_name(path)
        for target, line in _imports(path):
            if target != src and target != "linkc":
                out.append((src, target, f"{path.relative_to(PACKAGE.parent)}:{line}"))
    return tuple(out)


def test_every_part_has_a_layer() -> None:
    parts = {_part(m) for m in _modules()}
    assert parts <= set(LAYERS), f"parts without a layer: {sorted(parts - set(LAYERS))}"


def test_imports_point_down_the_pipeline() -> None:
    bad = []
    for src, dst, where in _edges():
        a, b = _part(src), _part(dst)
        if a == b:
            continue
        if (a, _subpart(dst)) in ALLOWED:
            continue
        if LAYERS[b] >= LAYERS[a] or b in FORBIDDEN.get(a, set()):
            bad.append(f"{where}: {src} -> {dst}")
        elif a in NO_PARSING and b in ("source", "schema"):
            bad.append(f"{where}: {src} -> {dst} (the resolved stage is the end of parsing)")
    assert not bad, "imports against the pipeline direction:\n" + "\n".join(bad)


def test_no_import_cycles() -> None:
    graph: dict[str, set[str]] = {}
    where: dict[tuple[str, str], str] = {}
    modules = _modules()
    for src, dst, loc in _edges():
        while dst not in modules and "." in dst:  # an attribute imported from a module
            dst = dst.rpartition(".")[0]
        if dst in _packages() and dst != src:
            # importing a package runs its __init__, which is the package's own module
            pass
        graph.setdefault(src, set()).add(dst)
        where.setdefault((src, dst), loc)
    # Tarjan's strongly connected components
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    cycles: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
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
                cycles.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    lines = []
    for comp in cycles:
        members = set(comp)
        edges = [f"  {where[(a, b)]}: {a} -> {b}" for a in comp for b in sorted(graph.get(a, ()))
                 if b in members]
        lines.append("cycle among " + ", ".join(comp) + ":\n" + "\n".join(edges))
    assert not cycles, "\n".join(lines)
