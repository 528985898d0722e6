"""Derivation scaling: build, assign causality, derive state equations, extract A and B.

Two families built through the API: the RLC ladder ``Se -> N x [1{R, I} -> 0{C}]`` and a
mass-spring-damper chain ``Se -> 1{m1, b1} -> 0{k1} -> 1{m2, b2} -> 0{k2} -> ...``, from 16
to 2000 states. As a baseline in the same process, the same equation sets are handed whole to
``sympy.solve`` (what slower tools do) for the small sizes, and the ratio is reported.

From text (issue 15): the RLC ladder written in the bond-list syntax, from the text to the
linearized A, B, C, D (``BondGraph.from_text`` -> ``state_equations`` -> ``linearize``), from
1,000 to ``--text-max`` states (10,000 by default; 100,000 with ``--text-max 100000``), with
the growth of the total per 10x more states; a linear graph of that size takes the linear fast
path (``bondsim.bondgraph.linear``), and up to ``--general-max`` states the same text is also
derived on the general route in the same process (the baseline, with the ratio); and a
Duffing chain (masses, dampers and cubic springs ``effort = a*q + c*q**3``) of ``--duffing``
states from the text to the compiled right-hand side (``compile_system``). Times are wall
and CPU (``time.process_time``): on a machine shared with other jobs the CPU time is the
better estimate of an unloaded run.

Run: ``python benchmarks/derivation_scaling.py [--max-states 2000] [--text-max 10000]
[--duffing 1000] [--general-max 10000] [--skip-api]``.
"""

from __future__ import annotations

import argparse
import datetime
import gc
import os
import platform
import time

import sympy

import bondsim as bs
from bondsim import config
from bondsim.simulate.compiled import compile_system


def rlc_ladder(sections: int) -> bs.BondGraph:
    """Se -> sections x [1{R, I} -> 0{C}]: 2 states a section."""
    bg = bs.BondGraph(name=f"rlc{sections}")
    previous = bg.add(bs.Se("E")).name
    for k in range(1, sections + 1):
        series, node = bg.add(bs.One(f"s{k}")), bg.add(bs.Zero(f"n{k}"))
        for element in (bs.R(f"R{k}"), bs.I(f"L{k}"), bs.C(f"C{k}")):
            bg.add(element)
        bg.connect(previous, series)
        bg.connect(series, f"R{k}")
        bg.connect(series, f"L{k}")
        bg.connect(series, node)
        bg.connect(node, f"C{k}")
        previous = node.name
    return bg


def msd_chain(masses: int) -> bs.BondGraph:
    """Se -> 1{m1, b1} -> 0{k1} -> 1{m2, b2} -> ... -> 0{k_n}: 2 states a mass."""
    bg = bs.BondGraph(name=f"msd{masses}")
    bg.add(bs.Se("F"))
    previous = "F"
    for k in range(1, masses + 1):
        velocity, spring = bg.add(bs.One(f"v{k}")), bg.add(bs.Zero(f"s{k}"))
        for element in (bs.I(f"m{k}"), bs.R(f"b{k}"), bs.C(f"k{k}")):
            bg.add(element)
        bg.connect(previous, velocity)
        bg.connect(velocity, f"m{k}")
        bg.connect(velocity, f"b{k}")
        bg.connect(velocity, spring)
        bg.connect(spring, f"k{k}")
        previous = spring.name
    return bg


FAMILIES = {"RLC ladder": rlc_ladder, "mass-spring-damper chain": msd_chain}


