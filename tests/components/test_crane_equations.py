"""Issue 7, a crane crab (gantry crane) from its raw equations.

A cart of mass m_c is pulled by a rope wound on drum 1 (J1, radius r1, motor torque tau1);
the load m_l hangs from the cart on a rope of length l paid out by drum 2 (J2, radius r2,
motor torque tau2) on the cart, swinging by theta from the vertical. Written cut open, with
the rope tensions F1, F2 and the drum accelerations as unknowns: the accelerations and
tensions form one algebraic loop, and the model has order 6 (x, l, theta and their rates).

Sign convention: drum 2 pays the rope out (l grows) as it turns forward, so the rope tension
F2 drives it forward and the torque tau2 = -r2*m_l*g holds the load at rest.
"""

import numpy as np
import sympy as sp

import bondsim as bs

CRANE = """
    J1*alpha1 = tau1 - r1*F1                  # drum 1 winds the cart rope
    r1*alpha1 = der(v)                        # the cart rope rolls on drum 1
    m_c*der(v) = F1 + F2*sin(theta)           # cart: rope 1 and the hoist rope
    J2*alpha2 = tau2 + r2*F2                  # drum 2 pays out the hoist rope
    r2*alpha2 = der(w)
    m_l*(der(v)*sin(theta) + der(w) - l*omega**2) = m_l*g*cos(theta) - F2   # load, along
    m_l*(der(v)*cos(theta) + l*der(omega) + 2*w*omega) = -m_l*g*sin(theta) # and across the rope
    der(x) = v
    der(l) = w
    der(theta) = omega
"""
PARAMS = {"m_c": 5.0, "m_l": 2.0, "J1": 0.04, "J2": 0.03, "r1": 0.1, "r2": 0.08, "g": 9.81}
x, l, theta, v, w, omega = sp.symbols("x l theta v w omega")
m_c, m_l, J1, J2, r1, r2, g, tau1, tau2 = sp.symbols("m_c m_l J1 J2 r1 r2 g tau1 tau2")

KINETIC = (m_c * v**2 / 2 + J1 * (v / r1)**2 / 2 + J2 * (w / r2)**2 / 2
           + m_l * (v**2 + w**2 + l**2 * omega**2 + 2 * v * w * sp.sin(theta)
                    + 2 * v * l * omega * sp.cos(theta)) / 2)
POTENTIAL = -m_l * g * l * sp.cos(theta)


def model():
    return bs.EquationModel(CRANE, variables=["F1", "F2", "alpha1", "alpha2"],
                            inputs=["tau1", "tau2"],
                            outputs={"E": KINETIC + POTENTIAL - tau2 * l / r2})


def test_order_six_and_one_loop_over_accelerations_and_tensions():
    sorting = model().sorting()
    assert sorting.order == 6 and not sorting.constrained
    assert len(sorting.loops) == 1
    assert {"F1", "F2", "dv/dt", "dw/dt"} <= set(sorting.loops[0])
    assert set(sorting.system.states) == {x, l, theta, v, w, omega}


def test_the_holding_torque_keeps_the_load_at_rest_exactly():
    system = model().system()
    rest = {v: 0, w: 0, omega: 0, theta: 0, tau1: 0, tau2: -r2 * m_l * g}
    assert sp.simplify(system.f.subs(rest)) == sp.zeros(6, 1)
    # and only that torque does
    off = {**rest, tau2: -r2 * m_l * g * sp.Rational(9, 10)}
    assert sp.simplify(system.f.subs(off)) != sp.zeros(6, 1)


def test_energy_is_conserved_with_the_cart_drive_off_and_a_constant_hoist_torque():
    """E = T + V - tau2*l/r2 (the work of the constant hoist torque) stays constant."""
    hoist = -0.9 * PARAMS["r2"] * PARAMS["m_l"] * PARAMS["g"]
    res = model().system().simulate(
        np.linspace(0, 3, 301), x0={"theta": 0.4, "l": 1.0, "v": 0.3, "omega": -0.2},
        params=PARAMS, inputs={"tau1": 0.0, "tau2": hoist}, rtol=1e-11, atol=1e-12)
    assert np.ptp(res["theta"]) > 0.3 and np.ptp(res["l"]) > 0.1  # it swings and hoists
    kinetic = sp.lambdify([v, w, omega, l, theta], KINETIC.subs(PARAMS))
    assert np.ptp(kinetic(res["v"], res["w"], res["omega"], res["l"], res["theta"])) > 0.5
    np.testing.assert_allclose(res["E"], res["E"][0], atol=1e-8)


def lagrangian_crane():
    xd, ld, thd = sp.symbols("x_dot l_dot theta_dot")
    T = KINETIC.xreplace({v: xd, w: ld, omega: thd})
    return bs.lagrangian([x, l, theta], T=T, V=POTENTIAL,
                         forces={x: tau1 / r1, l: tau2 / r2}, inputs=["tau1", "tau2"])


def test_equals_a_lagrangian_crane_at_random_states():
    ours, reference = model().system(), lagrangian_crane()
    rename = dict(zip(sp.symbols("x_dot l_dot theta_dot"), (v, w, omega)))
    rates = dict(zip(ours.states, ours.f))
    theirs = dict(zip([rename.get(s, s) for s in reference.states], reference.f))
    rng = np.random.default_rng(7)
    values = {sp.Symbol(k): val for k, val in PARAMS.items()}
    for _ in range(5):
        point = dict(zip((x, l, theta, v, w, omega, tau1, tau2),
                         rng.uniform([-1, 0.5, -1, -1, -1, -1, -2, -3], [1, 2, 1, 1, 1, 1, 2, 3])))
        point |= values
        for s in ours.states:
            a = float(rates[s].xreplace(point))
            b = float(theirs[s].xreplace(rename).xreplace(point))
            assert abs(a - b) <= 1e-10 * (1 + abs(b)), s
