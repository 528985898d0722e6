"""Issue 12, state selection: the engine never divides by a pivot that can vanish during a run
when a constant or parameter pivot exists.

Written as raw Newton-Euler equations, a double pendulum of two rods has the rods' centres
and absolute angles as unknowns. Its velocity constraints ``der(x1) = l/2*cos(phi1)*der(phi1)``
can be solved for ``der(x1)`` (pivot 1) or for ``der(phi1)`` (pivot ``l/2*cos(phi1)``, zero at
the horizontal). Only the first is right past the horizontal. Checked against the Lagrangian
model of the same pendulum (absolute angles) and by its energy, which nothing dissipates.
"""

import numpy as np
import pytest
import sympy as sp

import bondsim as bs
from bondsim import config
from bondsim.components import ComponentModel
from bondsim.components.planar import Body, Fixed, FixedTranslation, Revolute, World
from bondsim.core.structure import state_pivots

MASS, LENGTH, G = 1.0, 0.5, 9.81
INERTIA = MASS * LENGTH**2 / 12
PARAMS = {"m": MASS, "l": LENGTH, "J": INERTIA, "g": G}
T = np.linspace(0.0, 3.0, 301)
START = {"phi1": 2.0, "phi2": 2.0}  # at rest beyond the horizontal: it swings through it


def newton_euler_double_pendulum():
    """Two uniform rods on hinges, each with its centre (x, y) and absolute angle phi, and no
    state selection given."""
    return bs.EquationModel("""
        m*der(der(x1)) = Fx1 - Fx2
        m*der(der(y1)) = Fy1 - Fy2 - m*g
        J*der(der(phi1)) = -l/2*(cos(phi1)*(Fx1 + Fx2) + sin(phi1)*(Fy1 + Fy2))
        x1 - l/2*sin(phi1) = 0
        y1 + l/2*cos(phi1) = 0
        m*der(der(x2)) = Fx2
        m*der(der(y2)) = Fy2 - m*g
        J*der(der(phi2)) = -l/2*(cos(phi2)*Fx2 + sin(phi2)*Fy2)
        x2 - l/2*sin(phi2) = x1 + l/2*sin(phi1)
        y2 + l/2*cos(phi2) = y1 - l/2*cos(phi1)
    """, variables=["Fx1", "Fy1", "Fx2", "Fy2"], params=PARAMS)


def lagrangian_double_pendulum():
    """The same rods by Lagrange, in their absolute angles."""
    a, b, ad, bd = sp.symbols("phi1 phi2 phi1_dot phi2_dot")
    m, l, J, g = sp.symbols("m l J g")
    c1 = (l / 2 * sp.sin(a), -l / 2 * sp.cos(a))
    c2 = (l * sp.sin(a) + l / 2 * sp.sin(b), -l * sp.cos(a) - l / 2 * sp.cos(b))

    def speed2(p):
        return sum((c.diff(a) * ad + c.diff(b) * bd)**2 for c in p)

    T_ = m * (speed2(c1) + speed2(c2)) / 2 + J * (ad**2 + bd**2) / 2
    return bs.lagrangian([a, b], T=T_, V=m * g * (c1[1] + c2[1]), params=PARAMS)


def energy(res):
    """Kinetic plus potential energy from the rods' centres and angles in a result."""
    kinetic = sum(MASS / 2 * (res[f"x{i}_dot"]**2 + res[f"y{i}_dot"]**2)
                  + INERTIA / 2 * res[f"phi{i}_dot"]**2 for i in (1, 2))
    return kinetic + MASS * G * (res["y1"] + res["y2"])


@pytest.fixture(scope="module")
def reference():
    return lagrangian_double_pendulum().simulate(T, x0=START, rtol=1e-10, atol=1e-12)


def test_the_raw_double_pendulum_keeps_its_angles_as_states():
    """The angle rates are states; the Cartesian rates are dependent, by multiplication only."""
    system = newton_euler_double_pendulum().system()
    assert sorted(s.name for s in system.states) == ["phi1", "phi1_dot", "phi2", "phi2_dot"]
    assert state_pivots(system) == ()
    states = set(system.states)
    for x, value in system.dependent.items():
        for node in sp.preorder_traversal(value):
            assert not (node.is_Pow and node.exp.is_negative and node.base.free_symbols & states), (
                x, value)


@pytest.mark.parametrize("differentiated", [False, True])
def test_the_raw_double_pendulum_swings_past_horizontal_conserving_energy(
        reference, monkeypatch, differentiated):
    """Reduced by solving the constraints (the default at this size) or by differentiating
    the equations as they stand (Pantelides, as for long chains)."""
    if differentiated:
        monkeypatch.setattr(config, "EXPLICIT_UP_TO", 0)
    res = newton_euler_double_pendulum().system().simulate(T, x0=START, rtol=1e-10,
                                                            atol=1e-12)
    assert res["phi1"].min() < -1.0  # it swings through both horizontals
    e = energy(res)
    assert np.ptp(e) <= 1e-7 * np.abs(e).max()
    for name in ("phi1", "phi2"):
        np.testing.assert_allclose(res[name], reference[name], atol=1e-6)


