"""Three front ends, one System: bond graphs, component models and Lagrangian models agree.

Each case builds the same physics three ways and checks, after mapping the states
(``p = m*v``, ``q_k = s``, ``p_L = L*i``), that the state equations are the same vector field
(``d phi(x_B)/dt = f_A(phi(x_B))`` at random points), that the eigenvalues agree and that the
step responses coincide. A component model containing a `BondGraphComponent` is compared with
the all-component model.
"""

import numpy as np
import pytest
import sympy

import bondsim as bs
from bondsim.components import (
    ELECTRICAL,
    HYDRAULIC,
    ROTATIONAL,
    THERMAL,
    TRANSLATIONAL,
    BondGraphComponent,
    ComponentModel,
)
from bondsim.components.library import electrical as el
from bondsim.components.library import rotational as rot
from bondsim.components.library import translational as tr
from bondsim.lagrange import LagrangianModel

RNG = np.random.default_rng(7)

M, B, K = 2.0, 0.6, 50.0  # mass-spring-damper
RA, LA, KM, J, BM = 1.2, 0.05, 0.08, 2e-3, 1e-4  # DC motor


def _numbers(system, params):
    values = {p: v for p, v in system.params.items() if v is not None}
    values |= {sympy.Symbol(k): v for k, v in params.items()}
    missing = [p for p in system.params if p not in values]
    assert not missing, missing
    return values


def assert_same_dynamics(sys_a, sys_b, state_map, params_a=(), params_b=(), points=6):
    """``d/dt phi(x_B) = f_A(phi(x_B), u)`` along B's vector field, at random points.

    `state_map` gives every state of A as an expression of B's states and parameters; B may
    have more states (positions that feed nothing back) than A.
    """
    pa, pb = _numbers(sys_a, dict(params_a)), _numbers(sys_b, dict(params_b))
    names_b = {s.name: s for s in [*sys_b.states, *sys_b.params]}
    phi = [sympy.sympify(state_map[x.name], locals=names_b) for x in sys_a.states]
    rate_b = sympy.Matrix(phi).jacobian(sys_b.states) * sys_b.f
    inputs_b = {u.name: u for u in sys_b.inputs}
    assert {u.name for u in sys_a.inputs} <= set(inputs_b)
    for _ in range(points):
        xb = {x: RNG.normal() for x in sys_b.states}
        u = {name: RNG.normal() for name in inputs_b}
        xa = {x: float(e.xreplace(pb).xreplace(xb)) for x, e in zip(sys_a.states, phi)}
        ua = {s: u[s.name] for s in sys_a.inputs}
        ub = {s: u[s.name] for s in sys_b.inputs}
        fa = [float(e.xreplace(pa).xreplace(xa | ua)) for e in sys_a.f]
        fb = [float(e.xreplace(pb).xreplace(xb | ub)) for e in rate_b]
        np.testing.assert_allclose(fa, fb, rtol=1e-10, atol=1e-10)


def nonzero_poles(system, params=None):
    poles = np.asarray(system.linearize().numeric(params).poles(), dtype=complex)
    return np.sort_complex(poles[np.abs(poles) > 1e-9])


# --- mass-spring-damper driven by a force ---------------------------------------------------

def msd_bond_graph():
    return bs.BondGraph.from_text("""
        Se:F -> 1:v
        1:v -> I:m
        1:v -> R:b
        1:v -> C:k      compliance = 1/k
    """)


def msd_components():
    model = ComponentModel("msd")
    F, mass, spring, damper, wall = model.add(
        tr.Force("F"), tr.Mass("mass", m=M), tr.Spring("spring", c=K),
        tr.Damper("damper", d=B), tr.Fixed("wall"))
    model.connect(F.flange, mass.flange_a)
    model.connect(mass.flange_b, spring.flange_a)
    model.connect(spring.flange_b, wall.flange)
    model.connect(mass.flange_b, damper.flange_a)
    model.connect(damper.flange_b, wall.flange)
    return model.system()


def msd_lagrange():
    x, xd, F = sympy.symbols("x x_dot F")
    m, b, k = sympy.symbols("m b k")
    return LagrangianModel([x], T=m * xd**2 / 2, V=k * x**2 / 2, dissipation=b * xd**2 / 2,
                           forces={x: F}, inputs=[F],
                           params={"m": M, "b": B, "k": K}).system()


MSD_BG = {"m": M, "b": B, "k": K}


