"""Runs with events and piecewise functions: the CasADi route against the Python route.

- the bouncing ball of ``examples/bouncing_ball.py`` (restitution 0.8, t in [0, 3], 1,001
  outputs, rtol 1e-9, atol 1e-12, 8 impacts), default route (CasADi, events located between
  its runs) against LSODA and CVODE on the Python route; the event times against the closed
  form sqrt(2h/g) (1 + 2*0.8 + 2*0.8**2 + ...);
- the 20-mass Duffing chain of ``casadi_comparison.py`` (40 states, F = 2 sin t, t in
  [0, 50], 1,001 outputs, rtol 1e-6, atol 1e-9) with a passing event (the first mass
  crossing 0.5 upwards) and a terminal one (the last mass reaching 3), default route
  (with and without the events) against LSODA and CVODE; the event times and the states
  against a tight reference (CVODE at rtol 1e-11);
- the same chain with an event that resets a state (the first mass slowed by 10 % at each
  upward crossing of 0.5, 5 times), against the same reference;
- the gallery's ``air_tanks`` (a Piecewise valve law, t in [0, 120], 1,001 outputs, rtol
  1e-8, atol 1e-10): the default route (now CasADi) against BDF (the method its file names)
  and CVODE on the Python route, the largest difference of the states.

Each run is repeated (best of `--repeat`, after an untimed first run that compiles); CPU
time of the process. Run: ``python benchmarks/casadi_events.py [--repeat 5]``.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import time

import numpy as np

import bondsim as bs
from bondsim.io import load

HERE = pathlib.Path(__file__).resolve().parent
TIMES: dict = {}  # CPU seconds of each run, for the ratios


def best(fn, repeat: int) -> tuple[float, object]:
    result = fn()  # untimed: code generation and compilation
    spent = []
    for _ in range(repeat):
        start = time.process_time()
        result = fn()
        spent.append(time.process_time() - start)
    return min(spent), result


def ball_rows(repeat: int) -> list[str]:
    ball = bs.BondGraph.from_text("""
        Se:weight -> 1:v     effort = -m*g
        1:v -> I:m
        1:v -> Dq:h
    """).state_equations()
    impact = bs.Event("q_h", direction=-1, reset={"p_m": "-0.8*p_m"}, name="impact")
    first = math.sqrt(2 / 9.81)
    exact = np.cumsum([first] + [2 * first * 0.8**k for k in range(1, 6)])
    rows = []
    for method in (None, "LSODA", "CVODE"):
        def run(method=method):
            return ball.simulate(3, x0={"q_h": 1.0}, params={"m": 0.1, "g": 9.81},
                                 events=[impact], rtol=1e-9, atol=1e-12, method=method)
        spent, res = best(run, repeat)
        times = np.array([e.t for e in res.events])
        error = float(np.max(np.abs(times[:6] - exact))) if times.size >= 6 else math.nan
        height = float(np.max(np.abs(res["q_h"] - ball_height(res.t))))
        rows.append(f"| bouncing ball | {method or 'default'} | {res.stats['route']} | "
                    f"{1e3 * spent:.1f} | {len(res.events)} | {error:.1e} (impact times), "
                    f"{height:.1e} (height) |")
        TIMES[("ball", method)] = spent
    return rows


def ball_height(t: np.ndarray, g: float = 9.81, e: float = 0.8) -> np.ndarray:
    """The height of the ball dropped from 1 m (closed form, parabola after parabola)."""
    first = math.sqrt(2 / g)
    impacts = np.cumsum([first] + [2 * first * e**k for k in range(1, 40)])
    k = np.searchsorted(impacts, t, side="left")  # impacts before t
    start = np.where(k == 0, 0.0, impacts[np.maximum(k - 1, 0)])
    speed = np.where(k == 0, 0.0, e ** k * math.sqrt(2 * g))
    base = np.where(k == 0, 1.0, 0.0)
    s = t - start
    return base + speed * s - 0.5 * g * s * s


def chain_rows(repeat: int) -> list[str]:
    from casadi_comparison import T_EVAL, duffing_system

    from bondsim.signals import sine

    chain = duffing_system(20)
    events = [bs.Event("x1 - 0.5", direction=1, name="x1 up"),
              bs.Event("x20 - 3", direction=1, terminal=True, name="x20 at 3")]

    def tight():  # the reference: CVODE on the Python route at rtol 1e-11
        return chain.simulate(T_EVAL, inputs={"F": sine(2.0)}, events=events, rtol=1e-11,
                              atol=1e-13, method="CVODE")

    reference = tight()
    exact = np.array([e.t for e in reference.events])
    rows = []
    for method, with_events in ((None, False), (None, True), ("LSODA", True),
                                ("CVODE", True)):
        def run(method=method, with_events=with_events):
            return chain.simulate(T_EVAL, inputs={"F": sine(2.0)},
                                  events=events if with_events else None,
                                  rtol=1e-6, atol=1e-9, method=method)
        spent, res = best(run, repeat)
        times = np.array([e.t for e in res.events])
        if with_events:
            error = float(np.max(np.abs(times - exact))) if times.size == exact.size \
                else math.nan
            state = float(np.max(np.abs(res.x - reference.x)))
            note = f"{error:.1e} (event times), {state:.1e} (states)"
        else:
            note = "(no events)"
        rows.append(f"| Duffing chain, 20 masses | {method or 'default'} | "
                    f"{res.stats['route']} | {1e3 * spent:.1f} | {len(res.events)} | "
                    f"{note} |")
        TIMES[("chain", method, with_events)] = spent
    return rows


def kick_rows(repeat: int) -> list[str]:
    """The chain with an event that resets a state (the first mass slowed by 10 % each
    time it crosses 0.5 upwards): each restart integrates again from there."""
    from casadi_comparison import T_EVAL, duffing_system

    from bondsim.signals import sine

    chain = duffing_system(20)
    kick = [bs.Event("x1 - 0.5", direction=1, reset={"v1": "0.9*v1"}, name="kick")]

    def run(method=None, rtol=1e-6, atol=1e-9):
        return chain.simulate(T_EVAL, inputs={"F": sine(2.0)}, events=kick, rtol=rtol,
                              atol=atol, method=method)

    reference = run("CVODE", 1e-11, 1e-13)
    exact = np.array([e.t for e in reference.events])
    rows = []
    for method in (None, "LSODA", "CVODE"):
        spent, res = best(lambda method=method: run(method), repeat)
        times = np.array([e.t for e in res.events])
        error = float(np.max(np.abs(times - exact))) if times.size == exact.size else math.nan
        state = float(np.max(np.abs(res.x - reference.x)))
        rows.append(f"| Duffing chain, 5 resets | {method or 'default'} | {res.stats['route']} "
                    f"| {1e3 * spent:.1f} | {len(res.events)} | {error:.1e} (event times), "
                    f"{state:.1e} (states) |")
        TIMES[("kick", method)] = spent
    return rows


def tank_rows(repeat: int) -> list[str]:
    model = load(HERE.parent / "examples" / "gallery" / "air_tanks.toml")
    rows, reference = [], None
    for method in ("auto", "BDF", "CVODE"):
        spent, res = best(lambda method=method: model.simulate(method=method), repeat)
        reference = res if reference is None else reference
        diff = float(np.max(np.abs(res.x - reference.x)))
        rows.append(f"| air_tanks | {method} | {res.stats['route']} | {1e3 * spent:.1f} | "
                    f"| {diff:.1e} (of {np.max(np.abs(reference.x)):.0f}) |")
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    print("| model | method | route | CPU (ms) | events | largest error or difference |")
    print("|---|---|---|---:|---:|---:|")
    rows = ball_rows(args.repeat) + chain_rows(args.repeat) + kick_rows(args.repeat)
    for row in rows + tank_rows(args.repeat):
        print(row)
    spent = TIMES
    print(f"\nratios: bouncing ball default / LSODA "
          f"{spent['ball', None] / spent['ball', 'LSODA']:.2f}; Duffing chain default with "
          f"events / without {spent['chain', None, True] / spent['chain', None, False]:.2f}, "
          f"default / CVODE {spent['chain', None, True] / spent['chain', 'CVODE', True]:.2f}; "
          f"with 5 resets default / CVODE {spent['kick', None] / spent['kick', 'CVODE']:.2f}, "
          f"default / without events {spent['kick', None] / spent['chain', None, False]:.2f}")


if __name__ == "__main__":
    main()
