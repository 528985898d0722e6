"""Events and piecewise functions on the CasADi route (simulate/casadi_events.py): the same
event times and trajectories as the Python route and as the closed forms."""

import math

import numpy as np
import pytest
import sympy as sp

import bondsim as bs
from bondsim.core.errors import SimulationError

pytest.importorskip("casadi")

x, v = sp.symbols("x v")


def ball():
    """A ball dropped from 1 m: q_h the height, p_m the momentum (examples/bouncing_ball.py)."""
    return bs.BondGraph.from_text("""
        Se:weight -> 1:v     effort = -m*g
        1:v -> I:m
        1:v -> Dq:h
    """).state_equations()


IMPACT = bs.Event("q_h", direction=-1, reset={"p_m": "-0.8*p_m"}, name="impact")
PARAMS = {"m": 0.1, "g": 9.81}


def test_bouncing_ball_impacts_at_the_closed_form_times_on_both_routes():
    """Impacts at sqrt(2h/g) (1 + 2*0.8 + 2*0.8**2 + ...): the first five."""
    first = math.sqrt(2 / 9.81)
    exact = np.cumsum([first] + [2 * first * 0.8**k for k in range(1, 5)])
    fast = ball().simulate(3, x0={"q_h": 1.0}, params=PARAMS, events=[IMPACT],
                           rtol=1e-9, atol=1e-12)
    slow = ball().simulate(3, x0={"q_h": 1.0}, params=PARAMS, events=[IMPACT],
                           rtol=1e-9, atol=1e-12, method="LSODA")
    assert fast.stats["route"] == "casadi" and slow.stats["route"] == "python"
    assert fast.success and len(fast.events) == len(slow.events) >= 5
    np.testing.assert_allclose([e.t for e in fast.events[:5]], exact, atol=1e-7)
    np.testing.assert_allclose([e.t for e in fast.events], [e.t for e in slow.events],
                               atol=1e-7)
    for a, b in zip(fast.events, slow.events):  # the momentum just before each impact
        np.testing.assert_allclose(a.x, b.x, atol=1e-6)
        assert a.event is IMPACT
    np.testing.assert_allclose(fast.t, slow.t, atol=1e-7)  # outputs and impact instants
    np.testing.assert_allclose(fast.x, slow.x, atol=1e-6)


def test_a_terminal_event_stops_the_run_where_the_python_route_does():
    stop = bs.Event("q_h", direction=-1, terminal=True, name="ground")
    fast = ball().simulate(2, x0={"q_h": 1.0}, params=PARAMS, events=[stop])
    slow = ball().simulate(2, x0={"q_h": 1.0}, params=PARAMS, events=[stop], method="CVODE")
    assert fast.stats["route"] == "casadi"
    assert fast.status == slow.status == 1
    assert fast.message.startswith("stopped by event 'ground' at t = 0.4515")
    assert fast.t[-1] == pytest.approx(math.sqrt(2 / 9.81), abs=1e-7)
    assert slow.t[-1] == pytest.approx(fast.t[-1], abs=1e-6)
    assert fast.t.size == slow.t.size and fast.stats["events"] == 1


def test_a_passing_event_is_counted_in_its_direction_only():
    """x' = cos t: x = sin t crosses 0.5 upwards at pi/6 + 2 pi k; the output grid is coarse
    (the detection points are finer than the outputs)."""
    t = sp.Symbol("t")
    system = bs.System([x], [sp.cos(t)])
    up = bs.Event("x - 0.5", direction=1, name="up")
    res = system.simulate(np.linspace(0, 20, 5), events=[up], rtol=1e-10, atol=1e-12)
    assert res.stats["route"] == "casadi" and res.t.size == 5
    exact = [math.pi / 6 + 2 * math.pi * k for k in range(4)]
    np.testing.assert_allclose([e.t for e in res.events], exact, atol=1e-7)
    np.testing.assert_allclose(res["x"], np.sin(res.t), atol=1e-8)


def test_a_callable_event_stays_on_the_casadi_route():
    """A condition given as a Python callable of (t, x) is evaluated on the samples in
    numpy and located by Brent's method: the ground at sqrt(2/g)."""
    stop = bs.Event(lambda t, y: y[1], direction=-1, terminal=True, name="ground")
    res = ball().simulate(2, x0={"q_h": 1.0}, params=PARAMS, events=[stop])
    assert res.stats["route"] == "casadi"
    assert res.status == 1 and res.message.startswith("stopped by event 'ground'")
    assert res.t[-1] == pytest.approx(math.sqrt(2 / 9.81), abs=1e-7)


