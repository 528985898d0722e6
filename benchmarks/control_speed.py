"""Control design speed: `place`, `lqr` and `tune_pid` on plants of 4, 16 and 64 states.

Plants: chains of n/2 masses on springs and dampers (a force on the first mass, the position of
the last measured), as numeric LinearSystems. `place` and `lqr` are timed against
python-control's `place` and `lqr` on the same matrices, in the same process (bondsim adds its
feasibility checks: controllability with named hidden modes). `tune_pid` has no
python-control counterpart; it tunes a modal plant (poles spread over -1..-10, unit DC gain)
of the same size, and its baseline is one python-control closed-loop step response
(`feedback` + `step_response`), so the ratio says how many such evaluations the tuning costs.

Run: ``python benchmarks/control_speed.py``.
"""

from __future__ import annotations

import time
import warnings

import control
import numpy as np

import bondsim as bs


def chain(n_states: int) -> bs.LinearSystem:
    """x'' of n/2 unit masses joined by springs k = 1 and dampers b = 0.2, wall at the left."""
    n = n_states // 2
    K = 2 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1)
    K[-1, -1] = 1.0
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -0.2 * K]])
    B = np.zeros((2 * n, 1))
    B[n, 0] = 1.0
    C = np.zeros((1, 2 * n))
    C[0, n - 1] = 1.0
    return bs.LinearSystem(A, B, C, [[0.0]])


def best(fn, repeat: int = 3) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    print("| states | place (s) | control.place (s) | ratio | lqr (s) | control.lqr (s) | ratio |"
          " tune_pid (s) | one control step response (s) | ratio |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for n in (4, 16, 64):
        print(row(n))


def row(n: int) -> str:
    """One table row: the timings at `n` states."""
    lin = chain(n)
    poles = -np.linspace(1.0, 3.0, n)
    Q, R = np.eye(n), np.eye(1)
    ours_place = best(lambda: bs.place(lin, poles))
    theirs_place = best(lambda: control.place(lin.A, lin.B, poles))
    ours_lqr = best(lambda: bs.lqr(lin, Q, R))
    theirs_lqr = best(lambda: control.lqr(lin.A, lin.B, Q, R))
    rates = np.linspace(1.0, 10.0, n)
    modal = bs.LinearSystem(np.diag(-rates), np.ones((n, 1)), rates[None, :] / n, [[0.0]])
    plant = control.ss(modal.A, modal.B, modal.C, modal.D)
    loop = control.feedback(control.tf([2.0, 1.0], [1.0, 0.0]) * plant, 1)
    t = np.linspace(0, 10, 2001)
    one_step = best(lambda: control.step_response(loop, t))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ours_tune = best(lambda: bs.tune_pid(modal, settling_time=4.0, overshoot=10.0,
                                                 settling_threshold=0.1), repeat=1)
        tune = f"{ours_tune:.2f} | {one_step:.4f} | {ours_tune / one_step:.0f}"
    except bs.ModelError as error:
        tune = f"fails: {str(error)[:40]} | {one_step:.4f} | -"
    return (f"| {n} | {ours_place:.4f} | {theirs_place:.4f} | "
            f"{ours_place / theirs_place:.1f} | {ours_lqr:.4f} | {theirs_lqr:.4f} | "
            f"{ours_lqr / theirs_lqr:.1f} | {tune} |")


if __name__ == "__main__":
    main()