def test_msd_component_model_is_the_bond_graph():
    """Mughal Ex. 5.6, mass-spring-damper: p_m = m*v, q_k = s."""
    bg, comp = msd_bond_graph().state_equations(), msd_components()
    assert [x.name for x in comp.states] == ["mass_s", "mass_v"]
    assert_same_dynamics(bg, comp, {"p_m": "mass_m*mass_v", "q_k": "mass_s"}, MSD_BG)
    assert_same_dynamics(comp, bg, {"mass_v": "p_m/m", "mass_s": "q_k"}, (), MSD_BG)


def test_msd_lagrangian_is_the_bond_graph():
    bg, lag = msd_bond_graph().state_equations(), msd_lagrange()
    assert_same_dynamics(bg, lag, {"p_m": "m*x_dot", "q_k": "x"}, MSD_BG)
    assert_same_dynamics(lag, bg, {"x_dot": "p_m/m", "x": "q_k"}, (), MSD_BG)


def test_msd_eigenvalues_agree_with_the_closed_form():
    expected = np.sort_complex(np.roots([M, B, K]))  # m s^2 + b s + k
    np.testing.assert_allclose(nonzero_poles(msd_bond_graph().state_equations(), MSD_BG),
                               expected)
    np.testing.assert_allclose(nonzero_poles(msd_components()), expected)
    np.testing.assert_allclose(nonzero_poles(msd_lagrange()), expected)


def test_msd_step_responses_coincide():
    t = np.linspace(0, 3, 301)
    bg = msd_bond_graph().state_equations().simulate(t, inputs={"F": 1.0}, params=MSD_BG,
                                                       rtol=1e-9, atol=1e-12)
    comp = msd_components().simulate(t, inputs={"F": 1.0}, rtol=1e-9, atol=1e-12)
    lag = msd_lagrange().simulate(t, inputs={"F": 1.0}, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(comp["mass_s"], bg["q_k"], atol=1e-7)
    np.testing.assert_allclose(lag["x"], bg["q_k"], atol=1e-7)
    np.testing.assert_allclose(M * lag["x_dot"], bg["p_m"], atol=1e-7)
    wn, zeta = np.sqrt(K / M), B / (2 * np.sqrt(K * M))  # underdamped step, closed form
    wd = wn * np.sqrt(1 - zeta**2)
    x = (1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2)
                                       * np.sin(wd * t))) / K
    np.testing.assert_allclose(bg["q_k"], x, atol=1e-8)


# --- DC motor driving an inertia ------------------------------------------------------------

def motor_bond_graph():
    return bs.BondGraph.from_text("""
        Se:u -> 1:i
        1:i -> R:Ra
        1:i -> I:La
        1:i -> GY:K
        GY:K -> 1:w
        1:w -> I:J
        1:w -> R:b
    """)


MOTOR_BG = {"Ra": RA, "La": LA, "K": KM, "J": J, "b": BM}


def _motor_mechanics(model, drive):
    """Rotor inertia and bearing friction on the shaft `drive` (a rotational port)."""
    rotor, bearing, housing = model.add(rot.Inertia("rotor", J=J), rot.Damper("bearing", d=BM),
                                        rot.Fixed("housing"))
    model.connect(drive, rotor.flange_a)
    model.connect(rotor.flange_b, bearing.flange_a)
    model.connect(bearing.flange_b, housing.flange)
    return rotor


def motor_components():
    model = ComponentModel("motor")
    u, gnd, Ra, La, emf = model.add(el.VoltageSource("u"), el.Ground("gnd"),
                                    el.Resistor("Ra", R=RA), el.Inductor("La", L=LA),
                                    el.EMF("emf", psi=KM))
    model.connect(u.p, Ra.p)
    model.connect(Ra.n, La.p)
    model.connect(La.n, emf.p)
    model.connect(emf.n, u.n)
    model.connect(u.n, gnd.p)
    _motor_mechanics(model, emf.flange)
    return model.system()


def motor_lagrange():
    """Electromechanical Lagrangian: charge q and angle theta."""
    q, th, qd, thd, u = sympy.symbols("q theta q_dot theta_dot u")
    L, Jr, R, b, k = sympy.symbols("La J Ra b K")
    return LagrangianModel([q, th], T=L * qd**2 / 2 + Jr * thd**2 / 2,
                           dissipation=R * qd**2 / 2 + b * thd**2 / 2,
                           forces={q: u - k * thd, th: k * qd}, inputs=[u],
                           params=MOTOR_BG).system()


