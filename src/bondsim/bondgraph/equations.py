"""From a causal bond graph to the flat equation set of the shared structural engine.

Every element and junction contributes its equations written in the causal form its strokes
give (the engine takes that form as its first matching and checks it). Bond efforts and flows
are the engine's algebraic unknowns and never survive into the System.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from numbers import Number
from typing import TYPE_CHECKING, Any

import sympy

from ..core.equations import Equation, EquationSet
from ..core.errors import ModelError, ParseError
from ..core.expressions import parse_expression
from ..core.symbols import derivative_symbol, t
from .elements import (
    GY,
    MGY,
    MTF,
    TF,
    C,
    De,
    Df,
    Dq,
    Element,
    I,
    Junction,
    MSe,
    MSf,
    One,
    R,
    Se,
    Sensor,
    Sf,
    Storage,
    TwoPort,
    Zero,
)

if TYPE_CHECKING:
    from .causality import CausalityReport
    from .graph import BondGraph

__all__ = ["build_equations", "EquationListing", "listing"]

_STATE_NAME = re.compile(r"[qp]_\w+")


class _Namespace:
    """Every name a model's expressions can use, and the symbols behind them."""

    def __init__(self, graph: BondGraph):
        self.graph = graph
        self.e = {b.number: sympy.Symbol(f"e[{b.number}]") for b in graph.bonds}
        self.f = {b.number: sympy.Symbol(f"f[{b.number}]") for b in graph.bonds}
        self.bond = {name: graph.bonds_of(name) for name in graph.elements}
        self.states: dict[str, sympy.Symbol] = {}
        for element in graph.elements.values():
            if isinstance(element, C):
                self.states[f"q_{element.name}"] = sympy.Symbol(f"q_{element.name}")
            elif isinstance(element, I):
                self.states[f"p_{element.name}"] = sympy.Symbol(f"p_{element.name}")
        self.inputs = {
            e.name: sympy.Symbol(e.name)
            for e in graph.elements.values()
            if isinstance(e, (Se, Sf)) and e.value is None
        }
        for name in graph.inputs:
            if name in graph.elements or name in self.inputs:
                raise ModelError(f"input {name!r} is also the name of an element")
            self.inputs[name] = sympy.Symbol(name)
        self.params: dict[sympy.Symbol, Any] = {}
        self.signals: dict[str, sympy.Expr] = {}
        self.sensor_states: list[tuple[sympy.Symbol, sympy.Expr, Sensor]] = []
        for sensor in (e for e in graph.elements.values() if isinstance(e, Sensor)):
            self.signals[sensor.name] = self._measure(sensor)

    # -- names ------------------------------------------------------------------------------
    def param(self, name: str) -> sympy.Symbol:
        symbol = sympy.Symbol(name)
        if symbol not in self.params:
            default = self.graph.params.get(name)
            if isinstance(default, str):
                default = parse_expression(default)
            self.params[symbol] = default
            for other in sympy.sympify(default).free_symbols if default is not None else ():
                self.param(other.name)  # a default in other parameters brings them along
        return symbol

    def resolver(self, local: Mapping[str, sympy.Expr]) -> Callable[[str], sympy.Expr]:
        def resolve(name: str) -> sympy.Expr:
            if name in local:
                return local[name]
            if name == "t":
                return t
            for table in (self.states, self.inputs, self.signals):
                if name in table:
                    return table[name]
            element = self.graph.elements.get(name)
            if isinstance(element, (Se, Sf)):
                raise KeyError(f"{element.label} has a value; use e({name}) or f({name})")
            if isinstance(element, Junction):
                raise KeyError(f"{element.label} is a junction; use e({name}) or f({name})")
            if element is None and name not in self.graph.params and _STATE_NAME.fullmatch(name):
                raise KeyError(
                    f"unknown name {name!r}: there is no C or I element named {name[2:]!r}; "
                    f"declare it with 'param {name}' if it is a parameter"
                )
            return self.param(name)

        return resolve

    def references(self) -> dict[str, Callable[[str], sympy.Expr]]:
        return {"e": self.effort_of, "f": self.flow_of, "q": self.state_of("q", C),
                "p": self.state_of("p", I)}

    def _element(self, name: str) -> Element:
        element = self.graph.elements.get(name)
        if element is None:
            raise KeyError(f"no element named {name!r}")
        return element

    def effort_of(self, name: str) -> sympy.Expr:
        element = self._element(name)
        if element.ports == 1 or isinstance(element, Zero):
            return self.e[self.bond[name][0].number]
        raise KeyError(f"{element.label} has no single effort; read it on a one-port or 0-junction")

    def flow_of(self, name: str) -> sympy.Expr:
        element = self._element(name)
        if element.ports == 1 or isinstance(element, One):
            return self.f[self.bond[name][0].number]
        raise KeyError(f"{element.label} has no single flow; read it on a one-port or 1-junction")

    def state_of(self, prefix: str, kind: type) -> Callable[[str], sympy.Expr]:
        def read(name: str) -> sympy.Expr:
            element = self._element(name)
            if not isinstance(element, kind):
                raise KeyError(f"{prefix}({name}): {element.label} is not a {kind.kind} element")
            return self.states[f"{prefix}_{name}"]

        return read

    def _measure(self, sensor: Sensor) -> sympy.Expr:
        target = self.graph.elements[sensor.at]
        try:
            if isinstance(sensor, De):
                return self.effort_of(target.name)
            if isinstance(sensor, Df):
                return self.flow_of(target.name)
            prefix, kind, read = ("q", C, self.flow_of) if isinstance(sensor, Dq) else \
                ("p", I, self.effort_of)
            if isinstance(target, kind):
                return self.states[f"{prefix}_{target.name}"]
            state = sympy.Symbol(f"{prefix}_{sensor.name}")
            self.sensor_states.append((state, read(target.name), sensor))
            return state
        except KeyError as error:
            raise ModelError(f"sensor {sensor.label} at {target.label}: {error.args[0]}") from None

    # -- values -----------------------------------------------------------------------------
    def value(self, element: Element, raw: Any, what: str,
              local: Mapping[str, sympy.Expr] | None = None) -> sympy.Expr:
        """An element parameter as a sympy expression, every name resolved."""
        resolve = self.resolver(local or {})
        where = f"{element.label}: {what} = {raw}"
        try:
            if isinstance(raw, str):
                return parse_expression(raw, resolve, references=self.references())
            if isinstance(raw, sympy.Basic):
                return raw.xreplace({s: resolve(s.name) for s in raw.free_symbols})
            if isinstance(raw, Number) and not isinstance(raw, bool):
                return sympy.sympify(raw)
        except ParseError as error:
            column = None
            if element.column is not None and error.column is not None:
                column = element.column + error.column - 1
            raise ParseError(f"{where}: {error.message}", line=element.line, column=column,
                             source=self.graph.source) from None
        except KeyError as error:
            raise ParseError(f"{where}: {error.args[0]}", line=element.line,
                             source=self.graph.source) from None
        raise ModelError(f"{where}: expected a number, a sympy expression or a string")