def test_piecewise_equations_take_the_casadi_route_and_match_the_python_route():
    """A tank draining through a valve sign(h - h2)*sqrt(abs(h - h2)) into a second tank, the
    flow reversing once; and a heaviside source."""
    h1, h2 = sp.symbols("h1 h2")
    flow = sp.sign(h1 - h2) * sp.sqrt(sp.Abs(h1 - h2))
    t = sp.Symbol("t")
    system = bs.System([h1, h2], [-flow + sp.Heaviside(t - 2) * 0.5, flow - 0.1 * h2])
    fast = system.simulate(6, x0={"h1": 2.0}, rtol=1e-9, atol=1e-11)
    slow = system.simulate(6, x0={"h1": 2.0}, rtol=1e-9, atol=1e-11, method="LSODA")
    assert fast.stats["route"] == "casadi" and not fast.events
    np.testing.assert_allclose(fast.x, slow.x, atol=1e-6)


def test_piecewise_branches_translate_to_if_else():
    t = sp.Symbol("t")
    rate = sp.Piecewise((1.0, t < 1), (sp.Min(x, 2.0) * 0 - 1.0, True))
    fast = bs.System([x], [rate]).simulate([0, 0.5, 1.0, 2.0], rtol=1e-10, atol=1e-12)
    assert fast.stats["route"] == "casadi"
    np.testing.assert_allclose(fast["x"], [0, 0.5, 1.0, 0.0], atol=1e-8)


def test_a_sliding_relay_on_the_default_route_gives_the_python_routes_error():
    relay = bs.System([x], [-sp.sign(x)])
    with pytest.raises(SimulationError, match=r"switch x starts a sliding mode at t = 0\.5"):
        relay.simulate(2, x0={"x": 0.5})


def test_air_tanks_gallery_model_runs_on_the_casadi_route():
    """On the CasADi route (its valve's upstream side was a Piecewise, since blended
    smoothly by engineer thermo). Outside checks: the air's mass is conserved, and the
    pressures meet (100 psi and 14.7 psi tanks of equal volume: the flow stops once they
    are equal)."""
    from bondsim.io import load

    model = load("examples/gallery/air_tanks.toml")
    fast = model.simulate(method="auto")
    assert fast.stats["route"] == "casadi" and fast.success
    np.testing.assert_allclose(fast["q_tank1_3"] + fast["q_tank2_3"], 0.0, atol=1e-12)
    assert fast["P1"][0] > 6 * fast["P2"][0]
    assert fast["P1"][-1] == pytest.approx(fast["P2"][-1], rel=1e-6)


def test_a_sweep_of_a_piecewise_model_stays_on_the_casadi_route_in_the_workers():
    """The translation shipped to a worker carries the switches' function."""
    import pickle

    from bondsim.simulate.casadi_route import casadi_model, register

    k, t = sp.symbols("k t")
    system = bs.System([x], [k * sp.sign(t - 0.5)], params={k: 1.0})
    model = pickle.loads(pickle.dumps(casadi_model(system, [])))
    received = pickle.loads(pickle.dumps(system))
    register(received, [], model)
    res = received.simulate(np.linspace(0, 1, 11), params={"k": 2.0}, rtol=1e-10, atol=1e-12)
    assert res.stats["route"] == "casadi"
    np.testing.assert_allclose(res["x"], np.where(res.t < 0.5, -2 * res.t, 2 * res.t - 2),
                               atol=1e-8)


@pytest.mark.parametrize("direction", [1, -1])
def test_a_crossing_and_return_within_one_detection_interval_is_found(direction):
    """x = sin t exceeds 0.99999 for 0.009 s around pi/2 + 2 pi k, well inside one of the
    500 detection intervals (0.04 s): the cubic through the values and rates finds both
    crossings, at asin(0.99999) and pi - asin(0.99999)."""
    t = sp.Symbol("t")
    system = bs.System([x], [sp.cos(t)])
    peak = bs.Event("x - 0.99999", direction=direction, name="peak")
    res = system.simulate(np.linspace(0, 20, 5), events=[peak], rtol=1e-10, atol=1e-12)
    assert res.stats["route"] == "casadi"
    first = math.asin(0.99999) if direction == 1 else math.pi - math.asin(0.99999)
    exact = [first + 2 * math.pi * k for k in range(3)]
    np.testing.assert_allclose([e.t for e in res.events], exact, atol=1e-6)


