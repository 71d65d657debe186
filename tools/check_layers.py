"""Check the package's layers (``make lint``; ``tests/test_layers.py`` runs it too).

Rules (README, "Layout"; docs DESIGN "Where the house is going"):

1. ``models`` and ``robot`` import nothing from analysis, design, control, sim, scenarios,
   plot, cli (nor the runner modules ``studies``, ``demo``).
2. ``analysis`` and ``design`` import no plotting (``reorient.plot``, matplotlib).
3. Only ``reorient.plot`` imports matplotlib.
4. Nothing below the runners imports them: no layer other than ``scenarios`` itself, the
   runner re-exports and ``cli`` imports ``scenarios`` or ``cli``; ``explore`` (the export
   and the browser app of a scenario file) is a runner too.
5. No import cycles inside the package.
6. Every import inside the package names a module that exists (a stale import in a function
   body fails only when it runs).

Every ``import`` statement counts, wherever it is (module level or inside a function): the
source is parsed with :mod:`ast`, nothing is imported. An import under ``if TYPE_CHECKING:``
counts for rules 1-4 and 6 (a type from a higher layer is still a dependency on it) but not
for rule 5: it never runs, and a module annotating with the type of the module that imports
it (a writer taking a ``RobotSpec``) is not an import cycle. An import
``from a.b import c`` is an edge to the module ``a.b.c`` when that module exists, else to
``a.b``; importing a module is not counted as importing its parent packages.

Usage: ``python tools/check_layers.py [SRC_DIR]`` (default ``src``); prints one line per
violation as ``path:line: message`` and exits 1 if there is any.
"""

from __future__ import annotations

import ast
import sys
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

PACKAGE = "reorient"
#: layers (second component of a module's name) that may not import the listed layers
RUNNERS = frozenset({"scenarios", "cli", "studies", "demo", "explore"})
FORBIDDEN: Mapping[str, frozenset[str]] = {
    "models": frozenset({"analysis", "design", "control", "sim", "plot"}) | RUNNERS,
    "robot": frozenset({"analysis", "design", "control", "sim", "plot"}) | RUNNERS,
    "analysis": frozenset({"plot"}) | RUNNERS,
    "design": frozenset({"plot"}) | RUNNERS,
    "control": RUNNERS,
    "sim": RUNNERS,
    "plot": RUNNERS,
    "results": RUNNERS,
}
#: external packages only ``plot`` may import
PLOTTING = frozenset({"matplotlib", "pylab", "mpl_toolkits"})
PLOT_LAYER = "plot"


@dataclass(frozen=True)
class Import:
    """One import statement's target, as seen in ``path`` at ``line``."""

    source: str
    target: str
    path: Path
    line: int
    type_only: bool = False
    """Under ``if TYPE_CHECKING:`` (never executed)."""


@dataclass(frozen=True)
class Violation:
    path: Path
    line: int
    message: str

    def __str__(self) -> str:
        return f"{self.path}:{self.line}: {self.message}"


