"""A hanging chain of 20 rods from the planar library: built, reduced, linearized, simulated.

Every rod is a `Body` between two rigid half-rods (`FixedTranslation`) on a `Revolute` joint.
The engine sees 20 bodies whose absolute coordinates depend on every joint above them: it
differentiates the equations as they stand (Pantelides), so each equation keeps the size of
one link, and the model keeps the 40 joint coordinates as states and the frames, forces and
accelerations as algebraic variables (a DAE for IDA). The small swings are checked against
the chain's mass and stiffness matrices, and the free motion against the energy balance.
"""

import time

import numpy as np

from bondsim.components import ComponentModel
from bondsim.components import planar as pl

N, MASS, LENGTH, G = 20, 1.0, 0.5, 9.81
INERTIA = MASS * LENGTH**2 / 12


def chain(n: int = N) -> ComponentModel:
    model = ComponentModel(f"chain{n}")
    model.add(pl.World("world", g=G))
    previous = model.add(pl.Fixed("ground")).frame
    for i in range(1, n + 1):
        joint, upper, body, lower = model.add(
            pl.Revolute(f"j{i}"), pl.FixedTranslation(f"a{i}", rx=0.0, ry=-LENGTH / 2),
            pl.Body(f"b{i}", m=MASS, I=INERTIA),
            pl.FixedTranslation(f"c{i}", rx=0.0, ry=-LENGTH / 2))
        model.connect(previous, joint.frame_a)
        model.connect(joint.frame_b, upper.frame_a)
        model.connect(upper.frame_b, body.frame_a)
        model.connect(body.frame_a, lower.frame_a)
        previous = lower.frame_b
    return model


def expected_frequencies(n: int = N) -> np.ndarray:
    """Small swings in absolute angles: M = m A'A + J I (A: the centres' offsets, l above a
    rod and l/2 at it), K = diag(m g l (n - j + 1/2))."""
    offsets = np.tril(np.full((n, n), LENGTH), -1) + np.eye(n) * LENGTH / 2
    mass = MASS * offsets.T @ offsets + INERTIA * np.eye(n)
    stiffness = np.diag([MASS * G * LENGTH * (n - j + 0.5) for j in range(1, n + 1)])
    return np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(mass, stiffness)).real))


def main() -> None:
    start = time.perf_counter()
    system = chain().system()
    print(f"{N} rods: {len(system.states)} states, {len(system.algebraic)} algebraic "
          f"variables, reduced in {time.perf_counter() - start:.1f} s")
    lin = system.linearize(params={})
    frequencies = np.sort(np.abs(np.linalg.eigvals(np.asarray(lin.A, dtype=float)).imag))[::2]
    error = np.max(np.abs(frequencies / expected_frequencies() - 1))
    print(f"lowest swing frequencies (rad/s): {np.round(frequencies[:4], 4)}; "
          f"largest relative error against M and K: {error:.1e}")
    res = system.simulate(np.linspace(0, 1, 51), x0={"j1_phi": 0.5})
    print(f"after 1 s the lowest rod is at x = {res['b20_x'][-1]:.4f} m, "
          f"y = {res['b20_y'][-1]:.4f} m; energy balance relative residual "
          f"{res.energy_balance().relative_residual:.1e}")


if __name__ == "__main__":
    main()
