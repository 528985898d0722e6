"""The derivation's fast paths (issue 15) give what the general routines they replace give.

Each fast path is checked against the slower, independent routine it stands in for: the
Jacobian's coefficient reading against sympy's own differentiation, the block ordering and the
tearing against networkx, the immutable sparse matrices against sympy's constructor, the
stored energy of a polynomial law against ``sympy.integrate``; and the ladders and Duffing
chains derived from text against their state equations written by hand.
"""

from __future__ import annotations

import gc

import networkx as nx
import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

import bondsim as bs
from bondsim.bondgraph.elements import stored_energy
from bondsim.core.collector import collector_paused
from bondsim.core.derivatives import jacobian, jacobian_entries
from bondsim.core.sparse import frozen_sparse
from bondsim.core.structure import Block, _blt, _causal_order, _tear
from bondsim.core.symbols import symbols_checked

X = sympy.symbols("x0:4")
P = sympy.symbols("a b c")
ATOMS = [*X, *P, sympy.Integer(2), sympy.Rational(-1, 3), sympy.Float(0.5)]


def _expressions():
    leaves = st.sampled_from(ATOMS)
    return st.recursive(leaves, lambda inner: st.one_of(
        st.tuples(inner, inner).map(lambda ab: ab[0] + ab[1]),
        st.tuples(inner, inner).map(lambda ab: ab[0] * ab[1]),
        st.tuples(inner, st.sampled_from(P)).map(lambda ab: ab[0] / ab[1]),
        inner.map(lambda a: -a),
        inner.map(lambda a: a**2),
        inner.map(sympy.sin),
    ), max_leaves=8)


@settings(max_examples=60, deadline=None)
@given(st.lists(_expressions(), min_size=1, max_size=4))
def test_jacobian_equals_sympys_differentiation(exprs):
    fast = jacobian(sympy.Matrix(exprs), X)
    reference = sympy.Matrix(exprs).jacobian(X)
    assert (sympy.Matrix(fast) - reference).applyfunc(sympy.expand) == sympy.zeros(*fast.shape)


def test_jacobian_of_linear_terms_is_the_coefficient_sympy_builds():
    x, y = sympy.symbols("x y")
    R, L, C = sympy.symbols("R L C")
    f = [-R * x / L - y / C + 3, x / L, -x]
    J = jacobian(sympy.Matrix(f), [x, y])
    assert J.tolist() == [[-R / L, -1 / C], [1 / L, 0], [-1, 0]]
    for entry, expected in zip(J, [-R / L, -1 / C, 1 / L, 0, -1, 0]):
        assert entry.args == sympy.sympify(expected).args  # the same canonical tree


def _reference_blt(rows, var_of_eq, eq_of_var):
    graph = nx.DiGraph()
    graph.add_nodes_from(var_of_eq)
    for i in var_of_eq:
        for w in rows[i]:
            j = eq_of_var.get(w)
            if j is not None and j != i:
                graph.add_edge(j, i)
    dag = nx.condensation(graph)
    order = nx.lexicographical_topological_sort(dag, key=lambda c: min(dag.nodes[c]["members"]))
    blocks = []
    for c in order:
        members = tuple(sorted(dag.nodes[c]["members"]))
        blocks.append(Block(members, tuple(var_of_eq[i] for i in members)))
    return tuple(blocks)


@settings(max_examples=80, deadline=None)
@given(st.data())
def test_block_order_equals_networkx_condensation(data):
    n = data.draw(st.integers(1, 20))
    order = data.draw(st.permutations(range(n)))
    matched = data.draw(st.lists(st.booleans(), min_size=n, max_size=n))
    var_of_eq = {i: f"v{order[i]}" for i in range(n) if matched[i] or i == 0}
    eq_of_var = {v: i for i, v in var_of_eq.items()}
    rows = data.draw(st.lists(st.lists(st.integers(0, n - 1).map(lambda k: f"v{k}"),
                                       max_size=4), min_size=n, max_size=n))
    assert _blt(rows, var_of_eq, eq_of_var) == _reference_blt(rows, var_of_eq, eq_of_var)


def _reference_tear(graph):
    graph = graph.copy()
    tears = []
    while True:
        cyclic = [c for c in nx.strongly_connected_components(graph) if len(c) > 1]
        if not cyclic:
            return sorted(tears)
        for component in cyclic:
            sub = graph.subgraph(component)
            best = max(sorted(component), key=lambda n: sub.in_degree(n) * sub.out_degree(n))
            tears.append(best)
            graph.remove_node(best)


