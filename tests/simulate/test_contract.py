"""The solver contract and the one time-response type (issues 12 and 13).

Each defect gets its minimal reproduction: a blow-up reported at the time it happens, a
bounded step count, counted steps and rejections for every method, one time rule for
`simulate` and the exact LTI responses, no NaN reported as success, values resolved once.
"""

import re
import sys

import numpy as np
import pytest
import sympy

import bondsim as bs
from bondsim import System, config
from bondsim.analysis import Response, step_response
from bondsim.core.errors import MissingDependency, ModelError, SimulationError
from bondsim.simulate.events import Event, EventRecord
from bondsim.simulate.hybrid import HybridResult, HybridSystem, Transition
from bondsim.simulate.options import METHODS, SCIPY_METHODS, SolverOptions
from bondsim.simulate.response import SolverStats, TimeResponse, time_grid
from bondsim.simulate.result import SimResult
from bondsim.simulate.run import simulate
from bondsim.simulate.solvers import Integrator, integrator
from bondsim.simulate.values import RunValues

x, k, F = sympy.symbols("x k F")
ODE_METHODS = [m for m in METHODS if m != "IDA"]


def decay():
    return System([x], [-k * x])


# --- failures name the time the solver reached ----------------------------------------------

@pytest.mark.parametrize("method", METHODS)
def test_blow_up_names_the_time_reached(method):
    """dx/dt = x**2, x(0) = 1 is 1/(1 - t): it blows up at t = 1, not "after t = 0"."""
    with pytest.raises(SimulationError, match=r"t = 0\.99\d*|t = 1\b") as info:
        simulate(System([x], [x**2]), 2, x0={"x": 1.0}, method=method)
    reached = float(re.findall(r"t = (\d[\d.e+-]*)", str(info.value))[-1].rstrip(".e+-"))
    assert 0.99 < reached <= 1.0


def test_partial_result_of_a_blow_up():
    res = simulate(System([x], [x**2]), 2, x0={"x": 1.0}, partial=True)
    assert not res.success and res.status == -1
    assert "dx/dt = x**2: x**2 overflows" in res.message
    assert np.all(np.isfinite(res.x)) and 0.99 < res.t[-1] < 1.0
    early = res.t < 0.9
    np.testing.assert_allclose(res["x"][early], 1 / (1 - res.t[early]), rtol=1e-3)


def test_max_steps_exhaustion_is_a_simulation_error():
    with pytest.raises(SimulationError, match=r"stopped at t = [\d.]+: max_steps = 50"):
        simulate(decay(), 1e4, x0={"x": 1.0}, params={"k": 1}, max_steps=50)
    res = simulate(decay(), 1e4, x0={"x": 1.0}, params={"k": 1}, max_steps=50, partial=True)
    assert not res.success and res.stats["steps"] == 50 and res.t[-1] < 1e4


def test_division_by_zero_in_the_equations_is_not_a_success():
    """dx/dt = -1/(2x), x(0) = 1 is sqrt(1 - t): the rate is infinite at t = 1."""
    with pytest.raises(SimulationError, match=r"t = (0\.9\d*|1)\b"):
        simulate(System([x], [-1 / (2 * x)]), 2, x0={"x": 1.0}, method="RK45")


def test_output_dividing_by_zero_is_not_a_success():
    system = System([x], [sympy.Integer(1)], outputs=["y"], g=[1 / x])
    with pytest.raises(SimulationError, match="y = 1/x: the divisor x is zero at t = 0"):
        simulate(system, [0.0, 0.5, 1.0], x0={"x": 0.0})
    res = simulate(system, [0.0, 0.5, 1.0], x0={"x": 0.0}, partial=True)
    assert not res.success and "t = 0" in res.message
    np.testing.assert_allclose(res["y"][1:], [2.0, 1.0])


@pytest.mark.parametrize("value", [float("nan"), float("inf"), 1 + 2j])
def test_parameter_values_that_are_not_finite_reals_are_refused(value):
    with pytest.raises(ModelError, match="parameter k"):
        simulate(decay(), 1, x0={"x": 1.0}, params={"k": value})


