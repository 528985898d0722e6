"""Inverted pendulum on a cart: pole placement, an observer from the cart position and the
angle, and the compensator verified on the nonlinear plant from a 0.1 rad tilt."""

import numpy as np
import sympy

from bondsim import System
from bondsim.control import compensator, interconnect, observer, place


def cart_pendulum() -> System:
    x, th, xd, thd, F = sympy.symbols("x theta x_dot theta_dot F")
    M, m, l, g = sympy.symbols("M m l g")
    s, c = sympy.sin(th), sympy.cos(th)
    push = F + m * l * thd**2 * s
    den = M + m * s**2
    return System(
        [x, th, xd, thd],
        [xd, thd, (push - m * g * s * c) / den, ((M + m) * g * s - c * push) / (l * den)],
        inputs=[F], outputs=["x_m", "theta_m"], g=[x, th],
        params={"M": 1.0, "m": 0.1, "l": 0.5, "g": 9.81})


def main() -> None:
    plant = cart_pendulum()
    lin = plant.linearize()  # upright equilibrium
    K = place(lin, [-2, -3, -4, -5])
    L = observer(lin, [-8, -9, -10, -11])
    loop = interconnect([plant, compensator(lin, K, L)], outputs=["x_m", "theta_m"])
    res = loop.simulate(10, x0={"theta": 0.1}, rtol=1e-8, atol=1e-10)
    print("K =", np.round(K, 3))
    print("L =", np.round(L, 2).tolist())
    print("closed-loop poles:", np.round(np.sort(loop.linearize().numeric().poles().real), 4))
    print(f"theta: 0.1 rad -> {res['theta'][-1]:.2e} rad, x -> {res['x'][-1]:.2e} m "
          f"after {res.t[-1]:.0f} s")


if __name__ == "__main__":
    main()