def test_motor_component_model_is_the_bond_graph():
    bg, comp = motor_bond_graph().state_equations(), motor_components()
    assert_same_dynamics(bg, comp, {"p_La": "La_L*La_i", "p_J": "rotor_J*rotor_w"}, MOTOR_BG)


def test_motor_lagrangian_is_the_bond_graph():
    bg, lag = motor_bond_graph().state_equations(), motor_lagrange()
    assert_same_dynamics(bg, lag, {"p_La": "La*q_dot", "p_J": "J*theta_dot"}, MOTOR_BG)


def test_motor_eigenvalues_and_step_response():
    # (La s + Ra)(J s + b) + K^2 = 0
    expected = np.sort_complex(np.roots([LA * J, RA * J + LA * BM, RA * BM + KM**2]))
    bg = motor_bond_graph().state_equations()
    for system in (bg, motor_components(), motor_lagrange()):
        np.testing.assert_allclose(nonzero_poles(system, MOTOR_BG if system is bg else None),
                                   expected, rtol=1e-9)
    t = np.linspace(0, 5.0, 201)
    w_bg = bg.simulate(t, inputs={"u": 1.0}, params=MOTOR_BG, rtol=1e-9, atol=1e-12)["p_J"] / J
    w_comp = motor_components().simulate(t, inputs={"u": 1.0}, rtol=1e-9, atol=1e-12)
    w_lag = motor_lagrange().simulate(t, inputs={"u": 1.0}, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(w_comp["rotor_w"], w_bg, atol=1e-6)
    np.testing.assert_allclose(w_lag["theta_dot"], w_bg, atol=1e-6)
    assert w_bg[-1] == pytest.approx(KM / (RA * BM + KM**2), rel=1e-3)  # steady speed


# --- a bond graph inside a component model --------------------------------------------------

MOTOR_CIRCUIT = """
        Se:u -> 1:i
        1:i -> R:Ra
        1:i -> I:La
        1:i -> GY:K
        GY:K -> 1:w
        1:w -> Se:shaft
"""


def _mixed_motor(text, outputs=None):
    """The motor's circuit and gyrator as a bond graph (`text`) with the shaft as a
    rotational port, fed by a component source and driving the component rotor."""
    model = ComponentModel("mixed", outputs=outputs)
    u, gnd = model.add(el.VoltageSource("u"), el.Ground("gnd"))
    motor = model.add(BondGraphComponent(
        "motor", bs.BondGraph.from_text(text),
        ports={"u": (ELECTRICAL, "p", "n"), "shaft": (ROTATIONAL, "flange")},
        Ra=RA, La=LA, K=KM))
    model.connect(u.p, motor.p)
    model.connect(u.n, motor.n)
    model.connect(u.n, gnd.p)
    _motor_mechanics(model, motor.flange)
    return model


def test_bond_graph_motor_drives_component_rotor():
    """The motor's circuit and gyrator as a bond graph whose shaft is a rotational port."""
    mixed = _mixed_motor(MOTOR_CIRCUIT).system()
    # the port angle is constrained to the rotor's and eliminated by the engine
    assert [x.name for x in mixed.states] == ["motor_p_La", "rotor_phi", "rotor_w"]
    assert "motor_q_shaft" in {x.name for x in mixed.dependent}
    comp = motor_components()
    assert_same_dynamics(comp, mixed, {"La_i": "motor_p_La/motor_La", "rotor_phi": "rotor_phi",
                                       "rotor_w": "rotor_w"})
    np.testing.assert_allclose(nonzero_poles(mixed), nonzero_poles(comp), rtol=1e-9)
    t = np.linspace(0, 0.5, 101)
    a = mixed.simulate(t, inputs={"u": 1.0}, rtol=1e-9, atol=1e-12)
    b = comp.simulate(t, inputs={"u": 1.0}, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(a["rotor_w"], b["rotor_w"], atol=1e-6)


def test_bond_graph_rl_circuit_feeds_component_emf():
    """The armature circuit as a bond graph with two electrical ports, supply and EMF; the
    source of the EMF port takes power out of the graph (bond into the source)."""
    bg = bs.BondGraph.from_text("""
        Se:u -> 1:i
        1:i -> R:Ra
        1:i -> I:La
        1:i -> Se:e
    """)
    model = ComponentModel("mixed")
    u, gnd, emf = model.add(el.VoltageSource("u"), el.Ground("gnd"), el.EMF("emf", psi=KM))
    arm = model.add(BondGraphComponent("arm", bg, ports={"u": ELECTRICAL, "e": ELECTRICAL},
                                       Ra=RA, La=LA))
    assert sorted(arm.ports) == ["e_n", "e_p", "u_n", "u_p"]
    model.connect(u.p, arm.u_p)
    model.connect(u.n, arm.u_n)
    model.connect(u.n, gnd.p)
    model.connect(arm.e_p, emf.p)
    model.connect(arm.e_n, emf.n)
    model.connect(arm.e_n, gnd.p)  # the two ports' circuits are separate inside
    _motor_mechanics(model, emf.flange)
    mixed = model.system()
    assert_same_dynamics(motor_components(), mixed,
                         {"La_i": "arm_p_La/arm_La", "rotor_phi": "rotor_phi",
                          "rotor_w": "rotor_w"})
    # energy terms carry over: stored La energy and Ra dissipation in the component's names
    assert mixed.energy.stored["arm"] == sympy.sympify("arm_p_La**2/(2*arm_La)")
    res = mixed.simulate(np.linspace(0, 0.2, 401), inputs={"u": 1.0}, rtol=1e-10,
                         atol=1e-12)
    w = res["rotor_w"]
    i = res["arm_p_La"] / LA
    # power balance by hand: u*i = Ra i^2 + d/dt(La i^2/2 + J w^2/2) + b w^2
    stored = LA * i**2 / 2 + J * w**2 / 2
    from scipy.integrate import cumulative_simpson
    work = cumulative_simpson(1.0 * i - RA * i**2 - BM * w**2, x=res.t, initial=0.0)
    np.testing.assert_allclose(stored - stored[0], work, atol=1e-7)


def test_bond_graph_translational_port_next_to_a_component_mass():
    """A bond-graph mass-spring-damper pushed through a component mass: the two masses are
    one body; the engine keeps one of the momenta (derivative causality across front ends)."""
    model = ComponentModel("two")
    F, mass = model.add(tr.Force("F"), tr.Mass("extra", m=1.0))
    msd = model.add(BondGraphComponent("msd", msd_bond_graph(), ports={"F": TRANSLATIONAL},
                                       m=M, b=B, k=K))
    model.connect(F.flange, mass.flange_a)
    model.connect(mass.flange_b, msd.F)
    system = model.system()
    assert len(system.states) == 3  # p_m, q_k and the position of the body
    expected = np.sort_complex(np.roots([M + 1.0, B, K]))
    np.testing.assert_allclose(nonzero_poles(system), expected)


def test_flow_source_port_and_two_flanges():
    """A bond-graph damper driven by a velocity source between two flanges: the port's
    relative position is a state whose rate is the flow, and the force is b*v."""
    bg = bs.BondGraph.from_text("Sf:v -> R:b")
    damper = BondGraphComponent("d", bg, ports={"v": (TRANSLATIONAL, "flange_a", "flange_b")},
                                b=B)
    model = ComponentModel("pull")
    wall, body, F = model.add(tr.Fixed("wall"), tr.Mass("body", m=M), tr.Force("F"))
    model.add(damper)
    model.connect(wall.flange, damper.flange_a)
    model.connect(damper.flange_b, body.flange_a)
    model.connect(F.flange, body.flange_b)
    system = model.system()
    # m dv/dt = F - b v: one pole at -b/m besides the free position
    np.testing.assert_allclose(nonzero_poles(system), [-B / M])


def test_hydraulic_one_pin_port():
    bg = bs.BondGraph.from_text("Se:P -> R:Rv")
    valve = BondGraphComponent("valve", bg, ports={"P": HYDRAULIC}, Rv=2.0)
    assert sorted(valve.ports) == ["P_n", "P_p"]
    one = BondGraphComponent("valve", bg, ports={"P": (HYDRAULIC, "port")}, Rv=2.0)
    assert list(one.ports) == ["port"]
    assert [str(eq) for eq in one.equations] == ["port_p = e_Rv", "port_q = f_Rv", "f_Rv = e_Rv/Rv"]


def test_parameters_and_states_carry_over():
    comp = BondGraphComponent("msd", msd_bond_graph(), ports={"F": TRANSLATIONAL}, m=2)
    assert comp.parameters == {"m": None, "b": None, "k": None}
    assert comp.values == {"m": 2, "b": None, "k": None}
    assert [x.name for x in comp.states] == ["q_F", "p_m", "q_k"]
    assert comp.selection == {sympy.Symbol("q_F"): "avoid"}


def test_derivative_causality_preference_is_kept():
    """Two masses on one 1-junction: the graph puts m2 in derivative causality; flattened
    inside a component model, the engine eliminates the same momentum."""
    bg = bs.BondGraph.from_text("""
        Se:F -> 1:v
        1:v -> I:m1
        1:v -> I:m2
        1:v -> C:k
    """)
    alone = bg.state_equations()
    assert alone.dependent == {sympy.Symbol("p_m2"): sympy.sympify("m2*p_m1/m1")}
    comp = BondGraphComponent("pair", bg, ports={"F": TRANSLATIONAL})
    assert comp.selection[sympy.Symbol("p_m2")] == "avoid"
    model = ComponentModel("push")
    F = model.add(tr.Force("F"))
    model.add(comp)
    model.connect(F.flange, comp.F)
    system = model.system()
    assert [x.name for x in system.states] == ["pair_q_F", "pair_p_m1", "pair_q_k"]
    assert system.dependent == {sympy.Symbol("pair_p_m2"):
                                sympy.sympify("pair_m2*pair_p_m1/pair_m1")}


@pytest.mark.parametrize("ports, message", [
    ({"G": ELECTRICAL}, "no element 'G'"),
    ({"v": ELECTRICAL}, "not a Se or Sf source"),
    ({"F": THERMAL}, "not a power"),
    ({"F": "electrical"}, "expected a connector type"),
    ({}, "not exposed"),
])
def test_clear_errors(ports, message):
    with pytest.raises(bs.ModelError, match=message):
        BondGraphComponent("msd", msd_bond_graph(), ports=ports)


def test_source_with_a_value_is_refused():
    bg = bs.BondGraph()
    bg.add(bs.Se("E", effort=2.0))
    bg.add(bs.R("R1"))
    bg.connect("E", "R1")
    with pytest.raises(bs.ModelError, match="has a value"):
        BondGraphComponent("c", bg, ports={"E": ELECTRICAL})


def test_wrong_connector_kind_is_refused_at_connect():
    model = ComponentModel("bad")
    F = model.add(tr.Force("F"))
    msd = model.add(BondGraphComponent("msd", msd_bond_graph(), ports={"F": ROTATIONAL}))
    with pytest.raises(bs.ModelError, match="cannot connect"):
        model.connect(F.flange, msd.F)


def test_mixed_model_energy_audit_closes_and_sensors_are_variables():
    """Energy terms of the bond graph (La, Ra) and of the library parts (source, rotor,
    bearing) add up: the audit of the mixed model closes; the graph's sensor and declared
    output become variables usable in the model's outputs."""
    model = _mixed_motor(MOTOR_CIRCUIT + "1:i -> Df:current\noutput torque = e(shaft)\n",
                         outputs={"i": "motor_current", "T": "motor_torque"})
    system = model.system()
    res = system.simulate(np.linspace(0, 1, 2001), inputs={"u": 1.0}, rtol=1e-10, atol=1e-12)
    assert res.energy_balance().relative_residual < 1e-6
    np.testing.assert_allclose(res["i"], res["motor_p_La"] / LA, rtol=1e-12)
    np.testing.assert_allclose(res["T"], KM * res["i"], rtol=1e-12)  # gyrator torque


def test_parameter_defaults_and_expressions():
    """A default that is an expression of other parameters is put in place, so the
    flattened model keeps the relation (R2 = R3/2 = 2*R1 follows an overridden R1)."""
    bg = bs.BondGraph.from_text("""
        param R1 = 10
        param R2 = R3/2
        param R3 = 4*R1
        Se:u -> 1:i
        1:i -> R:R1
        1:i -> R:R2
        1:i -> C:C1
    """)
    model = ComponentModel("rc")
    u, gnd = model.add(el.VoltageSource("u"), el.Ground("gnd"))
    rc = model.add(BondGraphComponent("rc", bg, ports={"u": (ELECTRICAL, "p", "n")}, R1=5.0,
                                      C1=1e-3))
    assert rc.parameters == {"R1": 10, "C1": None}
    model.connect(u.p, rc.p)
    model.connect(u.n, rc.n)
    model.connect(u.n, gnd.p)
    system = model.system()
    # tau = (R1 + R2) C = 3 R1 C with R1 = 5
    np.testing.assert_allclose(system.linearize().numeric().poles(), [-1 / (15.0 * 1e-3)])


def test_declared_input_of_the_graph_is_refused():
    bg = bs.BondGraph.from_text("""
        input K
        MSe:u -> 1:i      effort = K*t
        1:i -> R:R1
    """)
    with pytest.raises(bs.ModelError, match="declared input"):
        BondGraphComponent("c", bg)
