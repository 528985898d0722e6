"""Exact switching: the jumps of piecewise functions (heaviside, sign, abs, min, max, floor,
ceiling) are located as internal events and the solver restarts there (issue 13)."""

import math

import numpy as np
import pytest
import sympy as sp

import bondsim as bs
from bondsim.core.errors import SimulationError

x = sp.Symbol("x")


def rc_switch():
    """Se, R and C on a 1-junction, the effort -2 when q_C < 1 and 1.5 beyond."""
    return bs.BondGraph.from_text("""
        MSe:E -> 1:a      effort = -2 + 3.5*heaviside(q_C - 1)
        1:a -> R:R
        1:a -> C:C
    """).state_equations()


def closed_form(t):
    """dq/dt = (E - q/C)/R, R = 1, C = 1/2, q(0) = 3: q falls toward 0.75 under E = 1.5
    until it crosses 1 at t1 = ln 3, then toward -1 under E = -2."""
    t1 = math.log(3)
    return np.where(t < t1, 0.75 + 2.25 * np.exp(-2 * t), -1 + 2 * np.exp(-2 * (t - t1)))


@pytest.mark.parametrize("method", ["LSODA", "BDF", "RK45", "CVODE", "Radau", "DOP853", "IDA"])
def test_the_switching_source_matches_the_closed_form_to_1e_8(method):
    run = rc_switch().simulate(3, x0={"q_C": 3}, params={"R": 1, "C": 0.5}, method=method,
                               rtol=1e-11, atol=1e-13)
    assert run.success and run.t.size == 1001  # the restart adds no output time
    np.testing.assert_allclose(run["q_C"], closed_form(run.t), atol=1e-8)
    assert not run.events  # internal: not the user's events


def test_a_switch_on_an_output_time_is_sampled_once():
    t1 = math.log(3)
    times = np.array([0.0, 0.5, t1, 2.0])
    # the located crossing is a few ulps from ln 3: put the grid time on it
    run = rc_switch().simulate(times, x0={"q_C": 3}, params={"R": 1, "C": 0.5},
                               rtol=1e-11, atol=1e-13)
    assert run.t.size == 4
    np.testing.assert_allclose(run["q_C"], closed_form(times), atol=1e-8)


def test_min_max_abs_floor_switch_exactly():
    """dx/dt = max(1 - x, 0.25) + floor(t) with abs in the output: x(t) from the pieces."""
    t = bs.t if hasattr(bs, "t") else sp.Symbol("t")
    system = bs.System([x], [sp.Max(1 - x, sp.Rational(1, 4)) + sp.floor(t)])
    run = system.simulate([0, 0.5, 1.0, 1.5, 2.0], x0={"x": 0}, rtol=1e-11, atol=1e-13)
    # 0 <= t <= 1: floor 0; x' = 1 - x while x < 3/4: x = 1 - exp(-t) reaches 3/4 at ln 4
    # > 1, so on [0, 1] x = 1 - exp(-t); on [1, 2] floor = 1 and x' = 2 - x while 1-x>1/4
    x1 = 1 - math.exp(-1)
    # x' = 2 - x from x1: x = 2 - (2 - x1) exp(-(t-1))
    expected = [0, 1 - math.exp(-0.5), x1, 2 - (2 - x1) * math.exp(-0.5),
                2 - (2 - x1) * math.exp(-1)]
    # max(1 - x, 1/4) switches at x = 3/4 (during [1, 2]): x' = 1/4 + 1 from there
    t_star = 1 + math.log((2 - x1) / (2 - 0.75))
    expected[3:] = [0.75 + 1.25 * (tk - t_star) if tk > t_star else e
                    for tk, e in zip([1.5, 2.0], expected[3:])]
    np.testing.assert_allclose(run["x"], expected, atol=1e-8)


@pytest.mark.parametrize("method", ["LSODA", "RK45", "BDF", "Radau", "IDA"])
def test_a_relay_in_a_sliding_mode_stops_with_a_clear_error(method):
    """dx/dt = -sign(x) from 0.5 reaches 0 at t = 0.5 and would chatter around it for
    ever: the first crossing is seen to slide (the motion turns straight back)."""
    relay = bs.System([x], [-sp.sign(x)])
    with pytest.raises(SimulationError, match=r"switch x starts a sliding mode at t = 0\.5"):
        relay.simulate(2, x0={"x": 0.5}, method=method)
    res = relay.simulate(2, x0={"x": 0.5}, method=method, partial=True)
    assert not res.success and res.t[-1] <= 0.5 + 1e-9
    np.testing.assert_allclose(res["x"], 0.5 - res.t, atol=1e-8)


def test_a_relay_on_cvode_is_bounded_by_max_steps():
    """CVODE's implicit steps approach the switch without crossing it: the run ends at its
    step budget with a SimulationError naming the time (not a hang)."""
    relay = bs.System([x], [-sp.sign(x)])
    with pytest.raises(SimulationError, match=r"stopped at t = 0\.5.*max_steps = 2000"):
        relay.simulate(2, x0={"x": 0.5}, method="CVODE", max_steps=2000)


def test_a_bouncing_relay_switches_every_time():
    """dx/dt = v, dv/dt = -sign(x): a nonlinear oscillator whose switch is crossed
    transversally (no sliding); from x = 1, v = 0 it returns to x = 1 at t = 4*sqrt(2)."""
    v = sp.Symbol("v")
    system = bs.System([x, v], [v, -sp.sign(x)])
    period = 4 * math.sqrt(2)
    run = system.simulate([0, period / 4, period / 2, period], x0={"x": 1, "v": 0},
                          rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(run["x"], [1, 0, -1, 1], atol=1e-8)
    np.testing.assert_allclose(run["v"], [0, -math.sqrt(2), 0, 0], atol=1e-8)
