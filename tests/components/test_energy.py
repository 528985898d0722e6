"""Energy audits of component models: each library component declares its stored energy and
its supplied or dissipated power, and ``energy_balance`` checks that the stored energy
changes by the supplied minus the dissipated energy.

Hand results checked on top of the balance: a mass-spring-damper stepped from rest by a
force F stores F**2/(2k) at the end and has dissipated as much (half the work F**2/k); a DC
motor in steady state turns the armature power u_a*i_a into R_a*i_a**2 + B_m*omega**2.
"""

import numpy as np
import pytest

from bondsim.components import ComponentModel
from bondsim.components.library import electrical as el
from bondsim.components.library import hydraulic as hy
from bondsim.components.library import rotational as rot
from bondsim.components.library import thermal as th
from bondsim.components.library import translational as tr


def test_damped_mass_spring_stepped_by_a_force_dissipates_half_the_work():
    m = ComponentModel("msd")
    force, mass = m.add(tr.Force("F"), tr.Mass("mass1", m=2.0))
    spring, damper, wall = m.add(tr.Spring("spring1", c=50.0), tr.Damper("damper1", d=3.0),
                                 tr.Fixed("wall"))
    m.connect(force.flange, mass.flange_b)
    m.connect(mass.flange_a, spring.flange_b)
    m.connect(mass.flange_a, damper.flange_b)
    m.connect(spring.flange_a, wall.flange)
    m.connect(damper.flange_a, wall.flange)
    res = m.system().simulate(np.linspace(0, 20, 4001), inputs={"F": 4.0}, rtol=1e-10,
                              atol=1e-12)
    balance = res.energy_balance()
    assert balance.relative_residual < 1e-6
    work = 4.0**2 / 50.0
    assert balance.stored[-1] == pytest.approx(work / 2, rel=1e-6)
    assert balance.supplied[-1] == pytest.approx(work, rel=1e-6)
    assert balance.dissipated[-1] == pytest.approx(work / 2, rel=1e-6)


def test_free_vibration_of_a_torsion_pendulum_loses_its_energy_to_the_damper():
    m = ComponentModel("torsion")
    disk, shaft, damper, housing = m.add(rot.Inertia("disk", J=0.5), rot.Spring("shaft", c=8.0),
                                         rot.Damper("oil", d=0.2), rot.Fixed("housing"))
    m.connect(disk.flange_a, shaft.flange_b)
    m.connect(disk.flange_b, damper.flange_b)
    m.connect(shaft.flange_a, housing.flange)
    m.connect(damper.flange_a, housing.flange)
    res = m.system().simulate(np.linspace(0, 60, 6001), x0={"disk_phi": 0.5}, rtol=1e-10,
                              atol=1e-12)
    balance = res.energy_balance()
    assert balance.stored[0] == pytest.approx(8.0 * 0.5**2 / 2)
    assert balance.dissipated[-1] == pytest.approx(balance.stored[0], rel=1e-4)
    assert balance.relative_residual < 1e-6