def library_double_pendulum():
    """The same rods from the planar library (the second joint's angle is relative)."""
    model = ComponentModel("double")
    model.add(World("world", g="g"))
    previous = model.add(Fixed("ground")).frame
    for i in (1, 2):
        joint, upper, body, lower = model.add(
            Revolute(f"j{i}"), FixedTranslation(f"a{i}", rx="0", ry="-l/2"),
            Body(f"b{i}", m="m", I="J"), FixedTranslation(f"c{i}", rx="0", ry="-l/2"))
        model.connect(previous, joint.frame_a)
        model.connect(joint.frame_b, upper.frame_a)
        model.connect(upper.frame_b, body.frame_a)
        model.connect(body.frame_a, lower.frame_a)
        previous = lower.frame_b
    return model


def test_the_library_double_pendulum_swings_past_horizontal_conserving_energy(reference):
    system = library_double_pendulum().system()
    assert state_pivots(system) == ()
    res = system.simulate(T, x0={"j1_phi": 2.0}, params=PARAMS, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(res["j1_phi"], reference["phi1"], atol=1e-6)
    np.testing.assert_allclose(res["j1_phi"] + res["j2_phi"], reference["phi2"], atol=1e-6)
    kinetic = sum(MASS / 2 * (res[f"b{i}_vx"]**2 + res[f"b{i}_vy"]**2) for i in (1, 2))
    kinetic += INERTIA / 2 * (res["j1_w"]**2 + (res["j1_w"] + res["j2_w"])**2)
    e = kinetic + MASS * G * (res["b1_y"] + res["b2_y"])
    assert np.ptp(e) <= 1e-7 * np.abs(e).max()


# --- the crane crab swinging beyond 90 degrees -----------------------------------------------

CRANE_PARAMS = {"m_c": 5.0, "m_l": 2.0, "J1": 0.04, "J2": 0.03, "r1": 0.1, "r2": 0.08,
                "g": 9.81}


def crane_equations():
    """The crane of examples/crane_equations.py: the swing angle theta enters the loop of
    accelerations and rope tensions through cos(theta) and sin(theta)."""
    return bs.EquationModel("""
        J1*alpha1 = tau1 - r1*F1
        r1*alpha1 = der(v)
        m_c*der(v) = F1 + F2*sin(theta)
        J2*alpha2 = tau2 + r2*F2
        r2*alpha2 = der(w)
        m_l*(der(v)*sin(theta) + der(w) - l*omega**2) = m_l*g*cos(theta) - F2
        m_l*(der(v)*cos(theta) + l*der(omega) + 2*w*omega) = -m_l*g*sin(theta)
        der(x) = v
        der(l) = w
        der(theta) = omega
    """, variables=["F1", "F2", "alpha1", "alpha2"], inputs=["tau1", "tau2"],
        params=CRANE_PARAMS)


def lagrangian_crane():
    x, l, th, xd, ld, thd = sp.symbols("x l theta x_dot l_dot theta_dot")
    m_c, m_l, J1, J2, r1, r2, g, tau1, tau2 = sp.symbols("m_c m_l J1 J2 r1 r2 g tau1 tau2")
    load = (x + l * sp.sin(th), -l * sp.cos(th))
    v2 = sum((c.diff(x) * xd + c.diff(th) * thd + c.diff(l) * ld)**2 for c in load)
    T_ = m_c * xd**2 / 2 + J1 * (xd / r1)**2 / 2 + J2 * (ld / r2)**2 / 2 + m_l * v2 / 2
    return bs.lagrangian([x, l, th], T=T_, V=m_l * g * load[1],
                         forces={x: tau1 / r1, l: tau2 / r2}, inputs=["tau1", "tau2"],
                         params=CRANE_PARAMS)


def test_the_crane_load_swinging_beyond_90_degrees_moves_as_lagrange():
    """Started at 2 rad (above the horizontal) with the hoist torque a little under the
    holding torque, the load swings down through the horizontal and across while the rope
    pays out."""
    hoist = -0.9 * CRANE_PARAMS["r2"] * CRANE_PARAMS["m_l"] * CRANE_PARAMS["g"]
    inputs = {"tau1": 0.0, "tau2": hoist}
    system = crane_equations().system()
    assert state_pivots(system) == ()  # no constraint among its states: nothing to choose
    ours = system.simulate(
        T, x0={"theta": 2.0, "l": 1.0, "v": 0.3, "omega": 1.0}, inputs=inputs, rtol=1e-10,
        atol=1e-12)
    theirs = lagrangian_crane().simulate(
        T, x0={"theta": 2.0, "l": 1.0, "x_dot": 0.3, "theta_dot": 1.0}, inputs=inputs,
        rtol=1e-10, atol=1e-12)
    assert ours["theta"].max() > 2.05 and ours["theta"].min() < -1.3
    for name in ("x", "l", "theta"):
        np.testing.assert_allclose(ours[name], theirs[name], atol=1e-6)
