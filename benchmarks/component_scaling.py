"""Component scaling: a translational chain of N masses, from model construction to compiled code.

``wall -[spring | damper]- m1 -[spring | damper]- m2 ... mN <- F``, built with
`bondsim.components.library.translational` (every component's equations, flattened and
connected, handed to the structural engine: each damper's relative position is a state the
engine finds constrained and eliminates). Stages: build the `ComponentModel`, ``equation_set()``
(flattening), the structural reduction to a `System`, and compilation (code generation with
common-subexpression elimination and the sparse Jacobian, as simulation does). Baselines in the
same run: the same chain as a bond graph through ``BondGraph.state_equations()`` (what
`derivation_scaling.py` measures) and compiled the same way, and for the speed of the generated
right-hand side a hand-written numpy function of the same chain.

Run: ``python benchmarks/component_scaling.py [--quick] [--sizes 10 50 200]``.
"""

from __future__ import annotations

import argparse
import math
import platform
import time

import numpy as np
import sympy

import bondsim as bs
from bondsim.components import ComponentModel
from bondsim.components.library.translational import Damper, Fixed, Force, Mass, Spring
from bondsim.core.structure import reduce
from bondsim.simulate.compiled import compile_system

M, C, D = 1.0, 100.0, 0.5  # every mass, spring and damper


def component_chain(n: int) -> ComponentModel:
    """The chain of `n` masses from the translational component library: 2n states."""
    model = ComponentModel(f"chain{n}")
    previous = model.add(Fixed("wall")).flange
    for k in range(1, n + 1):
        mass, spring, damper = model.add(Mass(f"m{k}", m=M), Spring(f"k{k}", c=C),
                                         Damper(f"b{k}", d=D))
        for port in (spring.flange_a, damper.flange_a):
            model.connect(previous, port)
        for port in (spring.flange_b, damper.flange_b):
            model.connect(port, mass.flange_a)
        previous = mass.flange_b
    model.connect(model.add(Force("F")).flange, previous)
    return model


def bondgraph_chain(n: int) -> bs.BondGraph:
    """The same chain as a bond graph: a 1-junction a mass, a 0-junction between neighbours
    and a 1-junction for each spring and damper pair's relative velocity: 2n states."""
    bg = bs.BondGraph(name=f"chain{n}")
    for k in range(1, n + 1):
        bg.add(bs.One(f"v{k}"))
        bg.add(bs.I(f"m{k}", mass=M))
        bg.connect(f"v{k}", f"m{k}")
        bg.add(bs.C(f"k{k}", stiffness=C))
        bg.add(bs.R(f"b{k}", resistance=D))
        if k == 1:
            relative = "v1"  # the wall does not move: the first pair sees v1
        else:
            relative = bg.add(bs.One(f"r{k}")).name
            bg.add(bs.Zero(f"n{k}"))
            bg.connect(f"v{k - 1}", f"n{k}")
            bg.connect(f"n{k}", f"v{k}")
            bg.connect(f"n{k}", relative)
        bg.connect(relative, f"k{k}")
        bg.connect(relative, f"b{k}")
    bg.add(bs.Se("F"))
    bg.connect("F", f"v{n}")
    return bg


def numpy_rhs(n: int):
    """A hand-written vectorized right-hand side for states ``[s1, v1, s2, v2, ...]``."""
    def rhs(t, x, F):
        s, v = x[0::2], x[1::2]
        stretch = np.diff(s, prepend=0.0)  # s_k - s_(k-1), the wall at 0
        rate = np.diff(v, prepend=0.0)
        force = C * stretch + D * rate  # the pair between k-1 and k, pulling k back
        net = -force
        net[:-1] += force[1:]
        net[-1] += F
        out = np.empty_like(x)
        out[0::2], out[1::2] = v, net / M
        return out
    return rhs


