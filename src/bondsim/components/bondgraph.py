"""`BondGraphComponent`: a bond graph used as a part of a component model.

The named external sources of the graph (``Se:u``, ``Sf:v`` without a value) become connector
ports; the graph's causal equations, states, parameters and energy terms become the
component's, in the component's names. The graph keeps its own causality inside; the shared
structural engine sorts the whole model, so a bond-graph inertia rigidly joined to a component
inertia is found as a constrained pair and reduced like any other.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import sympy

from ..core.errors import ModelError
from ..core.expressions import as_expression, parse_expression
from ..core.symbols import derivative_symbol, t
from .component import Component
from .connectors import ELECTRICAL, HYDRAULIC, ROTATIONAL, TRANSLATIONAL, ConnectorType

if TYPE_CHECKING:
    from ..bondgraph.graph import BondGraph

__all__ = ["BondGraphComponent"]

# domains whose across variable is the effort itself (a potential)
_EFFORT_ACROSS = (ELECTRICAL, HYDRAULIC)
# domains whose across variable is the time integral of the flow (a position or angle)
_DISPLACEMENT_ACROSS = (TRANSLATIONAL, ROTATIONAL)


def _port_spec(source: str, spec: Any) -> tuple[ConnectorType, tuple[str, ...]]:
    """(connector type, port names) from ``kind`` or ``(kind, name, ...)``."""
    kind, names = (spec[0], tuple(spec[1:])) if isinstance(spec, (tuple, list)) else (spec, ())
    if not isinstance(kind, ConnectorType):
        raise ModelError(f"port of source {source!r}: expected a connector type (ELECTRICAL, "
                         f"HYDRAULIC, TRANSLATIONAL, ROTATIONAL), optionally with port names "
                         f"as (kind, 'p', 'n'); got {spec!r}")
    if kind not in _EFFORT_ACROSS + _DISPLACEMENT_ACROSS:
        raise ModelError(f"source {source!r}: a {kind.name} port carries {kind.across} and "
                         f"{kind.through}, whose product is not a power; a bond-graph source "
                         "can be exposed as an electrical, hydraulic, translational or "
                         "rotational port")
    if not names:
        names = (f"{source}_p", f"{source}_n") if kind in _EFFORT_ACROSS else (source,)
    if len(names) not in (1, 2) or not all(isinstance(n, str) for n in names):
        raise ModelError(f"source {source!r}: give one port name (referenced to ground) or "
                         f"two (p and n, or flange_a and flange_b), got {names!r}")
    return kind, names


class BondGraphComponent(Component):
    """A bond graph as a component: its external sources become connector ports.

    A source ``Se:u`` or ``Sf:u`` without a value, listed in `ports`, becomes a port: the
    source's equation is replaced by the port's two. The port's across variables follow the
    graph, and its through variable carries the sign of the power, counted into the graph
    when the bond points away from the source and out of it when the bond points into it:

    - electrical and hydraulic (the across variable is the effort): with two pins ``p`` and
      ``n``, ``p.v - n.v`` is the bond's effort and the current into ``p`` (out of ``n``) is
      the bond's flow, or minus it when the bond points into the source; with one pin, its
      potential against ground is the effort. Pins of different ports are not joined inside
      (like the windings of a transformer): each circuit needs its own reference;
    - translational and rotational (the across variable is a position): the rate of the port
      position (of ``flange_b - flange_a`` with two flanges) is the bond's flow, and the
      force or torque the connection exerts on the port (on ``flange_b``, the opposite on
      ``flange_a``) is the bond's effort, or minus it when the bond points into the source
      (the graph then pushes what it is connected to). The port position is a state
      ``q_<source>`` with ``der(q_<source>) = flow``, marked ``select="avoid"``: connected
      to a body that has its own position, the engine eliminates it as a constrained state.

    The graph's states stay states (a storage element in derivative causality is marked
    ``select="avoid"``), its parameters become the component's with their defaults (a
    default that is an expression of other parameters is put in place), its energy terms
    carry over (the supplied power of exposed sources is internal to the model and is
    dropped), and its declared outputs and sensor signals become variables
    ``<name>_<output>``.

    Parameters
    ----------
    name : str
        An identifier; flattened variables are ``<name>_<variable>``.
    graph : BondGraph
    ports : mapping
        Source name -> connector type (`ELECTRICAL`, `HYDRAULIC`, `TRANSLATIONAL`,
        `ROTATIONAL`), or ``(type, port_name, ...)`` with one or two port names. Default
        names: ``<source>_p`` and ``<source>_n`` for electrical and hydraulic, ``<source>``
        (one flange referenced to the ground) for mechanical ports.
    **values
        Parameter values, as for any `Component` (``R1=10``).

    Raises
    ------
    ModelError
        For a source name the graph does not have, an element that is not a Se/Sf source,
        a source with a value, a connector type that carries no power, or an input of the
        graph that is not exposed (a component has no inputs of its own).

    Examples
    --------
    An RL circuit drawn as a bond graph, driven from a component voltage source:

    >>> from bondsim import BondGraph
    >>> from bondsim.components import ELECTRICAL, ComponentModel
    >>> from bondsim.components.library.electrical import Ground, VoltageSource
    >>> bg = BondGraph.from_text("Se:u -> 1:i\\n1:i -> R:R1\\n1:i -> I:L1")
    >>> coil = BondGraphComponent("coil", bg, ports={"u": (ELECTRICAL, "p", "n")}, R1=2.0,
    ...                           L1=0.5)
    >>> model = ComponentModel("rl")
    >>> src, gnd = model.add(VoltageSource("V", V=1.0), Ground("gnd"))
    >>> model.add(coil)
    BondGraphComponent('coil')
    >>> model.connect(src.p, coil.p); model.connect(src.n, coil.n); model.connect(src.n, gnd.p)
    >>> system = model.system()
    >>> system.states, system.f
    ([coil_p_L1], Matrix([[V_V - coil_R1*coil_p_L1/coil_L1]]))
    """

    def __init__(self, name: str, graph: BondGraph, ports: Mapping[str, Any] | None = None,
                 **values: Any):
        from ..bondgraph.graph import BondGraph

        if not isinstance(graph, BondGraph):
            raise ModelError(f"BondGraphComponent {name!r}: expected a BondGraph, got {graph!r}")
        self._graph = graph
        self._port_specs = dict(ports or {})
        self._eqset = graph.equation_set()
        self._inline: dict[sympy.Symbol, sympy.Expr] = {}
        parameters: dict[str, Any] = {}
        pending = list(self._eqset.params.items())
        while pending:
            symbol, default = pending.pop(0)
            if symbol.name in parameters or symbol in self._inline:
                continue
            if default is None or isinstance(default, (int, float, sympy.Number)):
                parameters[symbol.name] = default
                continue
            # an expression of other parameters: put in place, in the local names; the
            # parameters it names (declared with 'param') become the component's too
            self._inline[symbol] = expr = as_expression(default)
            for other in expr.free_symbols - {t}:
                raw = graph.params.get(other.name)
                if isinstance(raw, str):
                    raw = parse_expression(raw)
                pending.append((other, raw))
        for _ in range(len(self._inline)):  # expressions of expressions
            self._inline = {k: v.xreplace(self._inline) for k, v in self._inline.items()}
        self.parameters = parameters  # this instance's parameters (Component reads them)
        super().__init__(name, **values)

    def build(self) -> None:
        graph, eqset = self._graph, self._eqset
        label = f"BondGraphComponent {self.name!r}"
        names: dict[sympy.Symbol, Any] = dict(self._inline)

        # exposed sources -> ports
        sources: dict[str, tuple[ConnectorType, sympy.Expr, sympy.Expr]] = {}
        for source, spec in self._port_specs.items():
            element = graph.elements.get(source)
            if element is None:
                sources_there = [n for n, e in graph.elements.items() if e.kind in ("Se", "Sf",
                                                                                   "MSe", "MSf")]
                raise ModelError(f"{label}: the bond graph has no element {source!r}; its "
                                 f"sources are {', '.join(sources_there) or 'none'}")
            if element.kind not in ("Se", "Sf"):
                raise ModelError(f"{label}: {element.label} is not a Se or Sf source; only "
                                 "external sources can become ports")
            if element.value is not None:
                raise ModelError(f"{label}: {element.label} has a value ({element.value}); "
                                 "remove it to expose the source as a port")
            kind, port_names = _port_spec(source, spec)
            sources[source] = (kind, *self._port(source, kind, port_names))
        hidden = [u.name for u in eqset.inputs if u.name not in sources]
        declared = [u for u in hidden if u not in graph.elements]
        if declared:
            raise ModelError(f"{label}: the bond graph's declared input(s) "
                             f"{', '.join(declared)} have no counterpart in a component; "
                             "make them parameters ('param NAME') or ports of sources")
        if hidden:
            raise ModelError(f"{label}: the source(s) {', '.join(hidden)} of the bond graph are "
                             "not exposed; list each in ports= (a component has no inputs "
                             "of its own) or give it a value in the bond graph")

        # unknowns: states keep their names, bond variables take their readable names
        selection = {x: "avoid" for x in eqset.prefer_dependent}
        selection |= {x: "prefer" for x in eqset.prefer_states}
        selection |= {x: "always" for x in eqset.always_states}
        for x in eqset.states:
            names[x] = self.state(x.name, select=selection.get(x, "default"))
            names[derivative_symbol(x)] = derivative_symbol(names[x])
        taken = {s.name for s in [*self.states, *self.variables]} | set(self.parameters)
        for z in eqset.algebraic:
            readable = eqset.names.get(z, "")
            if not readable.isidentifier() or readable in taken:
                readable = z.name.replace("[", "").replace("]", "")
                while readable in taken:
                    readable += "_"
            taken.add(readable)
            names[z] = self.variable(readable)

        # an exposed source's own equation gives way to the port's two: the across variables
        # follow the graph (potential = effort, or rate of position = flow) and the through
        # variable carries the sign of the power, counted into the graph
        exposed = {graph.elements[s].label for s in sources}
        for source, (kind, across_rate, through) in sources.items():
            bond = graph.bonds_of(source)[0]
            e = names[sympy.Symbol(f"e[{bond.number}]")]
            f = names[sympy.Symbol(f"f[{bond.number}]")]
            sigma = 1 if bond.tail == source else -1
            if kind in _EFFORT_ACROSS:
                self.equation(across_rate, e)
                self.equation(through, sigma * f)
            else:
                self.equation(across_rate, f)
                self.equation(through, sigma * e)

        for eq in eqset.equations:
            if eq.origin not in exposed:
                self.equation(eq.lhs.xreplace(names), eq.rhs.xreplace(names))
        for output, expr in eqset.outputs.items():
            self.equation(self.variable(_fresh(output.name, taken)), expr.xreplace(names))
        for kind, terms in eqset.energy.items():
            for element_name, expr in terms.items():
                if kind == "supplied" and element_name in sources:
                    continue  # power through a port: exchanged with other components
                self.energy(kind, as_expression(expr).xreplace(names))

    def _port(self, source: str, kind: ConnectorType,
              port_names: tuple[str, ...]) -> tuple[sympy.Expr, sympy.Expr]:
        """Declare the port(s) of a source; (across difference or rate of the port position,
        through variable) as expressions of them."""
        ports = [self.add_port(n, kind) for n in port_names]
        if kind in _EFFORT_ACROSS:
            if len(ports) == 2:
                a, b = ports
                self.equation(b.through, -a.through)
                return a.across - b.across, a.through
            return ports[0].across, ports[0].through
        q = self.state(f"q_{source}", select="avoid")
        if len(ports) == 2:
            a, b = ports
            self.equation(a.through, -b.through)
            self.equation(q, b.across - a.across)
            return self.der(q), b.through
        self.equation(q, ports[0].across)
        return self.der(q), ports[0].through


def _fresh(name: str, taken: set[str]) -> str:
    while name in taken:
        name += "_"
    taken.add(name)
    return name
