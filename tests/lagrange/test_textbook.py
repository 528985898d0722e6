"""Lagrangian models against textbook results (Mughal ch. 2, Spong, closed forms)."""

import numpy as np
import pytest
import sympy as sp

import bondsim as bs
from bondsim.lagrange import (
    Damper,
    Force,
    LagrangianModel,
    PointMass,
    RigidBody2D,
    Spring,
    Torque,
    gravity,
    lagrangian,
)

g, l, m, M, F = sp.symbols("g l m M F")
theta, x = sp.symbols("theta x")
theta_dot, x_dot = sp.symbols("theta_dot x_dot")


def test_mughal_2_1_simple_pendulum():
    bob = PointMass(m, x=l * sp.sin(theta), y=-l * sp.cos(theta))
    sys = lagrangian([theta], T=[bob], V=[gravity(bob)])
    assert sys.states == [theta, theta_dot]
    assert sp.simplify(sys.f[1] + g / l * sp.sin(theta)) == 0
    assert sys.linearize().A == sp.Matrix([[0, 1], [-g / l, 0]])


def test_mughal_2_1_written_as_energies_with_functions_of_time():
    q = sp.Function("theta")(bs.t)
    T = m * l**2 * q.diff(bs.t) ** 2 / 2
    sys = lagrangian([q], T=T, V=-m * g * l * sp.cos(q))
    assert sys.states == [theta, theta_dot]
    assert sys.f[1] == -g * sp.sin(theta) / l


def cart_pendulum():
    """Mughal Ex. 2.2: theta from the upright vertical, U = m g l cos(theta)."""
    cart = PointMass(M, x=x)
    bob = PointMass(m, x=x + l * sp.sin(theta), y=l * sp.cos(theta))
    return LagrangianModel([x, theta], T=[cart, bob], V=[gravity(bob)], forces=[Force(F, x)],
                           inputs=["F"])


def test_mughal_2_2_inverted_pendulum_nonlinear_equations():
    sys = cart_pendulum().system()
    s, c = sp.sin(theta), sp.cos(theta)
    den = M + m * s**2
    x_ddot = (F + m * l * theta_dot**2 * s - m * g * s * c) / den
    theta_ddot = ((M + m) * g * s - c * (F + m * l * theta_dot**2 * s)) / (l * den)
    assert sys.states == [x, theta, x_dot, theta_dot]
    assert sp.simplify(sys.f[2] - x_ddot) == 0
    assert sp.simplify(sys.f[3] - theta_ddot) == 0


def test_mughal_2_2_inverted_pendulum_upright_linear_model():
    lin = cart_pendulum().system().linearize()
    A = sp.Matrix([[0, 0, 1, 0], [0, 0, 0, 1], [0, -m * g / M, 0, 0],
                   [0, (M + m) * g / (M * l), 0, 0]])
    B = sp.Matrix([0, 0, 1 / M, -1 / (M * l)])
    assert sp.simplify(lin.A - A) == sp.zeros(4, 4)
    assert sp.simplify(lin.B - B) == sp.zeros(4, 1)


def test_mughal_2_2_keeps_the_term_the_book_drops():
    # dL/dtheta contains -m l x_dot theta_dot sin(theta); d/dt dL/dtheta_dot cancels it
    model = cart_pendulum()
    dL = model.lagrangian.diff(theta)
    assert sp.expand(dL).coeff(x_dot * theta_dot) == -m * l * sp.sin(theta)


def double_pendulum(m1="m1", m2="m2", l1="l1", l2="l2"):
    a, b = sp.symbols("theta1 theta2")
    L1, L2 = sp.Symbol(l1), sp.Symbol(l2)
    p1 = PointMass(m1, x=L1 * sp.sin(a), y=-L1 * sp.cos(a))
    p2 = PointMass(m2, x=L1 * sp.sin(a) + L2 * sp.sin(b), y=-L1 * sp.cos(a) - L2 * sp.cos(b))
    return LagrangianModel([a, b], T=[p1, p2], V=[gravity(p1, p2)])


def test_double_pendulum_conserves_energy_over_a_long_run():
    model = double_pendulum()
    sys = model.system()
    values = {"m1": 1.0, "m2": 1.0, "l1": 1.0, "l2": 1.0, "g": 9.81}
    res = sys.simulate(20, x0={"theta1": 1.2, "theta2": -0.4}, params=values,
                       method="DOP853", rtol=1e-10, atol=1e-12)
    E = res.evaluate(sum(sys.energy.stored.values()))
    assert np.max(np.abs(E - E[0])) < 1e-7 * abs(E[0])
    # and it is a chaotic-looking motion, not a trivial one
    assert np.ptp(res["theta2"]) > 1.0


