"""Derivation scaling: build, assign causality, derive state equations, extract A and B.

Two families: the RLC ladder ``Se -> N x [1{R, I} -> 0{C}]`` and a mass-spring-damper chain
``Se -> 1{m1, b1} -> 0{k1} -> 1{m2, b2} -> 0{k2} -> ...``, from 16 to 2000 states. As a baseline
in the same process, the same equation sets are handed whole to ``sympy.solve`` (what slower
tools do) for the small sizes, and the ratio is reported.

Run: ``python benchmarks/derivation_scaling.py [--max-states 2000] [--markdown]``.
"""

from __future__ import annotations

import argparse
import platform
import time

import sympy

import bondsim as bs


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-states", type=int, default=2000)
    parser.add_argument("--baseline-max", type=int, default=32)
    args = parser.parse_args()
    sizes = [n for n in (16, 32, 64, 128, 256, 512, 1000, 2000) if n <= args.max_states]
    measure(rlc_ladder, 16)  # warm sympy's caches and imports
    print(f"machine: {platform.processor() or platform.machine()}, Python "
          f"{platform.python_version()}, sympy {sympy.__version__}")
    for family, make in FAMILIES.items():
        print(f"\n{family}\n")
        print("| states | build | causality | equations | A, B | total (s) | per state (ms) |")
        print("|---:|---:|---:|---:|---:|---:|---:|")
        for n in sizes:
            t = measure(make, n)
            print(f"| {n} | {t['build']:.3f} | {t['causality']:.3f} | {t['equations']:.3f} | "
                  f"{t['A, B']:.3f} | {t['total']:.3f} | {1000 * t['total'] / n:.2f} |")
        print("\n| states | sympy.solve on all equations (s) | bondsim total (s) | ratio |")
        print("|---:|---:|---:|---:|")
        for n in (n for n in (8, 16, 32) if n <= args.baseline_max):
            baseline = solve_baseline(make, n)
            ours = measure(make, n)["total"]
            print(f"| {n} | {baseline:.3f} | {ours:.3f} | {baseline / ours:.0f}x |")


if __name__ == "__main__":
    main()
