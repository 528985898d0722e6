"""The CasADi route and method="auto": every route gives the same trajectories to solver
tolerance (the CasADi route against scipy, CVODE, IDA and closed forms), and each fallback
says why."""

import math
import pickle

import numpy as np
import pytest
import sympy as sp

import bondsim as bs
import bondsim.config as config
from bondsim.signals import damped_sine, impulse, ramp, sine, step, table
from bondsim.simulate import choice as choice_module
from bondsim.simulate.casadi_route import CasadiModel, Unsupported, casadi_model
from bondsim.simulate.jit import wait_for_compilations
from bondsim.simulate.options import SolverOptions

pytest.importorskip("casadi")

x, v, z, k, b, F = sp.symbols("x v z k b F")


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    """Compiled integrators of these tests go to a folder of their own."""
    monkeypatch.setattr(config, "JIT_CACHE", str(tmp_path / "cache"))


def oscillator(nonlinear=False):
    """m = 1: x'' = -k x (- x^3) - b x' + F."""
    spring = k * x + (x**3 if nonlinear else 0)
    return bs.System([x, v], [v, -spring - b * v + F], inputs=[F], outputs=[sp.Symbol("y")],
                     g=[2 * x + F], params={k: 4.0, b: 0.5})


def test_rc_step_on_the_fast_route_matches_the_closed_form(rc):
    """Textbook RC charge: q = C E (1 - exp(-(t - t0)/RC)) after a step at t0 = 0.5."""
    t = np.linspace(0, 4, 401)
    res = rc.simulate(t, inputs={"E": step(2.0, t0=0.5)}, params={"R1": 0.5, "C1": 2.0})
    assert res.stats["route"] == "casadi" and res.success
    exact = np.where(t >= 0.5, 2.0 * 2.0 * (1 - np.exp(-(t - 0.5) / 1.0)), 0.0)
    np.testing.assert_allclose(res["q_C1"], exact, atol=2e-6)
    np.testing.assert_allclose(res["E"], np.where(t >= 0.5, 2.0, 0.0))
    current = np.where(t >= 0.5, 2.0 / 0.5 * np.exp(-(t - 0.5) / 1.0), 0.0)  # E/R e^(-t/RC)
    np.testing.assert_allclose(res["i"], current, atol=2e-6)  # the output


@pytest.mark.parametrize("nonlinear", [False, True])
def test_routes_agree_on_linear_and_nonlinear_oscillators(nonlinear):
    system = oscillator(nonlinear)
    t = np.linspace(0, 20, 501)
    run = {"x0": {"x": 1.0}, "inputs": {"F": sine(2.0, omega=1.3)}}
    reference = system.simulate(t, method="DOP853", rtol=1e-11, atol=1e-12, **run)
    fast = system.simulate(t, **run)
    assert fast.stats["route"] == "casadi" and fast.stats["method"] == "CVODE"
    for other in (fast, system.simulate(t, method="LSODA", **run),
                  system.simulate(t, method="CVODE", **run)):
        np.testing.assert_allclose(other.x, reference.x, atol=1e-4)  # 100 x rtol, globally
        np.testing.assert_allclose(other.y, reference.y, atol=2e-4)
    np.testing.assert_allclose(fast.u, reference.u, atol=1e-14)


@pytest.mark.parametrize("signal", [
    step(1.5, t0=0.7), ramp(0.5, t0=1.0), sine(2.0, omega=3.0, phase=0.3, t0=0.4),
    damped_sine(1.0, omega=2.0, m=-0.5), impulse(1.0, t0=1.0, width=0.25),
    table([0.0, 1.0, 1.5, 3.0], [0.0, 2.0, -1.0, 0.5]),
    table([0.5, 1.0, 2.5], [1.0, 2.0, -1.0], extrapolate="zero"),
    table([0.5, 1.0, 2.5], [1.0, 2.0, -1.0], extrapolate="linear"),
    table([0.5, 2.5], [1.0, -1.0], extrapolate="linear"),
    2 * step(1.0, t0=0.5) - ramp(1.0, t0=2.0) + sine(0.5) * step(1.0, t0=1.2),
])
def test_signals_become_the_same_expressions_of_time(signal):
    """The CasADi expression of each signal equals the signal itself at every time."""
    system = bs.System([x], [F - x], inputs=[F], outputs=[sp.Symbol("u")], g=[F])
    model = CasadiModel(system, [signal])
    t = np.linspace(-0.5, 3.5, 801)
    y = np.zeros((t.size, 1))
    np.testing.assert_allclose(model.outputs_at(t, y, [])[:, 0], signal(t), atol=1e-12)


