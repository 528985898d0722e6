"""The hub is a value: a frozen System and LinearSystem, changed only by `replace`."""

import dataclasses
import math
import pickle

import numpy as np
import pytest
import sympy as sp

import bondsim as bs
from bondsim.core.energy import Energy
from bondsim.core.system import FrozenDict, LinearSystem, System

x, v, F, m, k = sp.symbols("x v F m k")


def oscillator(**params):
    return System([x, v], [v, (F - k * x) / m], inputs=[F], params=params or None)


def test_assigning_an_attribute_of_a_system_is_an_attribute_error():
    sys = oscillator()
    for name, value in (("f", [v, -x]), ("params", {}), ("name", "other"), ("states", [x])):
        with pytest.raises(AttributeError):
            setattr(sys, name, value)
    with pytest.raises(dataclasses.FrozenInstanceError):
        sys.energy = None


def test_the_contents_of_a_system_cannot_be_changed_in_place():
    sys = oscillator(k=2)
    with pytest.raises(TypeError, match="replace"):
        sys.params[k] = 3
    with pytest.raises(TypeError):
        sys.f[0] = x
    with pytest.raises((TypeError, AttributeError)):
        sys.states.append(F)


def test_state_names_compare_equal_to_lists_and_tuples():
    sys = oscillator()
    assert sys.states == [x, v] and sys.states == (x, v) and sys.states != [v, x]
    assert repr(sys.states) == "[x, v]"
    assert sys.states + [F] == [x, v, F]


def test_replace_returns_a_new_validated_system_and_leaves_the_old_one():
    sys = oscillator(k=2, m=1)
    stiffer = sys.replace(params={"k": 8})
    assert stiffer is not sys
    assert stiffer.params == {k: 8, m: 1} and sys.params == {k: 2, m: 1}
    # the new defaults reach the simulation (no cache shared with the old System)
    a = sys.simulate(1.0, x0={"x": 1}).x[0, -1]
    b = stiffer.simulate(1.0, x0={"x": 1}).x[0, -1]
    assert a == pytest.approx(math.cos(math.sqrt(2)), abs=1e-5)
    assert b == pytest.approx(math.cos(math.sqrt(8)), abs=1e-5)


def test_replace_of_the_equations_recollects_the_parameters():
    sys = oscillator(k=2)
    b = sp.Symbol("b")
    damped = sys.replace(f=[v, (F - k * x - b * v) / m], params={"b": 0.5})
    assert damped.params == {k: 2, m: None, b: 0.5}
    assert damped.f[1] == (F - k * x - b * v) / m


def test_replace_refuses_unknown_fields_and_parameters_and_bad_models():
    sys = oscillator()
    with pytest.raises(TypeError, match="unknown field"):
        sys.replace(stats={})
    with pytest.raises(bs.ModelError, match="unknown parameter 'c'"):
        sys.replace(params={"c": 1})
    with pytest.raises(bs.ModelError, match="f has 1 entries, expected 2"):
        sys.replace(f=[v])


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -math.inf, 1 + 2j,
                                   sp.nan, sp.zoo, sp.I])
def test_a_nan_infinite_or_complex_parameter_default_is_refused(value):
    with pytest.raises(bs.ModelError, match="parameter k"):
        oscillator(k=value)


def test_an_equation_undefined_for_every_value_is_refused_naming_it():
    with pytest.raises(bs.ModelError, match=r"dv/dt .* undefined for every value"):
        System([x, v], [v, F / (m - m)], inputs=[F])


def test_time_cannot_be_an_input_or_state():
    with pytest.raises(bs.ModelError, match="'t' is time"):
        System([x], [-x], inputs=[bs.t])


def test_wrong_argument_types_are_type_errors():
    with pytest.raises(TypeError, match="sequence of names"):
        System("x", [-x])
    with pytest.raises(TypeError, match="params must be a mapping"):
        System([x], [-k * x], params=[("k", 1)])
    with pytest.raises(TypeError, match="name must be a string"):
        System([x], [-x], name=3)


def test_a_system_pickles_with_its_energy_and_defaults():
    sys = System([x], [-k * x], params={"k": 2}, energy={"stored": {"s": x**2 / 2}})
    back = pickle.loads(pickle.dumps(sys))
    assert back.params == {k: 2} and isinstance(back.params, FrozenDict)
    assert back.energy.stored == {"s": x**2 / 2} and back.f == sys.f


def test_energy_is_a_typed_value():
    sys = bs.lagrangian([x], T=m * sp.Symbol("x_dot") ** 2 / 2, V=k * x**2 / 2)
    assert isinstance(sys.energy, Energy)
    assert sys.energy.kinetic == m * sp.Symbol("x_dot") ** 2 / 2
    assert sys.energy.potential == k * x**2 / 2
    with pytest.raises(bs.ModelError, match="unknown energy kind"):
        System([x], [-x], energy={"stored": {}, "heat": {}})


def test_linear_system_is_frozen_with_read_only_matrices():
    lin = oscillator().linearize()
    with pytest.raises(AttributeError):
        lin.A = sp.zeros(2, 2)
    with pytest.raises(TypeError):
        lin.A[0, 0] = 1
    num = lin.numeric({"k": 4, "m": 1})
    np.testing.assert_allclose(num.A, [[0, 1], [-4, 0]])
    with pytest.raises(ValueError):
        num.A[0, 0] = 1.0
    assert isinstance(LinearSystem([[1.0]], [[0.0]], [[1.0]], [[0.0]]).A, np.ndarray)


def test_the_hub_has_no_lagrangian_method():
    """The canonical change of state lives in the Lagrangian front end."""
    assert not hasattr(System, "to_hamiltonian")
    sys = bs.lagrangian([x], T=m * sp.Symbol("x_dot") ** 2 / 2, V=k * x**2 / 2)
    assert bs.to_hamiltonian(sys).states == [x, sp.Symbol("p_x")]
