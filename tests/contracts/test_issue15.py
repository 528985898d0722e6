"""Black-box contracts of issue 15 (speed: the fast default route and ``method="auto"``).

Only the public API (``import bondsim as bs``, ``bondsim.signals``, ``bondsim.cli.main``) and
the ``bondsim`` command are used. The issue keeps every figure of speed in benchmarks/, so
nothing here is timed: these tests check what must hold whatever the route, namely that the
default is ``"auto"`` and says what it chose, that a stiff model never runs on an explicit
method or LSODA by default, that every route gives the same trajectories as closed forms and
independent integrations, that events, signals and outputs work on the default route (or it
falls back saying why), that sweeps give the same numbers on every executor, that the numba
back end is gone and that ``import bondsim`` stays light.

The three benchmark models of the issue, on short spans: an RLC ladder of 16 sections driven
by E = sin t (from bond-list text), a 20-mass chain with cubic (Duffing) springs driven by
F = 2 sin t (bond-list text with nonlinear C laws), and a stiff 128-section (256-state) ladder.
"""

import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp
from scipy.linalg import expm

import bondsim as bs
import bondsim.signals as signals
from bondsim.cli import main as cli_main

ROOT = Path(__file__).resolve().parents[2]
GALLERY = ROOT / "examples" / "gallery"

EXPLICIT = {"RK45", "RK23", "DOP853"}
NOT_FOR_STIFF = EXPLICIT | {"LSODA"}
# the methods a run may report
KNOWN_METHODS = {"RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA", "CVODE", "IDA"}


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    """Compiled code of these tests goes to a folder of their own, never to ~/.cache."""
    monkeypatch.setattr(bs.config, "JIT_CACHE", str(tmp_path / "jit"))


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "bondsim.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=120)


def in_process_cli(capsys, *args):
    code = cli_main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


# --- the RLC ladder, with its closed form -----------------------------------------------------

def ladder_text(sections: int) -> str:
    """Se:E -> 1:s1{R1, L1} -> 0:n1{C1} -> 1:s2{R2, L2} -> 0:n2{C2} -> ..."""
    lines = ["Se:E -> 1:s1"]
    for k in range(1, sections + 1):
        lines += [f"1:s{k} -> R:R{k}", f"1:s{k} -> I:L{k}", f"1:s{k} -> 0:n{k}",
                  f"0:n{k} -> C:C{k}"]
        if k < sections:
            lines.append(f"0:n{k} -> 1:s{k + 1}")
    return "\n".join(lines)


def ladder_params(R, L, C):
    out = {}
    for k, (r, l_, c) in enumerate(zip(R, L, C), start=1):
        out.update({f"R{k}": float(r), f"L{k}": float(l_), f"C{k}": float(c)})
    return out


def ladder_matrices(R, L, C):
    """Hand-written A, B of the ladder in the states p_L1, q_C1, p_L2, q_C2, ...:
    dp_Lk/dt = v_(k-1) - R_k i_k - v_k (v_0 = E), dq_Ck/dt = i_k - i_(k+1)."""
    n = len(R)
    A = np.zeros((2 * n, 2 * n))
    B = np.zeros((2 * n, 1))
    for k in range(n):
        p, q = 2 * k, 2 * k + 1
        A[p, p] = -R[k] / L[k]
        A[p, q] = -1 / C[k]
        A[q, p] = 1 / L[k]
        if k > 0:
            A[p, q - 2] = 1 / C[k - 1]
        else:
            B[p, 0] = 1.0
        if k < n - 1:
            A[q, p + 2] = -1 / L[k + 1]
    return A, B


def ladder_names(sections):
    return [name for k in range(1, sections + 1) for name in (f"p_L{k}", f"q_C{k}")]


def sine_response(A, B, times, omega=1.0):
    """x' = A x + B sin(omega t), x(0) = 0, in closed form: the periodic solution
    Im((j omega - A)^-1 B e^(j omega t)) plus the free motion that cancels it at t = 0."""
    n = A.shape[0]
    gain = np.linalg.solve(1j * omega * np.eye(n) - A, B[:, 0])
    periodic = np.array([np.imag(gain * np.exp(1j * omega * t)) for t in times])
    steps = np.diff(times)
    assert times[0] == 0.0 and np.allclose(steps, steps[0])  # one expm, then powers of it
    step = expm(A * steps[0])
    free = [-periodic[0]]
    for _ in steps:
        free.append(step @ free[-1])
    return periodic + np.array(free)


SECTIONS = 16
LADDER_R, LADDER_L, LADDER_C = [1.0] * SECTIONS, [0.5] * SECTIONS, [0.2] * SECTIONS
LADDER_T = np.linspace(0.0, 5.0, 51)


@pytest.fixture(scope="module")
def ladder():
    system = bs.BondGraph.from_text(ladder_text(SECTIONS)).state_equations()
    assert [s.name for s in system.states] == ladder_names(SECTIONS)
    return system


@pytest.fixture(scope="module")
def ladder_exact():
    A, B = ladder_matrices(LADDER_R, LADDER_L, LADDER_C)
    return sine_response(A, B, LADDER_T)


def ladder_run(system, **options):
    return system.simulate(LADDER_T, inputs={"E": signals.sine(1.0)},
                           params=ladder_params(LADDER_R, LADDER_L, LADDER_C), **options)


def states_of(res, names):
    return np.column_stack([res[name] for name in names])


# --- the Duffing chain, with an independent integration ---------------------------------------

MASSES = 20
DUFFING = {"m": 1.0, "k": 4.0, "eps": 0.5, "b": 0.1}
DUFFING_T = np.linspace(0.0, 4.0, 41)


def duffing_text(masses: int) -> str:
    """A wall spring s1 on mass 1, spring s_k between masses k-1 and k, a damper on each mass,
    F on the first; every spring e = k q + eps q^3."""
    law = "effort = k*q + eps*q**3"
    lines = ["Se:F -> 1:v1", f"1:v1 -> C:s1    {law}"]
    for j in range(1, masses + 1):
        lines += [f"1:v{j} -> I:m{j}    inertance = m", f"1:v{j} -> R:b{j}    resistance = b"]
        if j < masses:
            lines += [f"1:v{j} -> 0:x{j + 1}", f"0:x{j + 1} -> 1:v{j + 1}",
                      f"0:x{j + 1} -> C:s{j + 1}    {law}"]
    return "\n".join(lines)


def duffing_names(masses):
    return [f"p_m{j}" for j in range(1, masses + 1)] + [f"q_s{j}" for j in range(1, masses + 1)]


def duffing_rhs_plain(t, y):
    """The same equations, written mass by mass (a second hand derivation)."""
    m, k, eps, b = DUFFING["m"], DUFFING["k"], DUFFING["eps"], DUFFING["b"]
    p, q = y[:MASSES], y[MASSES:]
    v = p / m
    e = k * q + eps * q**3
    dp = np.empty(MASSES)
    dq = np.empty(MASSES)
    for j in range(MASSES):
        right = e[j + 1] if j + 1 < MASSES else 0.0
        if j == 0:  # the wall spring and the next spring both push back on mass 1
            dp[j] = 2.0 * np.sin(t) - e[0] - right - b * v[j]
            dq[j] = v[0]
        else:
            dp[j] = e[j] - right - b * v[j]
            dq[j] = v[j - 1] - v[j]
    return np.concatenate((dp, dq))


DUFFING_X0 = {"q_s1": 0.3, "q_s2": -0.2, "p_m3": 0.4}


@pytest.fixture(scope="module")
def duffing():
    bg = bs.BondGraph.from_text(duffing_text(MASSES))
    system = bg.state_equations()
    assert sorted(s.name for s in system.states) == sorted(duffing_names(MASSES))
    return system