def test_a_signal_input_run_matches_the_python_route():
    system = bs.System([x], [F - x], inputs=[F])
    u = table([0.0, 1.0, 2.0, 3.0], [0.0, 1.0, -1.0, 2.0]) + step(0.5, t0=1.5)
    t = np.linspace(0, 4, 81)
    fast, slow = system.simulate(t, inputs={"F": u}), system.simulate(
        t, inputs={"F": u}, method="BDF", rtol=1e-10, atol=1e-12)
    assert fast.stats["route"] == "casadi"
    np.testing.assert_allclose(fast.x, slow.x, atol=1e-5)
    np.testing.assert_array_equal(fast.t, slow.t)


def test_dae_on_idas_matches_ida():
    """x' = -z, z^3 + z = k x: IDAS on the CasADi route against IDA."""
    dae = bs.System([x], [-z], algebraic=[z], residuals=[z**3 + z - k * x],
                    params={k: 2.0})
    fast = dae.simulate(3, x0={"x": 1.0})
    slow = dae.simulate(3, x0={"x": 1.0}, method="IDA", rtol=1e-10, atol=1e-12)
    assert fast.stats["route"] == "casadi" and fast.stats["method"] == "IDA"
    assert fast.z[0, 0] == pytest.approx(1.0, abs=1e-9)  # consistent start: 1 + 1 = 2
    np.testing.assert_allclose(fast.x, slow.x, atol=1e-5)
    np.testing.assert_allclose(fast.z, slow.z, atol=1e-5)
    np.testing.assert_allclose(fast.z**3 + fast.z, 2.0 * fast.x, atol=1e-6)


def stiff_modes(n):
    """n decoupled modes with decay rates from 1 to 1e6."""
    xs = sp.symbols(f"s1:{n + 1}")
    rates = np.logspace(0, 6, n)
    system = bs.System(list(xs), [-float(r) * s for r, s in zip(rates, xs)])
    return system, dict.fromkeys([s.name for s in xs], 1.0), np.diag(-rates)


def test_a_stiff_256_state_model_takes_bdf_and_never_lsoda():
    system, x0, jac = stiff_modes(256)
    fast = system.simulate(np.linspace(0, 1, 11), x0=x0)
    assert fast.stats["route"] == "casadi" and "stiff" in fast.stats["reason"]
    assert "BDF formulas" in fast.stats["reason"]
    np.testing.assert_allclose(fast["s1"], np.exp(-np.linspace(0, 1, 11)), rtol=1e-4)
    np.testing.assert_allclose(fast["s256"][1:], 0.0, atol=1e-8)  # exp(-1e5) and less
    slow = choice_module.choose_method(system, jac, 1.0, "python")
    assert slow.stiff and slow.method in ("CVODE", "BDF")
    assert choice_module.choose_method(system, -np.eye(256), 1.0).method in ("CVODE", "BDF")


def test_a_stiff_model_with_events_runs_on_a_stiff_python_method():
    system, x0, _ = stiff_modes(8)
    # erfc has no CasADi counterpart: the Python route
    stop = bs.Event(sp.erfc(sp.Symbol("s1")) + 1, name="never")
    slow = system.simulate(np.linspace(0, 1, 11), x0=x0, events=[stop])
    assert slow.stats["route"] == "python" and slow.stats["method"] in ("CVODE", "BDF")
    assert "erfc" in slow.stats["reason"] and "no CasADi counterpart" in slow.stats["reason"]
    np.testing.assert_allclose(slow["s1"], np.exp(-np.linspace(0, 1, 11)), rtol=1e-4)


def test_a_small_smooth_model_on_the_python_route_keeps_lsoda():
    system = oscillator()
    res = system.simulate(5, x0={"x": 1.0}, inputs={"F": lambda t: math.cos(t)})
    assert res.stats["route"] == "python" and res.stats["method"] == "LSODA"
    assert "input F is a Python callable" in res.stats["reason"]


@pytest.mark.parametrize("rhs, why", [
    (-sp.erfc(x) * x, "erfc"),
])
def test_fallback_messages(rhs, why):
    res = bs.System([x], [rhs]).simulate(1, x0={"x": 1.0})
    assert res.success and res.stats["route"] == "python" and why in res.stats["reason"]