def test_dc_motor_turns_armature_power_into_copper_and_friction_losses():
    p = {"R_a": 1.2, "L_a": 0.05, "J": 0.02, "B_m": 0.01, "R_f": 40.0, "L_f": 2.0, "k_f": 2.5}
    m = ComponentModel("drive")
    motor = m.add(el.DCMotor("motor", field="separate", **p))
    u_a, u_f, gnd, load = m.add(el.VoltageSource("u_a", V=12.0), el.VoltageSource("u_f", V=20.0),
                                el.Ground("gnd"), rot.Torque("load", tau=0.0))
    m.connect(u_a.p, motor.p)
    m.connect(u_a.n, motor.n)
    m.connect(u_f.p, motor.field_p)
    m.connect(u_f.n, motor.field_n)
    m.connect(u_a.n, gnd.p)
    m.connect(u_f.n, gnd.p)
    m.connect(motor.flange, load.flange)
    # fine output steps over the electrical transients, where Simpson's rule needs them
    t = np.concatenate([np.linspace(0, 1, 4001), np.linspace(1, 40, 3901)[1:]])
    res = m.system().simulate(t, rtol=1e-10, atol=1e-12)
    balance = res.energy_balance()
    assert balance.relative_residual < 1e-6
    psi = p["k_f"] * 20.0 / p["R_f"]
    omega = psi * 12.0 / (p["R_a"] * p["B_m"] + psi**2)
    i_a, i_f = p["B_m"] * omega / psi, 20.0 / p["R_f"]
    supplied_rate = np.gradient(balance.supplied, t)[-2]
    dissipated_rate = np.gradient(balance.dissipated, t)[-2]
    assert supplied_rate == pytest.approx(12.0 * i_a + 20.0 * i_f, rel=1e-5)
    assert dissipated_rate == pytest.approx(
        p["R_a"] * i_a**2 + p["B_m"] * omega**2 + p["R_f"] * i_f**2, rel=1e-5)
    stored = p["J"] * omega**2 / 2 + p["L_a"] * i_a**2 / 2 + p["L_f"] * i_f**2 / 2
    assert balance.stored[-1] == pytest.approx(stored, rel=1e-6)


def test_atwood_machine_trades_potential_for_kinetic_energy():
    m = ComponentModel("atwood")
    pulley, m1, m2 = m.add(tr.Pulley("pulley", r=0.1, J=0.02), tr.Mass("m1", m=3.0),
                           tr.Mass("m2", m=1.0))
    g1, g2 = m.add(tr.Weight("G1", m=3.0), tr.Weight("G2", m=1.0))
    m.connect(pulley.rope_a, m1.flange_b)
    m.connect(m1.flange_a, g1.flange)
    m.connect(pulley.rope_b, m2.flange_b)
    m.connect(m2.flange_a, g2.flange)
    system = m.system()
    res = system.simulate(np.linspace(0, 1, 101), rtol=1e-10, atol=1e-12)
    balance = res.energy_balance()
    a = 2.0 * 9.81 / (3.0 + 1.0 + 0.02 / 0.1**2)
    kinetic = (3.0 + 1.0 + 0.02 / 0.1**2) * (a * 1.0) ** 2 / 2  # (m1 + m2 + J/r^2) v^2/2
    stored = system.energy.stored
    moving = res.evaluate(stored["m1"] + stored["m2"] + stored["pulley"])
    assert moving[-1] == pytest.approx(kinetic, rel=1e-8)
    assert balance.stored[-1] - balance.stored[0] == pytest.approx(0.0, abs=1e-8 * kinetic)
    assert balance.max_residual < 1e-8 * kinetic


def test_two_tanks_drain_the_pumped_energy_through_the_orifices():
    m = ComponentModel("tanks")
    pump, t1, r1, t2, r2, out = m.add(hy.FlowSource("q_in", Q=0.01), hy.Tank("tank1", A=2.0),
                                      hy.LinearOrifice("R1", R=4e5), hy.Tank("tank2", A=1.0),
                                      hy.LinearOrifice("R2", R=2e5), hy.FixedPressure("ambient"))
    m.connect(pump.port, t1.port)
    m.connect(t1.port, r1.a)
    m.connect(r1.b, t2.port)
    m.connect(t2.port, r2.a)
    m.connect(r2.b, out.port)
    res = m.system().simulate(np.linspace(0, 2000, 4001), rtol=1e-10, atol=1e-12)
    balance = res.energy_balance()
    assert balance.relative_residual < 1e-6
    h1 = 6e5 * 0.01 / 9810.0  # the levels at rest, by hand
    h2 = 2e5 * 0.01 / 9810.0
    stored = 9810.0 * (2.0 * h1**2 + 1.0 * h2**2) / 2
    assert balance.stored[-1] == pytest.approx(stored, rel=1e-3)


