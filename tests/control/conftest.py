"""The inverted pendulum on a cart, written directly as a nonlinear System."""

import pytest
import sympy

from bondsim import System

PENDULUM = {"M": 1.0, "m": 0.1, "l": 0.5, "g": 9.81}


def cart_pendulum() -> System:
    """States x, theta (from the vertical), x_dot, theta_dot; input F; outputs x_m, theta_m."""
    x, th, xd, thd, F = sympy.symbols("x theta x_dot theta_dot F")
    M, m, l, g = sympy.symbols("M m l g")
    s, c = sympy.sin(th), sympy.cos(th)
    den = M + m * s**2
    push = F + m * l * thd**2 * s
    xdd = (push - m * g * s * c) / den
    thdd = ((M + m) * g * s - c * push) / (l * den)
    return System([x, th, xd, thd], [xd, thd, xdd, thdd], inputs=[F],
                  outputs=["x_m", "theta_m"], g=[x, th], params=PENDULUM)


@pytest.fixture
def pendulum() -> System:
    return cart_pendulum()