def test_without_casadi_auto_falls_back_quietly(monkeypatch):
    real = choice_module.optional_import

    def missing(module, extra, feature):
        if module == "casadi":
            raise bs.MissingDependency("casadi", extra, feature)
        return real(module, extra, feature)

    monkeypatch.setattr(choice_module, "optional_import", missing)
    res = bs.System([x], [-k * x], params={k: 2.0}).simulate(1, x0={"x": 1.0})
    assert res.stats["route"] == "python" and "casadi is not installed" in res.stats["reason"]
    assert res["x"][-1] == pytest.approx(math.exp(-2), rel=1e-5)


def test_a_failing_run_is_repeated_on_the_python_route_which_names_the_time():
    blow_up = bs.System([x], [x**2])  # x = 1/(1 - t)
    with pytest.raises(bs.SimulationError, match=r"t = 0\.99"):
        blow_up.simulate(2, x0={"x": 1.0})
    res = blow_up.simulate(2, x0={"x": 1.0}, partial=True)
    assert not res.success and res.stats["route"] == "python"
    assert "CVODES failed" in res.stats["reason"] or "not finite" in res.stats["reason"]


def test_an_explicit_method_takes_the_python_route():
    res = oscillator().simulate(1, method="RK45")
    assert res.stats["route"] == "python" and res.stats["reason"] == "method 'RK45' was asked for"


def test_options_and_stats_say_auto():
    assert SolverOptions().method == "auto" == SolverOptions(method=None).method
    assert SolverOptions().resolved(is_dae=False).method == config.METHOD_ODE
    with pytest.raises(bs.ModelError, match="choose one of RK45, .*, IDA, or auto"):
        SolverOptions(method="Euler")
    stats = oscillator().simulate(1).stats
    assert {"route", "reason"} <= set(stats) and stats["steps"] > 0 and stats["nfev"] > 0


def test_a_repeated_run_is_compiled_to_c_with_the_same_numbers(monkeypatch):
    monkeypatch.setattr(config, "JIT_FROM", 1)
    system = oscillator(nonlinear=True)
    run = {"x0": {"x": 1.0}, "inputs": {"F": sine(2.0)}}
    first, second = system.simulate(10, **run), system.simulate(10, **run)
    assert "compiled to C in the background when run again" in first.stats["reason"]
    assert "being compiled to C in the background" in second.stats["reason"]
    assert wait_for_compilations()
    third = system.simulate(10, **run)
    assert "compiled to C with" in third.stats["reason"]
    for res in (second, third):
        np.testing.assert_array_equal(first.x, res.x)  # the same arithmetic, bitwise
    again = pickle.loads(pickle.dumps(system))  # another process's System: the disk cache
    fourth = again.simulate(10, **run)
    assert "loaded from the disk cache" in fourth.stats["reason"]
    np.testing.assert_array_equal(first.x, fourth.x)


def test_a_pickled_model_runs_the_same():
    system = oscillator(nonlinear=True)
    model = casadi_model(system, [sine(1.0)])
    copy = pickle.loads(pickle.dumps(model))
    y0 = np.array([1.0, 0.0])
    p = [4.0, 0.5] if [s.name for s in system.params] == ["k", "b"] else [0.5, 4.0]
    args = (0.0, np.linspace(0.1, 5, 50), y0, p, SolverOptions(), False)
    np.testing.assert_array_equal(model.integrate(*args)[0], copy.integrate(*args)[0])


def test_untranslatable_models_are_remembered():
    system = bs.System([x], [-sp.erfc(x)])
    for _ in range(2):
        with pytest.raises(Unsupported, match="erfc"):
            casadi_model(system, [])


def test_sweep_on_the_fast_route_is_bitwise_equal_in_processes(rc):
    space = {"R1": [0.5, 1.0, 2.0, 3.0]}
    runs = {"inputs": {"E": sine(1.0)}, "progress": False}
    one = bs.sweep(rc, space, 3.0, {"q": "final(q_C1)"}, processes=1, **runs)
    two = bs.sweep(rc.replace(params={"C1": 1.0}), space, 3.0, {"q": "final(q_C1)"},
                   processes=2, **runs)
    ref = bs.sweep(rc.replace(params={"C1": 1.0}), space, 3.0, {"q": "final(q_C1)"},
                   processes=1, **runs)
    assert list(one["error"]) != [""] * 4  # C1 has no value in rc: each row says so
    np.testing.assert_array_equal(two["q"], ref["q"])
    assert list(two["error"]) == [""] * 4
