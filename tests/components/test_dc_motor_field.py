"""A separately excited DC motor from components: field circuit (R_f, L_f, flux
psi = k_f*i_f), armature circuit (R_a, L_a), EMF (tau = psi*i_a, u_i = psi*omega) and a rotor
with viscous friction B_m.

By hand, in steady state with the armature voltage u_a: omega = psi*u_a/(R_a*B_m + psi**2) and
i_a = B_m*omega/psi; with a separate field psi = k_f*u_f/R_f.
"""

import numpy as np
import pytest
import sympy as sp

from bondsim.components import ComponentModel
from bondsim.components.library import electrical as el
from bondsim.components.library import rotational as rot
from bondsim.core.errors import ModelError

ARMATURE = {"R_a": 1.2, "L_a": 0.05, "J": 0.02, "B_m": 0.01}
FIELD = {"R_f": 40.0, "L_f": 2.0, "k_f": 2.5}


def drive(field):
    """The motor on a free shaft, fed by u_a (and u_f for a separate field)."""
    m = ComponentModel("drive")
    motor = m.add(el.DCMotor("motor", field=field))
    u_a, gnd, load = m.add(el.VoltageSource("u_a"), el.Ground("gnd"), rot.Torque("load", tau=0.0))
    m.connect(u_a.p, motor.p)
    m.connect(u_a.n, motor.n)
    m.connect(u_a.n, gnd.p)
    m.connect(motor.flange, load.flange)
    if field == "separate":
        u_f = m.add(el.VoltageSource("u_f"))
        m.connect(u_f.p, motor.field_p)
        m.connect(u_f.n, motor.field_n)
        m.connect(u_f.n, gnd.p)
        m.output("psi", "motor_emf_psi")
    m.output("P_el", "motor_emf_v*motor_emf_i")          # u_i*i_a
    m.output("P_mech", "-motor_emf_flange_tau*motor_emf_w")  # tau_m*omega_m
    return m


def test_constant_field_state_equations_are_the_textbook_ones():
    system = drive("constant").system()
    i, w = sp.symbols("motor_La_i motor_rotor_w")
    u, Ra, La, psi, J, B = sp.symbols("u_a R_a L_a psi J B_m")
    free_shaft = {p: v for p, v in system.params.items() if v is not None}  # load_tau = 0
    rates = dict(zip(system.states, system.f.subs(free_shaft)))
    assert sp.simplify(rates[i] - (u - Ra * i - psi * w) / La) == 0
    assert sp.simplify(rates[w] - (psi * i - B * w) / J) == 0


def test_constant_field_power_balance_and_steady_speed():
    params = {**ARMATURE, "psi": 0.8}
    res = drive("constant").system().simulate(np.linspace(0, 20, 401), inputs={"u_a": 12.0},
                                              params=params, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(res["P_el"], res["P_mech"], rtol=1e-9, atol=1e-9)
    assert np.ptp(res["P_el"]) > 10
    omega = 0.8 * 12.0 / (1.2 * 0.01 + 0.8**2)
    np.testing.assert_allclose(res["motor_rotor_w"][-1], omega, rtol=1e-6)
    np.testing.assert_allclose(res["motor_La_i"][-1], 0.01 * omega / 0.8, rtol=1e-6)


def test_separate_field_builds_the_flux_and_settles_at_the_same_formula():
    system = drive("separate").system()
    assert {x.name for x in system.states} == {"motor_La_i", "motor_Lf_i", "motor_rotor_phi",
                                               "motor_rotor_w"}
    res = system.simulate(np.linspace(0, 40, 801), inputs={"u_a": 12.0, "u_f": 20.0},
                          params={**ARMATURE, **FIELD}, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(res["P_el"], res["P_mech"], rtol=1e-9, atol=1e-9)
    psi = FIELD["k_f"] * 20.0 / FIELD["R_f"]
    np.testing.assert_allclose(res["motor_Lf_i"][-1], 20.0 / FIELD["R_f"], rtol=1e-8)
    np.testing.assert_allclose(res["psi"][-1], psi, rtol=1e-8)
    omega = psi * 12.0 / (ARMATURE["R_a"] * ARMATURE["B_m"] + psi**2)
    np.testing.assert_allclose(res["motor_rotor_w"][-1], omega, rtol=1e-6)
    # the field rises with L_f/R_f = 0.05 s: at t = 0.05 s it is 1 - 1/e of its final value
    i_f = np.interp(0.05, res.t, res["motor_Lf_i"])
    assert i_f == pytest.approx(0.5 * (1 - np.exp(-1)), rel=1e-3)


def test_unknown_field_mode_or_value_is_refused():
    with pytest.raises(ModelError, match="field="):
        el.DCMotor("m", field="series")
    with pytest.raises(ModelError, match="psi"):
        el.DCMotor("m", field="separate", psi=0.8)
