"""The structural engine's stages, one at a time, on small cases checked by hand: matching of
equations to unknowns, block-lower-triangular ordering (Tarjan), tearing of algebraic loops,
Pantelides index reduction, the state choice of the dummy derivatives, and the errors."""

import numpy as np
import pytest
import sympy as sp

from bondsim.core.equations import Equation, EquationSet
from bondsim.core.errors import ModelError, SimulationError, StructureError
from bondsim.core.structure import (
    analyze,
    assemble,
    check_pivots,
    reduce,
    reduce_structure,
    state_pivots,
)
from bondsim.core.symbols import derivative_symbol as d

x, y, a, b, c, e, u, k, m, l, J, tau = sp.symbols("x y a b c e u k m l J tau")
phi, w, vx, vy, F, L, g, H, V = sp.symbols("phi w vx vy F L g H V")


def no_state_divisions(expr, states):
    """Whether `expr` divides by nothing that holds a state."""
    return not any(node.is_Pow and node.exp.is_negative and node.base.free_symbols & states
                   for node in sp.preorder_traversal(expr))


# --- matching ---------------------------------------------------------------------------------

def test_matching_moves_an_equation_along_an_augmenting_path():
    """a + b = u could give a or b, but a = 2x is the only equation with a: the matching
    moves the first to b (e0 -> b, e1 -> a, e2 -> der(x)), the only perfect matching."""
    eqs = [Equation(a + b, u, "e0"), Equation(a, 2 * x, "e1"), Equation(d(x), b, "e2")]
    structure = analyze(EquationSet([x], [a, b], eqs, inputs=[u]))
    assert structure.matching == {0: b, 1: a, 2: d(x)}
    assert structure.unmatched_equations == () and structure.unmatched_unknowns == ()


def test_matching_takes_the_hint_of_the_front_end():
    """Either a = b or b = -a + u could give a; the hint solve_for=b on the first wins."""
    eqs = [Equation(a, b, "e0", solve_for=b), Equation(a + b, u, "e1"), Equation(d(x), a, "e2")]
    assert analyze(EquationSet([x], [a, b], eqs, inputs=[u])).matching[0] == b


def test_matching_avoids_a_coefficient_that_vanishes_at_rest():
    """H*cos(phi) = V*sin(phi) gives H (coefficient cos(0) = 1 at rest), not V (sin(0) = 0);
    H + V = u then gives V."""
    eqs = [Equation(H * sp.cos(phi), V * sp.sin(phi), "joint"), Equation(H + V, u, "sum"),
           Equation(d(phi), H, "rate")]
    structure = analyze(EquationSet([phi], [H, V], eqs, inputs=[u]))
    assert structure.matching[0] == H and structure.matching[1] == V


def test_an_unknown_no_equation_holds_is_left_unmatched():
    eqs = [Equation(d(x), a, "rate"), Equation(a, u, "law"), Equation(d(y), x, "rate y")]
    structure = analyze(EquationSet([x, y], [a, b], eqs, inputs=[u]))
    assert structure.unmatched_unknowns == (b,)


def test_a_constraint_among_the_states_is_the_leftover_equation():
    """x = y fixes no unknown: the matching leaves it over."""
    eqs = [Equation(d(x), u, "rate x"), Equation(d(y), -u, "rate y"), Equation(x, y, "tie")]
    structure = analyze(EquationSet([x, y], [], eqs, inputs=[u]))
    assert structure.unmatched_equations == (2,)


# --- block-lower-triangular ordering ----------------------------------------------------------

def test_blocks_come_in_causal_order():
    """a from x, b from a, c from a and b, der(x) from c: four blocks of one, in that order
    whatever the order the equations are written in."""
    eqs = [Equation(d(x), c, "e0"), Equation(c, b + a, "e1"), Equation(b, 2 * a, "e2"),
           Equation(a, x, "e3")]
    structure = analyze(EquationSet([x], [a, b, c], eqs))
    assert [blk.equations for blk in structure.blocks] == [(3,), (2,), (1,), (0,)]
    assert [blk.unknowns for blk in structure.blocks] == [(a,), (b,), (c,), (d(x),)]
    assert structure.loops == []


