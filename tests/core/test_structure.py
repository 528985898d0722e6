"""The shared structural engine on raw equation sets (no bond graph involved)."""

import pytest
import sympy as sp

from bondsim.core.equations import Equation, EquationSet
from bondsim.core.errors import StructureError
from bondsim.core.structure import analyze, reduce
from bondsim.core.symbols import derivative_symbol as d

x, y, a, b, c, u, k, m = sp.symbols("x y a b c u k m")


def test_causal_order_without_hints():
    """Equations in acausal residual form are matched and ordered: a from x, b from a, dx from b."""
    eqs = [
        Equation(0, d(x) - b, "rate"),
        Equation(b, 2 * a, "gain"),
        Equation(a + x, u, "sum"),
    ]
    sys = reduce(EquationSet([x], [a, b], eqs, inputs=[u]))
    assert sp.simplify(sys.f[0] - 2 * (u - x)) == 0


def test_linear_algebraic_loop_is_solved_and_reported():
    """a = u - b, b = k*a: a loop of two unknowns; a = u/(1 + k)."""
    eqs = [Equation(a, u - b, "e1", a), Equation(b, k * a, "e2", b), Equation(d(x), a - x, "e3")]
    eqset = EquationSet([x], [a, b], eqs, inputs=[u], params={k: None})
    structure = analyze(eqset)
    assert [blk.equations for blk in structure.loops] == [(0, 1)]
    sys = reduce(eqset)
    assert sp.simplify(sys.f[0] - (u / (1 + k) - x)) == 0


def test_nonlinear_loop_is_kept_as_residuals():
    """a + a**3 = u has no unique explicit solution: a stays an algebraic variable."""
    eqs = [Equation(a + a**3, u, "cubic", a), Equation(d(x), a, "rate")]
    sys = reduce(EquationSet([x], [a], eqs, inputs=[u]))
    assert sys.algebraic == [a]
    assert sp.expand(sys.residuals[0] - (a + a**3 - u)) == 0
    assert sys.f[0] == a


def test_single_occurrence_nonlinear_equation_is_inverted():
    """exp(a) = u is solved for a = log(u)."""
    eqs = [Equation(sp.exp(a), u, "exp", a), Equation(d(x), a, "rate")]
    sys = reduce(EquationSet([x], [a], eqs, inputs=[u]))
    assert sys.f[0] == sp.log(u)


def test_constrained_states_are_eliminated():
    """Two capacitors forced to the same voltage: x/k = y/m; the later state y depends on x."""
    ex, ey, fx, fy = sp.symbols("ex ey fx fy")
    eqs = [
        Equation(ex, x / k, "C1", ex),
        Equation(ey, y / m, "C2"),
        Equation(ey, ex, "junction", ey),
        Equation(d(x), fx, "C1", d(x)),
        Equation(d(y), fy, "C2", fy),
        Equation(fx, u - fy, "junction", fx),
    ]
    eqset = EquationSet([x, y], [ex, ey, fx, fy], eqs, inputs=[u], params={k: None, m: None})
    sys = reduce(eqset)
    assert sys.states == [x]
    assert sp.simplify(sys.dependent[y] - m * x / k) == 0
    # total flow u charges both: dx/dt = u*k/(k + m)
    assert sp.simplify(sys.f[0] - u * k / (k + m)) == 0


def test_conflicting_constraint_without_states_is_an_error():
    eqs = [Equation(a, u, "source 1", a), Equation(a, k, "source 2"), Equation(d(x), a, "rate")]
    with pytest.raises(StructureError, match="source 2"):
        reduce(EquationSet([x], [a], eqs, inputs=[u], params={k: None}))


def test_undetermined_unknown_is_named():
    eqs = [Equation(d(x), a + b, "rate"), Equation(a, u, "law")]
    with pytest.raises(StructureError, match="structurally singular.*b"):
        reduce(EquationSet([x], [a, b], eqs, inputs=[u]))
