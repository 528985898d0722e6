"""Operating points: f(x, u0) = 0, symbolically and numerically."""

import math

import numpy as np
import pytest
import sympy as sp

import bondsim as bs
from bondsim import ModelError, System
from bondsim.analysis import equilibrium
from bondsim.core.errors import ConvergenceError

x, v, F, m, b, k, g, L = sp.symbols("x v F m b k g L")


def mass_spring_damper():
    bg = bs.BondGraph.from_text("""
        Se:F -> 1:v
        1:v -> I:m
        1:v -> R:b
        1:v -> C:k      compliance = 1/k
    """)
    return bg.state_equations()


def test_bond_graph_mass_spring_damper_static_deflection():
    sys = mass_spring_damper()
    p_m, q_k = sys.states
    # F = k q at rest: q = F/k, no momentum
    assert sys.equilibrium(u0={"F": 3}) == {p_m: 0, q_k: 3 / k}
    point = equilibrium(sys, u0=[3.0], params={"k": 100.0})
    assert float(point[q_k]) == pytest.approx(0.03) and float(point[p_m]) == 0
    # linearizing there gives the same A (the model is linear)
    assert sys.linearize(x0=point).A == sys.linearize().A


def test_pendulum_numeric_with_guess():
    # θ'' = -(g/L) sin θ - b θ' + F: hanging (θ = 0) or inverted (θ = π), both at rest
    sys = System([x, v], [v, -(g / L) * sp.sin(x) - b * v + F], inputs=[F],
                 params={"g": 9.81, "L": 1.0, "b": 0.1})
    down = equilibrium(sys)
    assert down[x] == pytest.approx(0, abs=1e-12) and down[v] == pytest.approx(0, abs=1e-12)
    up = equilibrium(sys, guess={"x": 3.0})
    assert up[x] == pytest.approx(math.pi)
    # a constant torque F tilts it to sin θ = F L / g
    tilted = equilibrium(sys, u0={"F": 4.905}, guess=[0.1, 0])
    assert tilted[x] == pytest.approx(math.pi / 6)


def test_polynomial_with_several_solutions_takes_the_nearest_real_one():
    sys = System([x], [x**3 - x])  # equilibria -1, 0, 1
    assert equilibrium(sys)[x] == 0
    assert equilibrium(sys, guess=[0.8])[x] == 1
    assert equilibrium(sys, guess=[-2])[x] == -1


def test_continuum_of_equilibria_takes_the_guess():
    # a free mass: any position is an equilibrium at v = 0
    sys = System([x, v], [v, -b * v / m])
    assert equilibrium(sys, guess={"x": 2.5}) == {x: 2.5, v: 0}


def test_no_equilibrium_is_a_clear_error():
    with pytest.raises(ModelError, match="no real equilibrium"):
        equilibrium(System([x], [x**2 + 1]))
    # a numeric search that fails is a ConvergenceError (not a ModelError: the model may be
    # fine, the guess is not)
    with pytest.raises(ConvergenceError, match="no equilibrium found from the guess x = 0"):
        equilibrium(System([x], [sp.exp(x) + 1]))
    with pytest.raises(ModelError, match="no equilibrium"):
        equilibrium(System([x, v], [v, F], inputs=[F]), u0={"F": 1})
    with pytest.raises(ModelError, match="needs values for parameter.*k"):
        equilibrium(System([x], [sp.sin(x) - k]))
    with pytest.raises(ModelError, match="unknown input 'G'"):
        equilibrium(System([x], [F - x], inputs=[F]), u0={"G": 1})
    with pytest.raises(ModelError, match="depend explicitly on time"):
        equilibrium(System([x], [sp.sin(bs.t) - x]))
    with pytest.raises(TypeError):
        equilibrium(System([x], [x]), x0=[1.0])
    with pytest.raises(TypeError, match="equilibrium needs a System, got LinearSystem"):
        equilibrium(System([x], [-x]).linearize())


def test_numeric_result_solves_the_equations():
    sys = System([x, v], [v - x**2 * sp.cos(v), sp.exp(-x) - v + 0.2 * sp.sin(x * v)])
    point = equilibrium(sys, guess=[0.5, 0.5])
    f = sp.lambdify([x, v], list(sys.f))
    np.testing.assert_allclose(f(point[x], point[v]), [0, 0], atol=1e-10)