def test_strongly_connected_equations_form_loops_ordered_by_their_dependencies():
    """{a, b} is one loop, {c, e} a second that needs a, der(x) needs both: Tarjan's
    components in topological order."""
    eqs = [Equation(d(x), c + e, "e0"), Equation(c, a + e, "e1"), Equation(e, k * c, "e2"),
           Equation(a, b + x, "e3"), Equation(b, -a, "e4")]
    structure = analyze(EquationSet([x], [a, b, c, e], eqs, params={k: None}))
    assert [blk.equations for blk in structure.blocks] == [(3, 4), (1, 2), (0,)]
    assert [set(blk.unknowns) for blk in structure.loops] == [{a, b}, {c, e}]
    assert all(blk.is_loop for blk in structure.loops)


# --- tearing of algebraic loops ---------------------------------------------------------------

def test_a_linear_loop_is_solved_symbolically():
    """a = u - b, b = k*a: a = u/(1 + k), nothing left for Newton."""
    eqs = [Equation(a, u - b, "e1"), Equation(b, k * a, "e2"), Equation(d(x), a - x, "e3")]
    system = reduce(EquationSet([x], [a, b], eqs, inputs=[u], params={k: None}))
    assert system.algebraic == [] and not system.is_dae
    assert sp.simplify(system.f[0] - (u / (1 + k) - x)) == 0


def test_a_linear_loop_with_varying_coefficients_divides_by_its_determinant_only():
    """A rotation: a*cos(x) + b*sin(x) = u, b*cos(x) = a*sin(x), so a = u*cos(x), b =
    u*sin(x). Eliminating a from the first would divide by cos(x), zero at x = pi/2 where the
    loop is regular; the determinant cos^2 + sin^2 never vanishes."""
    eqs = [Equation(a * sp.cos(x) + b * sp.sin(x), u, "e1"),
           Equation(b * sp.cos(x), a * sp.sin(x), "e2"), Equation(d(x), a + 2 * b, "e3")]
    system = reduce(EquationSet([x], [a, b], eqs, inputs=[u]))
    assert sp.simplify(system.f[0] - u * (sp.cos(x) + 2 * sp.sin(x))) == 0
    assert system.f[0].xreplace({x: sp.pi / 2, u: 3}) == 6  # defined where cos(x) = 0


def test_a_nonlinear_loop_is_torn_and_left_to_newton():
    """a + b**3 = u and b = 2*a: one tear variable stays algebraic with one residual, the
    other unknown is expressed through it. At u = 9 the solution is a = 1, b = 2."""
    eqs = [Equation(a + b**3, u, "cubic"), Equation(b, 2 * a, "gain"), Equation(d(x), a, "rate")]
    system = reduce(EquationSet([x], [a, b], eqs, inputs=[u]))
    assert len(system.algebraic) == 1 and len(system.residuals) == 1
    (torn,) = system.algebraic
    exact = {a: 1, b: 2}[torn]
    assert system.residuals[0].xreplace({torn: exact, u: 9}) == 0
    assert system.residuals[0].xreplace({torn: exact + 1, u: 9}) != 0
    assert system.f[0].xreplace({torn: exact}) == 1


# --- Pantelides index reduction: the Cartesian pendulum ---------------------------------------

def cartesian_pendulum():
    """A point mass on a rod of length L, in x, y and the rod force F: index 3."""
    eqs = [Equation(d(x), vx, "x rate"), Equation(d(y), vy, "y rate"),
           Equation(m * d(vx), -x * F / L, "x force"),
           Equation(m * d(vy), -y * F / L - m * g, "y force"),
           Equation(x**2 + y**2, L**2, "rod")]
    return EquationSet([x, y, vx, vy], [F], eqs, params={m: 1.0, L: 1.0, g: 9.81})


