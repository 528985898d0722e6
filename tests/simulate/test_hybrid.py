"""Hybrid models: a friction clutch that slips and sticks, against closed forms.

Two inertias J1 (driven by the torque tau) and J2 (load torque, viscous damping b) are joined
by a dry-friction clutch pressed with the normal force Fn. Slipping, the clutch transmits
s*mu_k*Fn (s the sign of w1 - w2); sticking, the two are one body J1 + J2 and the transmitted
torque follows from the equations, until it exceeds mu_s*Fn.
"""

import numpy as np
import pytest
from scipy.integrate import cumulative_simpson

import bondsim as bs
from bondsim.simulate.hybrid import HybridMode, HybridResult, HybridSystem, Transition

J1, J2, MUK, MUS, FN = 0.5, 1.5, 0.3, 0.4, 100.0
PARAMS = {"J1": J1, "J2": J2, "mu_k": MUK, "mu_s": MUS, "Fn": FN}

BODIES = """
    J1*der(w1) = tau - tau_c
    J2*der(w2) = tau_c - b*w2 - load
    der(phi1) = w1
    der(phi2) = w2
"""


def clutch(b=0.0):
    """Modes from the acausal equations: only the clutch law differs."""
    slip = bs.EquationModel(BODIES + "tau_c = s*mu_k*Fn", variables=["tau_c"],
                            inputs=["tau", "load"], params={"b": b},
                            outputs={"tau_c": "tau_c"}, name="slip").system()
    stick = bs.EquationModel(BODIES + "w2 = w1", variables=["tau_c"], inputs=["tau", "load"],
                             params={"b": b}, outputs={"tau_c": "tau_c"}, name="stick").system()
    modes = [HybridMode("slip+", slip, {"s": 1}), HybridMode("slip-", slip, {"s": -1}),
             HybridMode("stick", stick)]
    lock = {"w1": "(J1*w1 + J2*w2)/(J1 + J2)"}  # momentum kept (w1 = w2 there anyway)
    holds = "abs(tau_c) <= mu_s*Fn"
    transitions = [
        Transition("slip+", "stick", "w1 - w2", -1, reset=lock, when=holds),
        Transition("slip+", "slip-", "w1 - w2", -1),
        Transition("slip-", "stick", "w1 - w2", +1, reset=lock, when=holds),
        Transition("slip-", "slip+", "w1 - w2", +1),
        Transition("stick", "slip+", "tau_c - mu_s*Fn", +1),
        Transition("stick", "slip-", "tau_c + mu_s*Fn", -1),
    ]
    return HybridSystem(modes, transitions, name="clutch")


def test_modes_differ_in_order():
    system = clutch()
    assert len(system.modes["slip+"].system.states) == 4
    stick = system.modes["stick"].system
    assert len(stick.states) == 3 and "w2" in {x.name for x in stick.dependent}


