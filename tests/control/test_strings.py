"""Issue 13: the control constructors read text with the safe expression parser, never
``sympify``; names are identifiers; wrong types are TypeErrors."""

import math

import pytest
import sympy

from bondsim.control import (
    PD,
    PI,
    PID,
    gain,
    lead_lag,
    saturation,
    summing_junction,
    transfer_function_system,
)
from bondsim.core.errors import ModelError, ParseError


@pytest.fixture
def payload(tmp_path):
    """Text that creates a marker file if anything evaluates it."""
    marker = tmp_path / "executed"
    code = f"__import__('os').system('touch {marker}')"
    yield code
    assert not marker.exists(), "a control constructor executed code from a string"


@pytest.mark.parametrize("build", [
    lambda text: transfer_function_system(text),
    lambda text: transfer_function_system([text], [1, 1]),
    lambda text: transfer_function_system([1], [1, text]),
    lambda text: PID(text),
    lambda text: PID(1.0, ki=text),
    lambda text: PID(1.0, kd=1.0, derivative_filter=text),
    lambda text: PI(1.0, text),
    lambda text: PD(text, 1.0, 0.1),
    lambda text: lead_lag(text, 1, 2),
    lambda text: gain(text),
    lambda text: saturation(text, 1),
], ids=["tf-expression", "tf-numerator", "tf-denominator", "pid-kp", "pid-ki", "pid-filter",
        "pi", "pd", "lead-lag", "gain", "saturation"])
def test_no_constructor_runs_code_from_text(payload, build):
    with pytest.raises(ParseError, match="attribute access|not allowed|column"):
        build(payload)


@pytest.mark.parametrize("build", [
    lambda text: PID(1.0, input=text),
    lambda text: PID(1.0, output=text),
    lambda text: PID(1.0, name=text),
    lambda text: summing_junction(["r", text]),
    lambda text: transfer_function_system([1], [1, 1], input=text),
    lambda text: gain(2, output=text),
])
def test_signal_and_system_names_must_be_identifiers(payload, build):
    with pytest.raises(ModelError, match="is not a valid name"):
        build(payload)


def test_the_text_transfer_function_is_the_one_written():
    """1/(s + 2) has the state-space form dx/dt = -2 x + e, u = x."""
    sys = transfer_function_system("3/(s^2 + 3*s + 2)")
    s = sympy.Symbol("s")
    G = sys.linearize().transfer_function()[0, 0]
    assert sympy.simplify(G - 3 / ((s + 1) * (s + 2))) == 0


def test_gain_names_become_parameters_and_expressions_are_parsed():
    pid = PID("k_p", "k_p/T_i")
    assert {p.name for p in pid.params} == {"k_p", "T_i"}
    e, integral = sympy.symbols("e integral")
    k_p, T_i = sympy.symbols("k_p T_i")
    assert sympy.expand(pid.g[0] - (k_p * e + k_p / T_i * integral)) == 0


def test_a_transfer_function_that_is_not_rational_is_refused():
    with pytest.raises(ModelError, match="not a ratio of polynomials in s"):
        transfer_function_system("exp(-s)/(s + 1)")


@pytest.mark.parametrize("build, expected", [
    (lambda: transfer_function_system(42), "expression in s"),
    (lambda: PID([1.0]), "kp must be a real number"),
    (lambda: PID(1.0, ki=1j), "ki must be a real number"),
    (lambda: PID(True), "kp must be a real number"),
    (lambda: PID(1.0, input=3), "input must be a name"),
    (lambda: PID(1.0, name=7), "name must be a name"),
    (lambda: summing_junction("r-y"), "a list of names"),
    (lambda: summing_junction(["r", 2]), "each input is a name"),
    (lambda: transfer_function_system([1], object()), "coefficient must be a real number"),
])
def test_wrong_argument_types_are_type_errors(build, expected):
    with pytest.raises(TypeError, match=expected):
        build()


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_gains_must_be_finite(value):
    with pytest.raises(ModelError, match="kp must be finite"):
        PID(value)


def test_zero_gains_given_as_floats_add_no_state():
    """sympy's Float(0.0) compares unequal to 0: a PI from tuned floats has no filter."""
    assert PID(1.0, 0.0, 0.0).states == []
    assert [x.name for x in PID(1.0, 2.0, 0.0).states] == ["integral"]


def test_a_scheduling_signal_name_must_be_an_identifier(payload):
    import numpy as np

    from bondsim.control.scheduling import GainSchedule

    schedule = GainSchedule("x", np.array([0.0, 1.0]), np.zeros((2, 1)), np.zeros((2, 1)),
                            np.array([[[1.0]], [[3.0]]]), ("x",), ("u",))
    with pytest.raises(ModelError, match="is not a valid name"):
        schedule.controller(scheduling=payload)
    assert [u.name for u in schedule.controller(scheduling="r").inputs] == ["x", "r"]
