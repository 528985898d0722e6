"""Controllers as systems and their interconnection into closed loops."""

import numpy as np
import pytest
import sympy

from bondsim import LinearSystem, ModelError, System
from bondsim.control import (
    PID,
    feedback,
    interconnect,
    lead_lag,
    parallel,
    saturation,
    series,
    summing_junction,
    transfer_function_system,
)


def _plant():
    # G(s) = 1/(s^2 + 3 s + 2) as a System: y'' + 3 y' + 2 y = u
    y, v, u = sympy.symbols("y_p v u_p")
    return System([y, v], [v, u - 3 * v - 2 * y], inputs=[u], outputs=["y"], g=[y],
                  name="plant")


def test_plant_with_actuator_and_pid_closed_loop_poles():
    # PID with derivative filter: kp + ki/s + kd s/(Tf s + 1); actuator 1/(s + 1000)
    kp, ki, kd, tf = 10.0, 5.0, 1.0, 0.01
    act = transfer_function_system([1], [1, 1000], input="u", output="u_p", name="act")
    pid = PID(kp, ki, kd, derivative_filter=tf)
    error = summing_junction(["r", "-y"], output="e")
    loop = interconnect([_plant(), act, pid, error], inputs=["r"], outputs=["y"])
    assert [s.name for s in loop.states] == ["plant_y_p", "plant_v", "act_x1",
                                             "pid_integral", "pid_filter"]
    # by hand: C(s) = (kp s (Tf s + 1) + ki (Tf s + 1) + kd s^2) / (s (Tf s + 1)),
    # 1 + C G Act = 0  <=>  s (Tf s + 1)(s^2 + 3 s + 2)(s + 1000) + Cn(s) = 0
    cn = np.polyadd(np.polyadd(kp * np.polymul([1, 0], [tf, 1]), ki * np.array([tf, 1])),
                    kd * np.array([1, 0, 0]))
    char = np.polyadd(np.polymul(np.polymul([1, 0], [tf, 1]),
                                 np.polymul([1, 3, 2], [1, 1000])), cn)
    expected = np.sort_complex(np.roots(char))
    got = np.sort_complex(loop.linearize().numeric().poles())
    np.testing.assert_allclose(got, expected, rtol=1e-6)
    # integral action: unit DC gain from r to y (computed directly: analysis.dcgain's
    # det-based singularity test misfires on this widely spread spectrum)
    A, B, C, D = loop.linearize().numeric()
    np.testing.assert_allclose(D - C @ np.linalg.solve(A, B), [[1.0]], rtol=1e-9)


def test_closed_loop_transfer_function_matches_hand_computation():
    # P(s) = 1/(s + 1), sensor 1/(0.1 s + 1), lead 2 (s + 1)/(s + 5): T = C P / (1 + C P H)
    plant = transfer_function_system([1], [1, 1], input="u", output="y", name="P")
    sensor = transfer_function_system([1], [0.1, 1], input="y", output="y_m", name="H")
    lead = lead_lag(2, 1, 5, input="e", output="u", name="C")
    err = summing_junction(["r", "-y_m"], output="e")
    loop = interconnect([plant, sensor, lead, err], inputs=["r"], outputs=["y"])
    s = sympy.Symbol("s")
    C, P, H = 2 * (s + 1) / (s + 5), 1 / (s + 1), 1 / (sympy.Rational(1, 10) * s + 1)
    hand = sympy.cancel(C * P / (1 + C * P * H))
    got = loop.linearize().transfer_function()[0, 0]
    for point in (0.3, 1.7 + 2j, -0.4 + 5j):
        assert complex(got.subs(s, point)) == pytest.approx(complex(hand.subs(s, point)),
                                                            rel=1e-9)


def test_linear_algebraic_loop_is_solved():
    # y = 2 u (pure gain) in feedback with e = r - y: y = 2 (r - y) -> y = 2 r / 3
    gain2 = System([], [], inputs=["u"], outputs=["y"], g=[2 * sympy.Symbol("u")])
    loop = feedback(gain2)
    assert sympy.simplify(loop.g[0] - sympy.Rational(2, 3) * sympy.Symbol("u")) == 0


def test_nonlinear_algebraic_loop_is_refused():
    a = System([], [], inputs=["y"], outputs=["z"], g=[sympy.sin(sympy.Symbol("y"))])
    b = System([], [], inputs=["z", "r"], outputs=["y"], g=[sympy.Symbol("r") - sympy.Symbol("z")])
    with pytest.raises(ModelError, match="nonlinear algebraic loop"):
        interconnect([a, b])


def test_series_and_parallel_of_first_order_lags():
    a = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    b = LinearSystem([[-2.0]], [[1.0]], [[3.0]], [[0.0]])
    s = sympy.Symbol("s")
    tf_series = series(a, b).linearize().transfer_function()[0, 0]
    tf_parallel = parallel(a, b).linearize().transfer_function()[0, 0]
    for point in (0.5, 2 + 1j):
        assert complex(tf_series.subs(s, point)) == pytest.approx(
            complex(3 / ((point + 1) * (point + 2))))
        assert complex(tf_parallel.subs(s, point)) == pytest.approx(
            complex(1 / (point + 1) + 3 / (point + 2)))


def test_saturation_limits_the_actuator():
    x, u = sympy.symbols("x u")
    plant = System([x], [u], inputs=[u], outputs=["y"], g=[x])
    ctrl = System([], [], inputs=["y", "r"], outputs=["u_c"],
                  g=[100 * (sympy.Symbol("r") - sympy.Symbol("y"))])
    loop = interconnect([plant, ctrl, saturation(-1, 1)], outputs=["u"])
    res = loop.simulate(np.linspace(0, 0.5, 51), inputs={"r": 10.0})
    np.testing.assert_allclose(res["x"], res.t, atol=1e-6)  # slope limited to 1
    assert np.all(res["u"] <= 1.0 + 1e-12)


def test_pid_needs_a_filter_for_a_derivative():
    with pytest.raises(ModelError, match="derivative_filter"):
        PID(1.0, 1.0, 0.5)


def test_unknown_signal_names_are_errors():
    plant = _plant()
    with pytest.raises(ModelError, match="unknown signal 'nope'"):
        interconnect([plant], connections=[("plant.u_p", "nope")])
    with pytest.raises(ModelError, match="no input 'plant.F'"):
        interconnect([plant], connections=[("plant.F", "y")])
    with pytest.raises(ModelError, match="no system named 'ghost'"):
        interconnect([plant], connections=[("ghost.u", "y")])
    with pytest.raises(ModelError, match="unknown output signal 'w'"):
        interconnect([plant], outputs=["w"])
    with pytest.raises(ModelError, match="not an unconnected input"):
        interconnect([plant], inputs=["r"])


def test_clashing_state_names_ask_for_system_names():
    a = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]], outputs=["ya"], inputs=["ua"])
    b = LinearSystem([[-2.0]], [[1.0]], [[1.0]], [[0.0]], outputs=["yb"], inputs=["ub"])
    with pytest.raises(ModelError, match="name the systems"):
        interconnect([a, b])


def test_unknown_keyword_is_rejected():
    with pytest.raises(TypeError):
        interconnect([_plant()], signals=["y"])
