"""The layering of the design, read from the source: front ends -> core -> back ends.

Every module under ``src/bondsim`` is parsed with :mod:`ast` (nothing is imported) and each
import statement becomes an arrow between the parts of the package:

- front ends, which describe a model: ``bondgraph``, ``lagrange``, ``components``;
- the core, the hub: ``core`` and the constants of ``config``;
- back ends, which use a model: ``simulate``, ``analysis``, ``control``, ``io``, ``export``,
  ``viz``, ``cli``, ``edit``;
- the public façade, ``bondsim/__init__.py`` and ``bondsim/signals.py``, which re-export names
  at their public address. It may import anything; nothing inside the package imports it.

The rules (issue 12, "The rules are tested"; issue 13, "no code from strings"):

1. The core imports no front end and no back end. It reaches a back end only through the one
   helper ``_backend(module)`` of ``core/system.py`` (with a literal module name, so this test
   sees the arrow), inside its convenience methods such as ``System.simulate``.
2. A front end imports no back end at module level, and lazily only in the few one-line
   convenience methods named in `FRONT_END_DELEGATIONS`.
3. The parts form no import cycle: not with the imports made when a module loads, and not
   when the lazy imports inside functions are counted too (the sanctioned delegations of
   rules 1 and 2 excepted).
4. No private name (``_x``) is imported from, or read off a module of, another part.
5. No ``sympify``, ``parse_expr``, ``eval``, ``exec``, ``compile`` or ``__import__`` call in
   ``src/``, and no ``sympy.S`` of anything but a number, except ``sympify(..., strict=True)``
   in ``core/expressions.py``, which builds internal values and refuses text.

Imports under ``if TYPE_CHECKING:`` run only for type checkers; they may name back-end types
(the return type of a delegation) but never make the core depend on a front end.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import networkx as nx
import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "bondsim"

FRONT_ENDS = frozenset({"bondgraph", "lagrange", "components"})
CORE = frozenset({"core", "config"})
BACK_ENDS = frozenset({"simulate", "analysis", "control", "io", "export", "viz", "cli", "edit"})
FACADE = frozenset({"bondsim", "signals"})

# The core's one way into a back end: (file, function).
BACKEND_HELPER = ("core/system.py", "_backend")
# Functions that import a module named by a variable: (file, function).
DYNAMIC_IMPORTERS = {
    BACKEND_HELPER,
    ("core/errors.py", "optional_import"),  # optional third-party packages, never bondsim
    ("__init__.py", "__getattr__"),  # the façade's lazily loaded names
}
# A front end's convenience methods that may import a back end, each one line long:
# (file, qualified function name) -> the back-end module it delegates to.
FRONT_END_DELEGATIONS = {
    ("bondgraph/graph.py", "BondGraph.draw"): "bondsim.viz.drawing",
    ("bondgraph/graph.py", "BondGraph._repr_svg_"): "bondsim.viz.drawing",
}
# The one place allowed to call sympify: internal values, with strict=True (no text).
SYMPIFY_ALLOWED = "core/expressions.py"
CODE_FROM_STRINGS = frozenset({"sympify", "parse_expr"})
BUILTINS_RUNNING_CODE = frozenset({"eval", "exec", "compile", "__import__"})


@dataclass(frozen=True)
class Arrow:
    """One import statement (or one name of a ``from`` import), from a module to a module."""

    path: str  # file of the importing module, relative to src/bondsim
    line: int
    source: str  # importing module, e.g. "bondsim.bondgraph.graph"
    target: str  # imported module, e.g. "bondsim.viz.drawing"
    name: str | None  # the name taken with ``from target import name``, if any
    function: str | None  # qualified name of the enclosing function; None: at load time
    type_checking: bool  # under ``if TYPE_CHECKING:``

    @property
    def lazy(self) -> bool:
        return self.function is not None

    def __str__(self) -> str:
        where = f" in {self.function}" if self.function else ""
        what = f"{self.target}.{self.name}" if self.name else self.target
        return f"{self.path}:{self.line}{where}: imports {what}"


@dataclass
class Module:
    """A parsed source file."""

    path: str
    name: str
    is_package: bool
    tree: ast.Module


@dataclass
class Source:
    """Every module of a package tree and the arrows between them."""

    root: Path
    modules: dict[str, Module] = field(default_factory=dict)
    arrows: list[Arrow] = field(default_factory=list)

    @classmethod
    def read(cls, root: Path) -> Source:
        source = cls(root)
        for file in sorted(root.rglob("*.py")):
            relative = file.relative_to(root)
            parts = [root.name, *relative.with_suffix("").parts]
            is_package = parts[-1] == "__init__"
            if is_package:
                parts.pop()
            module = Module(relative.as_posix(), ".".join(parts), is_package,
                            ast.parse(file.read_text(encoding="utf-8"), str(file)))
            source.modules[module.name] = module
        for module in source.modules.values():
            source.arrows += _Imports(source, module).arrows
        return source

    def part(self, module: str) -> str:
        """The part of the package a module belongs to: ``core``, ``viz``, ``cli``, ..."""
        pieces = module.split(".")
        return pieces[1] if len(pieces) > 1 else pieces[0]

    def resolve(self, module: Module, level: int, name: str | None) -> str:
        if level == 0:
            return name or ""
        base = module.name.split(".")
        if not module.is_package:
            base.pop()
        base = base[: len(base) - (level - 1)]
        return ".".join(base + ([name] if name else []))

    def internal(self, target: str) -> str | None:
        """The package module an import names, or None for anything outside the package."""
        while target and target not in self.modules:
            target = target.rpartition(".")[0]
        return target or None


def layer(part: str) -> str:
    for name, parts in (("front end", FRONT_ENDS), ("core", CORE), ("back end", BACK_ENDS),
                        ("façade", FACADE)):
        if part in parts:
            return name
    return "unclassified"


class _Imports(ast.NodeVisitor):
    """Collects the arrows of one module, with their enclosing function and guard."""

    def __init__(self, source: Source, module: Module):
        self.source, self.module = source, module
        self.scope: list[str] = []
        self.functions = 0
        self.type_checking = False
        self.arrows: list[Arrow] = []
        self.visit(module.tree)

    def arrow(self, node: ast.stmt, target: str, name: str | None) -> None:
        internal = self.source.internal(target)
        if internal is None:
            return
        self.arrows.append(Arrow(self.module.path, node.lineno, self.module.name, internal, name,
                                 ".".join(self.scope) if self.functions else None,
                                 self.type_checking))

    def visit_Import(self, node: ast.Import) -> None:
        for alias in node.names:
            self.arrow(node, alias.name, None)

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        base = self.source.resolve(self.module, node.level, node.module)
        for alias in node.names:
            submodule = f"{base}.{alias.name}"
            if submodule in self.source.modules:
                self.arrow(node, submodule, None)
            else:
                self.arrow(node, base, alias.name)

    def visit_If(self, node: ast.If) -> None:
        test = node.test
        guard = (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
            isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")
        if not guard:
            self.generic_visit(node)
            return
        before, self.type_checking = self.type_checking, True
        for child in node.body:
            self.visit(child)
        self.type_checking = before
        for child in node.orelse:
            self.visit(child)

    def visit_ClassDef(self, node: ast.ClassDef) -> None:
        self.scope.append(node.name)
        self.generic_visit(node)
        self.scope.pop()

    def visit_FunctionDef(self, node: ast.FunctionDef | ast.AsyncFunctionDef) -> None:
        self.scope.append(node.name)
        self.functions += 1
        self.generic_visit(node)
        self.functions -= 1
        self.scope.pop()

    visit_AsyncFunctionDef = visit_FunctionDef


def functions(tree: ast.Module) -> Iterator[tuple[str, ast.FunctionDef | ast.AsyncFunctionDef]]:
    """Every function and method of a module with its qualified name."""

    def walk(node: ast.AST, prefix: str):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                name = f"{prefix}{child.name}"
                yield name, child
                yield from walk(child, name + ".")
            elif isinstance(child, ast.ClassDef):
                yield from walk(child, f"{prefix}{child.name}.")
            else:
                yield from walk(child, prefix)

    yield from walk(tree, "")


def calls_in(source: Source) -> Iterator[tuple[Module, str | None, ast.Call]]:
    """Every call of every module, with its enclosing function's qualified name."""
    for module in source.modules.values():
        inside: dict[int, str] = {}
        for name, function in functions(module.tree):
            for node in ast.walk(function):
                inside[id(node)] = name  # innermost function wins: walk visits outer first
        for node in ast.walk(module.tree):
            if isinstance(node, ast.Call):
                yield module, inside.get(id(node)), node