def test_pantelides_differentiates_the_rod_constraint_twice():
    """The rod is left over (it holds no unknown); its derivative 2*x*der(x) + 2*y*der(y) = 0
    is left over in turn (der(y) is fixed by y rate too); the second round's constraint, at
    the velocity level, is differentiated once more: the rod twice in all, index 3."""
    eqset = cartesian_pendulum()
    assert analyze(eqset).unmatched_equations == (4,)
    rounds = []
    reduced, structure, dependent = reduce_structure(eqset, rounds=rounds)
    assert len(rounds) == 2
    assert [eq.origin for eq in rounds[0].constraints] == ["rod"]
    assert [eq.origin for eq in rounds[1].constraints] == ["rod (differentiated constraint)"]
    # the position constraint is nonlinear: y stays algebraic, fixed by it (a dummy
    # derivative der(y) fixed by its derivative); the velocity one gives vy
    assert rounds[0].kept == (y,) and rounds[0].dummy_derivatives == (d(y),)
    assert rounds[1].states == (vy,)
    assert reduced.states == [x, vx]
    assert structure.unmatched_equations == () and structure.unmatched_unknowns == ()
    system = assemble(reduced, structure, dependent, rounds=rounds)
    assert system.algebraic == [y]
    assert sp.expand(system.residuals[0] - (x**2 + y**2 - L**2)) == 0
    assert sp.simplify(system.dependent[vy] + vx * x / y) == 0
    # x'' = -x*(v^2 - g*y)/L^2 with v^2 = vx^2*(x^2 + y^2)/y^2 (by hand)
    expected = -x * (vx**2 * (x**2 + y**2) / y**2 - g * y) / (x**2 + y**2)
    assert sp.simplify(system.f[1] - expected) == 0


def test_the_cartesian_pendulum_records_the_pivot_it_cannot_avoid():
    """vy = -vx*x/y divides by y whatever state is chosen (x or y, both vanish somewhere):
    the pivot is recorded, and a run that crosses the horizontal (y = 0) is stopped there."""
    rounds = []
    reduced, structure, dependent = reduce_structure(cartesian_pendulum(), rounds=rounds)
    assert rounds[1].pivots == ((vy, 2 * y),)
    system = assemble(reduced, structure, dependent, rounds=rounds)
    assert state_pivots(system) == ((vy, y),)
    # read from the System itself: a System rebuilt with other defaults keeps the check
    assert state_pivots(system.replace(params={"L": 2.0})) == ((vy, y),)
    t = np.linspace(0.0, 1.0, 11)
    angle = 0.5 + 1.5 * t  # from 0.5 rad past the horizontal at pi/2 (t = 0.714)
    values = {"x": np.sin(angle), "vx": 1.5 * np.cos(angle), "y": -np.cos(angle)}
    with pytest.raises(SimulationError, match=r"divides by y .*dependent state vy.*"
                                              r"vanished at t = 0\.71"):
        check_pivots(system, t, values)
    check_pivots(system, t[:7], {name: v[:7] for name, v in values.items()})  # not yet


# --- the state choice of the dummy derivatives ------------------------------------------------

def rod_on_a_slider(**select):
    """A rod turning by phi whose tip drives a slider: vx = l*cos(phi)*w ties the slider's
    velocity to the rod's rate. Either vx (pivot 1) or w (pivot l*cos(phi), zero when the
    rod is horizontal) can be eliminated."""
    eqs = [Equation(d(phi), w, "rate"), Equation(m * d(vx), F, "slider"),
           Equation(J * d(w), -l * sp.cos(phi) * F + tau, "rod"),
           Equation(vx, l * sp.cos(phi) * w, "tip")]
    return EquationSet([phi, vx, w], [F], eqs, inputs=[tau],
                       params={m: None, J: None, l: None}, **select)


def test_the_state_with_a_constant_pivot_is_eliminated():
    system = reduce(rod_on_a_slider())
    assert system.states == [phi, w] and state_pivots(system) == ()
    assert sp.simplify(system.dependent[vx] - l * sp.cos(phi) * w) == 0
    # J*w' = -l*cos(phi)*m*(l*cos(phi)*w' - l*sin(phi)*w**2) + tau, by hand
    expected = (tau + m * l**2 * sp.sin(phi) * sp.cos(phi) * w**2) / (J + m * l**2 *
                                                                       sp.cos(phi)**2)
    assert sp.simplify(system.f[1] - expected) == 0
    assert no_state_divisions(system.dependent[vx], {phi, w})


