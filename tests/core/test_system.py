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


def dae_pendulum():
    """A point on a rod of length l in Cartesian coordinates, the rod force an algebraic
    variable (index 1 form: the acceleration constraint as residual)."""
    y, vy, lam, g, l = sp.symbols("y vy lam g l")
    ax, ay = -lam * x / m, -lam * y / m - g
    residual = x * ax + y * ay + v**2 + vy**2  # d2/dt2 (x^2 + y^2) / 2 = 0
    return System([x, y, v, vy], [v, vy, ax, ay], inputs=[], algebraic=[lam],
                  residuals=[residual], params={"m": 2, "g": 9.81, "l": 1})


def test_numeric_linearization_of_a_dae_equals_the_symbolic_one_with_numbers():
    point = {"x": 0.6, "y": -0.8, "v": 0.3, "vy": 0.225}
    numbers = {"m": 2.0, "g": 9.81}
    numeric = dae_pendulum().linearize(x0=point, params=numbers)
    assert not numeric.A.free_symbols
    symbolic = dae_pendulum().linearize(x0=point).A.xreplace(
        {sp.Symbol(k): value for k, value in numbers.items()})
    np.testing.assert_allclose(np.asarray(numeric.A, dtype=float),
                               np.asarray(symbolic, dtype=float), rtol=1e-12)


def test_linearize_rejects_an_unknown_parameter():
    with pytest.raises(ModelError, match="unknown parameter 'q'"):
        dae_pendulum().linearize(params={"q": 1})
