"""Issue 4: a pendulum in Cartesian coordinates with a length constraint kept by a Lagrange
multiplier. The shared engine reduces the index-3 DAE; the run stays on the circle and equals
the theta-coordinate pendulum theta'' = -(g/l) sin(theta)."""

import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp

import bondsim as bs


def test_cartesian_pendulum_dae_matches_the_angle_model():
    x, y, m, g, l = sp.symbols("x y m g l")
    x_dot, y_dot = sp.symbols("x_dot y_dot")
    sys = bs.lagrangian([x, y], T=m * (x_dot**2 + y_dot**2) / 2, V=m * g * y,
                        constraints=[x**2 + y**2 - l**2],
                        params={"m": 1.0, "g": 9.81, "l": 0.5})
    assert sys.is_dae
    theta0 = 0.4
    res = sys.simulate(np.linspace(0, 4, 401), x0={"x": 0.5 * np.sin(theta0)},
                       z0={"y": -0.5 * np.cos(theta0)}, rtol=1e-10, atol=1e-12)
    ref = solve_ivp(lambda t, s: [s[1], -9.81 / 0.5 * np.sin(s[0])], (0, 4), [theta0, 0.0],
                    t_eval=res.t, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(res["x"], 0.5 * np.sin(ref.y[0]), atol=1e-7)
    np.testing.assert_allclose(res["y"], -0.5 * np.cos(ref.y[0]), atol=1e-7)
    np.testing.assert_allclose(res["x"] ** 2 + res["y"] ** 2, 0.25, atol=1e-8)


def test_hanging_pendulum_stays_at_rest():
    x, y, m, g, l = sp.symbols("x y m g l")
    x_dot, y_dot = sp.symbols("x_dot y_dot")
    sys = bs.lagrangian([x, y], T=m * (x_dot**2 + y_dot**2) / 2, V=m * g * y,
                        constraints=[x**2 + y**2 - l**2],
                        params={"m": 2.0, "g": 9.81, "l": 0.5})
    assert [z.name for z in sys.algebraic] == ["y"]
    res = sys.simulate(1, x0={"x": 0.0}, z0={"y": -0.5}, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(res["y"], -0.5, atol=1e-9)
    np.testing.assert_allclose(res["x"], 0.0, atol=1e-9)