def ball_times(count, height=1.0):
    """Impacts of a ball dropped from `height` with restitution 0.8 (closed form)."""
    first = math.sqrt(2 * height / 9.81)
    return np.cumsum([first] + [2 * first * 0.8**k for k in range(1, count)])


def test_callable_condition_and_reset_stay_on_the_casadi_route():
    """The condition and the reset as Python callables of (t, x), x = [p_m, q_h]:
    evaluated on the samples in numpy; the impacts at the closed-form times, as with the
    expressions and as on the Python route."""
    states = [s.name for s in ball().states]
    h, p = states.index("q_h"), states.index("p_m")

    def bounce(t, y):
        new = np.array(y, dtype=float)
        new[p] = -0.8 * y[p]
        return new

    impact = bs.Event(lambda t, y: y[h], direction=-1, reset=bounce, name="impact")
    fast = ball().simulate(3, x0={"q_h": 1.0}, params=PARAMS, events=[impact],
                           rtol=1e-9, atol=1e-12)
    slow = ball().simulate(3, x0={"q_h": 1.0}, params=PARAMS, events=[impact],
                           rtol=1e-9, atol=1e-12, method="LSODA")
    assert fast.stats["route"] == "casadi" and len(fast.events) == len(slow.events) >= 5
    np.testing.assert_allclose([e.t for e in fast.events[:5]], ball_times(5), atol=1e-7)
    np.testing.assert_allclose(fast.x, slow.x, atol=1e-6)


def test_a_callable_reset_of_the_wrong_size_is_an_error():
    from bondsim.core.errors import ModelError

    impact = bs.Event("q_h", direction=-1, reset=lambda t, y: [0.0], name="impact")
    with pytest.raises(ModelError, match="reset of event 'impact' returned 1 values for 2"):
        ball().simulate(1, x0={"q_h": 1.0}, params=PARAMS, events=[impact])


def dae_ball():
    """A ball whose height x is read through w, w^3 + w = 2x (w = 1 at x = 1)."""
    w, g = sp.symbols("w g")
    return bs.System([x, v], [v, -g + 0 * x], algebraic=[w], residuals=[w**3 + w - 2 * x],
                     params={g: 9.81})


def test_events_of_a_model_with_algebraic_variables_run_on_idas():
    """Dropped from x = 2, bouncing at w = 1 (x = 1): the impacts of a ball dropped from
    1 m; the residual holds at every output, and IDA on the Python route agrees."""
    bounce = bs.Event("w - 1", direction=-1, reset={"v": "-0.8*v"}, name="bounce")
    fast = dae_ball().simulate(3, x0={"x": 2.0}, events=[bounce], rtol=1e-9, atol=1e-12)
    slow = dae_ball().simulate(3, x0={"x": 2.0}, events=[bounce], rtol=1e-9, atol=1e-12,
                               method="IDA")
    assert fast.stats["route"] == "casadi" and fast.stats["method"] == "IDA"
    assert len(fast.events) == len(slow.events) >= 5
    np.testing.assert_allclose([e.t for e in fast.events[:5]], ball_times(5), atol=1e-7)
    np.testing.assert_allclose(fast["w"] ** 3 + fast["w"], 2 * fast["x"], atol=1e-7)
    np.testing.assert_allclose(fast.x, slow.x, atol=1e-6)


def test_the_rate_of_an_algebraic_condition_comes_from_the_residuals():
    """d/dt (w^2) = 2 w w', w' = 2 x' / (3 w^2 + 1) from w^3 + w = 2x."""
    from bondsim.simulate.casadi_events import EventFunctions
    from bondsim.simulate.casadi_route import casadi_model

    system = dae_ball()
    model = casadi_model(system, [])
    functions = EventFunctions(model, system, [bs.Event("w**2")])
    p = [9.81]
    y = np.array([[1.0, -3.0, 1.0]])  # x = 1, v = -3, w = 1
    values, rates = functions.values_and_rates(np.array([0.0]), y, p)
    assert values[0, 0] == pytest.approx(1.0)
    assert rates[0, 0] == pytest.approx(2 * 1.0 * 2 * -3.0 / 4.0, rel=1e-12)