def called_name(call: ast.Call) -> str | None:
    if isinstance(call.func, ast.Name):
        return call.func.id
    if isinstance(call.func, ast.Attribute):
        return call.func.attr
    return None


def literal(node: ast.AST) -> str | None:
    return node.value if isinstance(node, ast.Constant) and isinstance(node.value, str) else None


# --- the checks: each returns one line "file:line: what" per violation -------------------------


def unclassified_parts(source: Source) -> list[str]:
    parts = {source.part(name) for name in source.modules}
    return [f"{part}: not in FRONT_ENDS, CORE, BACK_ENDS or FACADE of {Path(__file__).name}"
            for part in sorted(parts) if layer(part) == "unclassified"]


def core_violations(source: Source) -> list[str]:
    """Rule 1: the core imports no front end or back end; it delegates through `_backend`."""
    out = []
    for arrow in source.arrows:
        if layer(source.part(arrow.source)) != "core":
            continue
        target = layer(source.part(arrow.target))
        if target == "front end" or target == "façade":
            out.append(f"{arrow} (the core imports no {target})")
        elif target == "back end" and not arrow.type_checking:
            out.append(f"{arrow} (the core reaches a back end only through "
                       f"{BACKEND_HELPER[1]}() of {BACKEND_HELPER[0]})")
    for module, function, call in calls_in(source):
        if layer(source.part(module.name)) != "core" or called_name(call) != BACKEND_HELPER[1]:
            continue
        target = literal(call.args[0]) if call.args else None
        where = f"{module.path}:{call.lineno} in {function}"
        if target is None:
            out.append(f"{where}: {BACKEND_HELPER[1]}() needs a literal module name")
            continue
        full = target if target.startswith("bondsim.") else f"bondsim.{target.lstrip('.')}"
        if full not in source.modules:
            out.append(f"{where}: {BACKEND_HELPER[1]}({target!r}) names no module of bondsim")
        elif layer(source.part(full)) != "back end":
            out.append(f"{where}: {BACKEND_HELPER[1]}({target!r}) is not a back end")
    return out


