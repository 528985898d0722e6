"""EquationModel: acausal equations sorted, reduced and simulated by the shared engine."""

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

import bondsim as bs
from bondsim.components import EquationModel

RACK_AND_PINION = """
    J2*der(w) = T - r*Fc - B1*w        # pinion
    m*der(v) = Fc - B3*v - k2*x        # rack on a spring
    der(theta) = w
    der(x) = v
    x = r*theta                        # rolling without slip: a constraint among states
"""


def test_rack_and_pinion_structural_singularity_is_reduced_to_order_two():
    """Apparent inertia J2 + m r^2, friction B1 + B3 r^2, stiffness k2 r^2 (by hand)."""
    sorting = EquationModel(RACK_AND_PINION, variables=["Fc"], inputs=["T"]).sorting()
    J2, m, r, B1, B3, k2, T, w, theta = sp.symbols("J2 m r B1 B3 k2 T w theta")
    system = sorting.system
    assert sorting.order == 2 and system.states == [w, theta]
    expected = (T - (B1 + B3 * r**2) * w - k2 * r**2 * theta) / (J2 + m * r**2)
    assert sp.simplify(system.f[0] - expected) == 0
    assert system.dependent == {sp.Symbol("x"): r * theta, sp.Symbol("v"): r * w}
    # round 1 differentiates the rolling condition, round 2 the rack's velocity law
    assert sorting.constrained == ("x = r*theta", "der(x) = v")
    x, v = sp.symbols("x v")
    assert [(step.states, step.kept) for step in sorting.reductions] == [((x,), ()),
                                                                          ((v,), ())]
    assert [step.dummy_derivatives for step in sorting.reductions] == [
        (bs.core.symbols.derivative_symbol(x),), (bs.core.symbols.derivative_symbol(v),)]
    report = str(sorting)
    assert "dummy derivatives: dx/dt" in report and "model order: 2" in report


def test_each_equation_is_solved_for_its_textbook_variable():
    model = EquationModel("""
        m*der(v) = F - f_k - f_b
        der(x) = v
        f_k = k*x
        f_b = b*v
    """, variables=["f_k", "f_b"], inputs=["F"])
    solved = {text: variable for text, variable, _ in model.sorting().assignments}
    assert solved == {"f_k = k*x": "f_k", "f_b = b*v": "f_b",
                      "m*der(v) = F - f_k - f_b": "dv/dt", "der(x) = v": "dx/dt"}


def test_linear_algebraic_loop_is_reported_and_solved():
    model = EquationModel("der(x) = y - x\ny = u - k*z\nz = y/2", variables=["y", "z"],
                          inputs=["u"])
    sorting = model.sorting()
    assert sorting.loops == (("y", "z"),) or sorting.loops == (("z", "y"),)
    k, u, x = sp.symbols("k u x")
    assert sp.simplify(sorting.system.f[0] - (u / (1 + k / 2) - x)) == 0


def test_cartesian_pendulum_index_three_matches_the_angle_model():
    model = EquationModel("""
        der(x) = vx
        der(y) = vy
        m*der(vx) = -lam*x
        m*der(vy) = -lam*y - m*g
        x**2 + y**2 = l**2
    """, variables=["lam"], params={"m": 1.0, "g": 9.81, "l": 1.0})
    system = model.system()
    assert len(system.states) == 2 and system.is_dae
    theta0 = 0.3
    t = np.linspace(0, 3, 301)
    ref = solve_ivp(lambda t, s: [s[1], -9.81 * np.sin(s[0])], (0, 3), [theta0, 0.0],
                    t_eval=t, rtol=1e-12, atol=1e-12)
    for method in ("IDA", "LSODA"):  # IDA, or Newton on the kept constraint x^2 + y^2 = l^2
        res = system.simulate(t, x0={"x": np.sin(theta0)}, z0={"y": -np.cos(theta0)},
                              rtol=1e-10, atol=1e-12, method=method)
        np.testing.assert_allclose(res["x"], np.sin(ref.y[0]), atol=1e-7)
    assert "2*dx/dt*x + 2*dy/dt*y = 0 (differentiated constraint, line 6)" in str(
        model.sorting())


@pytest.mark.parametrize(
    ("text", "kwargs", "error", "match"),
    [
        ("der(x) = a + b", {"variables": ["a", "b"]}, bs.ModelError, "structurally singular"),
        ("der(x) = -x\n\nder(y) = = 2", {}, bs.ParseError, "line 3"),
        ("der(x) = foo(x)", {}, bs.ParseError, "unknown function 'foo'"),
        ("der(x) = -k*x", {"params": {"q": 1}}, bs.ModelError, "unknown parameter 'q'"),
        ("der(a) = 1", {"variables": ["a"]}, bs.ParseError, "declared as a variable"),
        ("der(x) = __import__('os').system('x')", {}, bs.ParseError, "line 1"),
    ],
)
def test_bad_models_name_the_line_or_the_variables(text, kwargs, error, match):
    with pytest.raises(error, match=match):
        EquationModel(text, **kwargs).system()


def test_expressions_of_dependent_states_evaluate_along_a_run():
    model = EquationModel(RACK_AND_PINION, variables=["Fc"], inputs=["T"])
    params = {"J2": 1.0, "m": 2.0, "r": 0.5, "B1": 0.1, "B3": 0.2, "k2": 3.0}
    res = model.system().simulate(np.linspace(0, 1, 11), inputs={"T": 1.0}, params=params)
    np.testing.assert_allclose(res.evaluate("x - r*theta"), 0.0, atol=1e-15)
    np.testing.assert_allclose(res.evaluate("m*v**2/2"), 2.0 * (0.5 * res["w"])**2 / 2)


@pytest.mark.parametrize("equations, kwargs, error, words", [
    ("der(x) = -x\n0 = 0", {}, bs.ParseError, "says nothing"),
    ("der(x) = -x\ny = y", {"variables": ["y"]}, bs.ParseError, "says nothing"),
    ("der(x) = der(t)", {}, bs.ParseError, "der(t)"),
    ("der(x) = -t*x", {"inputs": ["t"]}, bs.ModelError, "input 't'"),
    ("der(x) = y\ny = 1", {"variables": ["t", "y"]}, bs.ModelError, "variable 't'"),
    ("der(x) = y + u", {"variables": ["y"], "inputs": ["y"]}, bs.ModelError,
     "declared twice"),
])
def test_equation_models_refuse_what_says_nothing_or_means_time(equations, kwargs, error,
                                                                words):
    with pytest.raises(error) as caught:
        EquationModel(equations, **kwargs)
    assert words in str(caught.value)


def test_lines_end_at_newlines_only():
    """A U+2028 or form feed in a comment is not a line break (as for TOML files)."""
    with pytest.raises(bs.ParseError) as caught:
        EquationModel("der(x) = -x  # \u2028 \x0c\r\ny = x +", variables=["y"])
    assert caught.value.line == 2


@pytest.mark.parametrize("kwargs, expected", [
    ({"equations": None}, "equations must be a str"),
    ({"equations": ["der(x) = -x", 3]}, "equations must be a str"),
    ({"equations": "der(x) = -x", "inputs": "F"}, "inputs must be a sequence"),
])
def test_a_wrong_argument_type_is_a_type_error(kwargs, expected):
    with pytest.raises(TypeError, match=expected):
        EquationModel(**kwargs)


def test_outputs_given_as_sympy_are_kept_and_text_is_parsed():
    x = sp.Symbol("x")
    model = EquationModel("der(x) = -x", outputs={"double": 2 * x, "half": "x/2"})
    assert model.system().g == sp.Matrix([2 * x, x / 2])