@settings(max_examples=80, deadline=None)
@given(st.data())
def test_tearing_and_loop_order_equal_networkx(data):
    n = data.draw(st.integers(1, 12))
    edges = data.draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)),
                               max_size=3 * n))
    dependencies = {i: set() for i in range(n)}
    graph = nx.DiGraph()
    graph.add_nodes_from(range(n))
    for a, b in edges:
        if a != b:
            dependencies[a].add(b)
            graph.add_edge(a, b)
    tears = _tear(dependencies)
    assert tears == _reference_tear(graph)
    graph.remove_nodes_from(tears)
    rest = {i: t - set(tears) for i, t in dependencies.items() if i not in tears}
    assert _causal_order(rest) == list(nx.lexicographical_topological_sort(graph))


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 7), st.integers(1, 7),
       st.lists(st.tuples(st.integers(0, 6), st.integers(0, 6), _expressions()), max_size=15))
def test_frozen_sparse_is_sympys_immutable_sparse_matrix(rows, cols, cells):
    entries = {(i % rows, j % cols): v for i, j, v in cells}
    fast, reference = frozen_sparse(rows, cols, entries), sympy.ImmutableSparseMatrix(
        rows, cols, entries)
    assert type(fast) is type(reference)
    assert fast == reference and fast.args == reference.args and hash(fast) == hash(reference)
    assert fast.T == reference.T and 2 * fast == 2 * reference


@pytest.mark.parametrize("law", ["q/k", "a*q + c*q**3", "3*q", "a + c*q**2 - 2*q",
                                 "2*a*q**5/k + 1", "q**2/2 - a*q**4"])
def test_stored_energy_of_a_polynomial_law_is_its_integral(law):
    q, s = sympy.Symbol("q"), sympy.Dummy("s")
    law = bs.core.expressions.parse_expression(law)
    reference = sympy.integrate(law.xreplace({q: s}), (s, 0, q))
    assert stored_energy(law, q) == reference


def test_stored_energy_of_another_law_is_still_integrated():
    q = sympy.Symbol("q")
    assert stored_energy(sympy.sinh(q), q) == sympy.cosh(q) - 1


def ladder_text(sections: int) -> str:
    lines = ["Se:E -> 1:s1"]
    for k in range(1, sections + 1):
        lines += [f"1:s{k} -> R:R{k}", f"1:s{k} -> I:L{k}", f"1:s{k} -> 0:n{k}",
                  f"0:n{k} -> C:C{k}"]
        if k < sections:
            lines.append(f"0:n{k} -> 1:s{k + 1}")
    return "\n".join(lines)


def ladder_by_hand(sections: int) -> tuple[list, list]:
    """The ladder's state equations from Kirchhoff's laws: section k's inductor sees the
    voltage of the node before it (E for the first) less its resistor's drop and its
    capacitor's voltage; the capacitor takes the inductor's current less the next one's."""
    E = sympy.Symbol("E")
    p = [sympy.Symbol(f"p_L{k}") for k in range(1, sections + 1)]
    q = [sympy.Symbol(f"q_C{k}") for k in range(1, sections + 1)]
    R, L, C = ([sympy.Symbol(f"{x}{k}") for k in range(1, sections + 1)] for x in "RLC")
    states, f = [], []
    for k in range(sections):
        before = E if k == 0 else q[k - 1] / C[k - 1]
        after = p[k + 1] / L[k + 1] if k + 1 < sections else 0
        states += [p[k], q[k]]
        f += [before - R[k] * p[k] / L[k] - q[k] / C[k], p[k] / L[k] - after]
    return states, f


@pytest.mark.parametrize("sections", [1, 3, 40])
def test_ladder_from_text_matches_kirchhoff(sections):
    system = bs.BondGraph.from_text(ladder_text(sections)).state_equations()
    states, f = ladder_by_hand(sections)
    assert list(system.states) == states
    assert [sympy.expand(a - b) for a, b in zip(system.f, f)] == [0] * len(f)
    lin = system.linearize()
    A = sympy.Matrix(f).jacobian(states)
    assert (sympy.Matrix(lin.A) - A).applyfunc(sympy.expand) == sympy.zeros(*A.shape)
    assert lin.B[0, 0] == 1 and sum(abs(b) for b in lin.B) == 1
    stored = system.energy.stored
    assert sympy.expand(sum(stored.values()) - sum(
        x**2 / (2 * sympy.Symbol(("L" if x.name[0] == "p" else "C") + x.name[3:]))
        for x in states)) == 0


