"""Bad models give errors that name what is wrong."""

import pytest
import sympy as sp

from bondsim import ModelError
from bondsim.lagrange import Damper, Force, LagrangianModel, PointMass, Spring, lagrangian

x, m, k, F = sp.symbols("x m k F")
x_dot = sp.Symbol("x_dot")
T = m * x_dot**2 / 2


@pytest.mark.parametrize("kwargs, message", [
    (dict(T=T, forces={x: F}, inputs=["G", "F"]), "input 'G' does not appear"),
    (dict(T=T + sp.Symbol("y_dot") ** 2), "y_dot, the velocity of y, which is not a coord"),
    (dict(), "give the kinetic energy T="),
    (dict(T=T, L=T), "either L= or T= and V="),
    (dict(T=T, forces={"y": F}, inputs=["F"]), "key 'y' that is not a coordinate"),
    (dict(T=T, params={"c": 1}), "unknown parameter 'c'"),
    (dict(T=T * F, forces={x: F}, inputs=["F"]), "uses the input F"),
    (dict(T=T, V=k * x_dot), "potential energy V uses the velocity x_dot"),
    (dict(T=[Spring(k, x)]), "Spring cannot go in T="),
    (dict(T=[PointMass(m, x=x)], V=[Damper("b", x)]), "dissipation= takes dampers"),
    (dict(T=T, forces=[Force((F, 0), x)], inputs=["F"]), "2 component"),
    (dict(T=T, inputs=["x"]), "input 'x' is also a coordinate"),
])
def test_model_errors(kwargs, message):
    with pytest.raises(ModelError, match=message):
        lagrangian([x], **kwargs)


def test_wrong_argument_types_are_type_errors():
    """Text is no expression here (a string for T is refused, never evaluated)."""
    with pytest.raises(TypeError, match="must be a sympy expression"):
        lagrangian([x], T="m*x_dot**2")
    with pytest.raises(TypeError, match="must be a scalar expression"):
        lagrangian([x], T=sp.Matrix([T]))
    with pytest.raises(TypeError, match="the mass of a PointMass must be a number, a name"):
        lagrangian([x], T=[PointMass([1.0], x=x)])


@pytest.mark.parametrize("coordinates, message", [
    ([], "at least one coordinate"),
    ([x, "x"], "given twice"),
    ([1.5], "must be a name, a sympy Symbol or a function of time"),
    ([x + 1], "must be a name"),
    ([sp.Function("q")(sp.Symbol("s"))], "function of time"),
])
def test_bad_coordinates(coordinates, message):
    with pytest.raises(ModelError, match=message):
        lagrangian(coordinates, T=T)


def test_unknown_form_and_output():
    model = LagrangianModel([x], T=T, V=k * x**2 / 2)
    with pytest.raises(ModelError, match="unknown form"):
        model.system(form="fast")
    with pytest.raises(ModelError, match="output y uses z"):
        model.system(outputs={"y": sp.Symbol("z")})
    assert model.system(outputs={"y": k * x}).g == sp.Matrix([k * x])


def test_parameters_are_plain_symbols_with_defaults():
    mp = sp.Symbol("m", positive=True)
    sys = lagrangian([x], T=mp * x_dot**2 / 2, V=k * x**2 / 2, params={"m": 2.0})
    assert sys.params == {k: None, m: 2.0}
    assert all(s == sp.Symbol(s.name) for s in sys.params)
