"""bondsim's default simulation route against CasADi's CVODES with JIT-compiled C.

Three models of issue 15, t in [0, 50], 1,001 output points, rtol 1e-6, atol 1e-9:

- RLC ladder of 16 and of 128 sections (32 and 256 states, R = 1, L = 0.5, C = 0.2)
  driven by E = sin t (the bond graph of ``derivation_scaling.rlc_ladder``);
- a chain of 20 masses with cubic (Duffing) springs and dampers driven by F = 2 sin t
  (40 states, written as a System from its equations).

Baselines in the same process: CasADi's ``cvodes`` integrator on a hand-written SX model with
``jit=True`` (the system C compiler), and a hand-written vectorized numpy right-hand side with
its Jacobian on scipy's LSODA. bondsim runs with nothing set beyond the model (the default
``method="auto"``). Accuracy is the largest state error against a tight reference (CasADi
CVODES at rtol 1e-12, atol 1e-14). First calls are timed from a model not seen before in the
process, with an empty disk cache (a fresh ``bondsim.config.JIT_CACHE`` folder), in rounds:
bondsim's calls 1, 2 and 3 back to back (the second writes the C source and starts the
compiler in the background), then calls until one runs the compiled integrator; CasADi's
first call includes its JIT compilation (the CPU time of this process does not count the
compiler's: it is a child process, for CasADi as for bondsim).

Run: ``python benchmarks/casadi_comparison.py [--repeat 7] [--first-rounds 3]
[--compile-from 1|2]`` (``--compile-from 1``: compile from the first run on, to compare;
``--repeat 0``: the first calls only).
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time

import casadi as ca
import numpy as np
import sympy
from derivation_scaling import rlc_ladder
from scipy.integrate import solve_ivp

import bondsim as bs
import bondsim.config as config
from bondsim.signals import sine
from bondsim.simulate import casadi_route
from bondsim.simulate.jit import wait_for_compilations

R, L, C = 1.0, 0.5, 0.2
M, K, EPS, B = 1.0, 4.0, 0.5, 0.1
T_EVAL = np.linspace(0.0, 50.0, 1001)
RTOL, ATOL = 1e-6, 1e-9


def ladder_model(sections: int):
    """The bondsim System, its run arguments, and the hand-written CasADi and numpy forms."""
    system = rlc_ladder(sections).state_equations()
    params = {**{f"R{k}": R for k in range(1, sections + 1)},
              **{f"L{k}": L for k in range(1, sections + 1)},
              **{f"C{k}": C for k in range(1, sections + 1)}}
    names = [s.name for s in system.states]  # p_L1, q_C1, p_L2, ...

    def casadi_ode(x, t):
        p, q = x[0::2], x[1::2]
        i, v = p / L, q / C
        rows = []
        for k in range(sections):
            rows.append((ca.sin(t) if k == 0 else v[k - 1]) - R * i[k] - v[k])
            rows.append(i[k] - (i[k + 1] if k < sections - 1 else 0))
        return ca.vertcat(*rows)

    jac = np.zeros((2 * sections, 2 * sections))
    for k in range(sections):
        pk, qk = 2 * k, 2 * k + 1
        jac[pk, pk], jac[pk, qk], jac[qk, pk] = -R / L, -1 / C, 1 / L
        if k > 0:
            jac[pk, qk - 2] = 1 / C
        if k < sections - 1:
            jac[qk, pk + 2] = -1 / L

    def numpy_rhs(t, y):
        p, q = y[0::2], y[1::2]
        i, v = p / L, q / C
        out = np.empty_like(y)
        out[0::2] = np.concatenate(([np.sin(t)], v[:-1])) - R * i - v
        out[1::2] = i - np.concatenate((i[1:], [0.0]))
        return out

    run = {"inputs": {"E": sine(1.0)}, "params": params}
    return system, run, names, casadi_ode, numpy_rhs, (lambda t, y: jac)


def duffing_system(masses: int) -> bs.System:
    """m x_k'' = -k d_k - eps d_k^3 + k d_{k+1} + eps d_{k+1}^3 - b x_k' (+ F on the first),
    d_k = x_k - x_{k-1} (x_0 = 0 is the wall), the last mass free on its right."""
    x = sympy.symbols(f"x1:{masses + 1}")
    v = sympy.symbols(f"v1:{masses + 1}")
    m, k, eps, b, force = sympy.symbols("m k eps b F")

    def spring(d):
        return k * d + eps * d**3

    f = list(v)
    for j in range(masses):
        left = spring(x[j] - (x[j - 1] if j else 0))
        right = spring(x[j + 1] - x[j]) if j < masses - 1 else 0
        f.append((-left + right - b * v[j] + (force if j == 0 else 0)) / m)
    return bs.System([*x, *v], f, inputs=[force], params={m: M, k: K, eps: EPS, b: B})


def duffing_model(masses: int):
    system = duffing_system(masses)
    names = [s.name for s in system.states]

    def casadi_ode(y, t):
        x, v = y[:masses], y[masses:]
        rows = [v[j] for j in range(masses)]
        for j in range(masses):
            d = x[j] - (x[j - 1] if j else 0)
            left = K * d + EPS * d**3
            if j < masses - 1:
                e = x[j + 1] - x[j]
                right = K * e + EPS * e**3
            else:
                right = 0
            rows.append((-left + right - B * v[j] + (2 * ca.sin(t) if j == 0 else 0)) / M)
        return ca.vertcat(*rows)

    def numpy_rhs(t, y):
        x, v = y[:masses], y[masses:]
        d = np.diff(np.concatenate(([0.0], x)))
        s = K * d + EPS * d**3
        right = np.concatenate((s[1:], [0.0]))
        a = (-s + right - B * v) / M
        a[0] += 2 * np.sin(t) / M
        return np.concatenate((v, a))

    def numpy_jac(t, y):
        x = y[:masses]
        d = np.diff(np.concatenate(([0.0], x)))
        ks = K + 3 * EPS * d**2  # stiffness of each spring
        jac = np.zeros((2 * masses, 2 * masses))
        jac[:masses, masses:] = np.eye(masses)
        for j in range(masses):
            row = masses + j
            jac[row, j] -= ks[j] / M
            if j:
                jac[row, j - 1] += ks[j] / M
            if j < masses - 1:
                jac[row, j] -= ks[j + 1] / M
                jac[row, j + 1] += ks[j + 1] / M
            jac[row, row] = -B / M
        return jac

    run = {"inputs": {"F": sine(2.0)}}
    return system, run, names, casadi_ode, numpy_rhs, numpy_jac


def casadi_integrator(ode_of, size: int, jit: bool, rtol=RTOL, atol=ATOL):
    x, t = ca.SX.sym("x", size), ca.SX.sym("t")
    options = {"abstol": atol, "reltol": rtol}
    if jit:
        options |= {"jit": True, "compiler": "shell", "jit_options": {"verbose": False}}
    return ca.integrator("casadi", "cvodes", {"x": x, "t": t, "ode": ode_of(x, t)}, 0.0,
                         T_EVAL[1:], options)


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


ROUNDS: dict = {}  # label -> the CPU time of each function in each round


def interleaved(functions, repeat: int, label: str = "") -> list[tuple[float, float]]:
    """The best wall time and the best CPU time of each function, run in turn `repeat`
    times (the CPU time of this process is less disturbed by other jobs on the machine);
    the CPU times of every round are kept in `ROUNDS` for the median of the ratios."""
    times = [[] for _ in functions]
    for _ in range(repeat):
        for fn, spent in zip(functions, times):
            start, cpu = time.perf_counter(), time.process_time()
            fn()
            spent.append((time.perf_counter() - start, time.process_time() - cpu))
    ROUNDS[label] = [[c for _, c in spent] for spent in times]
    return [(min(w for w, _ in spent), min(c for _, c in spent)) for spent in times]


def median_ratio(label: str) -> float:
    """The median over the rounds of bondsim's CPU time over CasADi JIT's in the same
    round (robust to the load drifting between rounds)."""
    ours, theirs = ROUNDS[label][0], ROUNDS[label][1]
    return float(np.median(np.array(ours) / np.array(theirs)))


def compiled_code(reason: str) -> bool:
    """Whether a run's reason says it ran an integrator compiled to C."""
    return "an integrator compiled to C" in reason


