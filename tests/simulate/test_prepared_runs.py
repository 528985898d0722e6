"""A run met again with the same arguments skips its preparation (resolving the values,
validating the grid, choosing the method, sampling the inputs) and is integrated again: the
result is bitwise the first one's, and any changed argument, option or threshold gives a
fresh, closed-form-correct run. Model: x' = -k x + F, F = A sin(w t) or a step."""

import numpy as np
import pytest
import sympy as sp

import bondsim as bs
import bondsim.config as config
from bondsim.core.errors import ModelError
from bondsim.signals import sine, step
from bondsim.simulate import choice, values
from bondsim.simulate.casadi_route import CasadiModel, casadi_model

pytest.importorskip("casadi")

x, k, F = sp.symbols("x k F")


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setattr(config, "JIT_CACHE", str(tmp_path / "cache"))


@pytest.fixture
def counted(monkeypatch):
    """How often the values were resolved (the full path) and the model integrated."""
    calls = {"resolve": 0, "integrate": 0}
    resolve, integrate = values.RunValues.resolve.__func__, CasadiModel.integrate

    def counting_resolve(cls, *args, **kwargs):
        calls["resolve"] += 1
        return resolve(cls, *args, **kwargs)

    def counting_integrate(self, *args, **kwargs):
        calls["integrate"] += 1
        return integrate(self, *args, **kwargs)

    monkeypatch.setattr(values.RunValues, "resolve", classmethod(counting_resolve))
    monkeypatch.setattr(CasadiModel, "integrate", counting_integrate)
    return calls


def exact(t, x0, kk, amplitude, omega):
    """x(t) of x' = -k x + A sin(w t), x(0) = x0 (variation of constants)."""
    decay = np.exp(-kk * t)
    forced = amplitude / (kk**2 + omega**2) * (kk * np.sin(omega * t)
                                               - omega * np.cos(omega * t) + omega * decay)
    return x0 * decay + forced


def lag():
    return bs.System([x], [-k * x + F], inputs=[F], params={k: 1.0})


def test_a_run_met_again_is_integrated_again_and_equals_the_first(counted):
    system = lag()
    t = np.linspace(0.0, 5.0, 101)
    args = {"x0": {"x": 0.5}, "params": {"k": 2.0}, "inputs": {"F": sine(1.5, omega=2.0)}}
    first = system.simulate(t, **args)
    assert counted == {"resolve": 1, "integrate": 1}
    for n in range(2, 4):
        again = system.simulate(t, **args)
        assert counted == {"resolve": 1, "integrate": n}  # prepared once, integrated each time
        for field in ("x", "u", "y", "z"):
            assert getattr(again, field).tobytes() == getattr(first, field).tobytes()
        assert again.t is t
        assert [again.stats[f] for f in again.stats if f != "wall_time"] == \
            [first.stats[f] for f in first.stats if f != "wall_time"]
        assert again.params == [2.0] and again.params is not first.params
        np.testing.assert_allclose(again["x"], exact(t, 0.5, 2.0, 1.5, 2.0), atol=2e-5)
        again.x[:] = 7.0  # a result's arrays are its own
        again.u[:] = 7.0
    np.testing.assert_allclose(system.simulate(t, **args)["F"], 1.5 * np.sin(2.0 * t),
                               atol=1e-12)


@pytest.mark.parametrize("change", ["param", "param bits", "state", "signed zero", "input",
                                    "input kind", "grid in place", "end time", "options"])
def test_a_changed_argument_is_prepared_afresh(counted, change):
    system = lag()
    t = np.linspace(0.0, 4.0, 81)
    kk, x0, amplitude, end = 1.0, 0.25, 1.0, 4.0
    args = {"x0": {"x": x0}, "params": {"k": kk}, "inputs": {"F": sine(amplitude)}}
    system.simulate(t, **args)
    system.simulate(t, **args)
    assert counted["resolve"] == 1
    extra = {}
    if change == "param":
        kk = args["params"]["k"] = 1.5
    elif change == "param bits":
        kk = args["params"]["k"] = float(np.nextafter(1.0, 2.0))
    elif change == "state":
        x0 = args["x0"]["x"] = -0.75
    elif change == "signed zero":
        x0 = args["x0"]["x"] = 0.0
        system.simulate(t, **args)
        args["x0"]["x"] = -0.0
        counted["resolve"] -= 1
    elif change == "input":
        amplitude = 2.0
        args["inputs"]["F"] = sine(amplitude)
    elif change == "input kind":
        amplitude = 0.0
        args["inputs"]["F"] = 0  # a number, not a signal
    elif change == "grid in place":
        t *= 0.5
    elif change == "end time":
        t, end = 3.0, 3.0
    else:
        extra = {"rtol": 1e-9, "atol": 1e-12}
    res = system.simulate(t, **args, **extra)
    assert counted["resolve"] == 2  # resolved afresh
    times = np.linspace(0.0, end, config.GRID_POINTS) if np.ndim(t) == 0 else t
    np.testing.assert_allclose(res.t, times)
    np.testing.assert_allclose(res["x"], exact(times, x0, kk, amplitude, 1.0),
                               atol=2e-8 if extra else 2e-5)
    np.testing.assert_allclose(res["F"], amplitude * np.sin(times), atol=1e-12)
    if change == "signed zero":
        assert np.signbit(res["x"][0])