def module_names(src: Path, package: str = PACKAGE) -> dict[str, Path]:
    """Dotted name -> file of every module of ``package`` under ``src``."""
    out = {}
    for path in sorted((src / package).rglob("*.py")):
        parts = list(path.relative_to(src).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _resolve(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    """Absolute name of ``from <...> import`` in ``module`` (relative levels resolved)."""
    if node.level == 0:
        return node.module or ""
    base = module.split(".")
    base = base if is_package else base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join([*base, node.module] if node.module else base)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or \
        (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _import_nodes(tree: ast.AST) -> list[tuple[ast.Import | ast.ImportFrom, bool]]:
    """Every import statement of ``tree`` and whether it sits under ``if TYPE_CHECKING:``."""
    out = []
    stack: list[tuple[ast.AST, bool]] = [(tree, False)]
    while stack:
        node, type_only = stack.pop()
        if isinstance(node, ast.Import | ast.ImportFrom):
            out.append((node, type_only))
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            stack += [(child, True) for child in node.body]
            stack += [(child, type_only) for child in node.orelse]
            continue
        stack += [(child, type_only) for child in ast.iter_child_nodes(node)]
    return sorted(out, key=lambda item: item[0].lineno)


def imports(src: Path, package: str = PACKAGE) -> list[Import]:
    """Every import of the package's modules (internal and external), one per statement and
    target."""
    modules = module_names(src, package)
    found: dict[Import, None] = {}
    for name, path in modules.items():
        tree = ast.parse(path.read_text(), filename=str(path))
        is_package = path.name == "__init__.py"
        for node, type_only in _import_nodes(tree):
            if isinstance(node, ast.Import):
                found.update((Import(name, a.name, path, node.lineno, type_only), None)
                             for a in node.names)
            else:
                base = _resolve(name, is_package, node)
                for a in node.names:
                    sub = f"{base}.{a.name}"
                    target = sub if sub in modules else base
                    found[Import(name, target, path, node.lineno, type_only)] = None
    return list(found)


def layer(module: str) -> str:
    """``reorient.models.biped`` -> ``models``; ``reorient.cli`` -> ``cli``; the root -> ``""``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _internal(target: str, package: str) -> bool:
    return target == package or target.startswith(package + ".")


def layer_violations(found: Iterable[Import], modules: Iterable[str] = (),
                     package: str = PACKAGE) -> list[Violation]:
    """Rules 1-4 and 6 of the module docstring (6 only when ``modules`` are given)."""
    known = set(modules)
    out = []
    for imp in found:
        if known and _internal(imp.target, package) and imp.target not in known:
            out.append(Violation(imp.path, imp.line, f"{imp.source} imports {imp.target}, "
                                 "which does not exist"))
        src_layer = layer(imp.source)
        top = imp.target.split(".")[0]
        if top in PLOTTING and src_layer != PLOT_LAYER:
            out.append(Violation(imp.path, imp.line, f"{imp.source} imports {imp.target}: only "
                                 f"{package}.{PLOT_LAYER} imports matplotlib"))
        if _internal(imp.target, package):
            dst_layer = layer(imp.target)
            if dst_layer in FORBIDDEN.get(src_layer, frozenset()) and dst_layer != src_layer:
                out.append(Violation(imp.path, imp.line, f"{imp.source} imports {imp.target}: "
                                     f"{src_layer} may not import {dst_layer}"))
    return out


def cycles(found: Iterable[Import], package: str = PACKAGE) -> list[list[str]]:
    """Strongly connected components (more than one module, or a self-import) of the
    package's graph of executed imports, each sorted; Tarjan's algorithm, iterative."""
    graph: dict[str, set[str]] = {}
    for imp in found:
        graph.setdefault(imp.source, set())
        if _internal(imp.target, package) and not imp.type_only:
            graph[imp.source].add(imp.target)
            graph.setdefault(imp.target, set())
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1 or node in graph[node]:
                    out.append(sorted(component))
    return out


def _path(graph: Mapping[str, set[str]], start: str, goal: str) -> list[str]:
    """Shortest import chain ``start -> ... -> goal`` (breadth first; ``goal`` reachable)."""
    parent = {start: start}
    queue = [start]
    while goal not in parent:
        node = queue.pop(0)
        for child in sorted(graph[node]):
            parent.setdefault(child, node)
            queue.append(child)
    chain = [goal]
    while chain[-1] != start:
        chain.append(parent[chain[-1]])
    return chain[::-1]


def cycle_violations(found: list[Import], package: str = PACKAGE) -> list[Violation]:
    """One violation per import statement that closes an import cycle (rule 5), with the
    shortest cycle through it."""
    out = []
    for component in cycles(found, package):
        members = set(component)
        inside = [i for i in found
                  if i.source in members and i.target in members and not i.type_only]
        graph: dict[str, set[str]] = {m: set() for m in component}
        for imp in inside:
            graph[imp.source].add(imp.target)
        for imp in inside:
            chain = [imp.source, *_path(graph, imp.target, imp.source)]
            out.append(Violation(imp.path, imp.line, f"import cycle: {' -> '.join(chain)}"))
    return out


def check(src: Path, package: str = PACKAGE) -> list[Violation]:
    """Every violation of the rules under ``src``, sorted by file and line."""
    found = imports(src, package)
    return sorted(layer_violations(found, module_names(src, package), package)
                  + cycle_violations(found, package),
                  key=lambda v: (str(v.path), v.line, v.message))


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    src = Path(args[0]) if args else Path("src")
    violations = check(src)
    for v in violations:
        print(v)
    if violations:
        print(f"{len(violations)} layer violation(s)", file=sys.stderr)
    return 1 if violations else 0


if __name__ == "__main__":
    raise SystemExit(main())
