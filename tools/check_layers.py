"""Check the package's layers (``make lint``; ``tests/test_layers.py`` runs it too).

Rules (README, "Layout"; docs DESIGN "Where the house is going"):

1. Every layer -- each package (``models``, ``sim``, ...) and each root module (``errors``,
   ``verdict``, ...) -- imports only the layers :data:`ALLOWED` lists for it (an allow-list:
   a new package or root module has no rule until one is written, and fails the check). The
   order is core (errors, validation, rotations, the motor, the run contracts ``trajectory``
   and ``events``) <- models <- robot; control, analysis and plan over models; sim drives
   control; design over them; scenarios over all; the face (cli, report, explore, sweep) on
   top. The few arrows the design still breaks are listed one by one in :data:`EXCEPTIONS`
   (module, layer it imports, why), so they cannot grow unnoticed.
2. Only ``reorient.plot`` imports matplotlib.
3. No import cycles inside the package.
4. Every import inside the package names a module that exists (a stale import in a function
   body fails only when it runs).

Every ``import`` statement counts, wherever it is (module level or inside a function), and so
does every ``importlib.import_module(...)`` or ``__import__(...)`` of a constant name (an
f-string counts as its constant prefix, ``f"reorient.scenarios.{name}"`` as
``reorient.scenarios``) and every string constant that is the dotted name of one of the
package's modules (a lazy table's ``"reorient.sim.batch"``): the source is parsed with
:mod:`ast`, nothing is imported. An import under ``if TYPE_CHECKING:`` and a module named in a
string count for rules 1, 2 and 4 (a type from a higher layer is still a dependency on it) but
not for rule 3: they do not run when the module is imported, and a module annotating with the
type of the module that imports it (a writer taking a ``RobotSpec``) is not an import cycle.
An import ``from a.b import c`` is an edge to the module ``a.b.c`` when that module exists,
else to ``a.b``; importing a module is not counted as importing its parent packages.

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
#: the core: layers every layer above it may import
CORE = frozenset({"errors", "constants", "_validate", "_numba", "_kernels", "rotation_kernels",
                  "rotations", "motor", "files", "plausible", "results", "trajectory", "events",
                  "electrical", "verdict"})
#: the face: commands, reports and apps over the scenarios
FACE = frozenset({"cli", "__main__", "report", "explore", "sweep", "studies"})
#: the layers each layer may import (layer: second component of a module's name; ``""`` the
#: front door ``reorient/__init__.py``, which names every public module lazily)
ALLOWED: Mapping[str, frozenset[str]] = {
    "errors": frozenset(),
    "constants": frozenset(),
    "_numba": frozenset(),
    "_validate": frozenset({"errors"}),
    "files": frozenset({"errors"}),
    "plausible": frozenset({"_validate", "errors"}),
    "_kernels": frozenset({"_numba", "errors"}),
    "rotation_kernels": frozenset({"_numba", "constants"}),
    "rotations": frozenset({"_validate", "constants", "errors", "_numba", "rotation_kernels"}),
    "motor": frozenset({"_validate", "constants", "errors"}),
    "results": frozenset({"_validate", "errors", "plot"}),  # plot: the lazy Result.plot forward
    "trajectory": frozenset({"_validate", "errors", "results", "plot"}),
    "events": frozenset({"_validate", "errors", "trajectory"}),
    "electrical": frozenset({"_validate", "errors", "motor", "trajectory"}),
    "verdict": frozenset({"_validate", "errors", "motor", "trajectory"}),
    "models": CORE,
    "robot": CORE | {"models"},
    "analysis": CORE | {"models", "control"},
    "control": CORE | {"models", "plan"},
    "plan": CORE | {"models", "analysis", "control", "robot", "sim", "plot"},  # plot: Plan.plot
    "sim": CORE | {"models", "robot", "control", "plot"},  # plot: the lazy Trajectory.plot
    "design": CORE | {"models", "robot", "analysis", "control", "plan", "sim"},
    "plot": CORE | {"models", "robot", "analysis", "control", "plan", "sim", "design"},
    "scenarios": CORE | {"models", "robot", "analysis", "control", "plan", "sim", "design", "plot"},
    "report": CORE | {"models", "robot", "sim", "plot", "scenarios", "explore"},
    "explore": CORE | {"models", "robot", "analysis", "control", "plan", "sim", "design", "plot",
                       "scenarios"},
    "sweep": CORE | {"models", "robot", "sim", "plot", "scenarios"},
    "studies": frozenset({"scenarios"}),
    "cli": CORE | {"", "models", "robot", "analysis", "control", "plan", "sim", "design", "plot",
                   "scenarios", "report", "explore", "sweep"},  # "": the front door's names
    "__main__": frozenset({"cli"}),
    "": CORE | {"models", "robot", "analysis", "control", "plan", "sim", "design", "scenarios"},
}
#: the arrows the design still breaks, one by one: (module, layer it imports) -> why
EXCEPTIONS: Mapping[tuple[str, str], str] = {}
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


def _named(tree: ast.AST, modules: Mapping[str, Path], package: str
           ) -> list[tuple[str, int, bool]]:
    """``(module, line, runs)`` of every module named in a string: the argument of an
    ``importlib.import_module`` / ``__import__`` call (``runs``: it is an import when the call
    runs; an f-string by its constant prefix), or a string constant that is a module's name."""
    out = []
    calls: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and node.args and (
                (isinstance(node.func, ast.Attribute) and node.func.attr == "import_module")
                or (isinstance(node.func, ast.Name) and node.func.id in ("__import__", "import_module"))):
            arg = node.args[0]
            text = arg.value if isinstance(arg, ast.Constant) and isinstance(arg.value, str) else None
            runs = text is not None  # an f-string names a module of a package: not one module
            if isinstance(arg, ast.JoinedStr) and arg.values and isinstance(arg.values[0], ast.Constant):
                text = str(arg.values[0].value).rstrip(".")
            if text and (text == package or text.startswith(package + ".")):
                out.append((text, node.lineno, runs))
                calls.add(id(arg))
    for node in ast.walk(tree):
        if (isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in calls
                and node.value in modules and node.value != package):
            out.append((node.value, node.lineno, False))
    return out