def test_thresholds_changed_between_runs_are_honoured(monkeypatch):
    system = lag()
    system.simulate(2.0, inputs={"F": 1.0})
    system.simulate(2.0, inputs={"F": 1.0})
    monkeypatch.setattr(config, "GRID_POINTS", 11)
    assert system.simulate(2.0, inputs={"F": 1.0}).t.size == 11
    monkeypatch.setattr(config, "MAX_OUTPUT_POINTS", 5)
    with pytest.raises(ModelError, match="MAX_OUTPUT_POINTS"):
        system.simulate(2.0, inputs={"F": 1.0})


def test_the_stiffness_threshold_is_read_again(monkeypatch):
    system = bs.System([x], [-k * x], params={k: 30.0})
    for _ in range(2):
        assert "Adams" in system.simulate(10.0, x0={"x": 1.0}).stats["reason"]
    monkeypatch.setattr(config, "STIFF_FROM", 100.0)  # 30 x 10 >= 100: now stiff
    res = system.simulate(10.0, x0={"x": 1.0})
    assert "BDF" in res.stats["reason"]
    np.testing.assert_allclose(res["x"], np.exp(-30.0 * res.t), atol=1e-6)


def test_a_rerun_across_an_input_jump_equals_the_first():
    system = lag()
    t = np.linspace(0.0, 3.0, 61)
    args = {"params": {"k": 2.0}, "inputs": {"F": step(1.0, t0=1.0)}}
    first, again = system.simulate(t, **args), system.simulate(t, **args)
    assert again.x.tobytes() == first.x.tobytes()
    closed = np.where(t < 1.0, 0.0, (1.0 - np.exp(-2.0 * (t - 1.0))) / 2.0)
    np.testing.assert_allclose(again["x"], closed, atol=1e-6)


def test_a_rerun_that_fails_takes_the_full_path(monkeypatch):
    system = lag()
    args = {"x0": {"x": 1.0}, "params": {"k": 1.0}}
    system.simulate(2.0, **args)

    def failing(self, *a, **kw):
        raise RuntimeError("CVODES failed")

    monkeypatch.setattr(CasadiModel, "integrate", failing)
    res = system.simulate(2.0, **args)
    assert res.stats["route"] == "python" and "CVODES failed" in res.stats["reason"]
    np.testing.assert_allclose(res["x"], np.exp(-res.t), atol=1e-5)


@pytest.mark.parametrize("params", [{"k": np.float64(2.0)}, {k: 2.0}, {"k": sp.Float(2.0)}])
def test_arguments_of_other_kinds_are_resolved_every_time(counted, params):
    system = lag()
    for n in (1, 2):
        res = system.simulate(2.0, x0={"x": 1.0}, params=params)
        assert counted["resolve"] == n
        np.testing.assert_allclose(res["x"], np.exp(-2.0 * res.t), atol=1e-5)


def test_a_refused_value_is_refused_every_time():
    system = lag()
    system.simulate(1.0, params={"k": 1.0})
    for bad, error in ((True, TypeError), (float("nan"), ModelError)):
        for _ in range(2):
            with pytest.raises(error):
                system.simulate(1.0, params={"k": bad})


def test_jacobian_count_is_the_runs_own():
    system = lag()
    counts = [system.simulate(5.0, x0={"x": 1.0}, params={"k": 1.0}).stats for _ in range(3)]
    assert counts[0]["njev"] == counts[0]["nlu"] > 0
    assert all(c["njev"] == counts[0]["njev"] for c in counts)  # no running total


def test_the_key_tells_apart_what_the_run_reads():
    key = choice._run_key
    opts = choice.SolverOptions()
    base = key(np.arange(3.0), {"x": 0.0}, {"F": sine(1.0)}, {"k": 1.0}, None, None,
               "python", opts)
    assert base == key(np.arange(3.0), {"x": 0.0}, {"F": sine(1.0)}, {"k": 1}, None, None,
                       "python", opts)  # an int is the same number
    for other in [key(np.arange(3), {"x": 0.0}, {"F": sine(1.0)}, {"k": 1.0}, None, None,
                      "python", opts),
                  key(np.arange(3.0), {"x": -0.0}, {"F": sine(1.0)}, {"k": 1.0}, None, None,
                      "python", opts),
                  key(np.arange(3.0), {"x": 0.0}, {"F": 1.0}, {"k": 1.0}, None, None,
                      "python", opts),
                  key(np.arange(3.0), {"x": 0.0}, {"F": sine(1.0)}, {"k": 1.0}, None,
                      [0.0], "python", opts)]:
        assert other != base
    assert key(1.0, None, None, None, [bs.Event("x")], None, "python", opts) is None
    assert key([0.0, 1.0], None, None, None, None, None, "python", opts) is None
    assert key(1.0, None, None, {"k": True}, None, None, "python", opts) is None


