"""Component libraries checked against hand-derived and closed-form results."""

import numpy as np
import pytest
import sympy as sp

from bondsim.components import ComponentModel, EquationModel
from bondsim.components.library import electrical as el
from bondsim.components.library import hydraulic as hy
from bondsim.components.library import rotational as rot
from bondsim.components.library import thermal as th
from bondsim.components.library import translational as tr


def with_defaults(expr, system):
    """`expr` with the parameters that have a default (rest lengths, fixed positions) put in."""
    return expr.subs({p: v for p, v in system.params.items() if v is not None})


def dc_motor(name="motor"):
    """Armature circuit, EMF with constant psi, rotor J with viscous friction B_m to the housing."""
    m = ComponentModel(name)
    u, Ra, La, emf, gnd = m.add(el.VoltageSource("u_a"), el.Resistor("Ra", R="R_a"),
                                el.Inductor("La", L="L_a"), el.EMF("emf", psi="psi"),
                                el.Ground("gnd"))
    rotor, bearing, housing = m.add(rot.Inertia("rotor", J="J"), rot.Damper("bearing", d="B_m"),
                                    rot.Fixed("housing"))
    m.connect(u.p, Ra.p)
    m.connect(Ra.n, La.p)
    m.connect(La.n, emf.p)
    m.connect(emf.n, u.n)
    m.connect(u.n, gnd.p)
    m.connect(emf.flange, rotor.flange_a)
    m.connect(rotor.flange_b, bearing.flange_a)
    m.connect(bearing.flange_b, housing.flange)
    return m


MOTOR = {"R_a": 1.2, "L_a": 0.05, "psi": 0.8, "J": 0.02, "B_m": 0.01}