def imports(src: Path, package: str = PACKAGE) -> list[Import]:
    """Every import of the package's modules (internal and external), one per statement and
    target, with the modules named in strings (module docstring)."""
    modules = module_names(src, package)
    found: dict[Import, None] = {}
    for name, path in modules.items():
        tree = ast.parse(path.read_text(), filename=str(path))
        is_package = path.name == "__init__.py"
        for target, line, runs in _named(tree, modules, package):
            found[Import(name, target, path, line, not runs)] = None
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
                     package: str = PACKAGE, allowed: Mapping[str, frozenset[str]] | None = None,
                     exceptions: Mapping[tuple[str, str], str] | None = None) -> list[Violation]:
    """Rules 1, 2 and 4 of the module docstring (4 only when ``modules`` are given)."""
    allowed = ALLOWED if allowed is None else allowed
    exceptions = EXCEPTIONS if exceptions is None else exceptions
    known = set(modules)
    out = []
    unruled: set[str] = set()
    for imp in found:
        if known and _internal(imp.target, package) and imp.target not in known:
            out.append(Violation(imp.path, imp.line, f"{imp.source} imports {imp.target}, "
                                 "which does not exist"))
            continue
        src_layer = layer(imp.source)
        top = imp.target.split(".")[0]
        if top in PLOTTING and src_layer != PLOT_LAYER:
            out.append(Violation(imp.path, imp.line, f"{imp.source} imports {imp.target}: only "
                                 f"{package}.{PLOT_LAYER} imports matplotlib"))
        if src_layer not in allowed:
            if src_layer not in unruled:
                unruled.add(src_layer)
                out.append(Violation(imp.path, 1, f"{imp.source}: layer {src_layer!r} has no rule "
                                     "in ALLOWED (tools/check_layers.py)"))
            continue
        if _internal(imp.target, package):
            dst_layer = layer(imp.target)
            if (dst_layer != src_layer and dst_layer not in allowed[src_layer]
                    and (imp.source, dst_layer) not in exceptions):
                out.append(Violation(imp.path, imp.line, f"{imp.source} imports {imp.target}: "
                                     f"{src_layer or 'the front door'} may not import {dst_layer}"))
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
