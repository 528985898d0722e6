"""Composition: connection sets, hierarchical models, flattened names and error paths."""

import numpy as np
import pytest
import sympy as sp

import bondsim as bs
from bondsim.components import TRANSLATIONAL, Component, ComponentModel
from bondsim.components.library import electrical as el
from bondsim.components.library import rotational as rot
from bondsim.components.library import translational as tr

from .test_library import MOTOR, dc_motor


def test_a_motor_model_is_a_component_of_a_bigger_model():
    """The motor's exposed shaft drives a load inertia through a gear: J_total = J + J_L/n^2."""
    motor = dc_motor()
    motor.port("shaft", motor.rotor.flange_b)
    plant = ComponentModel("plant")
    motor, gear, load = plant.add(motor, rot.IdealGear("gear", ratio=2.0),
                                  rot.Inertia("load", J=0.08))
    free = plant.add(rot.Torque("T_load", tau=0.0))
    plant.connect(motor.shaft, gear.flange_a)
    plant.connect(gear.flange_b, load.flange_a)
    plant.connect(load.flange_b, free.flange)
    system = plant.system()
    assert [x.name for x in system.states] == ["motor_La_i", "motor_rotor_phi", "motor_rotor_w"]
    assert system.inputs == [sp.Symbol("motor_u_a")]
    res = system.simulate(np.linspace(0, 40, 201), inputs={"motor_u_a": 12.0}, params=MOTOR)
    p = MOTOR
    omega = p["psi"] * 12.0 / (p["R_a"] * p["B_m"] + p["psi"] ** 2)  # the load adds no friction
    np.testing.assert_allclose(res["motor_rotor_w"][-1], omega, rtol=1e-4)
    numbers = {p: v for p, v in system.params.items() if v is not None}
    torque_per_inertia = sp.diff(system.f[2], sp.Symbol("motor_La_i")).subs(numbers)
    assert sp.simplify(sp.Symbol("psi") / torque_per_inertia - (sp.Symbol("J") + 0.08 / 2**2)) == 0


def test_three_ports_in_one_connection_set_share_across_and_balance_through():
    """Parallel R and C fed by a current source: one node of three pins."""
    m = ComponentModel("node")
    src, r, c, g = m.add(el.CurrentSource("i_s"), el.Resistor("R1", R="R"),
                         el.Capacitor("C1", C="C"), el.Ground("gnd"))
    for pin in (r.p, c.p):
        m.connect(src.n, pin)
    for pin in (r.n, c.n, g.p):
        m.connect(src.p, pin)
    R, C, i_s, v = sp.symbols("R C i_s C1_v")
    assert sp.simplify(m.system().f[0] - (i_s - v / R) / C) == 0


def test_flattened_names_are_identifiers_and_sorting_reports_the_order():
    sorting = dc_motor().sorting()
    assert sorting.order == 3
    solved = {variable for _, variable, _ in sorting.assignments}
    assert {"dLa_i/dt", "drotor_w/dt", "Ra_i"} <= solved
    assert "model order: 3" in str(sorting)
    states = dc_motor().equation_set().states
    assert all(x.name.isidentifier() for x in states)


def test_a_component_written_as_text():
    class CubicSpring(Component):
        parameters = {"k": 1.0, "k3": 0.1}

        def build(self) -> None:
            self.add_port("flange_a", TRANSLATIONAL)
            self.add_port("flange_b", TRANSLATIONAL)
            self.variable("f")
            self.equation("f = k*(flange_b_s - flange_a_s) + k3*(flange_b_s - flange_a_s)^3")
            self.equation("flange_b_f = f")
            self.equation("flange_a_f = -f")

    m = ComponentModel("duffing")
    wall, spring, mass = m.add(tr.Fixed("wall"), CubicSpring("k"), tr.Mass("m1", m=1.0))
    force = m.add(tr.Force("F", F=0.0))
    m.connect(wall.flange, spring.flange_a)
    m.connect(spring.flange_b, mass.flange_a)
    m.connect(mass.flange_b, force.flange)
    system = m.system()
    s, k, k3 = sp.symbols("m1_s k_k k_k3")
    f = system.f[1].subs({"wall_s0": 0, "F_F": 0, "m1_m": 1})
    assert sp.expand(f - (-k * s - k3 * s**3)) == 0


@pytest.mark.parametrize(
    ("build", "match"),
    [
        (lambda m, a, b: m.connect(a.flange_a, b.p), "cannot connect mass1.flange_a"),
        (lambda m, a, b: m.connect("mass1.flange_c", "R1.p"), "unknown port 'mass1.flange_c'"),
        (lambda m, a, b: m.connect("nobody.p", "R1.p"), "unknown port 'nobody.p'"),
        (lambda m, a, b: m.add(tr.Mass("mass1")), "already has a component named 'mass1'"),
        (lambda m, a, b: tr.Mass("m2", mass=3.0), "unknown parameter"),
        (lambda m, a, b: tr.Mass("2m"), "must be an identifier"),
    ],
)
def test_bad_compositions_name_the_port_or_component(build, match):
    m = ComponentModel("bad")
    a, b = m.add(tr.Mass("mass1"), el.Resistor("R1"))
    with pytest.raises(bs.ModelError, match=match):
        build(m, a, b)


def test_unknown_port_attribute_lists_the_ports():
    with pytest.raises(AttributeError, match="its ports are flange_a, flange_b"):
        tr.Mass("mass1").flange_c  # noqa: B018


def test_a_port_of_a_component_outside_the_model_is_an_error():
    m = ComponentModel("m")
    mass = m.add(tr.Mass("mass1"))
    m.connect(mass.flange_a, tr.Fixed("wall").flange)
    with pytest.raises(bs.ModelError, match="wall.flange belongs to no component"):
        m.equation_set()


def test_an_unconnected_port_is_a_free_end():
    """As in Modelica, nothing flows through a port left open: the mass pushed at one flange
    and free at the other accelerates at F/m."""
    m = ComponentModel("loose")
    force, mass = m.add(tr.Force("F"), tr.Mass("mass1"))
    m.connect(force.flange, mass.flange_a)  # flange_b left open
    system = m.system()
    assert sp.simplify(system.f[system.states.index(sp.Symbol("mass1_v"))]
                       - sp.Symbol("F") / sp.Symbol("mass1_m")) == 0
    assert "mass1_flange_b_f = 0" in [text for text, _, _ in m.sorting().assignments]


def test_two_masses_pinned_to_the_wall_have_no_motion_left():
    """Force -> m1 -> m2 -> wall: constraints m1_s = m2_s and m2_s = s0; order 0, both
    masses at the wall's position."""
    m = ComponentModel("pinned")
    force, m1, m2, wall = m.add(tr.Force("F"), tr.Mass("m1"), tr.Mass("m2"), tr.Fixed("wall"))
    m.connect(force.flange, m1.flange_a)
    m.connect(m1.flange_b, m2.flange_a)
    m.connect(m2.flange_b, wall.flange)
    sorting = m.sorting()
    assert sorting.order == 0
    assert set(sorting.system.dependent.values()) >= {sp.Symbol("wall_s0")}
