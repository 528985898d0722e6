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
    H = r_h.evaluate(ham.energy.stored["H"])
    assert np.ptp(H) < 1e-8 * abs(H[0])


def test_hamiltonian_mass_matrix_form_keeps_velocities_algebraic():
    sys = msd().to_hamiltonian().system(form="mass_matrix")
    assert [z.name for z in sys.algebraic] == ["x_dot"]
    assert sys.residuals == sp.Matrix([m * x_dot - sp.Symbol("p_x")])


def test_to_hamiltonian_of_a_system_without_kinetic_energy_is_an_error():
    x = sp.Symbol("x")
    with pytest.raises(bs.ModelError, match="Lagrangian System"):
        to_hamiltonian(bs.System([x], [-x]))
    rc = bs.BondGraph.from_text("Se:E -> 1:a\n1:a -> R:R1\n1:a -> C:C1").state_equations()
    with pytest.raises(bs.ModelError, match="Lagrangian System"):
        to_hamiltonian(rc)


def test_system_to_hamiltonian_is_the_canonical_change_of_state():
    """Damped, forced oscillator: q' = p/m, p' = F - k q - b p/m (by hand)."""
    x, m, k, b, F = sp.symbols("x m k b F")
    sys = bs.lagrangian([x], T=m * sp.Symbol("x_dot") ** 2 / 2, V=k * x**2 / 2,
                        dissipation=b * sp.Symbol("x_dot") ** 2 / 2, forces={x: F},
                        inputs=["F"])
    canonical = to_hamiltonian(sys)
    p = sp.Symbol("p_x")
    assert canonical.states == [x, p]
    assert sp.simplify(canonical.f[0] - p / m) == 0
    assert sp.simplify(canonical.f[1] - (F - k * x - b * p / m)) == 0


def test_system_to_hamiltonian_of_the_double_pendulum_matches_hamiltons_equations():
    """Both routes, the System's change of state and H(q, p), give the same equations."""
    q1, q2, m, l, g = sp.symbols("q1 q2 m l g")
    v1, v2 = sp.symbols("q1_dot q2_dot")
    T = m * l**2 * (v1**2 + v2**2 / 2 + v1 * v2 * sp.cos(q1 - q2))
    V = -m * g * l * (2 * sp.cos(q1) + sp.cos(q2))
    canonical = to_hamiltonian(bs.lagrangian([q1, q2], T=T, V=V))
    direct = bs.hamiltonian([q1, q2], T=T, V=V)
    point = {q1: 0.3, q2: -0.2, sp.Symbol("p_q1"): 0.7, sp.Symbol("p_q2"): -0.4, m: 1.3,
             l: 0.8, g: 9.81}
    for a, c in zip(canonical.f, direct.f):
        assert float(a.xreplace(point)) == pytest.approx(float(c.xreplace(point)), rel=1e-10)


def test_port_hamiltonian_of_a_model_without_inputs_has_an_empty_input_matrix():
    """An undriven oscillator: J the symplectic matrix, R = 0, g with no columns."""
    x, m, k = sp.symbols("x m k")
    ph = LagrangianModel([x], T=m * sp.Symbol("x_dot") ** 2 / 2,
                         V=k * x**2 / 2).to_hamiltonian().port_hamiltonian()
    assert ph.J == sp.Matrix([[0, 1], [-1, 0]]) and ph.R == sp.zeros(2, 2)
    assert ph.g.shape == (2, 0)
    assert list(ph.system().f) == [sp.Symbol("p_x") / m, -k * x]