def test_dc_motor_power_balance_and_steady_speed():
    """u_i*i_a = tau_m*omega_m along the run; omega -> psi*u_a/(R_a*B_m + psi^2)."""
    model = dc_motor()
    model.output("P_el", "emf_v*emf_i")
    model.output("P_mech", "-emf_flange_tau*emf_w")
    system = model.system()
    assert system.states == list(sp.symbols("La_i rotor_phi rotor_w"))
    res = system.simulate(np.linspace(0, 20, 401), inputs={"u_a": 12.0}, params=MOTOR,
                          rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(res["P_el"], res["P_mech"], rtol=1e-9, atol=1e-9)
    assert np.ptp(res["P_el"]) > 10  # the balance is checked on a real transient
    p = MOTOR
    omega = p["psi"] * 12.0 / (p["R_a"] * p["B_m"] + p["psi"] ** 2)
    np.testing.assert_allclose(res["rotor_w"][-1], omega, rtol=1e-6)
    np.testing.assert_allclose(res.evaluate("La_i")[-1], p["B_m"] * omega / p["psi"], rtol=1e-6)


def mass_spring_damper(flip_spring=False, flip_damper=False):
    m = ComponentModel("msd")
    force, mass = m.add(tr.Force("F"), tr.Mass("mass1", m="m"))
    spring, damper, wall = m.add(tr.Spring("spring1", c="k"), tr.Damper("damper1", d="b"),
                                 tr.Fixed("wall"))
    m.connect(force.flange, mass.flange_b)
    for part, flipped in ((spring, flip_spring), (damper, flip_damper)):
        near, far = (part.flange_b, part.flange_a) if flipped else (part.flange_a, part.flange_b)
        m.connect(mass.flange_a, far)
        m.connect(near, wall.flange)
    return m


def test_mass_spring_damper_equals_the_equation_model():
    system = mass_spring_damper().system()
    reference = EquationModel("""
        m*der(v) = F - f_k - f_b
        der(s) = v
        f_k = k*s
        f_b = b*v
    """, variables=["f_k", "f_b"], inputs=["F"], states=["s", "v"]).system()
    values = {"m": 2.0, "k": 50.0, "b": 1.5}
    assert [x.name for x in system.states] == ["mass1_s", "mass1_v"]
    poles = np.sort_complex(system.linearize().poles(values))
    np.testing.assert_allclose(poles, np.sort_complex(reference.linearize().poles(values)))
    np.testing.assert_allclose(poles, np.sort_complex(np.roots([2.0, 1.5, 50.0])))


@pytest.mark.parametrize(("flip_spring", "flip_damper"), [(True, False), (False, True),
                                                          (True, True)])
def test_flipping_a_component_never_changes_the_result(flip_spring, flip_damper):
    base = mass_spring_damper().system()
    flipped = mass_spring_damper(flip_spring, flip_damper).system()
    assert flipped.states == base.states
    assert all(sp.simplify(with_defaults(a - b, base)) == 0 for a, b in zip(flipped.f, base.f))


def test_flipped_resistor_and_source_give_the_same_rc_circuit():
    def rc(flip):
        m = ComponentModel("rc")
        src, r, c, g = m.add(el.VoltageSource("u"), el.Resistor("R1", R="R"),
                             el.Capacitor("C1", C="C"), el.Ground("gnd"))
        m.connect(src.p, r.n if flip else r.p)
        m.connect(r.p if flip else r.n, c.p)
        m.connect(c.n, src.n)
        m.connect(src.n, g.p)
        return m.system()

    assert sp.simplify(rc(True).f[0] - rc(False).f[0]) == 0


def test_two_rigidly_joined_masses_are_one_body():
    """Structural singularity: order 2 with mass m1 + m2 (the spring k to the wall)."""
    m = ComponentModel("joined")
    force, m1, m2 = m.add(tr.Force("F"), tr.Mass("m1", m="m1"), tr.Mass("m2", m="m2"))
    spring, wall = m.add(tr.Spring("k", c="k"), tr.Fixed("wall"))
    m.connect(force.flange, m1.flange_a)
    m.connect(m1.flange_b, m2.flange_a)  # rigid: no compliance between the bodies
    m.connect(m2.flange_b, spring.flange_a)
    m.connect(spring.flange_b, wall.flange)
    system = m.system()
    F, k, s, mass1, mass2 = sp.symbols("F k m1_s m1 m2")
    assert system.states == list(sp.symbols("m1_s m1_v"))
    assert sp.simplify(with_defaults(system.f[1], system) - (F - k * s) / (mass1 + mass2)) == 0
    assert set(system.dependent) == set(sp.symbols("m2_s m2_v"))


def test_rack_and_pinion_matches_the_equation_model_form():
    """Apparent inertia J2 + m r^2, friction B1 + B3 r^2, stiffness k2 r^2 (by hand)."""
    m = ComponentModel("rack")
    torque, pinion, b1, housing = m.add(rot.Torque("T"), rot.Inertia("pinion", J="J2"),
                                        rot.Damper("B1", d="B1"), rot.Fixed("housing"))
    gear, rack, b3, k2, wall = m.add(tr.RackAndPinion("gear", r="r"), tr.Mass("rack", m="m"),
                                     tr.Damper("B3", d="B3"), tr.Spring("k2", c="k2"),
                                     tr.Fixed("wall"))
    m.connect(torque.flange, pinion.flange_a)
    m.connect(pinion.flange_a, b1.flange_b)
    m.connect(b1.flange_a, housing.flange)
    m.connect(pinion.flange_b, gear.flange_r)
    m.connect(gear.flange_t, rack.flange_a)
    for part in (b3, k2):
        m.connect(rack.flange_b, part.flange_a)
        m.connect(part.flange_b, wall.flange)
    system = m.system()
    J2, mass, r, B1, B3, k, T = sp.symbols("J2 m r B1 B3 k2 T")
    w, theta = sp.symbols("pinion_w pinion_phi")
    assert system.states == [theta, w]
    expected = (T - (B1 + B3 * r**2) * w - k * r**2 * theta) / (J2 + mass * r**2)
    assert sp.simplify(with_defaults(system.f[1], system) - expected) == 0


def test_ideal_gear_reflects_the_load_inertia():
    """J_motor + J_load/ratio^2 seen from the motor side."""
    m = ComponentModel("geared")
    torque, j1, gear, j2 = m.add(rot.Torque("T"), rot.Inertia("j1", J="J1"),
                                 rot.IdealGear("gear", ratio="n"), rot.Inertia("j2", J="J2"))
    free = m.add(rot.Torque("load", tau=0))
    m.connect(torque.flange, j1.flange_a)
    m.connect(j1.flange_b, gear.flange_a)
    m.connect(gear.flange_b, j2.flange_a)
    m.connect(j2.flange_b, free.flange)
    system = m.system()
    J1, J2, n, T = sp.symbols("J1 J2 n T")
    assert len(system.states) == 2
    assert sp.simplify(with_defaults(system.f[1], system) - T / (J1 + J2 / n**2)) == 0


def test_rc_step_response_against_the_closed_form():
    m = ComponentModel("rc")
    src, r, c, g = m.add(el.VoltageSource("u", V=5.0), el.Resistor("R1", R=1e3),
                         el.Capacitor("C1", C=1e-3), el.Ground("gnd"))
    m.connect(src.p, r.p)
    m.connect(r.n, c.p)
    m.connect(c.n, g.p)
    m.connect(src.n, g.p)
    t = np.linspace(0, 5, 101)
    res = m.system().simulate(t, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(res["C1_v"], 5.0 * (1 - np.exp(-t / 1.0)), atol=1e-7)


def test_series_rlc_step_response_against_the_closed_form():
    R, L, C = 2.0, 1.0, 0.25  # omega_n = 2, zeta = 0.5
    m = ComponentModel("rlc")
    src, r, ind, cap, g = m.add(el.VoltageSource("u"), el.Resistor("R1", R=R),
                                el.Inductor("L1", L=L), el.Capacitor("C1", C=C),
                                el.Ground("gnd"))
    m.connect(src.p, r.p)
    m.connect(r.n, ind.p)
    m.connect(ind.n, cap.p)
    m.connect(cap.n, src.n)
    m.connect(g.p, src.n)
    t = np.linspace(0, 6, 121)
    res = m.system().simulate(t, inputs={"u": 1.0}, rtol=1e-10, atol=1e-12)
    wd, s = np.sqrt(3.0), 1.0
    closed = 1 - np.exp(-s * t) * (np.cos(wd * t) + s / wd * np.sin(wd * t))
    np.testing.assert_allclose(res["C1_v"], closed, atol=1e-7)


def test_current_source_into_a_capacitor_ramps():
    m = ComponentModel("ramp")
    src, cap, g = m.add(el.CurrentSource("i0", I=2.0), el.Capacitor("C1", C=4.0),
                        el.Ground("gnd"))
    m.connect(src.n, cap.p)  # the source drives its current out of n into the capacitor
    m.connect(cap.n, src.p)
    m.connect(g.p, src.p)
    assert m.system().f[0] == sp.Symbol("i0_I") / sp.Symbol("C1_C")


def test_two_tanks_with_linear_orifices_reach_the_levels_by_hand():
    """q_in = q1 = q2 at rest: h2 = R2 q_in/(rho g), h1 = (R1 + R2) q_in/(rho g)."""
    m = ComponentModel("tanks")
    pump, t1, r1, t2, r2, out = m.add(hy.FlowSource("q_in"), hy.Tank("tank1", A=2.0),
                                      hy.LinearOrifice("R1", R=4e5), hy.Tank("tank2", A=1.0),
                                      hy.LinearOrifice("R2", R=2e5), hy.FixedPressure("ambient"))
    m.connect(pump.port, t1.port)
    m.connect(t1.port, r1.a)
    m.connect(r1.b, t2.port)
    m.connect(t2.port, r2.a)
    m.connect(r2.b, out.port)
    system = m.system()
    assert system.states == list(sp.symbols("tank1_h tank2_h"))
    q_in, rho_g = 0.01, 1000.0 * 9.81
    eq = system.equilibrium(u0={"q_in": q_in})
    np.testing.assert_allclose([float(eq[sp.Symbol("tank1_h")]), float(eq[sp.Symbol("tank2_h")])],
                               [6e5 * q_in / rho_g, 2e5 * q_in / rho_g], rtol=1e-9)


def test_nonlinear_orifice_empties_a_volume_at_the_torricelli_rate():
    """C dp/dt = -Cd sqrt(p): sqrt(p) falls linearly with slope Cd/(2C)."""
    m = ComponentModel("drain")
    vol, valve, out = m.add(hy.Volume("V1", C=2.0), hy.Orifice("valve", Cd=0.5),
                            hy.FixedPressure("ambient"))
    m.connect(valve.b, vol.port)  # flipped on purpose: the flow law is odd in dp
    m.connect(valve.a, out.port)
    t = np.linspace(0, 10, 51)
    res = m.system().simulate(t, x0={"V1_p": 16.0}, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(res["V1_p"], (4.0 - 0.5 / 4.0 * t) ** 2, rtol=1e-6)


def test_pipe_inertance_and_volume_oscillate_at_one_over_sqrt_ic():
    m = ComponentModel("water_hammer")
    source, pipe, vol = m.add(hy.PressureSource("p_s"), hy.PipeInertance("pipe", I=4.0),
                              hy.Volume("V1", C=0.25))
    m.connect(source.port, pipe.a)
    m.connect(pipe.b, vol.port)
    poles = m.system().linearize().poles({"pipe_I": 4.0, "V1_C": 0.25})
    np.testing.assert_allclose(sorted(np.abs(np.imag(poles))), [1.0, 1.0])


def test_thermal_rc_cooling_curve():
    """T(t) = T_amb + (T0 - T_amb) exp(-G t/C); a heater adds Q/G at steady state."""
    m = ComponentModel("cooling")
    body, wall, room, heater = m.add(th.HeatCapacitor("body", C=500.0),
                                     th.ThermalConductor("wall", G=10.0),
                                     th.FixedTemperature("room", T0=293.15),
                                     th.HeatFlowSource("heater"))
    m.connect(room.port, wall.b)
    m.connect(wall.a, body.port)
    m.connect(heater.port, body.port)
    system = m.system()
    t = np.linspace(0, 200, 41)
    res = system.simulate(t, x0={"body_T": 373.15}, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(res["body_T"], 293.15 + 80.0 * np.exp(-t / 50.0), rtol=1e-8)
    eq = system.equilibrium(u0={"heater": 100.0})
    np.testing.assert_allclose(float(eq[sp.Symbol("body_T")]), 303.15)


def atwood(J):
    """Two masses hanging over a pulley (radius r, inertia J); positions measured upwards."""
    m = ComponentModel("atwood")
    pulley = m.add(tr.Pulley("pulley", r="r", J=J, l=2.0))
    m1, m2 = m.add(tr.Mass("m1", m="m1"), tr.Mass("m2", m="m2"))
    g1, g2 = m.add(tr.Weight("G1", m="m1", g="g"), tr.Weight("G2", m="m2", g="g"))
    m.connect(pulley.rope_a, m1.flange_b)
    m.connect(m1.flange_a, g1.flange)
    m.connect(pulley.rope_b, m2.flange_b)
    m.connect(m2.flange_a, g2.flange)
    m.output("T_a", "pulley_tension_a")
    m.output("T_b", "pulley_tension_b")
    return m


@pytest.mark.parametrize("J", [0.0, "J"])
def test_atwood_machine_accelerates_as_derived_by_hand(J):
    """Mass m1 goes down at (m1 - m2) g/(m1 + m2 + J/r^2); the rope tension on side i is
    m_i (g +- a)."""
    system = atwood(J).system()
    m1, m2, g, r, inertia = sp.symbols("m1 m2 g r J")
    assert len(system.states) == 2
    speed = next(x for x in system.states if x.name.endswith(("_v", "_w")))
    rate = sp.simplify(system.f[system.states.index(speed)])
    if speed.name == "pulley_w":  # the pulley's angle is the kept coordinate
        rate *= r
    elif speed.name == "m2_v":
        rate = -rate
    reflected = inertia / r**2 if J == "J" else 0
    assert sp.simplify(rate + (m1 - m2) * g / (m1 + m2 + reflected)) == 0
    params = {"m1": 3.0, "m2": 1.0, "g": 9.81} | ({"r": 0.1, "J": 0.02} if J == "J" else {})
    res = system.simulate(np.linspace(0, 1, 11), params=params, rtol=1e-10, atol=1e-12)
    a = (3.0 - 1.0) * 9.81 / (4.0 + (0.02 / 0.01 if J == "J" else 0.0))
    np.testing.assert_allclose(res["T_a"], 3.0 * (9.81 - a), rtol=1e-9)
    np.testing.assert_allclose(res["T_b"], 1.0 * (9.81 + a), rtol=1e-9)


def test_winch_drum_lifts_a_load_against_its_weight():
    """A drum (radius r) on a rotor J lifts m: J_eff = J + m r^2 and the torque m g r holds it."""
    m = ComponentModel("winch")
    motor, rotor, drum = m.add(rot.Torque("tau"), rot.Inertia("rotor", J="J"),
                               tr.RopeDrum("drum", r="r"))
    load, weight = m.add(tr.Mass("load", m="m"), tr.Weight("G", m="m", g="g"))
    m.connect(motor.flange, rotor.flange_a)
    m.connect(rotor.flange_b, drum.flange)
    m.connect(drum.rope, load.flange_b)
    m.connect(load.flange_a, weight.flange)
    system = m.system()
    tau, J, r, mass, g = sp.symbols("tau J r m g")
    w = sp.Symbol("rotor_w")
    assert system.states == [sp.Symbol("rotor_phi"), w]
    assert sp.simplify(system.f[1] - (tau - mass * g * r) / (J + mass * r**2)) == 0