def test_passing_events_leave_the_solution_as_it_is_without_them():
    """Events that neither stop the run nor reset a state do not restart the
    integration: the states are those of the run without events, to the bit; two
    functions crossing within one detection interval are both found, in time order."""
    t = sp.Symbol("t")
    system = bs.System([x], [sp.cos(t)])
    times = np.linspace(0, 20, 1001)  # holds the 500 detection intervals' ends
    events = [bs.Event("x - 0.5", direction=1, name="a"),
              bs.Event("x - 0.50001", direction=1, name="b"),
              bs.Event("x + 0.5", name="c")]
    res = system.simulate(times, events=events, rtol=1e-10, atol=1e-12)
    plain = system.simulate(times, rtol=1e-10, atol=1e-12)
    assert res.stats["route"] == plain.stats["route"] == "casadi"
    np.testing.assert_array_equal(res.x, plain.x)
    a, b = math.asin(0.5), math.asin(0.50001)
    c = [math.pi + math.asin(0.5), 2 * math.pi - math.asin(0.5)]
    exact = sorted([(a + 2 * math.pi * k, "a") for k in range(4)]
                   + [(b + 2 * math.pi * k, "b") for k in range(4)]
                   + [(c[j] + 2 * math.pi * k, "c") for k in range(3) for j in range(2)])
    assert [e[0] for e in res.events] == [name for _, name in exact]
    np.testing.assert_allclose([e.t for e in res.events], [s for s, _ in exact], atol=1e-8)


def test_a_callable_condition_of_a_model_with_algebraic_variables_reads_them():
    """The callable receives the states, then the algebraic variables, as on the Python
    route: w - 1 read as y[2] stops the drop from x = 2 when x = 1, at sqrt(2/g)."""
    ground = bs.Event(lambda t, y: y[2] - 1, direction=-1, terminal=True, name="ground")
    res = dae_ball().simulate(1, x0={"x": 2.0}, events=[ground], rtol=1e-9, atol=1e-12)
    assert res.stats["route"] == "casadi" and res.status == 1
    assert res.t[-1] == pytest.approx(math.sqrt(2 / 9.81), abs=1e-7)
    assert res["x"][-1] == pytest.approx(1.0, abs=1e-7)


def test_too_many_events_leave_the_casadi_route_for_the_python_routes_error(monkeypatch):
    """A sawtooth (x' = 1, x reset to 0 at 1) resets 10 times in [0, 10.5]: above
    MAX_EVENTS = 5 the Python route takes the run and stops it with its message."""
    from bondsim import config

    monkeypatch.setattr(config, "MAX_EVENTS", 5)
    saw = bs.System([x], [1 + 0 * x])
    tooth = bs.Event("x - 1", direction=1, reset={"x": "0"}, name="tooth")
    with pytest.raises(SimulationError, match="after 5 events"):
        saw.simulate(10.5, events=[tooth])
    monkeypatch.setattr(config, "MAX_EVENTS", 50)
    res = saw.simulate(10.5, events=[tooth])
    assert res.stats["route"] == "casadi"
    np.testing.assert_allclose([e.t for e in res.events], np.arange(1, 11), atol=1e-9)


def test_a_reset_changed_between_runs_is_the_one_applied():
    """The event functions are kept for a run met again; a reset mapping changed in place
    (an Event is frozen, its mapping is not) is translated again."""
    reset = {"p_m": "-0.8*p_m"}
    impact = bs.Event("q_h", direction=-1, reset=reset, name="impact")
    system = ball()
    first = system.simulate(1.3, x0={"q_h": 1.0}, params=PARAMS, events=[impact])
    reset["p_m"] = "-0.5*p_m"  # the impacts accumulate at 3 sqrt(2/g) = 1.35
    second = system.simulate(1.3, x0={"q_h": 1.0}, params=PARAMS, events=[impact])
    drop = math.sqrt(2 / 9.81)
    assert first.events[1].t == pytest.approx(drop * (1 + 2 * 0.8), abs=1e-6)
    assert second.events[1].t == pytest.approx(drop * (1 + 2 * 0.5), abs=1e-6)