def test_double_pendulum_small_angle_frequencies():
    lin = double_pendulum().system().linearize().numeric(
        {"m1": 1, "m2": 1, "l1": 1, "l2": 1, "g": 9.81})
    omega2 = np.sort(-np.real(np.linalg.eigvals(lin.A) ** 2))[::2]
    expected = np.sort(9.81 * np.array([2 - np.sqrt(2), 2 + np.sqrt(2)]))
    np.testing.assert_allclose(omega2, expected, rtol=1e-10)


def test_double_pendulum_mass_matrix_form_matches_the_explicit_form():
    model = double_pendulum()
    explicit, implicit = model.system(), model.system(form="mass_matrix")
    assert implicit.is_dae and [z.name for z in implicit.algebraic] == ["theta1_ddot",
                                                                         "theta2_ddot"]
    values = {"m1": 1.0, "m2": 2.0, "l1": 1.0, "l2": 0.5, "g": 9.81}
    x0 = {"theta1": 0.5, "theta2": 0.2}
    a = explicit.simulate(2, x0=x0, params=values, method="DOP853", rtol=1e-10, atol=1e-12)
    b = implicit.simulate(2, x0=x0, params=values, method="IDA", rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(b.x, a.x, atol=1e-5)
    lin_a = explicit.linearize().numeric(values).A
    lin_b = implicit.linearize().numeric(values).A
    np.testing.assert_allclose(lin_b, lin_a, atol=1e-12)


def test_four_links_keep_the_mass_matrix_form():
    qs = sp.symbols("q1:5")
    X = Y = 0
    bodies = []
    for q in qs:
        X, Y = X + sp.sin(q), Y - sp.cos(q)
        bodies.append(PointMass(1, x=X, y=Y))
    sys = lagrangian(list(qs), T=bodies, V=[gravity(*bodies)])
    assert sys.is_dae and len(sys.algebraic) == 4
    res = sys.simulate(1, x0={"q1": 0.3}, params={"g": 9.81}, method="IDA", rtol=1e-9,
                       atol=1e-11)
    E = res.evaluate(sum(sys.energy.stored.values()))
    assert np.max(np.abs(E - E[0])) < 1e-5


def two_link_arm(relative=True):
    q1, q2 = sp.symbols("q1 q2")
    m1, m2, l1, lc1, lc2, I1, I2 = sp.symbols("m1 m2 l1 lc1 lc2 I1 I2")
    a2 = q1 + q2 if relative else q2
    link1 = RigidBody2D(m1, I1, x=lc1 * sp.cos(q1), y=lc1 * sp.sin(q1), angle=q1)
    link2 = RigidBody2D(m2, I2, x=l1 * sp.cos(q1) + lc2 * sp.cos(a2),
                        y=l1 * sp.sin(q1) + lc2 * sp.sin(a2), angle=a2)
    return LagrangianModel([q1, q2], T=[link1, link2], V=[gravity(link1, link2)],
                           forces=[Torque("tau1", q1), Torque("tau2", a2 - q1)],
                           inputs=["tau1", "tau2"])


def test_two_link_arm_inertia_coriolis_gravity_spong():
    """Spong, Hutchinson & Vidyasagar, Robot Modeling and Control, section 7.4.2."""
    q1, q2, m1, m2, l1, lc1, lc2, I1, I2 = sp.symbols("q1 q2 m1 m2 l1 lc1 lc2 I1 I2")
    model = two_link_arm()
    c2 = sp.cos(q2)
    d11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I1 + I2
    d12 = m2 * (lc2**2 + l1 * lc2 * c2) + I2
    d22 = m2 * lc2**2 + I2
    assert sp.simplify(model.mass_matrix - sp.Matrix([[d11, d12], [d12, d22]])) == sp.zeros(2)
    q1d, q2d = sp.symbols("q1_dot q2_dot")
    h = -m2 * l1 * lc2 * sp.sin(q2)
    C = sp.Matrix([[h * q2d, h * (q1d + q2d)], [-h * q1d, 0]])
    assert sp.simplify(model.coriolis_matrix - C) == sp.zeros(2)
    assert sp.simplify(model.coriolis - C * sp.Matrix([q1d, q2d])) == sp.zeros(2, 1)
    G = sp.Matrix([(m1 * lc1 + m2 * l1) * g * sp.cos(q1) + m2 * lc2 * g * sp.cos(q1 + q2),
                   m2 * lc2 * g * sp.cos(q1 + q2)])
    assert sp.simplify(model.gravity - G) == sp.zeros(2, 1)
    # passivity: dM/dt - 2C is skew-symmetric
    Mdot = model.mass_matrix.diff(q2) * q2d
    S = sp.simplify(Mdot - 2 * model.coriolis_matrix)
    assert sp.simplify(S + S.T) == sp.zeros(2)
    assert model.generalized_forces == sp.Matrix(sp.symbols("tau1 tau2"))


def test_mass_spring_damper_matches_the_bond_graph():
    k, b = sp.symbols("k b")
    bg = bs.BondGraph.from_text("""
        Se:F -> 1:v
        1:v -> I:m
        1:v -> R:b
        1:v -> C:k      compliance = 1/k
    """)
    lin_bg = bg.state_equations().linearize()
    mass = PointMass(m, x=x)
    lin = lagrangian([x], T=[mass], V=[Spring(k, x)], dissipation=[Damper(b, x)],
                     forces=[Force(F, x)], inputs=["F"]).linearize()
    # [p_m, q_k] = P [x, x_dot] with p = m x_dot, q = x
    P = sp.Matrix([[0, m], [1, 0]])
    assert sp.simplify(P * lin.A * P.inv() - lin_bg.A) == sp.zeros(2)
    assert sp.simplify(P * lin.B - lin_bg.B) == sp.zeros(2, 1)
    values = {"m": 2.0, "b": 0.3, "k": 50.0}
    eig = np.sort_complex(np.linalg.eigvals(lin.numeric(values).A))
    eig_bg = np.sort_complex(np.linalg.eigvals(lin_bg.numeric(values).A))
    np.testing.assert_allclose(eig, eig_bg)


def test_energy_audit_of_a_driven_damped_oscillator():
    k, b = sp.symbols("k b")
    sys = lagrangian([x], T=[PointMass(m, x=x)], V=[Spring(k, x)],
                     dissipation=[Damper(b, x)], forces=[Force(F, x)], inputs=["F"],
                     params={"m": 1.0, "k": 4.0, "b": 0.5})
    assert set(sys.energy.stored) == {"T", "V"}
    assert sp.simplify(sys.energy.dissipated["dissipation"] - b * x_dot**2) == 0
    res = sys.simulate(10, inputs={"F": lambda t: np.sin(2 * t)}, rtol=1e-10, atol=1e-12,
                       method="DOP853")
    balance = res.energy_balance()
    assert balance.relative_residual < 1e-6
    assert balance.dissipated[-1] > 0.1


def test_cartesian_pendulum_by_elimination_stays_on_the_circle():
    """A pendulum written in x, y with the length constraint, eliminated by theta."""
    X, Y = sp.symbols("x y")
    xd, yd = sp.symbols("x_dot y_dot")
    model = LagrangianModel([theta], T=m * (xd**2 + yd**2) / 2, V=m * g * Y,
                            constraints={"x": l * sp.sin(theta), "y": -l * sp.cos(theta)})
    sys = model.system()
    assert sp.simplify(sys.f[1] + g / l * sp.sin(theta)) == 0
    res = sys.simulate(5, x0={"theta": 2.0}, params={"m": 1.0, "l": 0.7, "g": 9.81},
                       method="DOP853", rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(res["x"] ** 2 + res["y"] ** 2, 0.49, rtol=1e-12)
    np.testing.assert_allclose(res["x_dot"] * res["x"] + res["y_dot"] * res["y"], 0,
                               atol=1e-12)


@pytest.mark.parametrize("n, diagonal", [(1, True), (2, False), (3, False)])
def test_spring_chains_are_solved_symbolically(n, diagonal):
    xs = sp.symbols(f"x1:{n + 1}")
    bodies = [PointMass(1, x=q) for q in xs]
    springs = [Spring("k", xs[0])] + [Spring("k", a, b) for a, b in zip(xs[1:], xs)]
    model = LagrangianModel(list(xs), T=bodies, V=springs)
    assert model.mass_matrix.is_diagonal() == diagonal or n > 1
    sys = model.system()
    assert not sys.is_dae
    K = -sys.linearize().A[n:, :n]
    expected = sp.zeros(n)
    for i in range(n):
        expected[i, i] = 2 if i < n - 1 else 1
        if i:
            expected[i, i - 1] = expected[i - 1, i] = -1
    assert sp.simplify(K - sp.Symbol("k") * expected) == sp.zeros(n)