def dynamic_import_violations(source: Source) -> list[str]:
    """Imports by a name in a variable hide arrows: only the listed functions may make them."""
    out = []
    for module, function, call in calls_in(source):
        if called_name(call) not in ("import_module", "__import__"):
            continue
        if (module.path, function) not in DYNAMIC_IMPORTERS:
            out.append(f"{module.path}:{call.lineno} in {function}: "
                       f"{called_name(call)}() outside {sorted(DYNAMIC_IMPORTERS)}")
    return out


def one_line_delegation(function: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    """A body of an import and one statement (after the docstring)."""
    body = list(function.body)
    if body and isinstance(body[0], ast.Expr) and literal(body[0].value) is not None:
        body.pop(0)
    imports = [s for s in body if isinstance(s, ast.Import | ast.ImportFrom)]
    return len(imports) == 1 and len(body) == 2


def front_end_violations(source: Source) -> list[str]:
    """Rule 2: a front end imports no back end but in its named one-line delegations."""
    out = []
    bodies = {(m.path, name): node for m in source.modules.values()
              for name, node in functions(m.tree)}
    for arrow in source.arrows:
        if layer(source.part(arrow.source)) != "front end":
            continue
        target = layer(source.part(arrow.target))
        if target == "façade":
            out.append(f"{arrow} (a front end imports no façade: it would load every back end)")
        if target != "back end" or arrow.type_checking:
            continue
        allowed = FRONT_END_DELEGATIONS.get((arrow.path, arrow.function or ""))
        if not arrow.lazy:
            out.append(f"{arrow} (a front end imports no back end)")
        elif allowed != arrow.target:
            out.append(f"{arrow} (a front end imports no back end; a one-line convenience "
                       "method may, when it is named in FRONT_END_DELEGATIONS)")
        elif not one_line_delegation(bodies[arrow.path, arrow.function]):
            out.append(f"{arrow} (a convenience delegation is an import and one statement)")
    return out


def delegation(source: Source, arrow: Arrow) -> bool:
    return FRONT_END_DELEGATIONS.get((arrow.path, arrow.function or "")) == arrow.target


def cycles(source: Source, arrows: list[Arrow]) -> list[str]:
    """Cycles of the graph of parts (the façade left out), each with the arrows that make it."""
    graph = nx.DiGraph()
    for arrow in arrows:
        a, b = source.part(arrow.source), source.part(arrow.target)
        if a != b and layer(a) != "façade" and layer(b) != "façade":
            graph.add_edge(a, b)
            graph.edges[a, b].setdefault("arrows", []).append(arrow)
    out = []
    for component in nx.strongly_connected_components(graph):
        if len(component) < 2:
            continue
        edges = [(a, b) for a, b in graph.subgraph(component).edges]
        lines = [f"  {a} -> {b}: {graph.edges[a, b]['arrows'][0]}"
                 + (f" (+{len(graph.edges[a, b]['arrows']) - 1} more)"
                    if len(graph.edges[a, b]["arrows"]) > 1 else "")
                 for a, b in sorted(edges)]
        out.append(f"cycle through {', '.join(sorted(component))}:\n" + "\n".join(lines))
    return out


def load_time_cycles(source: Source) -> list[str]:
    """Rule 3, imports made while modules load."""
    return cycles(source, [a for a in source.arrows if not a.lazy and not a.type_checking])


def lazy_cycles(source: Source) -> list[str]:
    """Rule 3, every import that can run, the sanctioned delegations excepted."""
    return cycles(source, [a for a in source.arrows
                           if not a.type_checking and not delegation(source, a)])


def private_name_violations(source: Source) -> list[str]:
    """Rule 4: no ``_name`` taken from another part, by import or by attribute."""
    out = []

    def private(name: str) -> bool:
        return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))

    for arrow in source.arrows:
        if source.part(arrow.source) == source.part(arrow.target):
            continue
        pieces = arrow.target.split(".")[1:] + ([arrow.name] if arrow.name else [])
        if any(private(piece) for piece in pieces):
            out.append(f"{arrow} (a private name of another part)")
    for module in source.modules.values():
        foreign = {}  # local name -> module of another part bound to it
        for node in ast.walk(module.tree):
            if isinstance(node, ast.ImportFrom):
                base = source.resolve(module, node.level, node.module)
                for alias in node.names:
                    full = f"{base}.{alias.name}"
                    if full in source.modules and source.part(full) != source.part(module.name):
                        foreign[alias.asname or alias.name] = full
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.asname and alias.name in source.modules and (
                            source.part(alias.name) != source.part(module.name)):
                        foreign[alias.asname] = alias.name
        out.extend(f"{module.path}:{node.lineno}: reads {foreign[node.value.id]}.{node.attr} "
                   "(a private name of another part)" for node in ast.walk(module.tree)
                   if isinstance(node, ast.Attribute) and private(node.attr)
                   and isinstance(node.value, ast.Name) and node.value.id in foreign)
    return out