def cpu_with_children() -> float:
    """CPU time of this process and of its children that ended (a compiler it waited for)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def first_calls(make, run: dict, size: int, casadi_ode) -> dict:
    """One round of first calls: wall and CPU time of bondsim's calls 1, 2 and 3 on a System
    not seen before (an empty disk cache), the call (and the time from the first call's
    start) at which compiled code first runs, calls made back to back until then; and
    CasADi's first call with its JIT."""
    previous = config.JIT_CACHE
    y0 = np.zeros(size)
    with tempfile.TemporaryDirectory() as folder:
        config.JIT_CACHE = folder
        fresh, _, _, _, _, _ = make()
        calls, reasons = [], []
        begin, total = time.perf_counter(), cpu_with_children()
        while len(calls) < 3 or (not compiled_code(reasons[-1])
                                 and time.perf_counter() - begin < 60.0):
            start, cpu = time.perf_counter(), time.process_time()
            res = fresh.simulate(T_EVAL, **run)
            calls.append((time.perf_counter() - start, time.process_time() - cpu))
            reasons.append(res.stats["reason"].rsplit("; ", 1)[-1])
        ready = time.perf_counter() - begin
        wait_for_compilations()
        config.JIT_CACHE = previous
    spent = cpu_with_children() - total  # bondsim's calls and its compiler, CPU
    start, cpu = time.perf_counter(), cpu_with_children()
    jitted = casadi_integrator(casadi_ode, size, jit=True)
    jitted(x0=y0)
    casadi = (time.perf_counter() - start, cpu_with_children() - cpu)
    compiled = next((i for i, r in enumerate(reasons) if compiled_code(r)), None)
    return {"calls": calls, "reasons": reasons, "casadi": casadi, "ready": ready,
            "spent": spent,
            "compiled_at": None if compiled is None else compiled + 1}