def test_a_state_to_avoid_never_costs_a_pivot_that_can_vanish():
    """stateSelect=avoid on w would divide by l*cos(phi): the safe pivot still wins."""
    system = reduce(rod_on_a_slider(prefer_dependent=[w]))
    assert system.states == [phi, w]


def test_a_number_pivot_is_preferred_to_a_parameter_and_avoid_to_both():
    """3*x = k*y: x (pivot 3) rather than the later state y (pivot k), unless y is to be
    avoided (both pivots are constant along a run)."""
    eqs = [Equation(d(x), k * u, "rate x"), Equation(d(y), 3 * u, "rate y"),
           Equation(3 * x, k * y, "tie")]
    default = reduce(EquationSet([x, y], [], eqs, inputs=[u], params={k: None}))
    assert default.states == [y] and sp.simplify(default.dependent[x] - k * y / 3) == 0
    avoided = reduce(EquationSet([x, y], [], eqs, inputs=[u], params={k: None},
                                 prefer_dependent=[y]))
    assert avoided.states == [x] and sp.simplify(avoided.dependent[y] - 3 * x / k) == 0


def test_a_pivot_that_vanishes_at_rest_is_recorded_and_stops_the_run_where_it_vanishes():
    """x*y = 1 is linear in x (pivot y) and in y (pivot x), nothing else: x = 1/y."""
    eqs = [Equation(d(y), -1, "clock"), Equation(x * y, 1, "hyperbola")]
    system = reduce(EquationSet([y, x], [], eqs))
    assert state_pivots(system) == ((x, y),)
    t = np.linspace(0.0, 2.0, 9)
    with pytest.raises(SimulationError, match=r"divides by y \(to compute the dependent "
                                              r"state x\), which vanished at t = 1\b"):
        check_pivots(system, t, {"y": 1.0 - t})
    check_pivots(system, t, {"y": 3.0 - t})


def test_check_pivots_needs_every_value_a_pivot_holds():
    eqs = [Equation(d(y), -1, "clock"), Equation(x * y, 1, "hyperbola")]
    system = reduce(EquationSet([y, x], [], eqs))
    with pytest.raises(TypeError, match="no values for y"):
        check_pivots(system, [0.0, 1.0], {})


# --- errors -----------------------------------------------------------------------------------

def test_a_singular_loop_is_a_structure_error_naming_its_equations():
    """a + b = u and 2a + 2b = x: structurally a loop, numerically singular."""
    eqs = [Equation(a + b, u, "first sum"), Equation(2 * a + 2 * b, x, "second sum"),
           Equation(d(x), a, "rate")]
    with pytest.raises(StructureError, match="loop through first sum, second sum is singular"):
        reduce(EquationSet([x], [a, b], eqs, inputs=[u]))


def test_an_over_determined_model_is_a_structure_error_naming_the_equation():
    eqs = [Equation(a, u, "source 1", a), Equation(a, k, "source 2"), Equation(d(x), a, "rate")]
    with pytest.raises(StructureError, match="source 2 over-determine the model"):
        reduce(EquationSet([x], [a], eqs, inputs=[u], params={k: None}))


def test_an_under_determined_model_is_a_structure_error_naming_the_unknowns():
    eqs = [Equation(d(x), a + b, "rate"), Equation(a, u, "law")]
    with pytest.raises(StructureError, match=r"structurally singular.*\(rate\).*b"):
        reduce(EquationSet([x], [a, b], eqs, inputs=[u]))


def test_a_constraint_on_states_that_must_stay_is_a_structure_error_naming_them():
    eqs = [Equation(d(x), u, "rate x"), Equation(d(y), -u, "rate y"), Equation(x, y, "tie")]
    with pytest.raises(StructureError, match="x, y must stay states"):
        reduce(EquationSet([x, y], [], eqs, inputs=[u], always_states=[x, y]))


def test_structure_errors_are_model_errors():
    assert issubclass(StructureError, ModelError)
