"""Inputs that jump: every route and method against closed forms, and against each other.

Each run ends a stretch 1e-12 of the time short of an input's jump (no step's corrector,
error estimate or last stage then evaluates the next piece) and restarts on the new piece.
A sample at the jump's instant is on the new piece: the states there (continuous), the input
as its signal gives it at that instant (signals are continuous from the right), the
algebraic variables and outputs consistent with both.
"""

import numpy as np
import pytest
import sympy as sp

import bondsim as bs
from bondsim.signals import impulse, step

pytest.importorskip("casadi")
pytest.importorskip("sksundae")

x, u, y = sp.symbols("x u y")
q, p, i, w = sp.symbols("q p i w")
TAU = 0.5
R, L, C = 1.0, 1.0, 0.25  # alpha = 1/2, omega_0 = 2
ALPHA = R / (2 * L)
OMEGA = np.sqrt(1 / (L * C) - ALPHA**2)
T = np.linspace(0.0, 3.0, 121)  # holds every jump instant below (0.5, 1, 1.25, 2)

SIGNALS = {  # name -> (signal, [(jump time, step height), ...])
    "pulse": (impulse(1.0, t0=1.0, width=1.0), [(1.0, 1.0), (2.0, -1.0)]),
    "step": (step(1.0, t0=1.0), [(1.0, 1.0)]),
    "piecewise": (step(1.0, t0=0.5) + step(-1.5, t0=1.25) + step(2.0, t0=2.0),
                  [(0.5, 1.0), (1.25, -1.5), (2.0, 2.0)]),
}
METHODS = ["auto", "BDF", "LSODA", "RK45", "CVODE", "IDA"]
NO_EVENT = [bs.Event("x - 10", name="never")]


def _superposed(response, jumps, t):
    """The response to steps of the given heights at the given times."""
    total = np.zeros((len(response(np.zeros(1))), t.size))
    for t0, height in jumps:
        s = t - t0
        on = s >= 0
        total[:, on] += height * np.asarray(response(s[on]))
    return total


def _lag(s):
    """x' = (u - x)/tau, unit step: x and the output y = u - x."""
    return [1 - np.exp(-s / TAU), np.exp(-s / TAU)]


def _rlc(s):
    """Series RLC from rest, unit step of the source: charge, current, inductor voltage."""
    decay = np.exp(-ALPHA * s)
    return [C * (1 - decay * (np.cos(OMEGA * s) + ALPHA / OMEGA * np.sin(OMEGA * s))),
            decay * np.sin(OMEGA * s) / (L * OMEGA),
            decay * (np.cos(OMEGA * s) - ALPHA / OMEGA * np.sin(OMEGA * s))]


LAG = bs.System([x], [(u - x) / TAU], inputs=[u], outputs=[y], g=[u - x])
# the RLC as a DAE: the current and the inductor's voltage are algebraic (w jumps with u)
RLC = bs.System([q, p], [i, w], inputs=[u], algebraic=[i, w],
                residuals=[p - L * i, w - (u - R * i - q / C)])


def _run(system, signal, method, events=None, rtol=1e-8):
    x0 = {s.name: 0.0 for s in system.states}
    return system.simulate(T, x0=x0, inputs={"u": signal}, method=method, rtol=rtol,
                           atol=rtol * 1e-3, events=events)


@pytest.mark.parametrize("events", [None, NO_EVENT], ids=["plain", "events"])
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", list(SIGNALS))
def test_a_first_order_lag_follows_its_closed_form_across_jumps(name, method, events):
    """tau x' = u - x from rest; at rtol 1e-8 the error stays near the tolerance on every
    route, and the sample at a jump's instant holds the new piece of u and y = u - x."""
    signal, jumps = SIGNALS[name]
    res = _run(LAG, signal, method, events)
    assert res.stats.route == ("casadi" if method == "auto" else "python")
    np.testing.assert_array_equal(res.t, T)
    exact = _superposed(_lag, jumps, T)
    np.testing.assert_allclose(res["x"], exact[0], rtol=0, atol=1e-7)  # 6.5e-8 at most
    np.testing.assert_allclose(res["y"], exact[1], rtol=0, atol=1e-7)
    for t0, _ in jumps:  # the jump's instant: on the new piece
        k = int(np.flatnonzero(T == t0)[0])
        assert res["u"][k] == signal(t0) != signal(T[k - 1])
        assert res["y"][k] == pytest.approx(signal(t0) - res["x"][k], abs=1e-12)


