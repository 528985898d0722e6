"""Lagrangian scaling: an n-link planar pendulum, n = 2 ... 10.

Time to derive the equations of motion and to linearize them at the hanging equilibrium
(symbolic masses, lengths and g), for bondsim's `LagrangianModel` and, in the same run, for
sympy.physics.mechanics' `LagrangesMethod` and `KanesMethod`. Every case runs in a worker
process with a time limit; a tool that exceeds it is not run at larger n.

Run: ``python benchmarks/lagrange_scaling.py [--max-links 10] [--limit 40]``.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import platform
import time

import sympy as sp


def bondsim_case(n: int) -> tuple[float, float, str]:
    from bondsim.lagrange import LagrangianModel, PointMass, gravity

    start = time.perf_counter()
    qs, ms, ls = sp.symbols(f"q1:{n + 1}"), sp.symbols(f"m1:{n + 1}"), sp.symbols(f"l1:{n + 1}")
    x = y = sp.Integer(0)
    bodies = []
    for q, m, length in zip(qs, ms, ls):
        x, y = x + length * sp.sin(q), y - length * sp.cos(q)
        bodies.append(PointMass(m, x=x, y=y))
    system = LagrangianModel(list(qs), T=bodies, V=[gravity(*bodies)]).system()
    derived = time.perf_counter()
    system.linearize()
    form = "mass matrix (DAE)" if system.is_dae else "explicit"
    return derived - start, time.perf_counter() - derived, form


def _mechanics_chain(n: int, lagrange: bool = False):
    from sympy.physics import mechanics as me

    q, u = me.dynamicsymbols(f"q1:{n + 1}"), me.dynamicsymbols(f"u1:{n + 1}")
    if lagrange:  # LagrangesMethod needs the velocities as time derivatives of q
        u = [qi.diff(me.dynamicsymbols._t) for qi in q]
    ms, ls, g = sp.symbols(f"m1:{n + 1}"), sp.symbols(f"l1:{n + 1}"), sp.Symbol("g")
    N = me.ReferenceFrame("N")
    origin = me.Point("O")
    origin.set_vel(N, 0)
    point, frames, points = origin, [], []
    for i in range(n):
        frame = N.orientnew(f"A{i}", "Axis", [q[i], N.z])
        frame.set_ang_vel(N, u[i] * N.z)
        new = point.locatenew(f"P{i}", -ls[i] * frame.y)
        new.v2pt_theory(point, N, frame)
        frames.append(frame)
        points.append(new)
        point = new
    return me, q, u, ms, g, N, points


def lagranges_case(n: int) -> tuple[float, float, str]:
    start = time.perf_counter()
    me, q, _, ms, g, N, points = _mechanics_chain(n, lagrange=True)
    qd = [qi.diff(me.dynamicsymbols._t) for qi in q]
    particles = []
    for point, m in zip(points, ms):
        particle = me.Particle(f"pa{point.name}", point, m)
        particle.potential_energy = m * g * point.pos_from(points[0]).dot(N.y)
        particles.append(particle)
    lagrangian = me.Lagrangian(N, *particles)
    method = me.LagrangesMethod(lagrangian, q)
    method.form_lagranges_equations()
    derived = time.perf_counter()
    rest = {qi: 0 for qi in q} | {v: 0 for v in qd}
    method.linearize(q_ind=q, qd_ind=qd, A_and_B=True, op_point=rest, simplify=False)
    return derived - start, time.perf_counter() - derived, "mass matrix + forcing"


def kanes_case(n: int) -> tuple[float, float, str]:
    start = time.perf_counter()
    me, q, u, ms, g, N, points = _mechanics_chain(n)
    t = me.dynamicsymbols._t
    particles = [me.Particle(f"pa{p.name}", p, m) for p, m in zip(points, ms)]
    loads = [(p, -m * g * N.y) for p, m in zip(points, ms)]
    kinematics = [qi.diff(t) - ui for qi, ui in zip(q, u)]
    method = me.KanesMethod(N, q_ind=q, u_ind=u, kd_eqs=kinematics)
    method.kanes_equations(particles, loads)
    derived = time.perf_counter()
    rest = {qi: 0 for qi in q} | {ui: 0 for ui in u} | {ui.diff(t): 0 for ui in u}
    method.linearize(A_and_B=True, op_point=rest, simplify=False)
    return derived - start, time.perf_counter() - derived, "mass matrix + forcing"


TOOLS = {"bondsim": bondsim_case, "sympy LagrangesMethod": lagranges_case,
         "sympy KanesMethod": kanes_case}


def _run(args):
    name, n = args
    return TOOLS[name](n)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-links", type=int, default=10)
    parser.add_argument("--limit", type=float, default=40.0, help="seconds per case")
    args = parser.parse_args()
    print(f"Machine: {platform.machine()}, Python {platform.python_version()}, "
          f"sympy {sp.__version__}, limit {args.limit:g} s a case\n")
    print("| links | tool | derive (s) | linearize (s) | total (s) | form |")
    print("|---:|---|---:|---:|---:|---|")
    stopped: set[str] = set()
    context = mp.get_context("spawn")
    for n in range(2, args.max_links + 1):
        for name in TOOLS:
            if name in stopped:
                print(f"| {n} | {name} | - | - | - | skipped (over the limit at fewer links) |")
                continue
            with context.Pool(1) as pool:
                job = pool.apply_async(_run, ((name, n),))
                try:
                    derive, linearize, form = job.get(timeout=args.limit)
                except mp.TimeoutError:
                    stopped.add(name)
                    print(f"| {n} | {name} | > {args.limit:g} | | | over the time limit |")
                    continue
                except Exception as error:  # a tool failing is a result, not a crash
                    stopped.add(name)
                    print(f"| {n} | {name} | failed | | | {type(error).__name__} |")
                    continue
            print(f"| {n} | {name} | {derive:.2f} | {linearize:.2f} | "
                  f"{derive + linearize:.2f} | {form} |", flush=True)


if __name__ == "__main__":
    main()