def test_heat_stored_in_a_body_is_the_heat_supplied_by_heater_and_room():
    m = ComponentModel("heating")
    body, wall, room, heater = m.add(th.HeatCapacitor("body", C=500.0),
                                     th.ThermalConductor("wall", G=10.0),
                                     th.FixedTemperature("room", T0=293.15),
                                     th.HeatFlowSource("heater", Q=100.0))
    m.connect(room.port, wall.b)
    m.connect(wall.a, body.port)
    m.connect(heater.port, body.port)
    res = m.system().simulate(np.linspace(0, 400, 801), x0={"body_T": 293.15}, rtol=1e-10,
                              atol=1e-10)
    balance = res.energy_balance()
    assert balance.dissipated[-1] == 0.0
    assert balance.relative_residual < 1e-6
    # the body warms towards 303.15 K; the stored heat is C*(T - T0)
    T_end = 293.15 + 10.0 * (1 - np.exp(-400 / 50.0))
    assert balance.stored[-1] - balance.stored[0] == pytest.approx(500.0 * (T_end - 293.15),
                                                                   rel=1e-6)


def test_rack_and_pinion_behind_a_gear_passes_the_motor_work_on_losslessly():
    """Torque step on a pinion behind an n:1 reduction, driving a rack on a spring: at rest
    the spring holds k*x = n*tau/r, storing (n*tau/r)**2/(2k), after the work (n*tau/r)**2/k
    was supplied."""
    m = ComponentModel("drive")
    torque, motor, gear, pinion = m.add(rot.Torque("T"), rot.Inertia("motor", J=1e-3),
                                        rot.IdealGear("gear", ratio=5.0),
                                        rot.Inertia("pinion", J=0.01))
    rp, rack, b3, k2, wall = m.add(tr.RackAndPinion("rp", r=0.05), tr.Mass("rack", m=2.0),
                                   tr.Damper("B3", d=40.0), tr.Spring("k2", c=500.0),
                                   tr.Fixed("wall"))
    m.connect(torque.flange, motor.flange_a)
    m.connect(motor.flange_b, gear.flange_a)
    m.connect(gear.flange_b, pinion.flange_a)
    m.connect(pinion.flange_b, rp.flange_r)
    m.connect(rp.flange_t, rack.flange_a)
    for part in (b3, k2):
        m.connect(rack.flange_b, part.flange_a)
        m.connect(part.flange_b, wall.flange)
    res = m.system().simulate(np.linspace(0, 20, 8001), inputs={"T": 0.5}, rtol=1e-10,
                              atol=1e-12)
    balance = res.energy_balance()
    assert balance.relative_residual < 1e-6
    force = 5.0 * 0.5 / 0.05  # the 5:1 reduction multiplies the torque by 5, the pinion by 1/r
    assert balance.stored[-1] == pytest.approx(force**2 / (2 * 500.0), rel=1e-6)
    assert balance.supplied[-1] == pytest.approx(force**2 / 500.0, rel=1e-6)


LOSSLESS = {"Fixed", "RackAndPinion", "RopeDrum", "IdealGear", "Ground", "EMF", "ExcitedEMF",
            "ThermalConductor"}


@pytest.mark.parametrize("module", [el, hy, rot, th, tr], ids=lambda m: m.__name__.split(".")[-1])
def test_every_component_that_stores_supplies_or_dissipates_declares_it(module):
    for name in module.__all__:
        cls = getattr(module, name)
        if not isinstance(cls, type) or issubclass(cls, ComponentModel):
            continue
        values = {"J": 0.1} if name == "Pulley" else {}  # a massless pulley stores nothing
        part = cls(name.lower(), **values)
        if name in LOSSLESS:
            assert not part.energy_terms, name
        else:
            assert part.energy_terms, f"{module.__name__}.{name} declares no energy terms"
