"""Issue 7, three-body translational system from its 16 cut-open equations.

Two lower bodies (m2, m3) on springs k1, k2 to the wall with a hydraulic damper B3 between
them; a top body m1 on wheels on both (viscous B1 to m2, B2 to m3), pushed by F. By hand:
dv1/dt = (F - (B1+B2) v1 + B1 v2 + B2 v3)/m1, and after a unit step the lower bodies come to
rest with v1 -> 1/(B1+B2), x2 -> B1/(k1 (B1+B2)) and x3 -> B2/(k2 (B1+B2)).
"""

import numpy as np
import pytest
import sympy as sp

import bondsim as bs
from bondsim.components import EquationModel

THREE_BODIES = """
    F_m1 = F - F_b1 - F_b2          # body balances: the inertial forces
    F_m2 = F_b1 - F_k1 - F_b3
    F_m3 = F_b2 + F_b3 - F_k2
    F_m1 = m1*der(v1)               # inertial laws: the derivatives
    F_m2 = m2*der(v2)
    F_m3 = m3*der(v3)
    der(x2) = v2
    der(x3) = v3
    v_b1 = v1 - v2                  # relative velocities
    v_b2 = v1 - v3
    v_b3 = v2 - v3
    F_b1 = B1*v_b1                  # constitutive laws: the internal forces
    F_b2 = B2*v_b2
    F_b3 = B3*v_b3
    F_k1 = k1*x2
    F_k2 = k2*x3
"""
VARIABLES = ["F_m1", "F_m2", "F_m3", "v_b1", "v_b2", "v_b3", "F_b1", "F_b2", "F_b3", "F_k1",
             "F_k2"]


def model():
    return EquationModel(THREE_BODIES, variables=VARIABLES, inputs=["F"])


def test_each_equation_is_solved_for_its_textbook_variable_class():
    solved = {text.split("#")[0].strip(): v for text, v, _ in model().sorting().assignments}
    assert solved["F_m1 = F - F_b1 - F_b2"] == "F_m1"
    assert solved["F_m1 = m1*der(v1)"] == "dv1/dt"
    assert solved["F_b3 = B3*v_b3"] == "F_b3"
    assert solved["F_k1 = k1*x2"] == "F_k1"
    assert solved["v_b2 = v1 - v3"] == "v_b2"
    assert len(solved) == 16


def test_state_equations_match_the_direct_derivation():
    system = model().system()
    F, B1, B2, B3, m1, m2, k1, v1, v2, v3, x2 = sp.symbols("F B1 B2 B3 m1 m2 k1 v1 v2 v3 x2")
    assert [s.name for s in system.states] == ["v1", "v2", "v3", "x2", "x3"]
    assert sp.simplify(system.f[0] - (F - (B1 + B2) * v1 + B1 * v2 + B2 * v3) / m1) == 0
    assert sp.simplify(system.f[1] - (B1 * (v1 - v2) - k1 * x2 - B3 * (v2 - v3)) / m2) == 0


def test_unit_step_settles_where_the_hand_calculation_says():
    params = {"m1": 1.0, "m2": 2.0, "m3": 1.5, "B1": 0.5, "B2": 1.5, "B3": 2.0, "k1": 3.0,
              "k2": 4.0}
    res = model().system().simulate(200, inputs={"F": 1.0}, params=params, rtol=1e-10,
                                    atol=1e-12)
    assert res["v1"][-1] == pytest.approx(1 / (0.5 + 1.5), rel=1e-6)
    assert res["x2"][-1] == pytest.approx(0.5 / (3.0 * 2.0), rel=1e-6)
    assert res["x3"][-1] == pytest.approx(1.5 / (4.0 * 2.0), rel=1e-6)
    assert abs(res["v2"][-1]) < 1e-8 and np.isfinite(res["v3"][-1])


CART_PENDULUM = """
    M*der(vx) = F - Hx                 # cart, pushed by F, pulled by the rod
    m*der(vxb) = Hx                    # bob: Newton in x and y
    m*der(vyb) = Hy - m*g
    der(x) = vx
    der(xb) = vxb
    der(yb) = vyb
    xb = x + l*sin(theta)              # the rod joins cart and bob
    yb = l*cos(theta)
    Hx*cos(theta) = Hy*sin(theta)      # a massless rod carries force along itself
"""