@pytest.fixture(scope="module")
def duffing_reference():
    names = duffing_names(MASSES)
    y0 = np.array([DUFFING_X0.get(name, 0.0) for name in names])
    sol = solve_ivp(duffing_rhs_plain, (DUFFING_T[0], DUFFING_T[-1]), y0, method="DOP853",
                    t_eval=DUFFING_T, rtol=1e-12, atol=1e-14)
    assert sol.success
    return names, sol.y.T


def test_duffing_reference_right_hand_sides_agree():
    """The two hand derivations of the chain agree (the reference is not a typo)."""
    rng = np.random.default_rng(1)
    for _ in range(5):
        y = rng.normal(size=2 * MASSES)
        t = float(rng.uniform(0, 5))
        plain = duffing_rhs_plain(t, y)
        p, q = y[:MASSES], y[MASSES:]
        e = DUFFING["k"] * q + DUFFING["eps"] * q**3
        assert plain[0] == pytest.approx(2 * np.sin(t) - e[0] - e[1] - DUFFING["b"] * p[0])
        assert plain[MASSES + 1] == pytest.approx(p[0] - p[1])


def duffing_params():
    return {"m": DUFFING["m"], "b": DUFFING["b"], "k": DUFFING["k"], "eps": DUFFING["eps"]}


def duffing_run(system, **options):
    return system.simulate(DUFFING_T, x0=DUFFING_X0, inputs={"F": signals.sine(2.0)},
                           params=duffing_params(), **options)


def test_large_ladder_derivation_gives_the_hand_written_matrices():
    """Issue 15's derivation item keeps the same readable System: a 150-section ladder
    (300 states, where the linear fast path may take over) has the textbook A and B."""
    n = 150
    system = bs.BondGraph.from_text(ladder_text(n)).state_equations()
    assert [s.name for s in system.states] == ladder_names(n)
    assert [s.name for s in system.inputs] == ["E"]
    p_L1, q_C1, E = sp.symbols("p_L1 q_C1 E")
    R1, L1, C1 = sp.symbols("R1 L1 C1")
    assert sp.expand(system.f[0] - (E - R1 * p_L1 / L1 - q_C1 / C1)) == 0
    rng = np.random.default_rng(0)
    R, L, C = (rng.uniform(0.5, 2.0, n) for _ in range(3))
    A, B, _, _ = system.linearize().numeric(ladder_params(R, L, C))
    A_hand, B_hand = ladder_matrices(R, L, C)
    np.testing.assert_allclose(np.asarray(A, float), A_hand, rtol=1e-14, atol=0)
    np.testing.assert_allclose(np.asarray(B, float), B_hand, rtol=1e-14, atol=0)


# --- the default is "auto", and it says what it chose -------------------------------------------

def test_solver_options_default_method_is_auto():
    assert bs.SolverOptions().method == "auto"
    assert bs.SolverOptions(method=None).method == "auto"
    assert bs.SolverOptions(method="auto").method == "auto"


def test_default_run_reports_method_route_and_reason(ladder, ladder_exact):
    res = ladder_run(ladder)
    stats = res.stats
    assert stats["method"] in KNOWN_METHODS
    assert stats["route"] in ("casadi", "python")
    assert isinstance(stats["reason"], str) and stats["reason"].strip()
    assert "method" in stats and "route" in stats and "reason" in stats  # a mapping
    assert res.success
    # at the default tolerances (rtol 1e-6, atol 1e-9) the default run is right
    err = np.max(np.abs(states_of(res, ladder_names(SECTIONS)) - ladder_exact))
    assert err < 1e-4 * np.max(np.abs(ladder_exact))


def test_explicit_auto_is_the_default(ladder):
    default = ladder_run(ladder)
    auto = ladder_run(ladder, method="auto")
    also = ladder_run(ladder, options=bs.SolverOptions(method="auto"))
    for res in (auto, also):
        assert res.stats["method"] == default.stats["method"]
        assert res.stats["route"] == default.stats["route"]
        np.testing.assert_allclose(res["q_C16"], default["q_C16"], rtol=1e-12, atol=1e-15)


def test_explicit_method_is_reported_as_asked(ladder):
    res = ladder_run(ladder, method="BDF")
    assert res.stats["method"] == "BDF"
    assert res.stats["route"] in ("python", "casadi")
    assert res.stats["reason"]


def test_casadi_is_the_default_route_when_installed(ladder):
    pytest.importorskip("casadi")
    res = ladder_run(ladder)
    assert res.stats["route"] == "casadi", res.stats["reason"]


