"""Planar chain: N uniform rods hanging on revolute joints, from model to compiled code.

Three routes, in the same run, each case in a worker process with a time limit (a route over
the limit is not run at larger N):

- bondsim `EquationModel`: each rod's Newton-Euler equations (centre of mass, absolute angle)
  and the joint constraints written as text, reduced by the structural engine (index
  reduction of the position constraints, the joint forces and accelerations as one loop);
- bondsim planar component library (`World`, `Fixed`, `Revolute`, `FixedTranslation`,
  `Body`), flattened and reduced the same way (relative joint angles);
- sympy.physics.mechanics `KanesMethod` with `RigidBody` rods (as `lagrange_scaling.py`
  does with particles), "compiled" as `lambdify(..., cse=True)` of the full mass matrix and
  forcing.

Every rod: m = 1, l = 0.5, inertia m l^2 / 12 about its centre, g = 9.81.

Run: ``python benchmarks/planar_chain.py [--quick] [--sizes 1 2 3] [--limit 120]``.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import platform
import sys
import time
from pathlib import Path

import numpy as np
import sympy as sp

M, L, G = 1.0, 0.5, 9.81
J = M * L**2 / 12


def newton_euler_model(n: int):
    """The chain as acausal text equations: 3n equations of motion, 2n joint constraints."""
    import bondsim as bs

    lines = []
    for i in range(1, n + 1):
        fx, fy = (f"F{a}{i + 1}" if i < n else "0" for a in "xy")
        lines += [
            f"m*der(der(x{i})) = Fx{i} - {fx}",
            f"m*der(der(y{i})) = Fy{i} - {fy} - m*g",
            f"J*der(der(phi{i})) = -l/2*(cos(phi{i})*(Fx{i} + {fx}) "
            f"+ sin(phi{i})*(Fy{i} + {fy}))",
        ]
        px, py = ((f"x{i - 1} + l/2*sin(phi{i - 1})", f"y{i - 1} - l/2*cos(phi{i - 1})")
                  if i > 1 else ("0", "0"))
        lines += [f"x{i} - l/2*sin(phi{i}) = {px}", f"y{i} + l/2*cos(phi{i}) = {py}"]
    # the rods' angles are the states; the centres' coordinates are what the engine eliminates
    select = {f"{c}{i}{d}": "avoid" for i in range(1, n + 1) for c in "xy" for d in ("", "_dot")}
    select |= {f"phi{i}{d}": "prefer" for i in range(1, n + 1) for d in ("", "_dot")}
    return bs.EquationModel(lines, variables=[f"F{a}{i}" for i in range(1, n + 1) for a in "xy"],
                            params={"m": M, "l": L, "J": J, "g": G}, state_select=select,
                            name=f"rods{n}")


def library_model(n: int):
    """The chain from the planar component library (`examples/pendulum_chain.py`)."""
    sys.path.insert(0, str(Path(__file__).parent.parent / "examples"))
    from pendulum_chain import chain

    return chain(n)


def _bondsim_case(make, n: int) -> tuple[float, float, str]:
    from bondsim.core.structure import reduce
    from bondsim.simulate.compiled import compile_system

    start = time.perf_counter()
    model = make(n)
    system = reduce(model.equation_set(), name=f"rods{n}")
    derived = time.perf_counter()
    compiled = compile_system(system)
    assert compiled.n_states == 2 * n
    form = (f"DAE, {compiled.n_algebraic} algebraic" if system.is_dae else "explicit ODE")
    return derived - start, time.perf_counter() - derived, form


def equation_model_case(n: int) -> tuple[float, float, str]:
    return _bondsim_case(newton_euler_model, n)


def library_case(n: int) -> tuple[float, float, str]:
    return _bondsim_case(library_model, n)


def kanes_case(n: int) -> tuple[float, float, str]:
    from sympy.physics import mechanics as me

    start = time.perf_counter()
    q, u = me.dynamicsymbols(f"q1:{n + 1}"), me.dynamicsymbols(f"u1:{n + 1}")
    m, length, inertia, g = sp.symbols("m l J g")
    t = me.dynamicsymbols._t
    N = me.ReferenceFrame("N")
    joint = me.Point("O")
    joint.set_vel(N, 0)
    bodies, loads = [], []
    for i in range(n):
        frame = N.orientnew(f"A{i}", "Axis", [q[i], N.z])  # absolute angles
        frame.set_ang_vel(N, u[i] * N.z)
        centre = joint.locatenew(f"G{i}", -length / 2 * frame.y)
        centre.v2pt_theory(joint, N, frame)
        bodies.append(me.RigidBody(f"rod{i}", centre, frame, m,
                                   (me.inertia(frame, 0, 0, inertia), centre)))
        loads.append((centre, -m * g * N.y))
        nxt = joint.locatenew(f"P{i}", -length * frame.y)
        nxt.v2pt_theory(joint, N, frame)
        joint = nxt
    method = me.KanesMethod(N, q_ind=q, u_ind=u,
                            kd_eqs=[qi.diff(t) - ui for qi, ui in zip(q, u)])
    method.kanes_equations(bodies, loads)
    derived = time.perf_counter()
    functions = sp.lambdify((q, u, (m, length, inertia, g)),
                            [method.mass_matrix_full, method.forcing_full], cse=True)
    mass, forcing = functions([0.1] * n, [0.0] * n, (M, L, J, G))
    assert np.asarray(mass).shape == (2 * n, 2 * n)
    return derived - start, time.perf_counter() - derived, "mass matrix + forcing"


ROUTES = {"bondsim EquationModel": equation_model_case, "bondsim planar library": library_case,
          "sympy KanesMethod": kanes_case}


def _run(args):
    name, n = args
    return ROUTES[name](n)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="N = 1, 2, 3 only")
    parser.add_argument("--sizes", type=int, nargs="+", default=None)
    parser.add_argument("--limit", type=float, default=120.0, help="seconds a case")
    args = parser.parse_args()
    sizes = args.sizes or ([1, 2, 3] if args.quick else [1, 2, 3, 4, 5, 10, 20, 50])
    print(f"machine: {platform.machine()}, Python {platform.python_version()}, "
          f"sympy {sp.__version__}, limit {args.limit:g} s a case\n")
    print("| links | route | derive / reduce (s) | compile (s) | total (s) | form |")
    print("|---:|---|---:|---:|---:|---|")
    stopped: set[str] = set()
    totals: dict[str, list[tuple[int, float]]] = {name: [] for name in ROUTES}
    context = mp.get_context("spawn")
    for n in sizes:
        for name in ROUTES:
            if name in stopped:
                continue
            with context.Pool(1) as pool:
                job = pool.apply_async(_run, ((name, n),))
                try:
                    derive, compile_, form = job.get(timeout=args.limit)
                except mp.TimeoutError:
                    stopped.add(name)
                    print(f"| {n} | {name} | > {args.limit:g} | | | over the time limit |",
                          flush=True)
                    continue
                except Exception as error:  # a route failing is a result, not a crash
                    stopped.add(name)
                    print(f"| {n} | {name} | failed | | | {type(error).__name__}: {error} |")
                    continue
            totals[name].append((n, derive + compile_))
            print(f"| {n} | {name} | {derive:.2f} | {compile_:.2f} | {derive + compile_:.2f} "
                  f"| {form} |", flush=True)
    print()
    for name, points in totals.items():
        if len(points) > 2:
            ns, ts = zip(*points[1:])  # from 2 links: one link has no loop at all
            k = float(np.polyfit(np.log(ns), np.log(ts), 1)[0])
            print(f"{name}: time ~ N^{k:.1f} over N = {', '.join(map(str, ns))}")


if __name__ == "__main__":
    main()