def code_from_string_violations(source: Source) -> list[str]:
    """Rule 5: nothing in src/ turns a string into code or into a sympy expression unsafely."""
    out = []
    sympy_s = set()
    for module in source.modules.values():
        for node in ast.walk(module.tree):
            if isinstance(node, ast.ImportFrom) and node.module == "sympy":
                sympy_s |= {(module.path, a.asname or a.name) for a in node.names if a.name == "S"}
    for module, function, call in calls_in(source):
        name = called_name(call)
        where = f"{module.path}:{call.lineno}" + (f" in {function}" if function else "")
        if name in CODE_FROM_STRINGS:
            strict = any(k.arg == "strict" and isinstance(k.value, ast.Constant)
                         and k.value.value is True for k in call.keywords)
            if not (name == "sympify" and strict and module.path == SYMPIFY_ALLOWED):
                out.append(f"{where}: {name}() (use bondsim.core.expressions.as_expression or "
                           "parse_expression)")
        elif name in BUILTINS_RUNNING_CODE and isinstance(call.func, ast.Name):
            out.append(f"{where}: {name}() runs code from a string")
        elif name == "S" and (
                (isinstance(call.func, ast.Attribute) and isinstance(call.func.value, ast.Name)
                 and call.func.value.id == "sympy")
                or (isinstance(call.func, ast.Name) and (module.path, "S") in sympy_s)):
            if not all(isinstance(a, ast.Constant) and isinstance(a.value, int | float)
                       and not isinstance(a.value, bool) for a in call.args):
                out.append(f"{where}: sympy.S() sympifies its argument (use as_expression)")
    return out