def _sign(element: Element, bond: Any, standard_in: bool) -> int:
    """+1 when the bond's direction is the element's standard power direction at that end."""
    return 1 if (bond.head == element.name) == standard_in else -1


def build_equations(graph: BondGraph, report: CausalityReport) -> EquationSet:
    """The equations of a graph whose causality is assigned, for `bondsim.core.structure`.

    The outputs are those of the graph's sensors and declared outputs.
    """
    ns = _Namespace(graph)
    receiver = report.strokes
    equations: list[Equation] = []
    states: list[sympy.Symbol] = []
    prefer_dependent: list[sympy.Symbol] = []
    origins: dict[sympy.Symbol, str] = {}
    dynamic = set(ns.states.values()) | set(ns.inputs.values()) | set(
        ns.e.values()) | set(ns.f.values()) | {s for s, _, _ in ns.sensor_states}

    energy: dict[str, dict[str, sympy.Expr]] = {"stored": {}, "supplied": {}, "dissipated": {}}

    def add(lhs, rhs, element, solve_for):
        equations.append(Equation(lhs, rhs, element.label, solve_for))

    def check_constant(element: Element, value: sympy.Expr, what: str, modulated: type):
        if value.free_symbols & dynamic:
            raise ModelError(
                f"{element.label}: {what} = {element.value} depends on states, inputs or "
                f"signals; use {modulated.kind}:{element.name} for a modulated element"
            )

    for element in graph.elements.values():
        if isinstance(element, Sensor):
            continue
        bonds = ns.bond[element.name]
        if element.ports == 1:
            bond = bonds[0]
            e, f = ns.e[bond.number], ns.f[bond.number]
            s = _sign(element, bond, element.orientation == "in")
            effort_in = receiver[bond.number] == element.name
            power_in = e * f if bond.head == element.name else -e * f
            if isinstance(element, R):
                energy["dissipated"][element.name] = power_in
            if isinstance(element, (Se, Sf)):
                energy["supplied"][element.name] = -power_in
                is_se = isinstance(element, Se)
                value = ns.inputs.get(element.name)
                if value is None:
                    value = ns.value(element, element.value, element.keys[0])
                    if not isinstance(element, (MSe, MSf)):
                        check_constant(element, value, element.keys[0], MSe if is_se else MSf)
                if is_se:
                    add(e, value, element, e)
                else:
                    add(f, s * value, element, f)
            elif isinstance(element, R):
                local = {"e": e, "f": s * f}
                if element.key == "flow":
                    add(f, s * ns.value(element, element.value, "flow", local), element,
                        f if effort_in else e)
                elif element.key == "effort":
                    add(e, ns.value(element, element.value, "effort", local), element,
                        f if effort_in else e)
                else:
                    r = ns.value(element, element.value or ns.param(element.name), "resistance")
                    if effort_in:
                        add(f, s * e / r, element, f)
                    else:
                        add(e, r * s * f, element, e)
            elif isinstance(element, Storage):
                is_c = isinstance(element, C)
                x = ns.states[("q_" if is_c else "p_") + element.name]
                dx = derivative_symbol(x)
                states.append(x)
                origins[x] = element.label
                integral = effort_in != is_c
                if not integral:
                    prefer_dependent.append(x)
                local = {"e": e, "f": s * f, "q" if is_c else "p": x}
                raw = element.value if element.value is not None else ns.param(element.name)
                if is_c:
                    if element.key == "effort":
                        law = ns.value(element, raw, "effort", local)
                    elif element.key == "stiffness":
                        law = ns.value(element, raw, "stiffness") * x
                    else:
                        law = x / ns.value(element, raw, "compliance")
                    add(e, law, element, e if integral else None)
                    add(dx, s * f, element, dx if integral else f)
                    energy["stored"][element.name] = _stored(law.xreplace({e: 0, f: 0}), x)
                else:
                    if element.key == "flow":
                        law = ns.value(element, raw, "flow", local)
                    else:
                        law = x / ns.value(element, raw, element.key or "inertance")
                    add(f, s * law, element, f if integral else None)
                    add(dx, e, element, dx if integral else e)
                    energy["stored"][element.name] = _stored(law, x)
        elif isinstance(element, TwoPort):
            b1, b2 = graph.two_port_bonds(element.name)
            e1, f1, e2, f2 = ns.e[b1.number], ns.f[b1.number], ns.e[b2.number], ns.f[b2.number]
            s1, s2 = _sign(element, b1, True), _sign(element, b2, False)
            m = ns.value(element, element.value if element.value is not None
                         else ns.param(element.name), "modulus")
            if not isinstance(element, (MTF, MGY)):
                check_constant(element, m, "modulus", MTF if isinstance(element, TF) else MGY)
            port1_effort_in = receiver[b1.number] == element.name
            if isinstance(element, TF):  # e1 = m*e2, F2 = m*F1
                if port1_effort_in:
                    add(e2, e1 / m, element, e2)
                    add(f1, s1 * s2 * f2 / m, element, f1)
                else:
                    add(e1, m * e2, element, e1)
                    add(f2, s1 * s2 * m * f1, element, f2)
            elif isinstance(element, GY):  # e1 = r*F2, e2 = r*F1
                if port1_effort_in:
                    add(f2, s2 * e1 / m, element, f2)
                    add(f1, s1 * e2 / m, element, f1)
                else:
                    add(e1, m * s2 * f2, element, e1)
                    add(e2, m * s1 * f1, element, e2)
        elif isinstance(element, Junction):
            zero = isinstance(element, Zero)
            common, summed = (ns.e, ns.f) if zero else (ns.f, ns.e)
            strong = next(b for b in bonds
                          if (receiver[b.number] == element.name) == zero)
            sigma = {b.number: 1 if b.head == element.name else -1 for b in bonds}
            for b in bonds:
                if b is not strong:
                    add(common[b.number], common[strong.number], element, common[b.number])
            rest = sum((sigma[b.number] * summed[b.number] for b in bonds if b is not strong),
                       sympy.Integer(0))
            add(summed[strong.number], -sigma[strong.number] * rest, element,
                summed[strong.number])

    for state, rate, sensor in ns.sensor_states:
        states.append(state)
        origins[state] = sensor.label
        equations.append(Equation(derivative_symbol(state), rate, sensor.label,
                                  derivative_symbol(state)))

    output_exprs: dict[sympy.Symbol, sympy.Expr] = {}
    for sensor in (e for e in graph.elements.values() if isinstance(e, Sensor)):
        output_exprs[sympy.Symbol(sensor.name)] = ns.signals[sensor.name]
    _add_outputs(ns, output_exprs, graph.outputs)

    names: dict[sympy.Symbol, str] = {}
    for bond in graph.bonds:
        origins[ns.e[bond.number]] = f"effort on {bond}"
        origins[ns.f[bond.number]] = f"flow on {bond}"
        ends = [n for n in (bond.head, bond.tail) if graph.elements[n].ports == 1]
        label = ends[0] if ends else f"{bond.tail}_{bond.head}"
        names[ns.e[bond.number]], names[ns.f[bond.number]] = f"e_{label}", f"f_{label}"
    algebraic = [v for b in graph.bonds for v in (ns.e[b.number], ns.f[b.number])]
    return EquationSet(
        states=states, algebraic=algebraic, equations=equations,
        inputs=list(ns.inputs.values()), params=ns.params, outputs=output_exprs,
        prefer_dependent=prefer_dependent, origins=origins, names=names, energy=energy,
    )


