"""DAE simulation: a hanging chain of N rods from the planar library, simulated with IDA.

bondsim hands IDA the generated Jacobian of the residuals (dense, or sparse with its pattern
from 100 unknowns). Baseline in the same process: the same compiled residual function given
to scikit-sundae's IDA without a Jacobian, so that IDA forms its own by difference
quotients (one residual call per unknown for every Jacobian). Both from the same consistent
start (the chain lifted straight at 0.5 rad), t in [0, 1], rtol 1e-6, atol 1e-9.

Run: ``python benchmarks/dae_simulation.py [--sizes 5 10 20]``.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent.parent / "examples"))

from pendulum_chain import chain  # noqa: E402

from bondsim.simulate.compiled import compile_system  # noqa: E402


def difference_quotient_ida(compiled, times, y0):
    """IDA on the compiled residuals, with its own difference-quotient Jacobian."""
    from sksundae import ida

    n, m = compiled.n_states, compiled.n_algebraic
    p = compiled.parameters()

    def resfn(t, y, yp, res):
        y = np.asarray(y)
        res[:n] = np.asarray(yp[:n]) - compiled.rhs(t, y, [], p)
        res[n:] = compiled.residuals(t, y, [], p)

    yp0 = np.concatenate([compiled.rhs(0.0, y0, [], p), np.zeros(m)])
    solver = ida.IDA(resfn, algebraic_idx=list(range(n, n + m)), calc_initcond="yp0",
                     calc_init_dt=1e-3, rtol=1e-6, atol=1e-9, max_num_steps=100_000)
    sol = solver.solve(times, y0, yp0)
    assert sol.success, sol.message
    return np.asarray(sol.y)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[5, 10, 20])
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, Python {platform.python_version()}\n")
    print("| rods | unknowns | bondsim IDA (s) | difference-quotient IDA (s) | ratio "
          "| largest difference |")
    print("|---:|---:|---:|---:|---:|---:|")
    times = np.linspace(0.0, 1.0, 51)
    for k, n in enumerate([3, *args.sizes]):  # 3 rods first, untimed: imports, first calls
        system = chain(n).system()
        compiled = compile_system(system)
        start = time.perf_counter()
        ours = system.simulate(times, x0={"j1_phi": 0.5}, method="IDA")
        ours_time = time.perf_counter() - start
        y0 = np.concatenate([ours.x[:, 0], ours.z[:, 0]])  # the same consistent start
        start = time.perf_counter()
        theirs = difference_quotient_ida(compiled, times, y0)
        their_time = time.perf_counter() - start
        difference = np.max(np.abs(theirs[:, :compiled.n_states] - ours.x.T))
        if k == 0:
            continue
        print(f"| {n} | {compiled.n_states + compiled.n_algebraic} | {ours_time:.2f} "
              f"| {their_time:.2f} | {their_time / ours_time:.1f} | {difference:.1e} |",
              flush=True)


if __name__ == "__main__":
    main()