def test_large_ladder_is_sparse_and_linearizes_to_the_hand_matrix():
    sections = 60  # 120 states: A beyond the dense limit, so the sparse route runs
    system = bs.BondGraph.from_text(ladder_text(sections)).state_equations()
    lin = system.linearize()
    assert isinstance(lin.A, sympy.ImmutableSparseMatrix)
    states, f = ladder_by_hand(sections)
    expected = {}
    for i, fi in enumerate(f):  # sympy's own derivative of each hand-written equation
        for j, x in enumerate(states):
            d = sympy.diff(fi, x)
            if d != 0:
                expected[i, j] = d
    assert lin.A.todok() == expected and len(expected) == 5 * sections - 2


def duffing_text(masses: int) -> str:
    lines = ["Se:F -> 1:v1"]
    for k in range(1, masses + 1):
        lines += [f"1:v{k} -> I:m{k}", f"1:v{k} -> R:b{k}", f"1:v{k} -> 0:s{k}",
                  f"0:s{k} -> C:k{k}   effort = a{k}*q + c{k}*q**3"]
        if k < masses:
            lines.append(f"0:s{k} -> 1:v{k + 1}")
    return "\n".join(lines)


def test_duffing_chain_from_text_matches_newton():
    masses = 3
    system = bs.BondGraph.from_text(duffing_text(masses)).state_equations()
    F = sympy.Symbol("F")
    p = [sympy.Symbol(f"p_m{k}") for k in range(1, masses + 1)]
    q = [sympy.Symbol(f"q_k{k}") for k in range(1, masses + 1)]
    m, b, a, c = ([sympy.Symbol(f"{x}{k}") for k in range(1, masses + 1)] for x in "mbac")
    spring = [a[k] * q[k] + c[k] * q[k] ** 3 for k in range(masses)]
    f = []
    for k in range(masses):
        pushed = F if k == 0 else spring[k - 1]
        f += [pushed - b[k] * p[k] / m[k] - spring[k],
              p[k] / m[k] - (p[k + 1] / m[k + 1] if k + 1 < masses else 0)]
    assert [sympy.expand(x - y) for x, y in zip(system.f, f)] == [0] * len(f)
    for k in range(masses):
        assert system.energy.stored[f"k{k + 1}"] == a[k] * q[k] ** 2 / 2 + c[k] * q[k] ** 4 / 4


def test_the_collector_is_paused_during_a_derivation_and_back_on_after():
    seen = []

    @collector_paused
    def outer():
        seen.append(gc.isenabled())
        inner()

    @collector_paused
    def inner():
        seen.append(gc.isenabled())

    assert gc.isenabled()
    outer()
    assert seen == [False, False] and gc.isenabled()
    with pytest.raises(ZeroDivisionError):
        collector_paused(lambda: 1 / 0)()
    assert gc.isenabled()


# derive: the linear fast path's helpers against sympy's own routines
@settings(max_examples=60, deadline=None)
@given(st.lists(_expressions(), min_size=1, max_size=5))
def test_symbols_in_is_the_union_of_free_symbols(exprs):
    from bondsim.core.symbols import symbols_in

    x = X[0]
    exprs = exprs + [sympy.Integral(exprs[0] * x, (x, 0, 1)), sympy.Matrix([exprs[-1]]),
                     sympy.Derivative(exprs[0], X[1])]
    assert symbols_in(exprs) == set().union(*(e.free_symbols for e in exprs))


@settings(max_examples=60, deadline=None)
@given(st.lists(_expressions(), min_size=1, max_size=6), st.sampled_from([0, 1, sympy.Symbol("a")]))
def test_linearization_skips_only_entries_the_point_leaves_alone(exprs, value):
    from bondsim.core.system import _untouched

    point = {X[0]: value, X[1]: 0}
    for expr in exprs:
        if _untouched(expr, point):
            assert expr.xreplace(point) is expr or expr.xreplace(point) == expr
            assert not expr.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo)


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["R1", "L2", "C10", "q_C1", "p_L2", "a", "Z", "_u"]),
                          st.sampled_from([1, 1, -1, 2, -2, 3])), min_size=1, max_size=5,
                unique_by=lambda t: t[0]),
       st.sampled_from([1, -1, 2, sympy.Rational(-1, 2)]))