def _stored(law: sympy.Expr, x: sympy.Symbol) -> sympy.Expr:
    """Energy stored as the integral of the constitutive law over the state, from 0 to x.

    Linear laws integrate by formula; others through sympy, and NaN marks one sympy cannot
    integrate (the energy audit then reports it unavailable).
    """
    coeff, rest = law.as_independent(x, as_Add=False)
    if rest == x:
        return coeff * x**2 / 2
    s = sympy.Dummy("s")
    stored = sympy.integrate(law.xreplace({x: s}), (s, 0, x))
    return sympy.nan if stored.has(sympy.Integral) else stored


def _add_outputs(ns: _Namespace, exprs: dict, outputs: Mapping[str, Any]) -> None:
    for name, expr in outputs.items():
        if not isinstance(name, str) or not name.isidentifier():
            raise ModelError(f"output name {name!r} is not a valid identifier")
        symbol = sympy.Symbol(name)
        if symbol in exprs:
            raise ModelError(f"output {name!r} is defined twice")
        exprs[symbol] = ns.value(_OutputOwner(name), expr, "output")


def with_outputs(graph: BondGraph, eqset: EquationSet, outputs: Mapping[str, Any]) -> EquationSet:
    """`eqset` with more outputs, name -> expression (``"e(k)"``, ``"f(m)"``, ...)."""
    ns = _Namespace(graph)
    exprs = dict(eqset.outputs)
    _add_outputs(ns, exprs, outputs)
    return replace(eqset, outputs=exprs, params=eqset.params | ns.params)