def test_model_simulate_defaults_to_auto():
    model = bs.load(GALLERY / "rc_rl_circuit.toml")
    assert model.solver_options().method == "auto"
    res = model.simulate()
    assert res.success
    assert res.stats["method"] in KNOWN_METHODS
    assert res.stats["route"] in ("casadi", "python")
    assert res.stats["reason"]
    # the same file's model on a method asked for, at tight tolerances
    ref = model.simulate(method="Radau", rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(res["q_C"], ref["q_C"], rtol=1e-4, atol=1e-9)


def test_model_file_method_is_respected(tmp_path):
    text = (GALLERY / "rc_rl_circuit.toml").read_text()
    path = tmp_path / "rc_lsoda.toml"
    path.write_text(text.replace("[simulation]", '[simulation]\nmethod = "LSODA"'))
    res = bs.load(path).simulate()
    assert res.stats["method"] == "LSODA"
    path.write_text(text.replace("[simulation]", '[simulation]\nmethod = "auto"'))
    res = bs.load(path).simulate()
    assert res.stats["route"] in ("casadi", "python") and res.stats["reason"]


# --- the right solver by default ----------------------------------------------------------------

STIFF_SECTIONS = 128
STIFF_L = [1e-4 if k % 2 else 1.0 for k in range(1, STIFF_SECTIONS + 1)]
STIFF_C = [1e-4 if k % 3 == 0 else 1.0 for k in range(1, STIFF_SECTIONS + 1)]
STIFF_R = [1.0] * STIFF_SECTIONS
STIFF_T = np.linspace(0.0, 1.0, 11)


@pytest.fixture(scope="module")
def stiff_ladder():
    """256 states, decay rates from about 1e-2 to 1e4 (R/L = 1e4 on every other section)."""
    system = bs.BondGraph.from_text(ladder_text(STIFF_SECTIONS)).state_equations()
    assert len(system.states) == 256
    return system


@pytest.fixture(scope="module")
def stiff_exact():
    A, B = ladder_matrices(STIFF_R, STIFF_L, STIFF_C)
    # an R-L section alone decays at R/L = 1e4 /s, over a span of 1 s: stiff by any measure
    assert max(r / l_ for r, l_ in zip(STIFF_R, STIFF_L)) * (STIFF_T[-1] - STIFF_T[0]) >= 1e4
    return sine_response(A, B, STIFF_T)


@pytest.mark.parametrize("signal", ["signal", "callable"])
def test_stiff_256_state_model_never_runs_on_explicit_or_lsoda(stiff_ladder, stiff_exact,
                                                               signal):
    # a Python callable input keeps the run off the CasADi route: the Python route's choice
    # must be as careful as the fast route's
    source = signals.sine(1.0) if signal == "signal" else (lambda t: np.sin(t))
    res = stiff_ladder.simulate(STIFF_T, inputs={"E": source},
                                params=ladder_params(STIFF_R, STIFF_L, STIFF_C))
    assert res.stats["method"] not in NOT_FOR_STIFF, res.stats["reason"]
    assert "stiff" in res.stats["reason"] and "not stiff" not in res.stats["reason"]
    if signal == "callable" and res.stats["route"] == "python":
        assert "input E" in res.stats["reason"]  # the fallback names the input
    err = np.max(np.abs(states_of(res, ladder_names(STIFF_SECTIONS)) - stiff_exact))
    assert err < 1e-3 * np.max(np.abs(stiff_exact))


x, y, z, u, k, tau = sp.symbols("x y z u k tau")


def two_rates():
    """x' = -k x + u, y' = -y: stiff or not by the value of k."""
    return bs.System([x, y], [-k * x + u, -y], inputs=[u], params={k: 1.0})


@pytest.mark.parametrize("route", ["default", "python"])
def test_stiffness_is_judged_with_the_run_parameters(route):
    system = two_rates()
    source = 0.0 if route == "default" else (lambda t: 0.0)
    mild = system.simulate(np.linspace(0, 2, 21), x0={"x": 1.0, "y": 1.0},
                           inputs={"u": source})
    assert "not stiff" in mild.stats["reason"]
    stiff = system.simulate(np.linspace(0, 2, 21), x0={"x": 1.0, "y": 1.0},
                            inputs={"u": source}, params={"k": 1e6})
    assert stiff.stats["method"] not in NOT_FOR_STIFF, stiff.stats["reason"]
    assert "not stiff" not in stiff.stats["reason"]
    np.testing.assert_allclose(stiff["y"], np.exp(-np.linspace(0, 2, 21)), rtol=1e-4)
    assert abs(stiff["x"][-1]) < 1e-6


def test_stiffness_is_judged_at_the_initial_state():
    """x' = -k x^3: the Jacobian -3 k x^2 is large only away from x = 0."""
    system = bs.System([x], [-k * x**3], params={k: 1e4})
    t = np.linspace(0, 1, 11)
    res = system.simulate(t, x0={"x": 2.0})
    assert res.stats["method"] not in NOT_FOR_STIFF, res.stats["reason"]
    exact = 2.0 / np.sqrt(1 + 2 * 1e4 * 4.0 * t)  # x = x0 / sqrt(1 + 2 k x0^2 t)
    np.testing.assert_allclose(res["x"], exact, rtol=1e-4)


@pytest.mark.parametrize("route", ["default", "python"])
def test_non_stiff_model_gets_a_non_stiff_method(route):
    """A lightly damped oscillator: x'' + 0.2 x' + 4 x = 0 over a few periods."""
    system = bs.System([x, y], [y, -4 * x - 0.2 * y + u], inputs=[u])
    source = 0.0 if route == "default" else (lambda t: 0.0)
    t = np.linspace(0, 6, 61)
    res = system.simulate(t, x0={"x": 1.0}, inputs={"u": source}, rtol=1e-9, atol=1e-12)
    assert "not stiff" in res.stats["reason"]
    assert res.stats["method"] in {"LSODA", "CVODE", "RK45", "DOP853"}, res.stats
    if res.stats["route"] == "casadi":
        assert "Adams" in res.stats["reason"]
    wd = np.sqrt(4 - 0.01)
    exact = np.exp(-0.1 * t) * (np.cos(wd * t) + 0.1 / wd * np.sin(wd * t))
    np.testing.assert_allclose(res["x"], exact, atol=1e-6)


def dae_system():
    """x' = -z + u, 0 = z^3 + z - x: along it 1.5 z^2 + ln z = 1.5 - t from z(0) = 1."""
    return bs.System([x], [-z + u], inputs=[u], algebraic=[z], residuals=[z**3 + z - x])


def dae_exact_z(t):
    from scipy.optimize import brentq

    return np.array([brentq(lambda w, s=s: 1.5 * w**2 + np.log(w) - (1.5 - s), 1e-9, 2.0,
                            xtol=1e-15) for s in t])


@pytest.mark.parametrize("route", ["default", "python"])
def test_dae_gets_a_dae_solver(route):
    system = dae_system()
    assert system.is_dae
    source = 0.0 if route == "default" else (lambda t: 0.0)
    t = np.linspace(0, 2, 21)
    res = system.simulate(t, x0={"x": 2.0}, z0={"z": 1.0}, inputs={"u": source},
                          rtol=1e-9, atol=1e-12)
    assert res.stats["method"] == "IDA", res.stats
    if route == "python" and res.stats["route"] == "python":
        assert "input u" in res.stats["reason"]
    np.testing.assert_allclose(res["z"], dae_exact_z(t), atol=1e-6)
    np.testing.assert_allclose(res["x"], res["z"] ** 3 + res["z"], atol=1e-8)


@pytest.mark.parametrize("method", [None, "IDA", "BDF", "LSODA", "CVODE", "Radau"])
def test_every_method_on_the_dae_gives_the_closed_form(method):
    t = np.linspace(0, 2, 21)
    res = dae_system().simulate(t, x0={"x": 2.0}, z0={"z": 1.0}, method=method,
                                rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(res["z"], dae_exact_z(t), atol=1e-6)


@pytest.mark.parametrize("case", ["step", "sine", "table"])
def test_dae_with_signal_inputs_and_outputs_agrees_across_routes(case):
    source = {"step": signals.step(1.0, t0=1.0), "sine": signals.sine(1.0),
              "table": signals.table([0, 1, 2], [0, 1, 0])}[case]
    w = sp.Symbol("w")
    system = bs.System([x], [-z + u], inputs=[u], algebraic=[z], residuals=[z**3 + z - x],
                       outputs=[w], g=[2 * z + u])
    t = np.linspace(0, 3, 31)
    runs = [system.simulate(t, x0={"x": 2.0}, z0={"z": 0.3}, inputs={"u": source},
                            method=method, rtol=1e-10, atol=1e-12)
            for method in (None, "IDA", "Radau")]
    assert runs[0].stats["method"] == "IDA"
    assert runs[0]["z"][0] == pytest.approx(1.0, abs=1e-9)  # made consistent: z^3 + z = 2
    for other in runs[1:]:
        np.testing.assert_allclose(runs[0]["z"], other["z"], atol=1e-7)
        np.testing.assert_allclose(runs[0]["w"], other["w"], atol=2e-7)


# --- every route gives the same trajectories --------------------------------------------------

ROUTES = [None, "auto", "BDF", "LSODA", "RK45", "DOP853", "Radau", "CVODE", "IDA"]


@pytest.mark.parametrize("method", ROUTES)
def test_ladder_16_sections_every_route_matches_closed_form(ladder, ladder_exact, method):
    res = ladder_run(ladder, method=method, rtol=1e-9, atol=1e-12)
    got = states_of(res, ladder_names(SECTIONS))
    assert np.max(np.abs(got - ladder_exact)) < 1e-6
    assert res.t.size == LADDER_T.size and np.array_equal(res.t, LADDER_T)


@pytest.mark.parametrize("method", [m for m in ROUTES if m != "Radau"])  # Radau: slow here
def test_duffing_chain_every_route_matches_independent_integration(duffing, duffing_reference,
                                                                   method):
    names, ref = duffing_reference
    res = duffing_run(duffing, method=method, rtol=1e-9, atol=1e-12)
    got = states_of(res, names)
    assert np.max(np.abs(got - ref)) < 1e-5 * max(1.0, np.max(np.abs(ref)))


def test_duffing_default_tolerances_are_honoured(duffing, duffing_reference):
    names, ref = duffing_reference
    res = duffing_run(duffing)
    assert np.max(np.abs(states_of(res, names) - ref)) < 1e-3 * np.max(np.abs(ref))


def test_lagrangian_pendulum_default_route_matches_scipy():
    """A pendulum from L = T - V (the Lagrange front end): theta'' = -(g/l) sin(theta)."""
    th, th_dot, gl = sp.symbols("theta theta_dot gl")
    system = bs.lagrangian([th], T=th_dot**2 / 2, V=-gl * sp.cos(th), params={gl: 9.81})
    t = np.linspace(0, 3, 31)
    res = system.simulate(t, x0={"theta": 2.5}, rtol=1e-10, atol=1e-12)
    ref = solve_ivp(lambda s, q: [q[1], -9.81 * np.sin(q[0])], (0, 3), [2.5, 0.0],
                    t_eval=t, rtol=1e-12, atol=1e-14, method="DOP853")
    np.testing.assert_allclose(res["theta"], ref.y[0], atol=1e-6)
    np.testing.assert_allclose(res["theta_dot"], ref.y[1], atol=1e-6)
    assert res.stats["route"] in ("casadi", "python") and res.stats["reason"]


def test_start_time_other_than_zero_and_absolute_time_signals():
    """x' = (u - x)/tau from x(2) = 0.5 with u = sin t (absolute time)."""
    system = bs.System([x], [(u - x) / tau], inputs=[u], params={tau: 0.5})
    t = np.linspace(2.0, 6.0, 41)
    periodic = (np.sin(t) - 0.5 * np.cos(t)) / 1.25
    exact = periodic + (0.5 - periodic[0]) * np.exp(-(t - 2.0) / 0.5)
    for method in (None, "LSODA"):
        res = system.simulate(t, x0={"x": 0.5}, inputs={"u": signals.sine(1.0)},
                              method=method, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(res.t, t)
        np.testing.assert_allclose(res["x"], exact, atol=1e-7)


def test_symbol_keys_and_sequence_initial_states_on_the_default_route():
    system = bs.System([x, y], [-k * x, -2 * k * y], params={k: 1.0})
    t = np.linspace(0, 1, 11)
    res = system.simulate(t, x0=[1.0, 2.0], params={k: 3.0})
    np.testing.assert_allclose(res["x"], np.exp(-3 * t), atol=1e-5)
    np.testing.assert_allclose(res["y"], 2 * np.exp(-6 * t), atol=1e-5)


def test_unknown_names_are_refused_on_the_default_route():
    system = bs.System([x], [-k * x], params={k: 1.0})
    with pytest.raises(bs.ModelError, match="kk"):
        system.simulate(1, x0={"x": 1.0}, params={"kk": 2.0})
    with pytest.raises(bs.ModelError, match="xx"):
        system.simulate(1, x0={"xx": 1.0})


def test_repeated_runs_with_new_parameters_are_not_stale(ladder):
    """Whatever is cached between runs (translation, compiled code) is keyed on what changes."""
    base = ladder_run(ladder)
    again = ladder_run(ladder)  # may run compiled code now
    np.testing.assert_array_equal(states_of(again, ladder_names(SECTIONS)),
                                  states_of(base, ladder_names(SECTIONS)))
    R = [2.5] + LADDER_R[1:]
    changed = ladder.simulate(LADDER_T, inputs={"E": signals.sine(1.0)},
                              params=ladder_params(R, LADDER_L, LADDER_C))
    A, B = ladder_matrices(R, LADDER_L, LADDER_C)
    exact = sine_response(A, B, LADDER_T)
    got = states_of(changed, ladder_names(SECTIONS))
    assert np.max(np.abs(got - exact)) < 1e-4 * np.max(np.abs(exact))
    # and a new time grid, a new input, new tolerances
    other_t = np.linspace(0.0, 3.0, 31)
    tight = ladder.simulate(other_t, inputs={"E": signals.sine(1.0, omega=2.0)},
                            params=ladder_params(R, LADDER_L, LADDER_C), rtol=1e-9,
                            atol=1e-12)
    exact = sine_response(A, B, other_t, omega=2.0)
    assert np.max(np.abs(states_of(tight, ladder_names(SECTIONS)) - exact)) < 1e-6


def decoupled(rates):
    xs = sp.symbols(f"w1:{len(rates) + 1}")
    return bs.System(list(xs), [-r * w for r, w in zip(rates, xs)]), xs


def test_models_alike_in_structure_do_not_share_compiled_code():
    """Two 32-state models that differ only in a number, each run twice (the second run may
    be compiled to C and cached on disk): each keeps its own solution."""
    t = np.linspace(0, 1, 11)
    for scale in (1.0, 2.0, 1.0, 2.0):
        system, xs = decoupled([scale * (1 + j / 32) for j in range(32)])
        for _ in range(2):
            res = system.simulate(t, x0=[1.0] * 32)
            for j in (0, 17, 31):
                np.testing.assert_allclose(res[xs[j].name],
                                           np.exp(-scale * (1 + j / 32) * t), rtol=1e-4)


def test_compiled_code_is_found_by_a_later_process(tmp_path):
    """A 32-state model run twice in one process (compiled to C there), then once in this
    process with the same cache folder: the same numbers."""
    cache = tmp_path / "shared-jit"
    script = textwrap.dedent(f"""
        import numpy as np, sympy as sp, bondsim as bs
        bs.config.JIT_CACHE = {str(cache)!r}
        xs = sp.symbols("w1:33")
        system = bs.System(list(xs), [-(1 + j / 32) * w for j, w in enumerate(xs)])
        t = np.linspace(0, 1, 11)
        for _ in range(2):
            res = system.simulate(t, x0=[1.0] * 32)
        np.save({str(tmp_path / "w.npy")!r}, np.array([res[s.name] for s in xs]))
        print(res.stats["route"])
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    bs.config.JIT_CACHE = str(cache)  # restored by the autouse fixture
    system, xs = decoupled([1 + j / 32 for j in range(32)])
    t = np.linspace(0, 1, 11)
    res = system.simulate(t, x0=[1.0] * 32)
    there = np.load(tmp_path / "w.npy")
    here = np.array([res[s.name] for s in xs])
    if done.stdout.strip() == "casadi":
        np.testing.assert_array_equal(here, there)
    np.testing.assert_allclose(here[0], np.exp(-t), rtol=1e-4)


# --- events, inputs as signals, outputs --------------------------------------------------------

G, H0, E_REST = 9.81, 1.0, 0.8
h, v, g = sp.symbols("h v g")


def ball():
    return bs.System([h, v], [v, -g], params={g: G})


def bounce_times(n):
    times = [np.sqrt(2 * H0 / G)]
    speed = np.sqrt(2 * G * H0)
    for j in range(1, n):
        times.append(times[-1] + 2 * E_REST**j * speed / G)
    return np.array(times)


def ball_height(t):
    """The closed-form height: a parabola between impacts, speed times e at each."""
    impacts = bounce_times(12)
    speed = np.sqrt(2 * G * H0)
    out = np.empty_like(t)
    for i, s in enumerate(t):
        before = impacts[impacts <= s]
        if before.size == 0:
            out[i] = H0 - G * s**2 / 2
        else:
            j = before.size
            up = E_REST**j * speed
            dt = s - before[-1]
            out[i] = up * dt - G * dt**2 / 2
    return out


@pytest.mark.parametrize("method", [None, "LSODA", "CVODE"])
def test_bouncing_ball_impact_times_and_heights_match_closed_form(method):
    t = np.linspace(0, 2.5, 251)
    impact = bs.Event("h", direction=-1, reset={"v": f"-{E_REST}*v"}, name="impact")
    res = ball().simulate(t, x0={"h": H0}, events=[impact], method=method, rtol=1e-10,
                          atol=1e-12)
    assert res.success
    if method is None:
        assert res.stats["route"] == "casadi" or res.stats["reason"]
    times = np.array([record[1] for record in res.events])
    expected = bounce_times(12)
    expected = expected[expected <= t[-1]]
    assert [record[0] for record in res.events] == ["impact"] * expected.size
    np.testing.assert_allclose(times, expected, atol=1e-6)
    assert res.stats["events"] == expected.size
    # the result holds the asked times and the event instants (the state just before each)
    asked = np.isin(res.t, t)
    np.testing.assert_array_equal(res.t[asked], t)
    np.testing.assert_allclose(res["h"][asked], ball_height(t), atol=1e-6)
    np.testing.assert_allclose(res["h"][~asked], 0.0, atol=1e-6)


def test_outputs_with_events_on_the_default_route():
    """The ball's energy g h + v^2/2 as an output: constant between impacts, times e^2 at
    each (the reset acts on v only)."""
    energy = sp.Symbol("energy")
    system = bs.System([h, v], [v, -g], outputs=[energy], g=[g * h + v**2 / 2],
                       params={g: G})
    t = np.linspace(0, 2.5, 126)
    impact = bs.Event("h", direction=-1, reset={"v": f"-{E_REST}*v"}, name="impact")
    res = system.simulate(t, x0={"h": H0}, events=[impact], rtol=1e-10, atol=1e-12)
    asked = np.isin(res.t, t)
    bounces = np.searchsorted(bounce_times(12), t, side="right")
    np.testing.assert_allclose(res["energy"][asked], G * H0 * E_REST ** (2 * bounces),
                               rtol=1e-6)


def test_terminal_event_stops_at_the_first_impact():
    stop = bs.Event("h", direction=-1, terminal=True, name="ground")
    res = ball().simulate(3.0, x0={"h": H0}, events=[stop])
    assert res.success
    first = np.sqrt(2 * H0 / G)
    assert res.t[-1] == pytest.approx(first, abs=1e-5)
    assert len(res.events) == 1 and res.events[0][1] == pytest.approx(first, abs=1e-5)
    assert res.events[0][0] == "ground"
    assert res["v"][-1] == pytest.approx(-np.sqrt(2 * G * H0), rel=1e-4)


def test_event_in_time_and_rising_direction():
    """x' = a: a rising event at t = 1.5 resets x to 0; a falling one would never fire."""
    a = sp.Symbol("a")
    system = bs.System([x], [a], params={a: 1.0})
    t = np.linspace(0, 3, 31)
    reset = bs.Event("t - 1.5", direction=1, reset={"x": "0"}, name="zero")
    never = bs.Event("t - 1.0", direction=-1, name="never")
    res = system.simulate(t, events=[reset, never])
    assert [record[0] for record in res.events] == ["zero"]
    assert res.events[0][1] == pytest.approx(1.5, abs=1e-7)
    later = t > 1.5 + 1e-9
    np.testing.assert_allclose(res["x"][later], t[later] - 1.5, atol=1e-7)
    np.testing.assert_allclose(res["x"][t < 1.5 - 1e-9], t[t < 1.5 - 1e-9], atol=1e-7)


@pytest.mark.parametrize("second", ["2*x - 1", "t - 0.5"])
@pytest.mark.parametrize("method", [None, "LSODA"])
def test_events_crossing_at_the_same_instant_are_all_recorded(method, second):
    """x' = 1 from 0: x - 0.5 and a second function cross zero together at t = 0.5; neither
    stops the run, so both are events of the run (scipy's rule, the Python route's)."""
    system = bs.System([x], [u], inputs=[u])
    events = [bs.Event("x - 0.5", name="a"), bs.Event(second, name="b")]
    res = system.simulate(np.linspace(0, 1, 11), x0={"x": 0.0}, inputs={"u": 1.0},
                          events=events, method=method)
    assert sorted(record[0] for record in res.events) == ["a", "b"], (res.stats["route"],
                                                                     res.events)
    np.testing.assert_allclose([record[1] for record in res.events], 0.5, atol=1e-9)
    assert res.stats["events"] == 2


def test_python_callable_event_works_or_falls_back_with_a_reason():
    impact = bs.Event(lambda t, state: state[0], direction=-1,
                      reset=lambda t, state: np.array([state[0], -E_REST * state[1]]),
                      name="impact")
    res = ball().simulate(np.linspace(0, 1.5, 151), x0={"h": H0}, events=[impact],
                          rtol=1e-10, atol=1e-12)
    assert res.stats["route"] == "casadi" or "callable" in res.stats["reason"], res.stats
    times = np.array([record[1] for record in res.events])
    np.testing.assert_allclose(times, bounce_times(2), atol=1e-6)


TAU = 0.5


def rc_system():
    """x' = (u - x)/tau with an output y = 2 x + u (a feedthrough)."""
    return bs.System([x], [(u - x) / tau], inputs=[u], outputs=[sp.Symbol("yy")],
                     g=[2 * x + u], params={tau: TAU})


def first_order_piecewise_linear(knots, values, t, x0=0.0):
    """x' = (u - x)/tau, u linear between knots (held before and after), in closed form."""
    knots = np.asarray(knots, float)
    values = np.asarray(values, float)
    breaks = np.concatenate(([-np.inf], knots, [np.inf]))
    out = np.empty_like(t)
    state, start = x0, 0.0
    for i, s in enumerate(t):
        while True:  # advance segment by segment until s
            nxt = breaks[np.searchsorted(breaks, start, side="right")]
            end = min(nxt, s)
            ua = np.interp(start, knots, values)
            slope = 0.0
            if knots[0] <= start < knots[-1]:
                j = np.searchsorted(knots, start, side="right") - 1
                slope = (values[j + 1] - values[j]) / (knots[j + 1] - knots[j])
            d = end - start
            # u = ua + slope*(t - start): x = ua + slope*(d - tau) + (x_s - ua + slope*tau)e^-d/tau
            state = ua + slope * (d - TAU) + (state - ua + slope * TAU) * np.exp(-d / TAU)
            start = end
            if end >= s:
                break
        out[i] = state
    return out


def step_exact(t, amplitude, t0):
    return np.where(t > t0, amplitude * (1 - np.exp(-(t - t0) / TAU)), 0.0)


def pulse_exact(t):
    inside = (t > 1.0) & (t <= 2.0)
    at_end = 1 - np.exp(-1.0 / TAU)
    return np.where(inside, 1 - np.exp(-(t - 1.0) / TAU),
                    np.where(t > 2.0, at_end * np.exp(-(t - 2.0) / TAU), 0.0))


def ramp_exact(t, slope, t0):
    s = np.maximum(t - t0, 0.0)
    return slope * (s - TAU * (1 - np.exp(-s / TAU)))


def sine_exact(t, omega):
    wt = omega * TAU
    return (np.sin(omega * t) - wt * np.cos(omega * t) + wt * np.exp(-t / TAU)) / (1 + wt**2)


SIGNAL_T = np.linspace(0.0, 4.0, 81)
SIGNAL_CASES = {
    "constant": (3.0, lambda t: np.full_like(t, 3.0),
                 lambda t: 3.0 * (1 - np.exp(-t / TAU))),
    "step": (signals.step(2.0, t0=1.0), lambda t: np.where(t >= 1.0, 2.0, 0.0),
             lambda t: step_exact(t, 2.0, 1.0)),
    "step text": ("step(2, t0=1)", lambda t: np.where(t >= 1.0, 2.0, 0.0),
                  lambda t: step_exact(t, 2.0, 1.0)),
    "pulse": (signals.step(1.0, t0=1.0) + signals.step(-1.0, t0=2.0),
              lambda t: np.where((t >= 1.0) & (t < 2.0), 1.0, 0.0), pulse_exact),
    "ramp": (signals.ramp(0.5, t0=0.5), lambda t: 0.5 * np.maximum(t - 0.5, 0.0),
             lambda t: ramp_exact(t, 0.5, 0.5)),
    "sine": (signals.sine(1.0, omega=2.0), lambda t: np.sin(2.0 * t),
             lambda t: sine_exact(t, 2.0)),
    "table": (signals.table([0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 1.0, 0.0]),
              lambda t: np.interp(t, [0, 1, 2, 3], [0, 1, 1, 0]),
              lambda t: first_order_piecewise_linear([0, 1, 2, 3], [0, 1, 1, 0], t)),
    "scaled sum": (2.0 * signals.step(1.0, t0=1.0) - signals.step(1.0, t0=3.0),
                   lambda t: np.where(t >= 1.0, 2.0, 0.0) - np.where(t >= 3.0, 1.0, 0.0),
                   lambda t: step_exact(t, 2.0, 1.0) - step_exact(t, 1.0, 3.0)),
}


@pytest.mark.parametrize("case", list(SIGNAL_CASES))
def test_signal_inputs_and_outputs_on_the_default_route(case):
    source, u_of, x_of = SIGNAL_CASES[case]
    res = rc_system().simulate(SIGNAL_T, inputs={"u": source}, rtol=1e-10, atol=1e-12)
    assert res.success
    # on the fast route, or off it with a reason that names the input
    assert res.stats["route"] == "casadi" or "input u" in res.stats["reason"], res.stats
    exact = x_of(SIGNAL_T)
    np.testing.assert_allclose(res["x"], exact, atol=1e-7)
    # the input and the output, away from the jumps (where either side is right)
    away = np.min(np.abs(SIGNAL_T[:, None] - np.array([1.0, 2.0, 3.0])[None, :]), axis=1) > 1e-9
    np.testing.assert_allclose(res["u"][away], u_of(SIGNAL_T)[away], atol=1e-9)
    np.testing.assert_allclose(res["yy"][away], 2 * exact[away] + u_of(SIGNAL_T)[away],
                               atol=2e-7)
    np.testing.assert_allclose(res.outputs["yy"], res["yy"])


MORE_SIGNALS = {
    "sine from t0": lambda: signals.sine(1.0, omega=2.0, phase=0.3, t0=1.0),
    "damped sine": lambda: signals.damped_sine(1.0, omega=3.0, m=-0.5),
    "ramp times sine": lambda: signals.ramp(1.0) * signals.sine(1.0),
    "impulse plus step": lambda: signals.impulse(1.0, t0=0.5) + signals.step(1.0, t0=2.0),
    "negated step": lambda: -signals.step(1.0, t0=1.0),
    "table, zero outside": lambda: signals.table([1, 2], [1, 3], extrapolate="zero"),
}


@pytest.mark.parametrize("case", list(MORE_SIGNALS))
def test_more_signals_give_the_python_routes_trajectory(case):
    source = MORE_SIGNALS[case]()
    auto = rc_system().simulate(SIGNAL_T, inputs={"u": source}, rtol=1e-10, atol=1e-12)
    ref = rc_system().simulate(SIGNAL_T, inputs={"u": source}, method="LSODA", rtol=1e-10,
                               atol=1e-12)
    assert auto.stats["route"] == "casadi" or "input u" in auto.stats["reason"], auto.stats
    np.testing.assert_allclose(auto["x"], ref["x"], atol=1e-7)
    np.testing.assert_allclose(auto["u"], ref["u"], atol=1e-12)
    np.testing.assert_allclose(auto["yy"], ref["yy"], atol=2e-7)


def test_long_table_falls_back_naming_the_input_and_is_right():
    knots = np.linspace(0, 4, 1201)
    values = np.sin(3 * knots)
    res = rc_system().simulate(SIGNAL_T, inputs={"u": signals.table(knots, values)},
                               rtol=1e-10, atol=1e-12)
    assert res.stats["route"] == "casadi" or "input u" in res.stats["reason"], res.stats
    exact = first_order_piecewise_linear(knots, values, SIGNAL_T)
    np.testing.assert_allclose(res["x"], exact, atol=1e-7)


def test_signals_of_the_issue_stay_on_the_fast_route():
    """docs/simulation-speed.md: step, ramp, sine, table and their sums keep the CasADi route."""
    pytest.importorskip("casadi")
    for case in ("step", "pulse", "ramp", "sine", "table", "step text"):
        res = rc_system().simulate(SIGNAL_T, inputs={"u": SIGNAL_CASES[case][0]})
        assert res.stats["route"] == "casadi", (case, res.stats["reason"])


def test_python_callable_input_works_or_falls_back_naming_the_input():
    res = rc_system().simulate(SIGNAL_T, inputs={"u": lambda t: np.sin(2.0 * t)},
                               rtol=1e-10, atol=1e-12)
    assert res.stats["route"] == "casadi" or (
        "input u" in res.stats["reason"] and "callable" in res.stats["reason"]), res.stats
    np.testing.assert_allclose(res["x"], sine_exact(SIGNAL_T, 2.0), atol=1e-7)


def test_white_noise_input_matches_an_explicit_method():
    noise = signals.white_noise(1.0, sample_time=0.1, seed=3)
    t = np.linspace(0, 1, 11)
    auto = rc_system().simulate(t, inputs={"u": noise}, rtol=1e-9, atol=1e-12)
    assert auto.stats["route"] == "casadi" or "input u" in auto.stats["reason"], auto.stats
    ref = rc_system().simulate(t, inputs={"u": noise}, method="RK45", rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(auto["x"], ref["x"], atol=1e-5)


def test_impulse_input_delivers_its_area():
    """An impulse of area 1 into x' = (u - x)/tau lifts x by 1/tau, then x decays."""
    res = rc_system().simulate(np.linspace(0, 3, 31),
                               inputs={"u": signals.impulse(1.0, t0=1.0, width=1e-3)},
                               rtol=1e-10, atol=1e-12)
    t = res.t
    after = t >= 1.5
    expected = (1 / TAU) * np.exp(-(t[after] - 1.0) / TAU)
    np.testing.assert_allclose(res["x"][after], expected, rtol=2e-3)


def test_outputs_of_a_bond_graph_on_the_default_route(ladder):
    """Outputs given to state_equations are computed on the default route too."""
    system = bs.BondGraph.from_text(ladder_text(SECTIONS)).state_equations(
        outputs={"v_last": "e(C16)", "i_first": "f(L1)"})
    res = ladder_run(system, rtol=1e-9, atol=1e-12)
    A, B = ladder_matrices(LADDER_R, LADDER_L, LADDER_C)
    exact = sine_response(A, B, LADDER_T)
    np.testing.assert_allclose(res["v_last"], exact[:, -1] / 0.2, atol=1e-6)
    np.testing.assert_allclose(res["i_first"], exact[:, 0] / 0.5, atol=1e-6)
    assert res.stats["route"] in ("casadi", "python") and res.stats["reason"]


# --- failures are told the truth ----------------------------------------------------------------

def test_blow_up_on_the_default_route_names_the_time():
    system = bs.System([x], [x**2])
    with pytest.raises(bs.SimulationError, match=r"t = 0\.99"):
        system.simulate(2.0, x0={"x": 1.0})
    res = system.simulate(2.0, x0={"x": 1.0}, partial=True)
    assert not res.success
    assert res.t[-1] < 1.0
    assert res.stats["reason"]


def test_sliding_mode_is_an_error_that_says_so():
    system = bs.System([x], [1 - 2 * sp.Heaviside(x - 0.5)])
    with pytest.raises(bs.SimulationError, match="sliding"):
        system.simulate(np.linspace(0, 2, 21))


def test_switch_in_time_on_the_default_route():
    """x' = heaviside(t - 1): x = max(t - 1, 0)."""
    system = bs.System([x], [sp.Heaviside(bs.t - 1)])
    t = np.linspace(0, 3, 31)
    res = system.simulate(t)
    np.testing.assert_allclose(res["x"], np.maximum(t - 1, 0), atol=1e-7)


# --- sweeps ---------------------------------------------------------------------------------------

SPACE = {"R1": [0.5, 1.0, 2.0, 4.0], "C16": [0.1, 0.2]}
METRICS = {"q16": "final(q_C16)", "pmax": "max(p_L1)", "vmin": "min(q_C1)"}


def ladder_with_defaults():
    system = bs.BondGraph.from_text(ladder_text(SECTIONS)).state_equations()
    return system.replace(params=ladder_params(LADDER_R, LADDER_L, LADDER_C))


def table_columns(table, names):
    return {name: np.asarray(table[name]) for name in names}


@pytest.fixture(scope="module")
def sweep_in_process():
    system = ladder_with_defaults()
    table = bs.sweep(system, SPACE, LADDER_T, METRICS, processes=1,
                     inputs={"E": signals.sine(1.0)})
    return system, table


def test_sweep_in_process_matches_single_runs(sweep_in_process):
    system, table = sweep_in_process
    assert list(table["R1"]) == [0.5, 0.5, 1.0, 1.0, 2.0, 2.0, 4.0, 4.0]
    assert all(not e for e in table["error"])
    for i in (0, 5):
        R = [table["R1"][i]] + LADDER_R[1:]
        C = LADDER_C[:-1] + [table["C16"][i]]
        A, B = ladder_matrices(R, LADDER_L, C)
        exact = sine_response(A, B, LADDER_T)
        assert table["q16"][i] == pytest.approx(exact[-1, -1], abs=1e-6)
        assert table["pmax"][i] == pytest.approx(exact[:, 0].max(), abs=1e-6)
        single = system.simulate(LADDER_T, inputs={"E": signals.sine(1.0)},
                                 params={"R1": table["R1"][i], "C16": table["C16"][i]})
        assert table["q16"][i] == pytest.approx(single["q_C16"][-1], rel=1e-9, abs=1e-15)


def test_sweep_on_two_local_processes_is_bitwise_equal(sweep_in_process):
    system, table = sweep_in_process
    two = bs.sweep(system, SPACE, LADDER_T, METRICS, processes=2,
                   inputs={"E": signals.sine(1.0)})
    names = ["R1", "C16", *METRICS]
    for name, column in table_columns(table, names).items():
        np.testing.assert_array_equal(np.asarray(two[name]), column, err_msg=name)
    assert list(two["error"]) == list(table["error"])


def test_sweep_on_a_dask_local_cluster_is_bitwise_equal(sweep_in_process):
    # dask[distributed] is in the test extra of pyproject.toml: this test must run, not skip
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert any(d.startswith("dask") for d in extras["optional-dependencies"]["test"])
    from distributed import Client, LocalCluster

    system, table = sweep_in_process
    # one worker process: the runs cross a process boundary in chunks (a second worker
    # would only add seconds of start-up on this loaded machine)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        on_dask = bs.sweep(system, SPACE, LADDER_T, METRICS, client=client,
                           inputs={"E": signals.sine(1.0)})
    for name, column in table_columns(table, ["R1", "C16", *METRICS]).items():
        np.testing.assert_array_equal(np.asarray(on_dask[name]), column, err_msg=name)


def test_monte_carlo_sweep_is_bitwise_equal_across_processes():
    from scipy import stats

    system = ladder_with_defaults()
    space = {"R1": stats.uniform(0.5, 2.0), "L1": [0.25, 0.5, 1.0]}
    kw = dict(samples=6, seed=11, inputs={"E": signals.sine(1.0)})
    one = bs.sweep(system, space, LADDER_T, {"q16": "final(q_C16)"}, processes=1, **kw)
    two = bs.sweep(system, space, LADDER_T, {"q16": "final(q_C16)"}, processes=2, **kw)
    for name in ("R1", "L1", "q16"):
        np.testing.assert_array_equal(np.asarray(two[name]), np.asarray(one[name]))
    assert len(set(np.asarray(one["R1"]).tolist())) == 6  # six draws, not one repeated


def first_impact(res):
    return res.events[0][1] if res.events else np.nan


def impacts(res):
    return float(len(res.events))


def default_method_is_careful(res):
    return float(res.stats["method"] not in NOT_FOR_STIFF)


def test_sweep_with_events_is_bitwise_equal_and_right():
    system = ball()
    impact = bs.Event("h", direction=-1, reset={"v": f"-{E_REST}*v"}, name="impact")
    space = {"g": [9.81, 3.7, 1.62]}
    kw = dict(x0={"h": H0}, events=[impact], rtol=1e-10, atol=1e-12)
    metrics = {"t1": first_impact, "n": impacts}
    one = bs.sweep(system, space, np.linspace(0, 2, 21), metrics, processes=1, **kw)
    two = bs.sweep(system, space, np.linspace(0, 2, 21), metrics, processes=2, **kw)
    for name in ("t1", "n"):
        np.testing.assert_array_equal(np.asarray(two[name]), np.asarray(one[name]))
    np.testing.assert_allclose(one["t1"], np.sqrt(2 * H0 / np.array(space["g"])), atol=1e-6)


def test_sweep_of_a_stiff_model_never_runs_on_explicit_or_lsoda():
    system = two_rates()
    table = bs.sweep(system, {"k": [1e5, 1e6]}, np.linspace(0, 2, 11),
                     {"careful": default_method_is_careful, "x_end": "final(x)"},
                     processes=1, x0={"x": 1.0, "y": 1.0})
    assert list(table["careful"]) == [1.0, 1.0]
    assert np.all(np.abs(table["x_end"]) < 1e-6)


# --- the numba back end is gone -----------------------------------------------------------------

def test_numba_backend_is_a_model_error_saying_it_was_removed():
    system = bs.System([x], [-x])
    with pytest.raises(bs.ModelError, match="removed") as caught:
        system.simulate(1, x0={"x": 1.0}, backend="numba")
    assert "numba" in str(caught.value)
    with pytest.raises(bs.ModelError, match="removed"):
        system.simulate(1, x0={"x": 1.0}, backend="numba", method="LSODA")
    with pytest.raises(bs.ModelError, match="removed"):
        bs.sweep(system, {}, 1, processes=1, backend="numba")
    with pytest.raises(bs.ModelError, match="removed"):
        bs.load(GALLERY / "rc_rl_circuit.toml").simulate(backend="numba")


def test_unknown_backend_is_named():
    with pytest.raises(bs.ModelError, match="cython"):
        bs.System([x], [-x]).simulate(1, backend="cython")


def test_fast_extra_is_casadi_not_numba():
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"]
    assert any(d.startswith("casadi") for d in extras["fast"])
    assert not any(d.startswith("numba") for d in extras["fast"])


# --- error paths ----------------------------------------------------------------------------------

@pytest.mark.parametrize("options, kind, named", [
    ({"method": "RK99"}, bs.ModelError, "RK99"),
    ({"method": "lsoda"}, bs.ModelError, "lsoda"),
    ({"method": 3}, TypeError, "method"),
    ({"rtol": -1.0}, bs.ModelError, "rtol"),
    ({"atol": 0.0}, bs.ModelError, "atol"),
    ({"rtol": "tight"}, TypeError, "rtol"),
    ({"max_steps": 0}, bs.ModelError, "max_steps"),
    ({"max_step": -1.0}, bs.ModelError, "max_step"),
    ({"first_step": float("nan")}, bs.ModelError, "first_step"),
    ({"options": {"rtol": 1e-3, "tolerance": 1}}, bs.ModelError, "tolerance"),
    ({"options": bs.SolverOptions(), "rtol": 1e-3}, TypeError, "rtol"),
    ({"tolerance": 1e-6}, TypeError, "tolerance"),
])
def test_bad_solver_settings_are_refused_naming_them(options, kind, named):
    system = bs.System([x], [-x])
    with pytest.raises(kind, match=named):
        system.simulate(1, x0={"x": 1.0}, **options)


def test_bad_run_values_on_the_default_route_are_named():
    system = bs.System([x], [-k * x + u], inputs=[u], params={k: None})
    with pytest.raises(bs.ModelError, match="k"):
        system.simulate(1, x0={"x": 1.0})  # no value for k
    with pytest.raises(bs.ModelError, match="k"):
        system.simulate(1, x0={"x": 1.0}, params={"k": float("nan")})
    with pytest.raises(bs.ModelError, match="increasing"):
        system.simulate([0.0, 2.0, 1.0], params={"k": 1.0})
    with pytest.raises(bs.ModelError, match="uu"):
        system.simulate(1, params={"k": 1.0}, inputs={"uu": 1.0})


def test_parameter_defaults_that_are_expressions_follow_the_run_values():
    m = sp.Symbol("m")
    system = bs.System([x], [-k * x], params={m: 2.0, k: 3 * m})
    t = np.linspace(0, 1, 11)
    np.testing.assert_allclose(system.simulate(t, x0=[1.0])["x"], np.exp(-6 * t), atol=1e-6)
    np.testing.assert_allclose(system.simulate(t, x0=[1.0], params={"m": 1.0})["x"],
                               np.exp(-3 * t), atol=1e-6)


def test_outputs_of_time_and_inputs_by_symbol_on_the_default_route():
    w = sp.Symbol("w")
    system = bs.System([x], [-x + u], inputs=[u], outputs=[w], g=[x * sp.cos(bs.t)])
    t = np.linspace(0, 2, 21)
    res = system.simulate(t, inputs={u: signals.step(1.0)}, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(res["x"], 1 - np.exp(-t), atol=1e-7)
    np.testing.assert_allclose(res["w"], (1 - np.exp(-t)) * np.cos(t), atol=1e-7)


def test_bad_method_in_a_sweep_and_a_model_is_named():
    system = bs.System([x], [-k * x], params={k: 1.0})
    with pytest.raises(bs.ModelError, match="RK99"):
        bs.sweep(system, {"k": [1, 2]}, 1, processes=1, method="RK99")
    with pytest.raises(bs.ModelError, match="tolerance"):
        bs.sweep(system, {"k": [1, 2]}, 1, processes=1, tolerance=1e-3)
    with pytest.raises(bs.ModelError, match="RK99"):
        bs.load(GALLERY / "rc_rl_circuit.toml").simulate(method="RK99")


@pytest.mark.parametrize("line, named", [('method = "RK99"', "RK99"), ("rtol = -1.0", "rtol"),
                                         ("tolerance = 1e-6", "tolerance")])
def test_bad_simulation_setting_in_a_file_is_named(tmp_path, capsys, line, named):
    text = (GALLERY / "rc_rl_circuit.toml").read_text()
    path = tmp_path / "bad.toml"
    path.write_text(text.replace("[simulation]", f"[simulation]\n{line}"))
    with pytest.raises(bs.ModelError, match=named):
        bs.load(path)
    code, _, err = in_process_cli(capsys, "check", str(path))
    assert code == 2 and named in err


# --- import weight and the command line -----------------------------------------------------------

def test_import_bondsim_is_light_and_a_default_run_stays_off_scipy_integrate():
    script = textwrap.dedent(f"""
        import sys
        import bondsim
        heavy = ("casadi", "scipy.integrate", "pint", "matplotlib", "pandas", "numba",
                 "sksundae", "control", "starlette", "dask", "distributed")
        print(sorted(m for m in heavy if m in sys.modules))
        model = bondsim.load({str(GALLERY / "rc_rl_circuit.toml")!r})
        res = model.simulate()
        print(res.stats["route"])
        print(sorted(m for m in ("scipy.integrate", "pint", "matplotlib") if m in sys.modules))
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    at_import, route, after_run = done.stdout.strip().splitlines()
    assert at_import == "[]"
    if route == "casadi":  # docs/performance.md: the CasADi route needs no scipy.integrate
        assert after_run == "[]"


def test_console_simulate_names_method_and_route(tmp_path):
    out_csv = tmp_path / "rc.csv"
    done = run_cli("simulate", str(GALLERY / "rc_rl_circuit.toml"), "-o", str(out_csv))
    assert done.returncode == 0, done.stderr
    first = done.stdout.splitlines()[0]
    assert any(f"{m} on the" in first for m in KNOWN_METHODS), first
    assert "route" in first
    data = np.genfromtxt(out_csv, delimiter=",", names=True)
    assert data.size == 1001  # points of the default grid (file gives t_end only)


GALLERY_SAMPLE = ["rc_rl_circuit", "algebraic_loop", "relay", "quarter_car",
                  "parallel_capacitors"]


@pytest.mark.parametrize("name", GALLERY_SAMPLE)
def test_cli_check_equations_simulate_on_gallery_files(capsys, name):
    path = str(GALLERY / f"{name}.toml")
    for command in ("check", "equations", "simulate"):
        code, out, err = in_process_cli(capsys, command, path)
        assert code == 0, (command, err)
        assert out.strip()
    first = out.splitlines()[0]
    assert first.startswith("Simulated") and "route" in first, first


def test_cli_simulate_of_a_file_naming_a_method_reports_it(tmp_path, capsys):
    text = (GALLERY / "rc_rl_circuit.toml").read_text()
    path = tmp_path / "rc_radau.toml"
    path.write_text(text.replace("[simulation]", '[simulation]\nmethod = "Radau"'))
    code, out, err = in_process_cli(capsys, "simulate", str(path))
    assert code == 0, err
    assert "Radau" in out.splitlines()[0]


# --- hybrid runs: the same default ---------------------------------------------------------

def test_hybrid_run_of_a_stiff_mode_never_runs_on_explicit_or_lsoda():
    """The issue's rule holds for every default run: a hybrid run's modes are integrated by
    the same back end, and a stiff mode must not land on LSODA by default."""
    stiff = bs.System([x, y], [-1e6 * x + u, -y], inputs=[u])
    tick = bs.Transition("a", "a", "t - 0.5", direction=1, name="tick")
    res = bs.simulate_hybrid({"a": stiff}, [tick], np.linspace(0, 1, 11), "a",
                             x0={"x": 1.0, "y": 1.0})
    assert res.success
    np.testing.assert_allclose(res["y"][-1], np.exp(-1.0), rtol=1e-5)
    methods = {m.strip() for m in res.stats["method"].split(",")}
    assert not methods & NOT_FOR_STIFF, res.stats


def test_hybrid_run_reports_only_methods_that_ran():
    mild = bs.System([x], [-x])
    tick = bs.Transition("a", "a", "t - 0.5", direction=1, name="tick")
    res = bs.simulate_hybrid({"a": mild}, [tick], np.linspace(0, 1, 11), "a", x0={"x": 1.0})
    np.testing.assert_allclose(res["x"][-1], np.exp(-1.0), rtol=1e-5)
    methods = [m.strip() for m in res.stats["method"].split(",")]
    assert set(methods) <= KNOWN_METHODS, res.stats  # "auto" is a request, not a method