def test_unknown_names_are_refused_with_the_known_ones():
    with pytest.raises(ModelError, match="unknown parameter 'q'; known parameters: k"):
        simulate(decay(), 1, params={"q": 1, "k": 1})
    with pytest.raises(ModelError, match="unknown state 'y'; known states: x"):
        simulate(decay(), 1, x0={"y": 1}, params={"k": 1})
    with pytest.raises(ModelError, match="unknown input"):
        simulate(decay(), 1, inputs={"F": 1}, params={"k": 1})


# --- statistics --------------------------------------------------------------------------

@pytest.mark.parametrize("method", ODE_METHODS)
def test_every_method_counts_steps_and_rejections(method):
    res = simulate(decay(), 2, x0={"x": 1.0}, params={"k": 3}, method=method)
    stats = res.stats
    assert stats["method"] == method
    assert stats["steps"] > 0 and stats["nfev"] >= stats["steps"]
    assert stats["rejected"] is not None and stats["rejected"] >= 0
    np.testing.assert_allclose(res["x"], np.exp(-3 * res.t), atol=2e-5)


def test_ida_counts_steps_and_rejections_of_a_dae():
    z = sympy.Symbol("z")
    dae = System([x], [-z], algebraic=[z], residuals=[z - 2 * x])
    res = simulate(dae, 1, x0={"x": 1.0}, z0={"z": 2.0}, method="IDA", rtol=1e-8)
    assert res.stats["steps"] > 0 and res.stats["rejected"] is not None
    assert res.stats["njev"] > 0 and res.stats["nlu"] is None  # scikit-sundae hides LU counts
    np.testing.assert_allclose(res["x"], np.exp(-2 * res.t), rtol=1e-5)
    np.testing.assert_allclose(res["z"], 2 * np.exp(-2 * res.t), rtol=1e-5)


@pytest.mark.parametrize("method, stages", [("RK45", 6), ("RK23", 3)])
def test_explicit_rk_rejections_account_for_every_evaluation(method, stages):
    """A jump the solver is not told about forces rejected steps; each attempt costs one
    evaluation per stage, plus two to start (f0 and the initial-step probe)."""
    def jump(t):
        return 0.0 if t < 1.234 else 50.0

    system = System([x], [-x + F], inputs=[F])
    res = simulate(system, [0.0, 3.0], inputs={"F": jump}, method=method)
    stats = res.stats
    assert stats["rejected"] > 0
    assert stats["nfev"] == stages * (stats["steps"] + stats["rejected"]) + 2


def test_stats_behave_like_a_mapping_and_add():
    a = SolverStats("BDF", nfev=10, njev=1, nlu=2, steps=5, rejected=1, events=0)
    b = SolverStats("BDF", nfev=4, njev=0, nlu=None, steps=2, rejected=0, events=1)
    total = a + b
    assert total["nfev"] == 14 and total["nlu"] is None and total["events"] == 1
    assert dict(a)["steps"] == 5 and a.get("nope") is None


# --- options -----------------------------------------------------------------------------

def test_options_and_keywords_are_one_set_of_settings():
    a = simulate(decay(), 1, x0={"x": 1.0}, params={"k": 1},
                 options=SolverOptions(method="BDF", rtol=1e-9, atol=1e-12))
    b = simulate(decay(), 1, x0={"x": 1.0}, params={"k": 1}, method="BDF", rtol=1e-9,
                 atol=1e-12)
    np.testing.assert_array_equal(a.x, b.x)
    assert a.stats["method"] == "BDF"
    with pytest.raises(TypeError, match="not both"):
        simulate(decay(), 1, params={"k": 1}, options=SolverOptions(), rtol=1e-8)
    with pytest.raises(ModelError, match="unknown method"):
        simulate(decay(), 1, params={"k": 1}, method="Euler")


def test_every_method_has_an_adapter_behind_one_protocol():
    for method in METHODS:
        adapter = integrator(method)
        assert isinstance(adapter, Integrator) and adapter.method == method
    assert set(SCIPY_METHODS) < set(METHODS)


# --- one time rule -----------------------------------------------------------------------

