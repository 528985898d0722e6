"""Canonical momenta, Hamilton's equations and the port-Hamiltonian structure."""

import numpy as np
import pytest
import sympy as sp

import bondsim as bs
from bondsim.lagrange import (
    Damper,
    Force,
    LagrangianModel,
    PointMass,
    Spring,
    gravity,
    hamiltonian,
    to_hamiltonian,
)

x, theta, m, k, b, F, g, l = sp.symbols("x theta m k b F g l")
x_dot = sp.Symbol("x_dot")


def msd():
    return LagrangianModel([x], T=[PointMass(m, x=x)], V=[Spring(k, x)],
                           dissipation=[Damper(b, x)], forces=[Force(F, x)], inputs=["F"])


def test_momenta_and_hamiltonian_of_a_pendulum():
    bob = PointMass(m, x=l * sp.sin(theta), y=-l * sp.cos(theta))
    hm = LagrangianModel([theta], T=[bob], V=[gravity(bob)]).to_hamiltonian()
    p = sp.Symbol("p_theta")
    assert sp.simplify(hm.H - (p**2 / (2 * m * l**2) - m * g * l * sp.cos(theta))) == 0
    sys = hm.system()
    assert sys.states == [theta, p]
    assert sp.simplify(sys.f[1] + m * g * l * sp.sin(theta)) == 0


def test_mass_spring_damper_is_the_bond_graph_model():
    """Hamilton's states [x, p_x] are the bond graph's [q_k, p_m]."""
    sys = msd().to_hamiltonian().system()
    p = sp.Symbol("p_x")
    assert list(sys.f) == [p / m, F - b * p / m - k * x]


def test_port_hamiltonian_structure():
    ph = msd().to_hamiltonian().port_hamiltonian()
    assert ph.J == sp.Matrix([[0, 1], [-1, 0]])
    assert ph.R == sp.Matrix([[0, 0], [0, b]])
    assert ph.g == sp.Matrix([[0], [1]])
    assert ph.output == sp.Matrix([sp.Symbol("p_x") / m])  # the velocity, power-conjugate to F
    assert sp.expand(ph.H - (sp.Symbol("p_x") ** 2 / (2 * m) + k * x**2 / 2)) == 0


def test_port_hamiltonian_refuses_forces_that_are_not_input_affine():
    model = LagrangianModel([x], T=m * x_dot**2 / 2, forces={x: F * x_dot}, inputs=["F"])
    with pytest.raises(bs.ModelError, match="port-Hamiltonian form"):
        model.to_hamiltonian().port_hamiltonian()


def test_hamiltonian_simulation_matches_lagrangian_and_conserves_h():
    a, c = sp.symbols("theta1 theta2")
    p1 = PointMass(1, x=sp.sin(a), y=-sp.cos(a))
    p2 = PointMass(1, x=sp.sin(a) + sp.sin(c), y=-sp.cos(a) - sp.cos(c))
    kw = dict(T=[p1, p2], V=[gravity(p1, p2)], params={"g": 9.81})
    ham = hamiltonian([a, c], **kw)
    lag = LagrangianModel([a, c], **kw).system()
    opts = dict(method="DOP853", rtol=1e-10, atol=1e-12)
    r_h = ham.simulate(3, x0={"theta1": 0.8}, **opts)
    r_l = lag.simulate(3, x0={"theta1": 0.8}, **opts)
    np.testing.assert_allclose(r_h["theta2"], r_l["theta2"], atol=1e-7)
    H = r_h.evaluate(ham.energy["stored"]["H"])
    assert np.ptp(H) < 1e-8 * abs(H[0])


def test_hamiltonian_mass_matrix_form_keeps_velocities_algebraic():
    sys = msd().to_hamiltonian().system(form="mass_matrix")
    assert [z.name for z in sys.algebraic] == ["x_dot"]
    assert sys.residuals == sp.Matrix([m * x_dot - sp.Symbol("p_x")])


def test_to_hamiltonian_needs_the_model_not_the_system():
    with pytest.raises(bs.ModelError, match="LagrangianModel"):
        to_hamiltonian(msd().system())