def measure(label: str, make, repeat: int, first_rounds: int = 3) -> dict:
    system, run, names, casadi_ode, numpy_rhs, numpy_jac = make()
    size = len(names)
    y0 = np.zeros(size)
    reference = casadi_integrator(casadi_ode, size, jit=False, rtol=1e-12, atol=1e-14)
    exact = np.hstack([y0[:, None], np.asarray(reference(x0=y0)["xf"])])

    # first calls: bondsim from a fresh System and an empty disk cache, its calls 1, 2, 3
    # back to back, then calls until the one that runs compiled code; CasADi with its JIT
    firsts = [first_calls(make, run, size, casadi_ode) for _ in range(first_rounds)]
    if not repeat:  # the first calls only
        return {"model": label, "states": size, "firsts": firsts}
    for _ in range(2):  # compiled (or loaded) outside the timing
        system.simulate(T_EVAL, **run)
    wait_for_compilations()
    res = system.simulate(T_EVAL, **run)
    jitted = casadi_integrator(casadi_ode, size, jit=True)
    plain = casadi_integrator(casadi_ode, size, jit=False)
    # interleaved, best of `repeat` each: the machine's load drifts during a measurement
    ours, theirs, theirs_plain = interleaved(
        [lambda: system.simulate(T_EVAL, **run), lambda: jitted(x0=y0),
         lambda: plain(x0=y0)], repeat, label)
    hand = best(lambda: solve_ivp(numpy_rhs, (0, 50), y0, method="LSODA", t_eval=T_EVAL,
                                  jac=numpy_jac, rtol=RTOL, atol=ATOL), max(repeat // 3, 1))
    casadi_x = np.hstack([y0[:, None], np.asarray(jitted(x0=y0)["xf"])])
    ours_x = np.vstack([res[name] for name in names])
    hand_x = solve_ivp(numpy_rhs, (0, 50), y0, method="LSODA", t_eval=T_EVAL, jac=numpy_jac,
                       rtol=RTOL, atol=ATOL).y
    return {
        "model": label, "states": size, "route": res.stats["route"],
        "method": res.stats["method"], "reason": res.stats["reason"],
        "ours": ours[0], "casadi": theirs[0], "casadi_vm": theirs_plain[0], "numpy": hand,
        "ours_cpu": ours[1], "casadi_cpu": theirs[1], "median_ratio": median_ratio(label),
        "firsts": firsts,
        "err_ours": float(np.max(np.abs(ours_x - exact))),
        "err_casadi": float(np.max(np.abs(casadi_x - exact))),
        "err_numpy": float(np.max(np.abs(hand_x - exact))),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15)
    parser.add_argument("--first-rounds", type=int, default=3)
    parser.add_argument("--compile-from", type=int, default=None,
                        help="the run from which the integrator is compiled (1 or 2)")
    parser.add_argument("--markdown", action="store_true")
    args = parser.parse_args()
    if args.compile_from is not None:
        casadi_route._COMPILE_FROM_RUN = args.compile_from
    models = [("RLC ladder, 16 sections", lambda: ladder_model(16)),
              ("RLC ladder, 128 sections", lambda: ladder_model(128)),
              ("Duffing chain, 20 masses", lambda: duffing_model(20))]
    print(f"{platform.processor() or platform.machine()}, Python {platform.python_version()}, "
          f"casadi {ca.__version__}, bondsim {getattr(bs, '__version__', '')}, "
          f"{time.strftime('%Y-%m-%d', time.gmtime())}")
    rows = [measure(label, make, args.repeat, args.first_rounds) for label, make in models]
    steady = [r for r in rows if "ours" in r]
    print("\n| model | states | bondsim default (ms) | CasADi cvodes JIT (ms) | ratio | "
          "ratio of CPU times | median of the rounds' CPU ratios | CasADi without JIT (ms) | "
          "numpy RHS, LSODA (ms) |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in steady:
        print(f"| {r['model']} | {r['states']} | {1e3 * r['ours']:.1f} | {1e3 * r['casadi']:.1f} "
              f"| {r['ours'] / r['casadi']:.2f} | {r['ours_cpu'] / r['casadi_cpu']:.2f} | "
              f"{r['median_ratio']:.2f} | "
              f"{1e3 * r['casadi_vm']:.1f} | {1e3 * r['numpy']:.1f} |")
    print("\nFirst calls, wall s, each round: bondsim's calls 1, 2, 3 on a new System with an "
          "empty disk cache (CPU s of this process in brackets), CasADi's first call with JIT "
          "(CPU s with its compiler's in brackets), the ratios of the wall times to it, the "
          "call at which compiled code first ran (s from the first call's start; the wall "
          "time of that call, which loads the library), and the CPU s of bondsim's calls up "
          "to then with its compiler's")
    print("\n| model | round | call 1 | call 2 | call 3 | CasADi first with JIT | 1 / CasADi | "
          "(1 + 2) / CasADi | (1 + 2 + 3) / CasADi | slowest call / CasADi | compiled from | "
          "CPU up to then |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        for k, f in enumerate(r["firsts"]):
            (w1, c1), (w2, c2), (w3, c3) = f["calls"][:3]
            cw, cc = f["casadi"]
            at = "never" if f["compiled_at"] is None else \
                f"call {f['compiled_at']} ({f['ready']:.2f} s), " \
                f"{f['calls'][f['compiled_at'] - 1][0]:.3f}"
            print(f"| {r['model']} | {k + 1} | {w1:.3f} ({c1:.3f}) | {w2:.3f} ({c2:.3f}) | "
                  f"{w3:.3f} ({c3:.3f}) | {cw:.3f} ({cc:.3f}) | {w1 / cw:.2f} | "
                  f"{(w1 + w2) / cw:.2f} | {(w1 + w2 + w3) / cw:.2f} | "
                  f"{max(w1, w2, w3) / cw:.2f} | {at} | {f['spent']:.2f} |")
    print("\nMedians over the rounds of the wall-time ratios to CasADi's first call with JIT:")
    print("\n| model | 1 / CasADi | (1 + 2) / CasADi | (1 + 2 + 3) / CasADi | "
          "slowest call / CasADi |")
    print("|---|---:|---:|---:|---:|")
    for r in rows:
        cells = []
        for upto, op in ((1, sum), (2, sum), (3, sum), (3, max)):
            wall = np.median([op(w for w, _ in f["calls"][:upto]) / f["casadi"][0]
                              for f in r["firsts"]])
            cells.append(f"{wall:.2f}")
        print(f"| {r['model']} | " + " | ".join(cells) + " |")
    print("\n| model | error bondsim | error CasADi | error numpy/LSODA |")
    print("|---|---:|---:|---:|")
    for r in steady:
        print(f"| {r['model']} | {r['err_ours']:.1e} | {r['err_casadi']:.1e} | "
              f"{r['err_numpy']:.1e} |")
    print()
    for r in steady:
        print(f"- {r['model']}: route {r['route']}, {r['method']}: {r['reason']}")


if __name__ == "__main__":
    main()
