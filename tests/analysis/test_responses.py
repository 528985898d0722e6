"""Exact LTI responses against closed forms (inverse Laplace transforms by hand)."""

import control
import numpy as np
import pytest
import sympy as sp

from bondsim import LinearSystem, ModelError
from bondsim.analysis import (
    Response,
    damped_sinusoidal_response,
    forced_response,
    impulse_response,
    initial_response,
    sinusoidal_response,
    step_response,
    total_response,
)

T = np.linspace(0.0, 8.0, 401)

# Mughal Ex. 7.x: G(s) and, by partial fractions, its impulse response g(t) and step response.
CLOSED_FORMS = [
    pytest.param((2, 0), (1, 0, 1), lambda t: 2 * np.cos(t), lambda t: 2 * np.sin(t),
                 id="2s/(s^2+1)"),
    pytest.param((2, 3), (1, 3, 2), lambda t: np.exp(-t) + np.exp(-2 * t),
                 lambda t: 1.5 - np.exp(-t) - 0.5 * np.exp(-2 * t), id="(2s+3)/(s^2+3s+2)"),
    pytest.param((2, 3), (1, 2, 1), lambda t: (2 + t) * np.exp(-t),
                 lambda t: 3 - (3 + t) * np.exp(-t), id="(2s+3)/(s+1)^2"),
    pytest.param((2, 2), (1, 2, 2), lambda t: 2 * np.exp(-t) * np.cos(t),
                 lambda t: 1 + np.exp(-t) * (np.sin(t) - np.cos(t)), id="2(s+1)/(s^2+2s+2)"),
]


@pytest.mark.parametrize("num, den, impulse, step", CLOSED_FORMS)
def test_mughal_7_impulse_and_step_responses(num, den, impulse, step, companion):
    lin = companion(num, den)
    t, y = impulse_response(lin, T)
    np.testing.assert_allclose(y, impulse(T), atol=1e-12)
    t, y = lin.step_response(T)
    np.testing.assert_allclose(y, step(T), atol=1e-12)
    assert t is not None and y.shape == T.shape


@pytest.mark.parametrize("num, den, impulse, step", CLOSED_FORMS)
def test_step_at_t0_is_the_shifted_step(num, den, impulse, step, companion):
    t0 = 1.234  # not on the grid
    t, y = step_response(companion(num, den), T, t0=t0, amplitude=2.0)
    np.testing.assert_allclose(y, np.where(T >= t0, 2 * step(T - t0), 0.0), atol=1e-12)
    t, y = impulse_response(companion(num, den), T, t0=t0)
    np.testing.assert_allclose(y, np.where(T >= t0, impulse(T - t0), 0.0), atol=1e-12)


def test_initial_response_of_an_oscillator():
    lin = LinearSystem([[0.0, 1.0], [-4.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    res = lin.initial_response(T, {"x0": 1.0, "x1": 2.0})
    np.testing.assert_allclose(res.y, np.cos(2 * T) + np.sin(2 * T), atol=1e-12)
    np.testing.assert_allclose(res["x1"], -2 * np.sin(2 * T) + 2 * np.cos(2 * T), atol=1e-12)
    assert res.kind == "initial"


def test_sinusoidal_response_of_a_lag():
    # 1/(s + 1) driven by sin(w t): y = (sin wt - w cos wt + w e^-t) / (1 + w^2)
    lin = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    w = 3.0
    t, y = sinusoidal_response(lin, T, omega=w)
    exact = (np.sin(w * T) - w * np.cos(w * T) + w * np.exp(-T)) / (1 + w**2)
    np.testing.assert_allclose(y, exact, atol=1e-12)
    t, y = sinusoidal_response(lin, T, omega=w, amplitude=2.0, phase=np.pi / 2)  # 2 cos(wt)
    exact = 2 * (np.cos(w * T) + w * np.sin(w * T) - np.exp(-T)) / (1 + w**2)
    np.testing.assert_allclose(y, exact, atol=1e-12)


def test_damped_sinusoidal_response_of_an_integrator():
    # ∫ e^{m τ} sin(w τ) dτ = (e^{m t}(m sin wt - w cos wt) + w) / (m^2 + w^2)
    lin = LinearSystem([[0.0]], [[1.0]], [[1.0]], [[0.0]])
    w, m = 2.0, -0.5
    t, y = damped_sinusoidal_response(lin, T, omega=w, m=m)
    exact = (np.exp(m * T) * (m * np.sin(w * T) - w * np.cos(w * T)) + w) / (m**2 + w**2)
    np.testing.assert_allclose(y, exact, atol=1e-12)


def test_forced_response_is_exact_for_piecewise_linear_inputs():
    # ramp into 1/(s + 1): y = t - 1 + e^-t, on a non-uniform grid
    lin = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    t = np.concatenate([np.linspace(0, 1, 7), np.linspace(1.5, 6, 10)])
    res = lin.forced_response(t, t)
    np.testing.assert_allclose(res.y, t - 1 + np.exp(-t), atol=1e-12)
    # python-control's forced_response uses the same first-order hold
    u = np.sin(T) + 0.3 * T
    ref = control.forced_response(lin.to_control(), T, u)
    np.testing.assert_allclose(forced_response(lin, T, u).y, ref.outputs, atol=1e-12)
    # constants and callables are inputs too
    np.testing.assert_allclose(forced_response(lin, T, 1.0).y, 1 - np.exp(-T), atol=1e-12)
    np.testing.assert_allclose(forced_response(lin, T, lambda tk: 1.0).y, 1 - np.exp(-T),
                               atol=1e-12)


def test_total_response_is_free_plus_forced(companion):
    lin = companion((2, 2), (1, 2, 2)).numeric()
    u = np.cos(2 * T)
    res = total_response(lin, T, u, x0=[1.0, -1.0])
    np.testing.assert_allclose(res.y, res.free.y + res.forced.y, atol=1e-12)
    np.testing.assert_allclose(res.free.y, initial_response(lin, T, [1.0, -1.0]).y,
                               atol=1e-12)
    np.testing.assert_allclose(res.y, forced_response(lin, T, u, x0=[1.0, -1.0]).y)


def test_mimo_shapes_and_named_access():
    A = np.array([[-1.0, 0.0], [1.0, -2.0]])
    lin = LinearSystem(A, np.eye(2), np.eye(2), np.zeros((2, 2)), inputs=["u1", "u2"],
                       outputs=["ya", "yb"])
    res = step_response(lin, T)
    assert res.y.shape == (2, 2, T.size) and res.x.shape == (2, 2, T.size)
    assert res["ya"].shape == (2, T.size)
    ref = control.step_response(lin.to_control(), T)
    np.testing.assert_allclose(res.y, ref.outputs, atol=1e-12)
    one = step_response(lin, T, input="u2")
    assert one.y.shape == (2, T.size)
    np.testing.assert_allclose(one["yb"], 0.5 * (1 - np.exp(-2 * T)), atol=1e-12)
    np.testing.assert_allclose(one["u2"], np.ones_like(T))
    forced = forced_response(lin, T, np.vstack([np.ones_like(T), np.zeros_like(T)]))
    assert forced.y.shape == (2, T.size)
    with pytest.raises(KeyError, match="no output, state or input 'yc'"):
        res["yc"]


def test_response_is_frozen_and_unpacks():
    res = step_response(LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), T)
    assert isinstance(res, Response)
    t, y = res
    assert t is res.t and y is res.y
    with pytest.raises(AttributeError):
        res.kind = "other"


def test_impulse_with_feedthrough_warns():
    lin = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[1.0]])
    with pytest.warns(UserWarning, match="impulse"):
        t, y = impulse_response(lin, T)
    np.testing.assert_allclose(y, np.exp(-T), atol=1e-12)