def measure_components(n: int) -> tuple[dict[str, float], object]:
    times = {}
    start = time.perf_counter()
    model = component_chain(n)
    times["build"] = time.perf_counter() - start
    start = time.perf_counter()
    eqset = model.equation_set()
    times["flatten"] = time.perf_counter() - start
    start = time.perf_counter()
    system = reduce(eqset, name=model.name)
    times["reduce"] = time.perf_counter() - start
    start = time.perf_counter()
    compiled = compile_system(system)
    times["compile"] = time.perf_counter() - start
    times["total"] = sum(times.values())
    assert compiled.n_states == 2 * n and compiled.n_algebraic == 0
    return times, compiled


def measure_bondgraph(n: int) -> tuple[dict[str, float], object]:
    times = {}
    start = time.perf_counter()
    bg = bondgraph_chain(n)
    times["build"] = time.perf_counter() - start
    start = time.perf_counter()
    system = bg.state_equations()
    times["equations"] = time.perf_counter() - start
    start = time.perf_counter()
    compiled = compile_system(system)
    times["compile"] = time.perf_counter() - start
    times["total"] = sum(times.values())
    assert compiled.n_states == 2 * n
    return times, compiled


def rhs_seconds(function, *args, repeats: int = 200) -> float:
    """Best time of one call ``function(*args)``, over a few batches."""
    best = math.inf
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(repeats):
            function(*args)
        best = min(best, (time.perf_counter() - start) / repeats)
    return best


def check_same_model(compiled, n: int) -> None:
    """The compiled component chain and the numpy function agree at a random state."""
    rng = np.random.default_rng(n)
    x = rng.normal(size=2 * n)
    assert [s.name for s in compiled.states[:2]] == ["m1_s", "m1_v"]
    p = compiled.parameters()
    ours = compiled.rhs(0.0, x, [1.5], p)
    np.testing.assert_allclose(ours, numpy_rhs(n)(0.0, x, 1.5), rtol=1e-12, atol=1e-12)


def exponent(sizes: list[int], seconds: list[float]) -> float:
    """Least-squares slope of log(time) against log(N)."""
    return float(np.polyfit(np.log(sizes), np.log(seconds), 1)[0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="N = 10, 50, 200 only")
    parser.add_argument("--sizes", type=int, nargs="+", default=None)
    args = parser.parse_args()
    sizes = args.sizes or ([10, 50, 200] if args.quick else [10, 50, 200, 1000, 2000])
    measure_components(5)  # warm imports and sympy's caches
    measure_bondgraph(5)
    print(f"machine: {platform.processor() or platform.machine()}, Python "
          f"{platform.python_version()}, sympy {sympy.__version__}\n")
    print("| masses | states | build | flatten | reduce | compile | components total (s) | "
          "per mass (ms) | bond graph total (s) | ratio | rhs call (us) | numpy rhs (us) | "
          "ratio |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    totals, bond_totals = [], []
    for n in sizes:
        t, compiled = measure_components(n)
        check_same_model(compiled, n)
        b, _ = measure_bondgraph(n)
        totals.append(t["total"])
        bond_totals.append(b["total"])
        x, p, rhs = np.zeros(2 * n), compiled.parameters(), numpy_rhs(n)
        ours = rhs_seconds(compiled.rhs, 0.0, x, [1.0], p)
        hand = rhs_seconds(rhs, 0.0, x, 1.0)
        print(f"| {n} | {2 * n} | {t['build']:.3f} | {t['flatten']:.3f} | {t['reduce']:.3f} | "
              f"{t['compile']:.3f} | {t['total']:.2f} | {1000 * t['total'] / n:.1f} | "
              f"{b['total']:.2f} | {t['total'] / b['total']:.1f} | {1e6 * ours:.1f} | "
              f"{1e6 * hand:.1f} | {ours / hand:.1f} |", flush=True)
    if len(sizes) > 1:
        print(f"\ngrowth exponent (time ~ N^k, least squares over N = "
              f"{', '.join(map(str, sizes))}): components k = {exponent(sizes, totals):.2f}, "
              f"bond graph k = {exponent(sizes, bond_totals):.2f}")


if __name__ == "__main__":
    main()