CHECKS = {
    "every part has a layer": unclassified_parts,
    "core imports no front end or back end": core_violations,
    "dynamic imports only in the listed functions": dynamic_import_violations,
    "front ends import no back end": front_end_violations,
    "no import cycle at load time": load_time_cycles,
    "no import cycle counting lazy imports": lazy_cycles,
    "no private name across parts": private_name_violations,
    "no code from strings": code_from_string_violations,
}


def _file_and_line(violation: str) -> tuple[str, int]:
    path, _, rest = violation.partition(":")
    line = rest.partition(":")[0].partition(" ")[0]
    return path, int(line) if line.isdigit() else 0


def _file_and_line(violation: str) -> tuple[str, int]:
    path, _, rest = violation.partition(":")
    line = rest.partition(":")[0].partition(" ")[0]
    return path, int(line) if line.isdigit() else 0


@pytest.fixture(scope="module")
def source() -> Source:
    return Source.read(SRC)


@pytest.mark.parametrize("check", list(CHECKS), ids=list(CHECKS))
def test_the_source_keeps_the_rule(source, check):
    violations = sorted(CHECKS[check](source), key=_file_and_line)
    assert not violations, f"{check}:\n" + "\n".join(violations)


# --- the checks themselves, on a small made-up package -----------------------------------------

TOY = {
    "__init__.py": "from .bondgraph.graph import BondGraph\n",
    "config.py": "LIMIT = 3\n",
    "core/__init__.py": "",
    "core/system.py": (
        "import importlib\n"
        "from ..bondgraph import graph\n"  # core -> front end
        "def _backend(module):\n"
        "    return importlib.import_module('bondsim.' + module)\n"
        "class System:\n"
        "    def simulate(self):\n"
        "        return _backend('simulate.run').simulate(self)\n"
        "    def poles(self):\n"
        "        from ..analysis.poles import poles\n"  # lazy import, not the helper
        "        return poles(self)\n"
        "    def bad(self):\n"
        "        return _backend('bondgraph.graph')\n"  # the helper used for a front end
    ),
    "core/expressions.py": (
        "import sympy\n"
        "def as_expression(v):\n"
        "    return sympy.sympify(v, strict=True)\n"
    ),
    "bondgraph/__init__.py": "",
    "bondgraph/graph.py": (
        "from typing import TYPE_CHECKING\n"
        "from ..core.system import System\n"
        "if TYPE_CHECKING:\n"
        "    from ..viz.drawing import Drawing\n"  # allowed: only for type checkers
        "class BondGraph:\n"
        "    def draw(self):\n"
        "        '''Draw.'''\n"
        "        from ..viz.drawing import draw\n"
        "        return draw(self)\n"
        "    def _repr_svg_(self):\n"
        "        from ..viz.drawing import draw\n"
        "        x = draw(self)\n"
        "        return x.svg\n"  # two statements: not a one-line delegation
        "    def simulate(self):\n"
        "        from ..simulate.run import simulate\n"  # not in the allowlist
        "        return simulate(self)\n"
    ),
    "simulate/__init__.py": "",
    "simulate/run.py": (
        "import sympy\n"
        "from ..core.system import System\n"
        "from ..core import expressions\n"
        "def simulate(s):\n"
        "    from ..viz.plots import plot\n"  # lazy: simulate -> viz
        "    exec('1')\n"
        "    expressions._parser('x')\n"  # private attribute of another part
        "    return sympy.sympify(s), sympy.S(2), sympy.S(s)\n"
    ),
    "analysis/__init__.py": "",
    "analysis/poles.py": "from ..core.expressions import _private\ndef poles(s): pass\n",
    "viz/__init__.py": "",
    "viz/drawing.py": "from ..bondgraph.graph import BondGraph\ndef draw(g): pass\n",
    "viz/plots.py": "from ..simulate import run\ndef plot(): pass\n",  # viz -> simulate
}