def test_cart_pendulum_from_newton_euler_equations_has_order_four_and_equals_lagrange():
    """Six integrators are written, the angle is algebraic; the engine differentiates the
    rod constraints (promoting the angle to a state) and ends with order 4, equal to the
    Lagrangian model of Mughal Ex. 2.2."""
    model = EquationModel(CART_PENDULUM, variables=["Hx", "Hy", "theta"], inputs=["F"])
    system = model.system()
    assert len(system.states) == 4 and not system.is_dae
    x, th, M, m, l, g = sp.symbols("x theta M m l g")
    xd, thd = sp.symbols("x_dot theta_dot")
    lagrange = bs.lagrangian(
        [x, th], T=M * xd**2 / 2 + m * ((xd + l * thd * sp.cos(th))**2
                                        + (l * thd * sp.sin(th))**2) / 2,
        V=m * g * l * sp.cos(th), forces={x: sp.Symbol("F")}, inputs=["F"])
    params = {"M": 1.0, "m": 0.3, "l": 0.7, "g": 9.81}
    t = np.linspace(0, 1.5, 151)
    ours = system.simulate(t, x0={"theta": 0.2}, params=params, inputs={"F": 0.5},
                           rtol=1e-10, atol=1e-12)
    reference = lagrange.simulate(t, x0={"theta": 0.2}, params=params, inputs={"F": 0.5},
                                  rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(ours["x"], reference["x"], atol=1e-7)
    np.testing.assert_allclose(ours["theta"], reference["theta"], atol=1e-7)


DOUBLE_PENDULUM_ON_CART = """
    M*der(vx) = F - H1x
    m1*der(v1x) = H1x - H2x
    m1*der(v1y) = H1y - H2y - m1*g
    m2*der(v2x) = H2x
    m2*der(v2y) = H2y - m2*g
    der(x) = vx
    der(x1) = v1x
    der(y1) = v1y
    der(x2) = v2x
    der(y2) = v2y
    x1 = x + l1*sin(th1)
    y1 = l1*cos(th1)
    x2 = x1 + l2*sin(th2)
    y2 = y1 + l2*cos(th2)
    H1x*cos(th1) = H1y*sin(th1)
    H2x*cos(th2) = H2y*sin(th2)
"""


def test_double_inverted_pendulum_on_a_cart_has_order_six_and_equals_lagrange():
    """Ten integrators written, order 6 after index reduction; the same motion and the same
    upright eigenvalues as the Lagrangian model (the rod equations are solved for the force
    whose coefficient does not vanish upright, so the model is defined there)."""
    model = EquationModel(DOUBLE_PENDULUM_ON_CART, inputs=["F"],
                          variables=["H1x", "H1y", "H2x", "H2y", "th1", "th2"])
    system = model.system()
    assert len(system.states) == 6 and not system.is_dae
    x, a, b, M, m1, m2, l1, l2, g = sp.symbols("x th1 th2 M m1 m2 l1 l2 g")
    xd, ad, bd = sp.symbols("x_dot th1_dot th2_dot")
    v1 = (xd + l1 * ad * sp.cos(a), -l1 * ad * sp.sin(a))
    v2 = (v1[0] + l2 * bd * sp.cos(b), v1[1] - l2 * bd * sp.sin(b))
    T = M * xd**2 / 2 + m1 * (v1[0]**2 + v1[1]**2) / 2 + m2 * (v2[0]**2 + v2[1]**2) / 2
    V = m1 * g * l1 * sp.cos(a) + m2 * g * (l1 * sp.cos(a) + l2 * sp.cos(b))
    lagrange = bs.lagrangian([x, a, b], T=T, V=V, forces={x: sp.Symbol("F")}, inputs=["F"])
    params = {"M": 1.0, "m1": 0.3, "m2": 0.2, "l1": 0.6, "l2": 0.4, "g": 9.81}
    t = np.linspace(0, 1.0, 101)
    start = {"th1": 0.1, "th2": -0.05}
    ours = system.simulate(t, x0=start, params=params, inputs={"F": 0.3}, rtol=1e-10,
                           atol=1e-12)
    reference = lagrange.simulate(t, x0=start, params=params, inputs={"F": 0.3}, rtol=1e-10,
                                  atol=1e-12)
    for name in ("x", "th1", "th2"):
        np.testing.assert_allclose(ours[name], reference[name], atol=1e-6)
    ours_eig = np.sort_complex(np.linalg.eigvals(system.linearize().numeric(params).A))
    reference_eig = np.sort_complex(np.linalg.eigvals(lagrange.linearize().numeric(params).A))
    np.testing.assert_allclose(ours_eig, reference_eig, atol=1e-8)


ELEVEN_EQUATIONS = """
    M*der(der(x)) = F - H1                                   # cart
    m1*der(der(x1)) = H1 - H2                                # lower rod: Newton
    m1*der(der(y1)) = V1 - V2 - m1*g
    J1*der(der(th1)) = l1*(V1*sin(th1) - H1*cos(th1)) + (L1 - l1)*(V2*sin(th1) - H2*cos(th1))
    m2*der(der(x2)) = H2                                     # upper rod: Newton
    m2*der(der(y2)) = V2 - m2*g
    J2*der(der(th2)) = l2*(V2*sin(th2) - H2*cos(th2))
    x1 = x + l1*sin(th1)                                     # joints
    y1 = l1*cos(th1)
    x2 = x + L1*sin(th1) + l2*sin(th2)
    y2 = L1*cos(th1) + l2*cos(th2)
"""


def test_double_inverted_pendulum_from_eleven_newton_euler_equations():
    """Rigid rods (mass m_i, inertia J_i about the centre of mass at l_i, lower rod length
    L1), written as the 11 Newton-Euler and joint equations: 7 coordinates with second
    derivatives are 14 integrators, the joints leave order 6, and the model equals the
    Lagrangian one at random states and in its upright eigenvalues."""
    model = EquationModel(ELEVEN_EQUATIONS, inputs=["F"], variables=["H1", "V1", "H2", "V2"],
                          state_select={"x": "prefer", "th1": "prefer", "th2": "prefer"})
    assert len(model.equations) - len(model.states) // 2 == 11 and len(model.states) == 14
    sorting = model.sorting()
    system = sorting.system
    assert sorting.order == 6 and not system.is_dae
    assert {x.name for x in system.states} == {"x", "th1", "th2", "x_dot", "th1_dot",
                                                "th2_dot"}
    x, a, b, M, m1, m2, J1, J2, l1, l2, L1, g = sp.symbols(
        "x th1 th2 M m1 m2 J1 J2 l1 l2 L1 g")
    xd, ad, bd = sp.symbols("x_dot th1_dot th2_dot")
    c1 = (xd + l1 * ad * sp.cos(a), -l1 * ad * sp.sin(a))
    c2 = (xd + L1 * ad * sp.cos(a) + l2 * bd * sp.cos(b),
          -L1 * ad * sp.sin(a) - l2 * bd * sp.sin(b))
    T = (M * xd**2 + m1 * (c1[0]**2 + c1[1]**2) + J1 * ad**2
         + m2 * (c2[0]**2 + c2[1]**2) + J2 * bd**2) / 2
    V = m1 * g * l1 * sp.cos(a) + m2 * g * (L1 * sp.cos(a) + l2 * sp.cos(b))
    lagrange = bs.lagrangian([x, a, b], T=T, V=V, forces={x: sp.Symbol("F")}, inputs=["F"])
    params = {"M": 1.0, "m1": 0.3, "m2": 0.2, "J1": 0.01, "J2": 0.004, "l1": 0.3,
              "l2": 0.2, "L1": 0.6, "g": 9.81}
    ours = sp.lambdify([system.states, sp.Symbol("F")], system.f.subs(params))
    theirs = sp.lambdify([lagrange.states, sp.Symbol("F")], lagrange.f.subs(params))
    order = [system.states.index(s) for s in lagrange.states]
    rng = np.random.default_rng(7)
    for _ in range(5):
        point = rng.uniform(-1, 1, 6)
        state = np.empty(6)
        state[order] = point
        np.testing.assert_allclose(np.ravel(ours(state, 0.4))[order],
                                   np.ravel(theirs(point, 0.4)), rtol=1e-9, atol=1e-12)
    ours_eig = np.sort_complex(np.linalg.eigvals(system.linearize().numeric(params).A))
    reference_eig = np.sort_complex(np.linalg.eigvals(lagrange.linearize().numeric(params).A))
    np.testing.assert_allclose(ours_eig, reference_eig, atol=1e-8)