class _OutputOwner(Element):
    """Stands in for an element in messages about an output expression."""

    kind = "output"
    ports = 0


@dataclass(frozen=True)
class EquationListing:
    """The causal equations of a bond graph grouped by element, and a summary.

    Attributes
    ----------
    entries : tuple of (str, tuple of str)
        Element label and its equations as text, in the order elements were added.
    summary : str
    """

    entries: tuple[tuple[str, tuple[str, ...]], ...]
    summary: str

    def __str__(self) -> str:
        lines = []
        for label, equations in self.entries:
            lines.append(label)
            lines.extend(f"  {text}" for text in equations)
        lines.append(self.summary)
        return "\n".join(lines)


def listing(graph: BondGraph) -> EquationListing:
    """See `BondGraph.equations`."""
    report = graph.assign_causality()
    eqset = graph.equation_set()
    system = graph.state_equations()
    grouped: dict[str, list[str]] = {}
    for eq in eqset.equations:
        text = str(eq)
        if eq.solve_for is None:
            text += "    (constraint: derivative causality)"
        elif eq.solve_for != eq.lhs:
            text += f"    (solved for {eq.solve_for})"
        grouped.setdefault(eq.origin, []).append(text)
    n = len(eqset.equations)
    kept = len(system.states) + len(system.algebraic)

    def count(k: int, word: str) -> str:
        return f"{k} {word}{'' if k == 1 else 's'}"

    summary = (
        f"{count(n, 'equation')} in {count(len(eqset.unknowns), 'unknown')}: "
        f"{count(len(system.states), 'state equation')}, "
        f"{len(system.dependent)} dependent storage, "
        f"{count(len(report.algebraic_loops), 'algebraic loop')}, "
        f"{count(len(system.algebraic), 'algebraic residual')}; "
        f"{count(n - kept - len(system.dependent), 'equation')} eliminated by substitution"
    )
    return EquationListing(tuple((k, tuple(v)) for k, v in grouped.items()), summary)