def test_canonical_products_of_the_linear_path_are_sympys(powers, number):
    from bondsim.bondgraph.linear import _ONE, _product

    monomial = frozenset((sympy.Symbol(n), k) for n, k in powers)
    built = _product(sympy.sympify(number), monomial, _ONE)
    reference = sympy.Mul(number, *(sympy.Symbol(n) ** k for n, k in powers))
    assert built == reference and built.args == reference.args
    assert hash(built) == hash(reference) and sympy.srepr(built) == sympy.srepr(reference)


# -- issue 15, engineer growth: the linearization's entries, matrices and symbols -----------------

UNDEFINED = (sympy.zoo, sympy.nan, sympy.oo, -sympy.oo)


@settings(max_examples=60, deadline=None)
@given(st.lists(_expressions(), min_size=1, max_size=4))
def test_jacobian_entries_are_the_entries_of_the_jacobian(exprs):
    entries = jacobian_entries(exprs, X)
    assert entries == jacobian(sympy.Matrix(exprs), X).todok()
    rows = [i for i, _ in entries]
    assert rows == sorted(rows)  # row by row, as a sparse matrix keeps them


def test_frozen_sparse_drops_the_zeros_sympy_drops():
    a = sympy.Symbol("a")
    entries = {(1, 2): a, (0, 0): sympy.Float(0.0), (0, 1): sympy.Integer(0), (1, 0): 2 * a}
    fast = frozen_sparse(2, 3, entries)
    reference = sympy.ImmutableSparseMatrix(2, 3, entries)
    assert fast.args == reference.args and hash(fast) == hash(reference)
    assert fast.todok() == reference.todok() == {(1, 2): a, (1, 0): 2 * a}


@pytest.mark.parametrize("x0", [None, {"q_C1": "T0", "p_L2": 1.5}])
def test_large_linearization_is_sympys_sparse_matrix_of_the_jacobian(x0):
    """A 204-state ladder (A beyond config.DENSE_LIMIT entries): each matrix is what sympy
    builds from the Jacobian at the point, item for item and in the same order."""
    system = bs.BondGraph.from_text(ladder_text(102)).state_equations()
    lin = system.linearize(x0=x0, u0={"E": 2})
    point = {x: 0 for x in system.states} | {system.inputs[0]: 2}
    point |= {sympy.Symbol(k): bs.core.expressions.as_expression(v)
              for k, v in (x0 or {}).items()}
    J = jacobian(system.f, system.states)
    reference = sympy.ImmutableSparseMatrix(J.rows, J.cols, {
        k: v.xreplace(point) for k, v in J.todok().items()})
    assert type(lin.A) is type(reference)
    assert lin.A.args == reference.args and hash(lin.A) == hash(reference)
    assert list(lin.A.todok().items()) == list(reference.todok().items())
    assert list(lin.A.args[2].items()) == list(reference.args[2].items())
    assert lin.A._rep == reference._rep
    assert lin.A.args[2].elements == reference.args[2].elements
    B = jacobian(system.f, system.inputs).xreplace(point).as_immutable()  # small: dense
    assert type(lin.B) is type(B) and lin.B.args == B.args
    assert list(lin.params) == list(system.params)  # a linear model: A is the same anywhere


def _with_undefined():
    leaves = st.sampled_from([*ATOMS, *UNDEFINED])
    return st.recursive(leaves, lambda inner: st.one_of(
        st.tuples(inner, inner).map(lambda ab: sympy.Add(*ab, evaluate=False)),
        st.tuples(inner, inner).map(lambda ab: sympy.Mul(*ab, evaluate=False)),
        inner.map(sympy.sin),
        inner.map(lambda a: sympy.Pow(a, 2, evaluate=False)),
    ), max_leaves=6)


@settings(max_examples=80, deadline=None)
@given(st.lists(_with_undefined(), min_size=1, max_size=4))
def test_symbols_checked_is_has_and_free_symbols(exprs):
    free, index = symbols_checked(exprs, UNDEFINED)
    holding = [k for k, e in enumerate(exprs) if e.has(*UNDEFINED)]
    assert index == (holding[0] if holding else None)
    if index is None:
        assert free == set().union(*(e.free_symbols for e in exprs))


def test_an_undefined_output_is_named():
    x, y, k = sympy.symbols("x y k")
    with pytest.raises(bs.ModelError, match=r"output y = zoo\*k is undefined for every"):
        bs.System([x], [-x], outputs=[y], g=[k / 0])
    assert list(bs.System([x], [-k * x], outputs=[y], g=[y * 0 + x]).params) == [k]