def test_symbolic_system_needs_parameters():
    k = sp.Symbol("k")
    lin = LinearSystem(sp.Matrix([[-k]]), sp.Matrix([1]), sp.Matrix([[1]]), sp.zeros(1, 1))
    with pytest.raises(ModelError, match="step_response needs numbers.*parameter.*k"):
        lin.step_response(T)
    np.testing.assert_allclose(lin.step_response(T, params={"k": 2}).y,
                               0.5 * (1 - np.exp(-2 * T)), atol=1e-12)


def test_error_paths():
    lin = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(ModelError, match="strictly increasing"):
        step_response(lin, [0.0, 2.0, 1.0])
    with pytest.raises(ModelError, match="u has shape"):
        forced_response(lin, T, np.ones((2, T.size)))
    with pytest.raises(ModelError, match="unknown input 'v'"):
        step_response(lin, T, input="v")
    with pytest.raises(ModelError, match="x0 has 2 values for 1 states"):
        initial_response(lin, T, [1.0, 2.0])
    with pytest.raises(ModelError, match="unknown state 'q'"):
        initial_response(lin, T, {"q": 1.0})
    with pytest.raises(ModelError, match="t >= 0"):
        initial_response(lin, [-1.0, 0.0], [1.0])
    with pytest.raises(TypeError):
        step_response(lin, T, T0=1.0)


def test_plot(companion):
    res = step_response(companion((2, 3), (1, 3, 2)), T)
    ax = res.plot()
    assert ax.get_lines()[0].get_xdata().size == T.size


def test_a_number_is_the_default_grid_from_zero():
    """Issue 12: one time rule; ``step_response(lin, 5)`` is [0, 5] on the default grid,
    as ``simulate(5)`` is (before, the number was a single time)."""
    from bondsim import config

    lin = LinearSystem([[-2.0]], [[1.0]], [[4.0]], [[0.0]])
    t, y = step_response(lin, 5)
    np.testing.assert_array_equal(t, np.linspace(0, 5, config.GRID_POINTS))
    np.testing.assert_allclose(y, 2 * (1 - np.exp(-2 * t)), atol=1e-12)
    t, y = impulse_response(lin, 1.5)
    assert t[0] == 0.0 and t[-1] == 1.5
    with pytest.raises(ModelError, match="positive"):
        step_response(lin, -1)


def test_responses_are_time_responses_with_named_trajectories():
    from bondsim.simulate.response import TimeResponse

    A = np.array([[-1.0, 0.0], [1.0, -2.0]])
    lin = LinearSystem(A, np.eye(2), np.eye(2), np.zeros((2, 2)), inputs=["u1", "u2"],
                       outputs=["ya", "yb"])
    one = step_response(lin, T, input="u2")
    assert isinstance(one, TimeResponse) and one.success
    assert one.output_names == ("ya", "yb") and list(one.outputs) == ["ya", "yb"]
    np.testing.assert_allclose(one.outputs["yb"], 0.5 * (1 - np.exp(-2 * T)), atol=1e-12)
    assert list(one.inputs) == ["u1", "u2"] and set(one.states) == set(one.state_names)
    assert one.stats["method"] == "expm" and one.stats["steps"] == T.size - 1
    both = step_response(lin, T)  # one experiment per input
    frame = both.to_dataframe()
    assert "ya[u1]" in frame.columns and "yb[u2]" in frame.columns
    np.testing.assert_allclose(frame["yb[u2]"], 0.5 * (1 - np.exp(-2 * T)), atol=1e-12)
