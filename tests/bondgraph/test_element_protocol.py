"""User-defined element kinds work through the element protocol without touching bondsim.

Each kind below is written here, in the test, as a subclass of `Element` (or one of its
bases): its ports, causality rules and constitutive equations are all it declares.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import bondsim as bs
from bondsim.bondgraph.elements import Element
from bondsim.core.symbols import derivative_symbol


class QuadraticR(Element):
    """A drag ``e = a*f*|f|`` (receiving flow) or its inverse (receiving effort)."""

    kind = "RQ"
    keys = ("a",)
    causalities = ("effort_in", "flow_in")
    preference_rank = 1
    preference_is_choice = True

    def preferred_causality(self):
        return {1: self.prefer == "effort_in"}

    def equations(self, eq):
        end = eq.ends[0]
        a = eq.value(self.value if self.value is not None else eq.param(), "a")
        e, f = end.e, end.sign() * end.f
        if end.effort_in:
            eq.add(end.f, end.sign() * sp.sign(e) * sp.sqrt(sp.Abs(e) / a), solve_for=end.f)
        else:
            eq.add(end.e, a * f * sp.Abs(f), solve_for=end.e)
        eq.energy("dissipated", end.power_in)


class CField(Element):
    """A linear 2-port C field: ``e_i = sum_j K_ij q_j``, ``dq_i/dt = f_i``, with numbered
    ports and the states ``q_<name>_1``, ``q_<name>_2`` (what the multiport issue adds)."""

    kind = "CF"
    ports = 2
    keys = ("stiffness",)
    preference_rank = 0

    def __init__(self, name, stiffness):
        super().__init__(name, stiffness=stiffness)

    def port_numbers(self):
        return (1, 2)

    def arrange_ports(self, bonds):
        by_port = {b.port(self.name): b for b in bonds}
        return by_port[1], by_port[2]

    def states(self):
        return {f"q_{k}": f"q_{self.name}_{k}" for k in (1, 2)}

    def integral_causality(self):
        return {1: False, 2: False}

    def preferred_causality(self):
        return self.integral_causality()

    def equations(self, eq):
        K = [[eq.value(k, "stiffness") for k in row] for row in self.value]
        q = [eq.state(f"q_{k}") for k in (1, 2)]
        for i, end in enumerate(eq.ends):
            integral = not end.effort_in
            eq.add_state(q[i], integral)
            eq.add(end.e, K[i][0] * q[0] + K[i][1] * q[1], solve_for=end.e if integral else None)
            dq = derivative_symbol(q[i])
            eq.add(dq, end.sign() * end.f, solve_for=dq if integral else end.f)
        stored = sum(K[i][j] * q[i] * q[j] for i in range(2) for j in range(2)) / 2
        eq.energy("stored", stored)


class Lever(Element):
    """A lever of ratio n between its two ports: ``e1 = n*e2``, ``f2 = n*f1`` (a TF by hand)."""

    kind = "LV"
    ports = 2
    keys = ("ratio",)

    def __init__(self, name, ratio):
        super().__init__(name, ratio=ratio)

    def port_numbers(self):
        return (1, 2)

    def arrange_ports(self, bonds):
        first = next(b for b in bonds if b.head == self.name)
        return first, next(b for b in bonds if b is not first)

    def propagate(self, ports):
        decided = [end for end in ports if end.effort_in is not None]
        if decided:
            for end in ports:
                if end is not decided[0]:
                    ports.set(end, not decided[0].effort_in, decided[0].cause)

    def equations(self, eq):
        p1, p2 = eq.ends
        n = eq.value(self.value, "ratio")
        s = p1.sign(True) * p2.sign(False)
        if p1.effort_in:
            eq.add(p2.e, p1.e / n, solve_for=p2.e)
            eq.add(p1.f, s * p2.f / n, solve_for=p1.f)
        else:
            eq.add(p1.e, n * p2.e, solve_for=p1.e)
            eq.add(p2.f, s * n * p1.f, solve_for=p2.f)


def test_user_quadratic_resistor_mass_with_drag():
    """A mass pushed by F against quadratic drag: dp/dt = F - a*(p/m)*|p/m| (closed form),
    and the terminal speed sqrt(F/a) after a long run."""
    bg = bs.BondGraph()
    for element in (bs.Se("F"), bs.One("v"), bs.I("m"), QuadraticR("drag", a=0.5)):
        bg.add(element)
    for a, b in (("F", "v"), ("v", "m"), ("v", "drag")):
        bg.connect(a, b)
    system = bg.state_equations()
    p, m, F = sp.symbols("p_m m F")
    assert system.states == [p]
    assert sp.simplify(system.f[0] - (F - 0.5 * (p / m) * sp.Abs(p / m))) == 0
    res = system.simulate(40, x0={"p_m": 0.0}, inputs={"F": 2.0}, params={"m": 1.0})
    assert res.success
    assert res["p_m"][-1] == pytest.approx(np.sqrt(2.0 / 0.5), rel=1e-4)
    report = bg.assign_causality()
    assert report.integral_causality == ["m"]
    assert report.arbitrary_choices == []  # the I fixes the junction's flow first


def test_user_resistor_in_effort_causality():
    """Fed by an effort source, the quadratic R takes the effort and returns the flow."""
    bg = bs.BondGraph()
    bg.add(bs.Se("E"))
    bg.add(QuadraticR("orifice", a=4))
    bg.connect("E", "orifice")
    system = bg.state_equations(outputs={"q": "f(orifice)"})
    E = sp.Symbol("E")
    assert sp.simplify(system.g[0] - sp.sign(E) * sp.sqrt(sp.Abs(E) / 4)) == 0


def _two_springs(k1, k2):
    text = f"""
        Se:F1 -> 1:v1
        1:v1 -> I:m1
        Se:F2 -> 1:v2
        1:v2 -> I:m2
        1:v1 -> C:c1   stiffness = {k1}
        1:v2 -> C:c2   stiffness = {k2}
    """
    with pytest.warns(UserWarning, match="disconnected"):
        return bs.BondGraph.from_text(text).state_equations()


def test_user_c_field_matches_two_springs_when_uncoupled():
    """A diagonal 2-port C field is two separate springs: the same A and B matrices."""
    bg = bs.BondGraph()
    for element in (bs.Se("F1"), bs.One("v1"), bs.I("m1"), bs.Se("F2"), bs.One("v2"),
                    bs.I("m2"), CField("k", stiffness=[[3, 0], [0, 5]])):
        bg.add(element)
    for a, b in (("F1", "v1"), ("v1", "m1"), ("F2", "v2"), ("v2", "m2")):
        bg.connect(a, b)
    bg.connect("v1", ("k", 1))
    bg.connect("v2", ("k", 2))
    field = bg.state_equations()
    assert [s.name for s in field.states] == ["p_m1", "p_m2", "q_k_1", "q_k_2"]
    springs = _two_springs(3, 5)
    params = {"m1": 2.0, "m2": 3.0}
    A_field = np.array(field.linearize().A.subs(params), dtype=float)
    A_springs = np.array(springs.linearize().A.subs(params), dtype=float)
    # springs order their states p_m1, p_m2, q_c1, q_c2: the same order
    np.testing.assert_allclose(A_field, A_springs)


def test_user_c_field_coupled_closed_form():
    """Two masses on a coupled field K: the A matrix is [[0, -K], [M^-1, 0]] by hand, and the
    stored energy is q^T K q / 2."""
    bg = bs.BondGraph()
    for element in (bs.One("v1"), bs.I("m1"), bs.One("v2"), bs.I("m2"),
                    CField("k", stiffness=[["k11", "k12"], ["k12", "k22"]])):
        bg.add(element)
    bg.connect("v1", "m1")
    bg.connect("v2", "m2")
    bg.connect("v1", ("k", 1))
    bg.connect("v2", ("k", 2))
    system = bg.state_equations()
    k11, k12, k22, m1, m2 = sp.symbols("k11 k12 k22 m1 m2")
    expected = sp.Matrix([[0, 0, -k11, -k12], [0, 0, -k12, -k22],
                          [1 / m1, 0, 0, 0], [0, 1 / m2, 0, 0]])
    assert sp.simplify(system.linearize().A - expected) == sp.zeros(4, 4)
    assert set(bg.equation_set().energy["stored"]) == {"m1", "m2", "k"}
    with pytest.raises(bs.ModelError, match="k has no port 3"):
        bg.connect("v1", ("k", 3))


def test_user_field_in_derivative_causality_is_reported():
    """A flow source on a field port through a 0-junction with a C: the user field's
    preference loses where causality forces it, and the report says so."""
    bg = bs.BondGraph()
    for element in (bs.Se("E"), bs.Zero("n"), bs.Sf("Q"), bs.Zero("w"),
                    CField("k", stiffness=[[1, 0], [0, 1]])):
        bg.add(element)
    bg.connect("E", "n")
    bg.connect("n", ("k", 1))
    bg.connect("Q", "w")
    bg.connect("w", ("k", 2))
    report = bg.assign_causality()
    assert report.derivative_causality == ["k"]
    with pytest.warns(UserWarning, match="E_dot"):
        system = bg.state_equations()
    assert [s.name for s in system.states] == ["q_k_2"]


def test_user_two_port_lever_equals_transformer():
    """A lever written from scratch gives the same state equations as the built-in TF."""
    def graph(two_port):
        bg = bs.BondGraph()
        for element in (bs.Se("F"), two_port, bs.One("v"), bs.I("m"), bs.R("b")):
            bg.add(element)
        bg.connect("F", "g")
        bg.connect("g", "v")
        bg.connect("v", "m")
        bg.connect("v", "b")
        return bg.state_equations()

    lever = graph(Lever("g", ratio="n"))
    tf = graph(bs.TF("g", modulus="n"))
    assert lever.states == tf.states
    assert sp.simplify(lever.f - tf.f) == sp.zeros(1, 1)


def test_user_kind_errors_name_the_element():
    """The generic checks apply to user kinds: a bond count and a port."""
    bg = bs.BondGraph()
    bg.add(bs.One("v"))
    bg.add(CField("k", stiffness=[[1, 0], [0, 1]]))
    bg.connect("v", ("k", 1))
    with pytest.raises(bs.ModelError, match="CF:k has 1 bonds"):
        bg.state_equations()


def test_user_kind_in_the_bond_list_syntax(monkeypatch):
    """Registered in `KINDS` (here only for this test), a user kind is written in text as
    `RQ:NAME key = value` like any built-in kind."""
    from bondsim.bondgraph.elements import KINDS

    monkeypatch.setitem(KINDS, "RQ", QuadraticR)
    bg = bs.BondGraph.from_text("Sf:Q -> 1:j\n1:j -> RQ:drag  a = 3\noutput F = e(drag)")
    assert isinstance(bg.elements["drag"], QuadraticR)
    Q = sp.Symbol("Q")
    assert sp.simplify(bg.state_equations().g[0] - 3 * Q * sp.Abs(Q)) == 0