def test_a_number_means_the_default_grid_and_an_array_exactly_those_times():
    res = simulate(decay(), 5, x0={"x": 1.0}, params={"k": 1})
    np.testing.assert_array_equal(res.t, np.linspace(0, 5, config.GRID_POINTS))
    two = simulate(decay(), [0, 5], x0={"x": 1.0}, params={"k": 1})
    np.testing.assert_array_equal(two.t, [0.0, 5.0])
    np.testing.assert_allclose(two["x"][-1], np.exp(-5), rtol=1e-4)


def test_simulate_and_step_response_agree_on_the_grid():
    system = System([x], [-k * x + F], inputs=[F], outputs=["y"], g=[x])
    res = simulate(system, 5, inputs={"F": 1.0}, params={"k": 2}, rtol=1e-10, atol=1e-12)
    t, y = step_response(system.linearize(), 5, params={"k": 2})
    np.testing.assert_array_equal(res.t, t)
    exact = (1 - np.exp(-2 * t)) / 2
    np.testing.assert_allclose(y, exact, atol=1e-12)
    np.testing.assert_allclose(res["y"], exact, atol=1e-8)


@pytest.mark.parametrize("t, error", [(0, ModelError), (-1, ModelError),
                                      (float("nan"), ModelError), ([0, 1, 1], ModelError),
                                      ([0, np.inf], ModelError), ("5", TypeError),
                                      (True, TypeError)])
def test_bad_time_arguments(t, error):
    with pytest.raises(error):
        simulate(decay(), t, params={"k": 1})


def test_output_size_is_refused_before_allocating(monkeypatch):
    monkeypatch.setattr(config, "MAX_OUTPUT_POINTS", 1000)
    with pytest.raises(ModelError, match=r"1001 output times x 1 signals = 1001 values"):
        simulate(decay(), 1, params={"k": 1})
    with pytest.raises(ModelError, match="MAX_OUTPUT_POINTS"):
        time_grid(1.0, points=10**12)


# --- one result type ---------------------------------------------------------------------

def test_results_share_one_base():
    res = simulate(System([x], [-k * x + F], inputs=[F], outputs=["y"], g=[2 * x]), 1,
                   x0={"x": 1.0}, inputs={"F": 0.5}, params={"k": 1})
    assert isinstance(res, SimResult) and isinstance(res, TimeResponse) and res.success
    assert list(res.states) == ["x"] and list(res.inputs) == ["F"]
    np.testing.assert_array_equal(res.outputs["y"], 2 * res["x"])
    t, y = res
    assert t is res.t and y is res.y
    frame = res.to_dataframe()
    assert list(frame.columns) == ["x", "F", "y"] and frame.index.name == "t"
    with pytest.raises(AttributeError):
        res.t = None
    lin = step_response(bs.LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), 2)
    assert isinstance(lin, Response) and isinstance(lin, TimeResponse)
    assert lin.success and lin.stats["method"] == "expm"
    np.testing.assert_array_equal(lin.outputs["y0"], lin.y)
    assert list(lin.to_dataframe().columns) == ["y0", "x0", "u0"]


def test_to_dataframe_without_pandas_names_the_package(monkeypatch):
    res = simulate(decay(), [0, 1], x0={"x": 1.0}, params={"k": 1})
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(MissingDependency, match="pandas"):
        res.to_dataframe()


def test_hybrid_results_are_time_responses_and_identify_guards_by_object():
    tank = bs.EquationModel("der(h) = 1").system()
    # a transition named like the old internal event labels must not confuse the run
    res = HybridSystem({"fill": tank}, [Transition("fill", "fill", "h - 1", 1,
                                                   reset={"h": 0}, name="#7")]).simulate(
        2.5, "fill")
    assert isinstance(res, HybridResult) and isinstance(res, TimeResponse) and res.success
    assert [round(s[0], 6) for s in res.transitions] == [1.0, 2.0]
    assert res.transitions[0][1] == "#7"
    assert list(res.states) == ["h"] and res.stats["steps"] > 0
    assert res.to_dataframe().shape == (res.t.size, 1)


