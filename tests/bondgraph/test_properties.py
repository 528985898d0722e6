"""Property tests on random valid bond graphs of linear elements (hypothesis).

The graphs are trees of alternating 0- and 1-junctions, built through the Python API, with
random directions on the junction-to-junction bonds. Rules that keep every graph valid and its
storage free of input derivatives:

- every junction has at least one R (so no junction is left without a causal "setter"
  and no source is ever forced onto a storage element);
- Se only on 1-junctions, Sf only on 0-junctions (a source never fixes a junction's common
  variable, so it never conflicts with storage or another source);
- storage bonds point from the junction to the element, source bonds from the source to the
  junction.

Then the only constrained storage is a second C on a 0-junction that already has one, or a
second I on a 1-junction that already has one: each such extra element must be in derivative
causality, with a dependency on another state alone (q_C2 = C2/C1*q_C1, p_I2 = I2/I1*p_I1),
and every other storage element can be, and by SCAP is, in integral causality.

Checked properties:
1. f and g contain only states, inputs and parameters (no bond efforts/flows);
2. len(states) == len(report.integral_causality), and the derivative-causality count is the
   count of extra setters described above;
3. energy balance: d/dt of sum(q^2/(2C)) + sum(p^2/(2I)) over integral AND dependent storage,
   evaluated from f, equals sum(e*f) over sources minus sum(e*f) over resistors, with the
   sources' and resistors' e and f taken from requested outputs e(X), f(X).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import bondsim as bs

SETTINGS = settings(
    max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)


@dataclass
class LadderSpec:
    junctions: list[tuple[str, str]] = field(default_factory=list)  # (name, "0" | "1")
    links: list[tuple[str, str]] = field(default_factory=list)  # (tail, head) junction bonds
    elements: list[tuple[str, str, str]] = field(default_factory=list)  # (kind, name, junction)
    seed: int = 0

    def names(self, *kinds: str) -> list[str]:
        return [name for kind, name, _ in self.elements if kind in kinds]

    def expected_derivative_count(self) -> int:
        count = 0
        for j, jkind in self.junctions:
            setter = "C" if jkind == "0" else "I"
            n = sum(1 for kind, _, at in self.elements if kind == setter and at == j)
            count += max(0, n - 1)
        return count


@st.composite
def ladder_specs(draw) -> LadderSpec:
    n = draw(st.integers(1, 4))
    spec = LadderSpec()
    kinds: list[str] = []
    for i in range(n):
        if i == 0:
            kind = draw(st.sampled_from(["0", "1"]))
        else:
            parent = draw(st.integers(0, i - 1))
            kind = "1" if kinds[parent] == "0" else "0"
            a, b = f"j{parent}", f"j{i}"
            spec.links.append((a, b) if draw(st.booleans()) else (b, a))
        kinds.append(kind)
        spec.junctions.append((f"j{i}", kind))
    for i, kind in enumerate(kinds):
        j = f"j{i}"
        for r in range(draw(st.integers(1, 2))):
            spec.elements.append(("R", f"r{i}_{r}", j))
        for c in range(draw(st.integers(0, 2))):
            spec.elements.append(("C", f"c{i}_{c}", j))
        for k in range(draw(st.integers(0, 2))):
            spec.elements.append(("I", f"i{i}_{k}", j))
        source = "Se" if kind == "1" else "Sf"
        if i == 0 or draw(st.booleans()):
            spec.elements.append((source, f"{source.lower()}{i}", j))
    spec.seed = draw(st.integers(0, 2**32 - 1))
    return spec


def build(spec: LadderSpec):
    bg = bs.BondGraph()
    for name, kind in spec.junctions:
        bg.add(bs.Zero(name) if kind == "0" else bs.One(name))
    classes = {"R": bs.R, "C": bs.C, "I": bs.I, "Se": bs.Se, "Sf": bs.Sf}
    for kind, name, _ in spec.elements:
        bg.add(classes[kind](name))
    for tail, head in spec.links:
        bg.connect(tail, head)
    for kind, name, j in spec.elements:
        if kind in ("Se", "Sf"):
            bg.connect(name, j)
        else:
            bg.connect(j, name)
    return bg


def port_outputs(spec: LadderSpec) -> dict[str, str]:
    outputs = {}
    for name in spec.names("Se", "Sf", "R"):
        outputs[f"e_{name}"] = f"e({name})"
        outputs[f"f_{name}"] = f"f({name})"
    return outputs


def derive(spec: LadderSpec):
    bg = build(spec)
    report = bg.assign_causality()
    system = bg.state_equations(outputs=port_outputs(spec))
    return report, system


def free_symbols(matrix_or_exprs) -> set[sp.Symbol]:
    out: set[sp.Symbol] = set()
    for expr in list(matrix_or_exprs):
        out |= sp.sympify(expr).free_symbols
    return out


@SETTINGS
@given(ladder_specs())
def test_generated_equations_contain_no_bond_variables(spec):
    """Every free symbol of f and g is a state, an input or a parameter of the model."""
    report, system = derive(spec)
    allowed = set(system.states) | set(system.inputs) | set(system.params)
    assert free_symbols(system.f) <= allowed, free_symbols(system.f) - allowed
    assert free_symbols(system.g) <= allowed, free_symbols(system.g) - allowed
    # and, independently of what the System claims, only names the graph defines
    storage = spec.names("C", "I")
    expected_states = {sp.Symbol(("q_" if n.startswith("c") else "p_") + n) for n in storage}
    expected_inputs = {sp.Symbol(n) for n in spec.names("Se", "Sf")}
    expected_params = {sp.Symbol(n) for n in spec.names("R", "C", "I")}
    universe = expected_states | expected_inputs | expected_params
    assert free_symbols(system.f) <= universe, free_symbols(system.f) - universe
    assert free_symbols(system.g) <= universe, free_symbols(system.g) - universe
    assert set(system.inputs) == expected_inputs
    assert set(system.params) <= expected_params
    assert set(system.states) | set(system.dependent) == expected_states
    assert not set(system.states) & set(system.dependent)
    for expr in system.dependent.values():
        assert sp.sympify(expr).free_symbols <= set(system.states) | expected_params
    assert system.f.shape == (len(system.states), 1)
    assert system.outputs == [sp.Symbol(k) for k in port_outputs(spec)]


@SETTINGS
@given(ladder_specs())
def test_state_count_equals_integral_causality_count(spec):
    """One state per storage element in integral causality; the rest derivative."""
    report, system = derive(spec)
    assert len(system.states) == len(report.integral_causality)
    storage = set(spec.names("C", "I"))
    integral = set(report.integral_causality)
    derivative = set(report.derivative_causality)
    assert integral | derivative == storage
    assert not integral & derivative
    assert len(derivative) == spec.expected_derivative_count()
    expected_states = {
        sp.Symbol(("q_" if n.startswith("c") else "p_") + n) for n in integral
    }
    assert set(system.states) == expected_states
    expected_dependent = {
        sp.Symbol(("q_" if n.startswith("c") else "p_") + n) for n in derivative
    }
    assert set(system.dependent) == expected_dependent


@SETTINGS
@given(ladder_specs())
def test_energy_balance_along_random_states_and_inputs(spec):
    """dH/dt from f equals source power minus dissipated power at random points.

    H = sum(q^2/(2C)) + sum(p^2/(2I)) over all storage; a dependent storage variable x_d =
    h(x) changes at dh/dt = grad(h).f. Source power is e*f on the source's bond (pointing into
    the graph), dissipated power e*f on each resistor's bond (pointing into the R).
    """
    report, system = derive(spec)
    rng = np.random.default_rng(spec.seed)
    values: dict[sp.Symbol, float] = {}
    for name in spec.names("R", "C", "I"):
        values[sp.Symbol(name)] = float(rng.uniform(0.5, 2.0))
    for x in system.states:
        values[x] = float(rng.uniform(-1.0, 1.0))
    for u in system.inputs:
        values[u] = float(rng.uniform(-1.0, 1.0))

    def num(expr) -> float:
        return float(sp.sympify(expr).xreplace(values))

    rate = {x: num(fx) for x, fx in zip(system.states, list(system.f))}
    level = {x: values[x] for x in system.states}
    for xd, h in system.dependent.items():
        h = sp.sympify(h)
        level[xd] = num(h)
        rate[xd] = sum(num(sp.diff(h, x)) * rate[x] for x in system.states)

    terms_storage = []
    for name in spec.names("C"):
        q = sp.Symbol("q_" + name)
        terms_storage.append(level[q] * rate[q] / values[sp.Symbol(name)])
    for name in spec.names("I"):
        p = sp.Symbol("p_" + name)
        terms_storage.append(level[p] * rate[p] / values[sp.Symbol(name)])

    out = {str(y): num(gy) for y, gy in zip(system.outputs, list(system.g))}
    source_power = [out[f"e_{n}"] * out[f"f_{n}"] for n in spec.names("Se", "Sf")]
    dissipated = [out[f"e_{n}"] * out[f"f_{n}"] for n in spec.names("R")]

    # each source's own variable is the input itself
    for n in spec.names("Se"):
        np.testing.assert_allclose(out[f"e_{n}"], values[sp.Symbol(n)], rtol=1e-12)
    for n in spec.names("Sf"):
        np.testing.assert_allclose(out[f"f_{n}"], values[sp.Symbol(n)], rtol=1e-12)
    # resistors dissipate: e*f = R*f^2 >= 0
    for n in spec.names("R"):
        np.testing.assert_allclose(
            out[f"e_{n}"], values[sp.Symbol(n)] * out[f"f_{n}"], rtol=1e-9, atol=1e-12
        )

    dH = sum(terms_storage)
    balance = sum(source_power) - sum(dissipated)
    scale = 1.0 + sum(abs(t) for t in terms_storage + source_power + dissipated)
    np.testing.assert_allclose(dH, balance, rtol=0, atol=1e-9 * scale)