def test_a_final_integrator_is_bound_and_reused(monkeypatch):
    calls = {"integrator": 0, "bound": 0}
    integrator, bound_run = CasadiModel._integrator, CasadiModel._integrate_bound

    def counting_integrator(self, *a, **kw):
        calls["integrator"] += 1
        return integrator(self, *a, **kw)

    def counting_bound(self, *a, **kw):
        calls["bound"] += 1
        return bound_run(self, *a, **kw)

    monkeypatch.setattr(CasadiModel, "_integrator", counting_integrator)
    monkeypatch.setattr(CasadiModel, "_integrate_bound", counting_bound)
    system = lag()  # one state: never compiled, its virtual machine is final
    args = {"x0": {"x": 1.0}, "params": {"k": 3.0}, "inputs": {"F": step(2.0, t0=0.5)}}
    runs = [system.simulate(2.0, **args) for _ in range(4)]
    assert calls == {"integrator": 4, "bound": 4}  # 2 stretches: found twice, then bound
    closed = np.where(runs[0].t < 0.5, np.exp(-3.0 * runs[0].t),
                      np.exp(-3.0 * runs[0].t) + 2.0 / 3.0 * (1 - np.exp(-3.0 * (runs[0].t - 0.5))))
    for res in runs:
        assert res.x.tobytes() == runs[0].x.tobytes()
        assert res.stats["steps"] == runs[0].stats["steps"] > 0
        np.testing.assert_allclose(res["x"], closed, atol=1e-6)


def test_a_bound_compiled_integrator_is_left_inside_without_compilation(monkeypatch):
    from bondsim.simulate.casadi_route import without_compilation
    from bondsim.simulate.jit import wait_for_compilations

    bound_runs = []
    bound_run = CasadiModel._integrate_bound

    def counting_bound(self, *a, **kw):
        bound_runs.append(self.reason)
        return bound_run(self, *a, **kw)

    monkeypatch.setattr(CasadiModel, "_integrate_bound", counting_bound)
    monkeypatch.setattr(config, "JIT_FROM", 1)
    system = lag()
    args = {"x0": {"x": 1.0}, "params": {"k": 2.0}}
    first = system.simulate(1.0, **args)  # the virtual machine
    system.simulate(1.0, **args)  # starts the compiler
    wait_for_compilations()
    compiled = system.simulate(1.0, **args)  # loads the compiled integrator, and binds it
    # a C compiler is part of the test environment (.ci/run installs gcc)
    assert "virtual machine" not in compiled.stats["reason"], compiled.stats["reason"]
    assert not bound_runs
    again = system.simulate(1.0, **args)
    assert len(bound_runs) == 1 and again.stats["reason"] == compiled.stats["reason"]
    with without_compilation():
        plain = system.simulate(1.0, **args)
    assert len(bound_runs) == 1 and "virtual machine" in plain.stats["reason"]
    for res in (compiled, again, plain):
        assert res.x.tobytes() == first.x.tobytes()
    np.testing.assert_allclose(first["x"], np.exp(-2.0 * first.t), atol=1e-6)


def test_integrate_binds_again_for_other_arguments():
    system = lag()
    model = casadi_model(system, [sine(0.0)])
    options, grid, bound = choice.SolverOptions(), np.linspace(0.1, 1.0, 10), {}
    for kk in (1.0, 1.0, 4.0, 4.0):
        y, _ = model.integrate(0.0, grid, np.array([1.0]), [kk], options, False, bound=bound)
        np.testing.assert_allclose(y[:, 0], np.exp(-kk * grid), atol=1e-6)
        assert bound["p"] == [kk]
    for start in (2.0, -0.5):  # the bound buffers read each call's start
        y, _ = model.integrate(0.0, grid, np.array([start]), [4.0], options, False, bound=bound)
        np.testing.assert_allclose(y[:, 0], start * np.exp(-4.0 * grid), atol=1e-6)


@pytest.mark.parametrize("t", [np.float64(2.0), np.array(2.0), np.linspace(0.0, 2.0, 5)[::2],
                               np.arange(3), np.linspace(0.0, 2.0, 3, dtype=np.float32)])
def test_a_rerun_gives_the_times_the_first_run_gave(t):
    system = lag()
    first, again = system.simulate(t, x0={"x": 1.0}), system.simulate(t, x0={"x": 1.0})
    assert again.t.tobytes() == first.t.tobytes() and again.t.dtype == np.float64
    assert again.x.tobytes() == first.x.tobytes()
    np.testing.assert_allclose(again["x"], np.exp(-again.t), atol=1e-6)