def test_events_are_recorded_with_the_event_object():
    g = sympy.Symbol("g")
    fall = System([x, F], [F, -g])  # height x, velocity F
    bounce = Event("x", direction=-1, reset={"F": "-0.5*F"}, name="impact")
    res = simulate(fall, 1.0, x0={"x": 1.0}, params={"g": 9.81}, events=[bounce])
    record = res.events[0]
    assert isinstance(record, EventRecord) and record.event is bounce
    name, te, state = record
    assert name == "impact" and te == pytest.approx(np.sqrt(2 / 9.81), rel=1e-6)


def test_max_events_comes_from_config(monkeypatch):
    monkeypatch.setattr(config, "MAX_EVENTS", 3)
    g = sympy.Symbol("g")
    fall = System([x, F], [F, -g])
    bounce = Event("x", direction=-1, reset={"F": "-0.9*F"})
    with pytest.raises(SimulationError, match=r"stopped at t = [\d.]+ after 3 events"):
        simulate(fall, 10.0, x0={"x": 1.0}, params={"g": 9.81}, events=[bounce])
    res = simulate(fall, 10.0, x0={"x": 1.0}, params={"g": 9.81}, events=bounce,
                   partial=True)
    assert not res.success and len(res.events) == 3 and res.t[-1] < 10.0


# --- values resolved once ----------------------------------------------------------------

def test_run_values_resolve_names_and_symbols_once():
    system = System([x], [-k * x + F], inputs=[F])
    values = RunValues.resolve(system, params={k: 3}, x0=[2.0], inputs={"F": "step(1, t0=1)"})
    assert values.params == (3.0,) and values.x0.tolist() == [2.0]
    assert values.u(0.5) == [0.0] and values.u(1.5) == [1.0] and values.breakpoints == (1.0,)
    with pytest.raises(AttributeError):
        values.params = (1.0,)
    with pytest.raises(TypeError, match="params must be a mapping"):
        RunValues.resolve(system, params=[1.0])


@pytest.mark.parametrize("method", ["CVODE", "IDA"])
def test_sundials_counts_from_the_solver_loop_equal_the_stepped_counts(method):
    """The fast path reads steps and rejections off the evaluation times; stepping one
    internal step at a time counts them directly. A jump the solver is not told about
    forces rejections."""
    from bondsim.simulate.compiled import compile_system
    from bondsim.simulate.solvers import Problem, SundialsIntegrator

    system = System([x], [-x + F], inputs=[F])
    problem = Problem(compile_system(system), lambda t: [0.0 if t < 1.234 else 50.0], [])
    runs = [SundialsIntegrator(method, one_step=one).integrate(
        problem, 0.0, 3.0, np.array([1.0]), np.linspace(0, 3, 301)[1:], SolverOptions(),
        10**6) for one in (False, True)]
    fast, stepped = runs
    assert fast.rejected > 0
    assert (fast.steps, fast.rejected, fast.nfev) == (stepped.steps, stepped.rejected,
                                                     stepped.nfev)
    np.testing.assert_array_equal(fast.t, stepped.t)
    np.testing.assert_allclose(fast.y, stepped.y, rtol=1e-12)


def test_sweeps_and_hybrid_runs_take_the_same_solver_options():
    table = bs.sweep(decay(), {"k": [1.0, 2.0]}, 1.0, {"x_end": "final(x)"}, x0={"x": 1.0},
                     options=SolverOptions(method="Radau", rtol=1e-10, atol=1e-12),
                     processes=1)
    np.testing.assert_allclose(table["x_end"], np.exp([-1.0, -2.0]), rtol=1e-8)
    with pytest.raises(TypeError, match="not both"):
        bs.sweep(decay(), {"k": [1.0]}, 1.0, options=SolverOptions(), rtol=1e-8,
                 processes=1)
    tank = bs.EquationModel("der(h) = 1").system()
    hybrid = HybridSystem({"fill": tank}, [Transition("fill", "fill", "h - 1", 1,
                                                      reset={"h": 0})])
    res = hybrid.simulate(1.5, "fill", options=SolverOptions(method="BDF"))
    assert res.stats["method"] == "BDF"
    with pytest.raises(TypeError, match="not both"):
        hybrid.simulate(1.5, "fill", options=SolverOptions(), method="BDF")