@pytest.mark.parametrize("method", ["BDF", "CVODE", "RK45"])
def test_the_python_route_ends_a_stretch_short_of_a_jump(method):
    """Two lags in series under a unit pulse on [1, 2) at rtol 1e-6: stretches that ran up to
    the jump let the last step see the pulse off (BDF 1.7e-6, RK45 5.3e-6, CVODE 6.8e-6 of
    error); short of the jump the error stays at the tolerance's size."""
    x1, x2 = sp.symbols("x1 x2")
    system = bs.System([x1, x2], [u - x1, x1 - x2], inputs=[u])
    t = np.linspace(0, 3, 301)
    res = system.simulate(t, x0={"x1": 0, "x2": 0}, inputs={"u": "impulse(1, t0=1, width=1)"},
                          rtol=1e-6, atol=1e-9, method=method)

    def response(s):
        return [1 - np.exp(-s), 1 - np.exp(-s) - s * np.exp(-s)]

    exact = _superposed(response, [(1.0, 1.0), (2.0, -1.0)], t)
    error = max(np.max(np.abs(res["x1"] - exact[0])), np.max(np.abs(res["x2"] - exact[1])))
    assert error < {"BDF": 1.2e-6, "CVODE": 3e-6, "RK45": 1e-6}[method]  # 0.9, 2.1, 0.12e-6


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", list(SIGNALS))
def test_an_rlc_dae_follows_its_closed_form_across_jumps(name, method):
    """Series RLC with the current and the inductor voltage algebraic: IDAS (the CasADi route),
    IDA, and the ODE methods with Newton on the residuals; the inductor voltage jumps with the
    source, and at a jump's instant it is on the new piece on every route."""
    signal, jumps = SIGNALS[name]
    res = _run(RLC, signal, method)
    assert res.stats.route == ("casadi" if method == "auto" else "python")
    exact = _superposed(_rlc, jumps, T)
    np.testing.assert_allclose(res["q"], exact[0], rtol=0, atol=5e-8)  # 2.0e-8 at most
    np.testing.assert_allclose(res["i"], exact[1], rtol=0, atol=1e-7)  # 4.4e-8
    np.testing.assert_allclose(res["w"], exact[2], rtol=0, atol=2e-7)  # 9.3e-8
    for t0, _ in jumps:
        k = int(np.flatnonzero(T == t0)[0])
        assert res["u"][k] == signal(t0)
        # the new piece's value (IDA and IDAS gave the old one: an error of the jump's height)
        assert res["w"][k] == pytest.approx(exact[2][k], abs=2e-7)


@pytest.mark.parametrize("system", [LAG, RLC], ids=["lag", "rlc"])
def test_the_routes_agree_with_each_other_across_jumps(system):
    """Every method against the CasADi route on the piecewise input, at the output times and
    at the jumps' instants, within the tolerance's size."""
    signal, _ = SIGNALS["piecewise"]
    fast = _run(system, signal, "auto")
    assert fast.stats.route == "casadi"
    methods = ["BDF", "LSODA", "RK45", "CVODE", "IDA"]
    for method in methods:
        res = _run(system, signal, method)
        for name in [s.name for s in (*system.states, *system.algebraic, *system.outputs)]:
            np.testing.assert_allclose(res[name], fast[name], rtol=0, atol=3e-7,
                                       err_msg=f"{method}: {name}")


def _nonlinear_loop():
    return bs.BondGraph.from_text("""
    Se:E -> 1:a
    1:a -> R:R1   effort = R1*f + k3*f^3
    1:a -> 0:b
    0:b -> R:R2
    0:b -> 1:c
    1:c -> R:R3
    1:c -> C:C
    """).state_equations()


@pytest.mark.parametrize("source", ["1", "impulse(1, t0=0.5, width=1)"], ids=["constant",
                                                                              "pulse"])
def test_a_strongly_nonlinear_loop_stays_on_the_casadi_route(source):
    """The cubic loop whose start CasADi's IDAS could not make consistent (IDACalcIC failed and
    the run fell back to the Python route): IDAS now starts, and restarts after the pulse's
    jumps, from Newton's root; it matches the Python route and a reference that solves the
    loop by bisection at every evaluation."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    from bondsim.signals import parse_signal

    system = _nonlinear_loop()
    R1, k3, R2, R3, Cv = 1.0, 2.0, 2.0, 0.5, 1.0
    params = {"R1": R1, "k3": k3, "R2": R2, "R3": R3, "C": Cv}
    t = np.linspace(0, 2, 41)
    runs = {method: system.simulate(t, x0={"q_C": 0.0}, inputs={"E": source}, params=params,
                                    method=method, rtol=1e-9, atol=1e-12)
            for method in ("auto", "IDA")}
    assert runs["auto"].stats.route == "casadi"
    E = parse_signal(source)

    def effort(source_now, charge):  # the 0-junction's effort solves the loop
        def residual(e):
            f = (e - charge / Cv) / R3 + e / R2
            return R1 * f + k3 * f**3 + e - source_now
        return brentq(residual, -10, 10, xtol=1e-14)

    edges = [0.0, *[b for b in E.breakpoints if 0 < b < 2], 2.0]
    charge, reference = [0.0], []
    for a, b in zip(edges[:-1], edges[1:]):  # the source is constant on each stretch
        inside = t[(t >= a) & (t < b)] if b < 2 else t[t >= a]
        level = E(a)

        def rate(_, state, level=level):
            return [(effort(level, state[0]) - state[0] / Cv) / R3]

        sol = solve_ivp(rate, (a, b), charge, method="LSODA", dense_output=True, rtol=1e-11,
                        atol=1e-14)
        reference.extend(sol.sol(inside)[0])
        charge = sol.y[:, -1]
    reference = np.array(reference)
    e_reference = np.array([effort(E(tk), qk) for tk, qk in zip(t, reference)])
    for res in runs.values():
        np.testing.assert_allclose(res["q_C"], reference, rtol=0, atol=1e-8)
        np.testing.assert_allclose(res.z[0], e_reference, rtol=0, atol=1e-8)
    np.testing.assert_allclose(runs["auto"]["q_C"], runs["IDA"]["q_C"], rtol=0, atol=1e-8)


@pytest.mark.parametrize("method", METHODS)
def test_a_jump_off_the_output_grid_adds_no_sample(method):
    """Output times that miss the jump are exactly the times asked for (CVODE and IDA used to
    add the jump's instant, the end of their stretch, to the result)."""
    t = np.linspace(0.0, 3.0, 8)
    res = LAG.simulate(t, x0={"x": 0.0}, inputs={"u": step(1.0, t0=1.0)}, method=method,
                       rtol=1e-8, atol=1e-11)
    np.testing.assert_array_equal(res.t, t)
    np.testing.assert_allclose(res["x"], _superposed(_lag, [(1.0, 1.0)], t)[0], atol=1e-7)
