"""A run that goes past an accumulation of events (Zeno behaviour) is not a success."""

import numpy as np
import pytest
import sympy as sp

import bondsim as bs
from bondsim.simulate.events import EventRecord, accumulation

h, v, g = sp.symbols("h v g")
G, H0, E = 9.81, 1.0, 0.8
# the bounces' spacings shrink by E: they accumulate at sqrt(2 H0/G) (1 + E)/(1 - E)
LIMIT = np.sqrt(2 * H0 / G) * (1 + E) / (1 - E)


def ball():
    return bs.System([h, v], [v, -g], params={g: G})


def impact():
    return bs.Event("h", direction=-1, reset={"v": f"-{E}*v"}, name="impact")


@pytest.mark.parametrize("method", [None, "LSODA", "CVODE", "BDF"])
def test_a_run_past_the_accumulation_raises_with_the_limit(method):
    with pytest.raises(bs.SimulationError, match="event 'impact' accumulates at t = ") as err:
        ball().simulate(np.linspace(0, 10, 101), x0={"h": H0}, events=[impact()],
                        method=method)
    limit = float(str(err.value).split("t = ")[1].split(" ")[0])
    assert limit == pytest.approx(LIMIT, abs=2e-3)


@pytest.mark.parametrize("method", [None, "LSODA"])
def test_partial_keeps_the_run_up_to_the_last_occurrence(method):
    res = ball().simulate(np.linspace(0, 10, 101), x0={"h": H0}, events=[impact()],
                          method=method, partial=True)
    assert not res.success and "Zeno" in res.message
    assert res.t[-1] <= LIMIT + 1e-3 and res.t[-1] == res.events[-1][1]
    assert res["h"].min() > -1e-6  # without the guard the ball ends 173 m below the floor


def test_a_run_that_ends_before_the_limit_is_untouched():
    res = ball().simulate(np.linspace(0, 3.5, 36), x0={"h": H0}, events=[impact()])
    assert res.success and len(res.events) == 9  # impacts before t = 3.5, closed form
    first = np.sqrt(2 * H0 / G)
    expected = first + 2 * first * np.cumsum(E ** np.arange(1, 9))
    np.testing.assert_allclose([r[1] for r in res.events][1:], expected, atol=1e-5)


def test_evenly_spaced_occurrences_are_not_an_accumulation():
    x, w = sp.symbols("x w")
    oscillator = bs.System([x, w], [w, -x])
    res = oscillator.simulate(np.linspace(0, 100, 201), x0={"x": 1.0},
                              events=[bs.Event("x", name="zero")])
    assert res.success and len(res.events) == 32  # every pi, from pi/2


def test_the_rule_on_records_alone():
    bounce = bs.Event("h", direction=-1)
    times = np.cumsum(0.5 ** np.arange(20))  # limit 2
    records = [EventRecord(bounce, t, np.zeros(2)) for t in times]
    assert accumulation(records, 1.99) is None
    assert accumulation(records[:11], 10.0) is None  # too few occurrences to judge
    last, message = accumulation(records, 10.0)
    assert last == times[-1] and "at t = 2 " in message
    growing = [EventRecord(bounce, t, np.zeros(2)) for t in np.cumsum(1.01 ** np.arange(20))]
    assert accumulation(growing, 100.0) is None