def test_slip_to_stick_time_and_speed_closed_form():
    """Constant torques: the relative speed falls linearly until the plates lock."""
    tau, load, w10 = 10.0, 5.0, 20.0
    res = clutch().simulate(np.linspace(0, 1, 201), "slip+", x0={"w1": w10},
                            inputs={"tau": tau, "load": load}, params=PARAMS)
    a1, a2 = (tau - MUK * FN) / J1, (MUK * FN - load) / J2
    t_lock = w10 / (a2 - a1)
    assert [m for m, _, _ in res.history] == ["slip+", "stick"]
    assert res.transitions[0][0] == pytest.approx(t_lock, rel=1e-7)
    w_lock = a2 * t_lock
    stick = res.segments[1].result
    np.testing.assert_allclose(stick["w1"], w_lock + (tau - load) / (J1 + J2)
                               * (stick.t - t_lock), rtol=1e-7)
    slip = res.segments[0].result
    np.testing.assert_allclose(slip["w1"], w10 + a1 * slip.t, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(slip["w2"], a2 * slip.t, rtol=1e-8, atol=1e-8)
    during = res.mode == "stick"
    np.testing.assert_array_equal(res["w1"][during], res["w2"][during])  # one body
    # transmitted torque while stuck, by hand: J2 w' = tau_c - load
    np.testing.assert_allclose(stick["tau_c"], load + J2 * (tau - load) / (J1 + J2))


def test_energy_work_in_minus_dissipated():
    """Stored kinetic energy = work of tau and load - friction losses, with damping."""
    b = 0.2
    res = clutch(b).simulate(np.linspace(0, 2, 2001), "slip+", x0={"w1": 20.0},
                             inputs={"tau": 10.0, "load": 5.0}, params=PARAMS)
    assert {m for m, _, _ in res.history} == {"slip+", "stick"}
    total = 0.0
    for segment in res.segments:
        r = segment.result
        w1, w2 = r["w1"], r["w2"]
        power = 10.0 * w1 - 5.0 * w2 - b * w2**2 - r["tau_c"] * (w1 - w2)
        stored = 0.5 * J1 * w1**2 + 0.5 * J2 * w2**2
        if r.t.size > 2:
            work = cumulative_simpson(power, x=r.t, initial=0.0)
            np.testing.assert_allclose(stored - stored[0], work, atol=1e-5 * stored.max())
            total += work[-1]
    w1, w2 = res["w1"], res["w2"]
    stored = 0.5 * J1 * w1**2 + 0.5 * J2 * w2**2
    assert stored[-1] - stored[0] == pytest.approx(total, rel=1e-6)
    # friction heat only while slipping: mu_k Fn |w1 - w2| > 0 there, 0 in stick
    slipping = res.mode != "stick"
    assert np.all(np.abs(w1 - w2)[~slipping] == 0)


def test_reslip_when_the_torque_ramps_past_the_static_limit():
    tau0, slope, t_ramp, load = 10.0, 20.0, 1.0, 5.0
    res = clutch().simulate(np.linspace(0, 4, 401), "stick",
                            inputs={"tau": f"{tau0} + ramp({slope}, t0={t_ramp})",
                                    "load": load}, params=PARAMS)
    # stuck: tau_c = (J1*load + J2*tau)/(J1 + J2) reaches mu_s*Fn at
    tau_slip = ((J1 + J2) * MUS * FN - J1 * load) / J2
    t_slip = t_ramp + (tau_slip - tau0) / slope
    assert [m for m, _, _ in res.history] == ["stick", "slip+"]
    assert res.transitions[0][0] == pytest.approx(t_slip, rel=1e-6)
    slip = res.segments[1].result
    assert np.all(slip["w1"][1:] > slip["w2"][1:])  # the driven side runs ahead


def test_entering_stick_needs_the_static_limit():
    """A large driving torque when the speeds meet: the plates pass through and slip the
    other way (slip- -> slip+), never sticking."""
    res = clutch().simulate(np.linspace(0, 1, 101), "slip-", x0={"w2": 10.0},
                            inputs={"tau": 60.0}, params=PARAMS)
    assert [m for m, _, _ in res.history] == ["slip-", "slip+"]
    a1, a2 = (60.0 + MUK * FN) / J1, (-MUK * FN) / J2
    assert res.transitions[0][0] == pytest.approx(10.0 / (a1 - a2), rel=1e-7)


def test_result_joins_segments():
    res = clutch().simulate(1.0, "slip+", x0={"w1": 20.0}, inputs={"tau": 10.0, "load": 5.0},
                            params=PARAMS)
    assert isinstance(res, HybridResult)
    assert res.t.size == res.mode.size == res["w1"].size
    assert np.all(np.diff(res.t) >= 0) and res.t[-1] == 1.0
    assert "stick" in str(res)


def test_errors():
    with pytest.raises(bs.ModelError, match="no mode 'coast'"):
        clutch().simulate(1.0, "coast", params=PARAMS)
    with pytest.raises(bs.ModelError, match="unknown parameter"):
        clutch().simulate(1.0, "stick", params=PARAMS | {"mass": 1})
    with pytest.raises(bs.ModelError, match="mu_s"):
        clutch().simulate(1.0, "stick", params={"J1": 1, "J2": 1, "Fn": 1, "mu_k": 1})
    slip = clutch().modes["slip+"].system
    with pytest.raises(bs.ModelError, match="no mode"):
        HybridSystem([HybridMode("a", slip)], [Transition("a", "b", "w1")])
    with pytest.raises(bs.ModelError, match="gets no value"):
        other = bs.EquationModel("der(x) = -x").system()
        HybridSystem([HybridMode("a", slip), HybridMode("b", other)],
                     [Transition("a", "b", "w1")])


def test_no_alternative_holds_is_an_error():
    slip = clutch().modes["slip+"].system
    stick = clutch().modes["stick"].system
    system = HybridSystem([HybridMode("slip+", slip, {"s": 1}), HybridMode("stick", stick)],
                          [Transition("slip+", "stick", "w1 - w2", -1, when="tau_c < -1e9")])
    with pytest.raises(bs.SimulationError, match="no condition holds"):
        system.simulate(1.0, "slip+", x0={"w1": 1.0},
                        params={k: v for k, v in PARAMS.items() if k != "mu_s"})


def test_inconsistent_initial_mode_warns():
    """Stuck with a torque above the static limit: the limit is never crossed."""
    with pytest.warns(UserWarning, match="starts past the guard"):
        clutch().simulate(0.1, "stick", inputs={"tau": 100.0}, params=PARAMS)


G, E, H = 9.81, 0.5, 1.0


def bouncing_ball():
    fall = bs.EquationModel("der(h) = v\nder(v) = -g", params={"g": G}).system()
    return HybridSystem({"flight": fall}, [Transition("flight", "flight", "h", direction=-1,
                                                      reset={"v": "-e*v"}, name="bounce")])


def test_bouncing_ball_impact_times_closed_form():
    """A self-transition with a reset, and a parameter (e) only the transition uses."""
    # the impacts accumulate at t1 + 2 v1/g * e/(1 - e) = 1.35 s (Zeno); stop before
    res = bouncing_ball().simulate(1.3, "flight", x0={"h": H}, params={"e": E})
    t1, v1 = np.sqrt(2 * H / G), np.sqrt(2 * G * H)
    expected = t1 + np.concatenate([[0], np.cumsum([2 * E**k * v1 / G for k in range(1, 5)])])
    times = [t for t, *_ in res.transitions]
    np.testing.assert_allclose(times, expected, rtol=1e-6)
    assert np.nanmin(res["h"]) > -1e-6


def test_zeno_is_stopped():
    with pytest.raises(bs.SimulationError, match="chattering"):
        bouncing_ball().simulate(5.0, "flight", x0={"h": H}, params={"e": E},
                                 max_transitions=10)


def test_modes_from_component_models():
    """The same clutch from library inertias: slipping, a friction torque pair between them;
    stuck, the flanges connected (the engine makes the two one body)."""
    from bondsim.components import ROTATIONAL, Component, ComponentModel
    from bondsim.components.library.rotational import Inertia, Torque

    class Friction(Component):
        parameters = {"s": 1.0, "mu_k": 0.3, "Fn": 100.0}

        def build(self):
            a, b = self.add_port("flange_a", ROTATIONAL), self.add_port("flange_b", ROTATIONAL)
            self.equation(a.tau, "s*mu_k*Fn")  # the connection pushes back on the clutch
            self.equation(b.tau, "-s*mu_k*Fn")

    def bodies(name):
        model = ComponentModel(name, outputs={"tau_c": "J2_flange_a_tau"})
        drive, load, j1, j2 = model.add(Torque("tau"), Torque("load"), Inertia("J1", J=J1),
                                        Inertia("J2", J=J2))
        model.connect(drive.flange, j1.flange_a)
        model.connect(load.flange, j2.flange_b)
        return model, j1, j2

    slip, j1, j2 = bodies("slip")
    clutch_part = slip.add(Friction("clutch", mu_k="mu_k", Fn="Fn"))
    slip.connect(j1.flange_b, clutch_part.flange_a)
    slip.connect(clutch_part.flange_b, j2.flange_a)
    stick, j1, j2 = bodies("stick")
    stick.connect(j1.flange_b, j2.flange_a)
    stick_system = stick.system()
    assert {x.name for x in stick_system.dependent} >= {"J2_w"}
    system = HybridSystem(
        [HybridMode("slip+", slip.system(), {"clutch_s": 1}), HybridMode("stick", stick_system)],
        [Transition("slip+", "stick", "J1_w - J2_w", -1, when="abs(tau_c) <= mu_s*Fn")])
    tau, load, w10 = 10.0, -5.0, 20.0  # Torque drives along phi: a load of -5 brakes
    res = system.simulate(1.0, "slip+", x0={"J1_w": w10}, inputs={"tau": tau, "load": load},
                          params={"mu_k": MUK, "mu_s": MUS, "Fn": FN})
    a1, a2 = (tau - MUK * FN) / J1, (MUK * FN + load) / J2
    assert [m for m, _, _ in res.history] == ["slip+", "stick"]
    assert res.transitions[0][0] == pytest.approx(w10 / (a2 - a1), rel=1e-7)


def test_plot_shades_the_modes():
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    res = clutch().simulate(1.0, "slip+", x0={"w1": 20.0}, inputs={"tau": 10.0, "load": 5.0},
                            params=PARAMS)
    ax = res.plot("w1", "w2")
    labels = ax.get_legend_handles_labels()[1]
    assert labels == ["w1", "w2", "mode slip+", "mode stick"]
    import matplotlib.pyplot as plt
    plt.close(ax.figure)