def measure(make, n_states: int) -> dict[str, float]:
    """Seconds for each stage on a fresh graph with `n_states` states."""
    times = {}
    start = time.perf_counter()
    bg = make(n_states // 2)
    times["build"] = time.perf_counter() - start
    start = time.perf_counter()
    bg.assign_causality()
    times["causality"] = time.perf_counter() - start
    start = time.perf_counter()
    system = bg.state_equations()
    times["equations"] = time.perf_counter() - start
    start = time.perf_counter()
    lin = system.linearize()
    times["A, B"] = time.perf_counter() - start
    times["total"] = sum(times.values())
    assert len(system.states) == n_states and lin.A.shape == (n_states, n_states)
    return times


def solve_baseline(make, n_states: int) -> float:
    """Seconds for sympy.solve on the whole flat equation set of the same model."""
    eqset = make(n_states // 2).equation_set()
    start = time.perf_counter()
    solution = sympy.solve([eq.residual for eq in eqset.equations], eqset.unknowns, dict=True)
    elapsed = time.perf_counter() - start
    assert len(solution) == 1
    return elapsed


def ladder_text(sections: int) -> str:
    """The RLC ladder in the bond-list syntax: 2 states a section."""
    lines = ["Se:E -> 1:s1"]
    for k in range(1, sections + 1):
        lines += [f"1:s{k} -> R:R{k}", f"1:s{k} -> I:L{k}", f"1:s{k} -> 0:n{k}",
                  f"0:n{k} -> C:C{k}"]
        if k < sections:
            lines.append(f"0:n{k} -> 1:s{k + 1}")
    return "\n".join(lines)


def duffing_text(masses: int) -> str:
    """A chain of masses with dampers and cubic springs, driven by a force: 2 states a mass."""
    lines = ["Se:F -> 1:v1"]
    for k in range(1, masses + 1):
        lines += [f"1:v{k} -> I:m{k}", f"1:v{k} -> R:b{k}", f"1:v{k} -> 0:s{k}",
                  f"0:s{k} -> C:k{k}   effort = a{k}*q + c{k}*q**3"]
        if k < masses:
            lines.append(f"0:s{k} -> 1:v{k + 1}")
    return "\n".join(lines)


class Collections:
    """CPU seconds Python's cyclic garbage collector spends, read through `gc.callbacks`: a
    derivation pauses it, and the collections after the pause walk every object the paused
    stage made, wherever they fall (reported apart, still inside the stage times)."""

    def __init__(self):
        self.seconds = 0.0
        self._start = 0.0
        gc.callbacks.append(self._callback)

    def _callback(self, phase: str, info: dict) -> None:
        if phase == "start":
            self._start = time.process_time()
        else:
            self.seconds += time.process_time() - self._start


COLLECTIONS = Collections()


class Clock:
    """Wall and CPU seconds of each stage, and the collector's CPU seconds within them."""

    def __init__(self):
        self.stages: dict[str, tuple[float, float]] = {}
        self._start = (time.perf_counter(), time.process_time())
        self._collected = self._collected_at_lap = COLLECTIONS.seconds

    def collector(self) -> float:
        """CPU seconds of garbage collections between the start and the last lap."""
        return self._collected_at_lap - self._collected

    def lap(self, name: str) -> None:
        now = (time.perf_counter(), time.process_time())
        self.stages[name] = (now[0] - self._start[0], now[1] - self._start[1])
        self._start = now
        self._collected_at_lap = COLLECTIONS.seconds

    def total(self) -> tuple[float, float]:
        return (sum(w for w, _ in self.stages.values()),
                sum(c for _, c in self.stages.values()))


def measure_text(n_states: int) -> Clock:
    """Text -> BondGraph -> System -> LinearSystem for the ladder with `n_states` states."""
    text = ladder_text(n_states // 2)
    clock = Clock()
    bg = bs.BondGraph.from_text(text)
    clock.lap("parse")
    bg.assign_causality()
    clock.lap("causality")
    system = bg.state_equations()
    clock.lap("equations")
    lin = system.linearize()
    clock.lap("A, B, C, D")
    assert len(system.states) == n_states and lin.A.shape == (n_states, n_states)
    return clock


def measure_duffing(n_states: int) -> Clock:
    """Text -> BondGraph -> System -> compiled right-hand side for the Duffing chain."""
    text = duffing_text(n_states // 2)
    clock = Clock()
    bg = bs.BondGraph.from_text(text)
    clock.lap("parse")
    system = bg.state_equations()
    clock.lap("equations")
    compiled = compile_system(system)
    clock.lap("compile")
    assert compiled.n_states == n_states
    return clock


def measure_general(n_states: int) -> float:
    """CPU seconds of the same text -> A, B, C, D on the general route (the equation set and
    the structural engine), the fast path for linear graphs switched off."""
    saved = config.LINEAR_PATH_FROM
    config.LINEAR_PATH_FROM = 10**12
    try:
        return measure_text(n_states).total()[1]
    finally:
        config.LINEAR_PATH_FROM = saved


def text_tables(text_max: int, duffing: int, general_max: int = 10_000) -> None:
    # a 100,000-state ladder is about 5 MB of text, the default limit of a model's text
    config.MAX_FILE_BYTES = max(config.MAX_FILE_BYTES, 60 * text_max)
    sizes = [n for n in (1000, 2000, 5000, 10_000, 20_000, 50_000, 100_000) if n <= text_max]
    print("\nRLC ladder from text to A, B, C, D (wall s / CPU s)\n")
    print("| states | parse | causality | equations | A, B, C, D | total wall | total CPU |"
          " CPU per state (ms) | general route CPU | ratio |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    totals, collected = {}, {}
    for n in sizes:
        clock = measure_text(n)
        wall, cpu = clock.total()
        totals[n] = (wall, cpu)
        collected[n] = clock.collector()
        cells = " | ".join(f"{w:.2f} / {c:.2f}" for w, c in clock.stages.values())
        general = f"{measure_general(n):.2f}" if n <= general_max else ""
        ratio = f"{float(general) / cpu:.1f}x" if general else ""
        print(f"| {n} | {cells} | {wall:.2f} | {cpu:.2f} | {1000 * cpu / n:.2f} | {general} | "
              f"{ratio} |", flush=True)
    print("\nof which the garbage collector (CPU s): " + ", ".join(
        f"{n}: {c:.2f}" for n, c in collected.items()))
    for n in sizes:
        if 10 * n in totals:
            (w1, c1), (w2, c2) = totals[n], totals[10 * n]
            print(f"\ngrowth {n} -> {10 * n} states: {w2 / w1:.1f}x wall, {c2 / c1:.1f}x CPU")
    if duffing:
        clock = measure_duffing(duffing)
        wall, cpu = clock.total()
        print(f"\nDuffing chain, {duffing} states, text to compiled right-hand side "
              "(wall s / CPU s)\n")
        print("| parse | equations | compile | total wall | total CPU |")
        print("|---:|---:|---:|---:|---:|")
        cells = " | ".join(f"{w:.2f} / {c:.2f}" for w, c in clock.stages.values())
        print(f"| {cells} | {wall:.2f} | {cpu:.2f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-states", type=int, default=2000)
    parser.add_argument("--baseline-max", type=int, default=32)
    parser.add_argument("--text-max", type=int, default=10_000)
    parser.add_argument("--duffing", type=int, default=1000)
    parser.add_argument("--general-max", type=int, default=10_000,
                        help="largest ladder also derived on the general route (baseline)")
    parser.add_argument("--skip-api", action="store_true",
                        help="only the tables from text (issue 15)")
    args = parser.parse_args()
    sizes = [n for n in (16, 32, 64, 128, 256, 512, 1000, 2000) if n <= args.max_states]
    measure(rlc_ladder, 16)  # warm sympy's caches and imports
    compile_system(bs.BondGraph.from_text(duffing_text(2)).state_equations())
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, sympy {sympy.__version__}, "
          f"{datetime.date.today()}, load average {os.getloadavg()[0]:.1f} at the start")
    if not args.skip_api:
        for family, make in FAMILIES.items():
            print(f"\n{family}\n")
            print("| states | build | causality | equations | A, B | total (s) | "
                  "per state (ms) |")
            print("|---:|---:|---:|---:|---:|---:|---:|")
            for n in sizes:
                t = measure(make, n)
                print(f"| {n} | {t['build']:.3f} | {t['causality']:.3f} | "
                      f"{t['equations']:.3f} | {t['A, B']:.3f} | {t['total']:.3f} | "
                      f"{1000 * t['total'] / n:.2f} |")
            print("\n| states | sympy.solve on all equations (s) | bondsim total (s) | ratio |")
            print("|---:|---:|---:|---:|")
            for n in (n for n in (8, 16, 32) if n <= args.baseline_max):
                baseline = solve_baseline(make, n)
                ours = measure(make, n)["total"]
                print(f"| {n} | {baseline:.3f} | {ours:.3f} | {baseline / ours:.0f}x |")
    text_tables(args.text_max, args.duffing, args.general_max)


if __name__ == "__main__":
    main()