@pytest.fixture(scope="module")
def toy(tmp_path_factory) -> Source:
    root = tmp_path_factory.mktemp("toy") / "bondsim"
    for path, text in TOY.items():
        (root / path).parent.mkdir(parents=True, exist_ok=True)
        (root / path).write_text(text)
    return Source.read(root)


def test_arrows_are_resolved_with_their_function_and_guard(toy):
    arrows = {(a.path, a.line): a for a in toy.arrows}
    assert arrows["core/system.py", 2].target == "bondsim.bondgraph.graph"
    assert arrows["core/system.py", 2].function is None
    assert arrows["core/system.py", 9].function == "System.poles"
    assert (arrows["core/system.py", 9].target, arrows["core/system.py", 9].name) == (
        "bondsim.analysis.poles", "poles")
    assert arrows["bondgraph/graph.py", 4].type_checking
    assert arrows["simulate/run.py", 3].target == "bondsim.core.expressions"
    assert not any(a.target.startswith("sympy") for a in toy.arrows)


def test_the_core_rule_finds_each_kind_of_violation(toy):
    found = "\n".join(core_violations(toy))
    assert "core/system.py:2: imports bondsim.bondgraph.graph (the core imports no front end)" \
        in found
    assert "core/system.py:9 in System.poles: imports bondsim.analysis.poles.poles" in found
    assert "core/system.py:12 in System.bad: _backend('bondgraph.graph') is not a back end" \
        in found
    assert "simulate.run" not in found and len(core_violations(toy)) == 3


def test_the_front_end_rule_allows_only_named_one_line_delegations(toy):
    found = front_end_violations(toy)
    assert len(found) == 2, found
    assert "BondGraph._repr_svg_" in found[0] and "an import and one statement" in found[0]
    assert "BondGraph.simulate" in found[1] and "FRONT_END_DELEGATIONS" in found[1]


def test_cycles_are_found_at_load_time_and_with_lazy_imports(toy):
    assert load_time_cycles(toy) == [
        "cycle through bondgraph, core:\n"
        "  bondgraph -> core: bondgraph/graph.py:2: imports bondsim.core.system.System\n"
        "  core -> bondgraph: core/system.py:2: imports bondsim.bondgraph.graph"
    ]
    lazy = "\n".join(lazy_cycles(toy))
    assert "simulate -> viz: simulate/run.py:5 in simulate: imports bondsim.viz.plots.plot" in lazy
    assert "viz -> simulate: viz/plots.py:1: imports bondsim.simulate.run" in lazy
    assert "BondGraph.draw" not in lazy  # the sanctioned delegation


def test_private_names_across_parts_are_found(toy):
    assert private_name_violations(toy) == [
        "analysis/poles.py:1: imports bondsim.core.expressions._private "
        "(a private name of another part)",
        "simulate/run.py:7: reads bondsim.core.expressions._parser "
        "(a private name of another part)",
    ]


def test_code_from_strings_is_found(toy):
    assert code_from_string_violations(toy) == [
        "simulate/run.py:6 in simulate: exec() runs code from a string",
        "simulate/run.py:8 in simulate: sympify() (use bondsim.core.expressions.as_expression "
        "or parse_expression)",
        "simulate/run.py:8 in simulate: sympy.S() sympifies its argument (use as_expression)",
    ]


def test_dynamic_imports_and_unclassified_parts(toy):
    assert dynamic_import_violations(toy) == []  # core/system.py:_backend is listed
    assert unclassified_parts(toy) == []
