"""System and LinearSystem: construction, printing, linearization, numbers, python-control."""

import numpy as np
import pytest
import sympy as sp

from bondsim import LinearSystem, ModelError, System

x, v, F, m, k, b, c = sp.symbols("x v F m k b c")


def pendulum_like():
    return System([x, v], [v, (F - k * sp.sin(x) - b * v * sp.Abs(v)) / m], inputs=[F],
                  outputs=["pos"], g=[x], params={"m": 2})


def test_params_collected_with_defaults():
    sys = pendulum_like()
    assert sys.params == {m: 2, b: None, k: None}


def test_linearize_at_rest_and_elsewhere():
    sys = pendulum_like()
    lin = sys.linearize()
    assert lin.A == sp.Matrix([[0, 1], [-k / m, 0]])
    assert lin.B == sp.Matrix([[0], [1 / m]])
    assert lin.C == sp.Matrix([[1, 0]])
    # d(v|v|)/dv = 2|v|: at v = 3 the damping term is -6b/m
    lin = sys.linearize(x0={"x": sp.pi, v: 3})
    assert lin.A == sp.Matrix([[0, 1], [k / m, -6 * b / m]])


def test_linearize_rejects_unknown_names():
    with pytest.raises(ModelError, match="unknown state 'y'"):
        pendulum_like().linearize(x0={"y": 1})


def test_numeric_needs_every_parameter():
    lin = pendulum_like().linearize()
    with pytest.raises(ModelError, match="no value for parameter.*k"):
        lin.numeric({"b": 1})
    A, B, C, D = lin.numeric({"k": 8, "b": 1})
    np.testing.assert_allclose(A, [[0, 1], [-4, 0]])
    np.testing.assert_allclose(B, [[0], [0.5]])


def test_to_control_keeps_names_and_poles():
    ss = pendulum_like().linearize().to_control({"k": 8, "b": 0})
    np.testing.assert_allclose(sorted(ss.poles().imag), [-2, 2])
    assert ss.state_labels == ["x", "v"]
    assert ss.input_labels == ["F"]


def test_linear_system_from_lists_and_shape_errors():
    lin = LinearSystem([[0, 1], [-2, -3]], [[0], [1]], [[1, 0]], [[0]])
    assert not lin.is_symbolic
    assert lin.A.shape == (2, 2)
    with pytest.raises(ModelError, match="B has shape"):
        LinearSystem([[0, 1], [-2, -3]], [[0, 1, 2]], [[1, 0]], [[0]])


def test_printing_reads_like_the_textbook():
    text = str(pendulum_like())
    assert "dx/dt = v" in text
    assert "pos = x" in text


def test_name_clash_is_an_error():
    with pytest.raises(ModelError, match="used twice: state and input"):
        System([x], [F], inputs=[x])


def test_undefined_jacobian_is_an_error():
    sys = System([x], [sp.sqrt(x)])
    with pytest.raises(ModelError, match="undefined at the operating point"):
        sys.linearize()
