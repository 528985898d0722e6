"""Issue 7, long chains of links: index reduction by differentiating the equations as they
stand (Pantelides), so that every expression keeps the size of one link.

Checked against the small-swing frequencies from the chain's mass and stiffness matrices,
between the planar library and the Newton-Euler equations, against the explicit reduction of
the same equations, and by the energy balance of the free motion.
"""

import numpy as np
import pytest
import sympy as sp

import bondsim as bs
from bondsim import config
from bondsim.components import ComponentModel
from bondsim.components import planar as pl

MASS, LENGTH, G = 1.0, 0.5, 9.81
INERTIA = MASS * LENGTH**2 / 12


def newton_euler_chain(n, select=None):
    """n uniform rods on hinges: each rod's Newton-Euler equations (centre, absolute angle)
    and the two hinge constraints, as text; `select` adds to the state selection."""
    lines = []
    for i in range(1, n + 1):
        fx, fy = (f"F{a}{i + 1}" if i < n else "0" for a in "xy")
        lines += [f"m*der(der(x{i})) = Fx{i} - {fx}",
                  f"m*der(der(y{i})) = Fy{i} - {fy} - m*g",
                  f"J*der(der(phi{i})) = -l/2*(cos(phi{i})*(Fx{i} + {fx}) "
                  f"+ sin(phi{i})*(Fy{i} + {fy}))"]
        px, py = ((f"x{i - 1} + l/2*sin(phi{i - 1})", f"y{i - 1} - l/2*cos(phi{i - 1})")
                  if i > 1 else ("0", "0"))
        lines += [f"x{i} - l/2*sin(phi{i}) = {px}", f"y{i} + l/2*cos(phi{i}) = {py}"]
    avoid = {f"{c}{i}{d}": "avoid" for i in range(1, n + 1) for c in "xy" for d in ("", "_dot")}
    return bs.EquationModel(lines, variables=[f"F{a}{i}" for i in range(1, n + 1) for a in "xy"],
                            params={"m": MASS, "l": LENGTH, "J": INERTIA, "g": G},
                            state_select=avoid | (select or {}), name=f"rods{n}")


def library_chain(n):
    """The same chain from the planar library (relative joint angles)."""
    model = ComponentModel(f"rods{n}")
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


@pytest.fixture(scope="module")
def twelve():
    return newton_euler_chain(12)


def test_a_long_chain_differentiates_its_equations_and_keeps_the_order_of_its_joints(twelve):
    sorting = twelve.sorting()
    assert sorting.order == 24
    assert [step.as_equations for step in sorting.reductions] == [True, True]
    assert "the equations differentiated as they stand" in str(sorting)
    system = sorting.system
    assert sorted(s.name for s in system.states) == sorted(
        f"phi{i}{d}" for i in range(1, 13) for d in ("", "_dot"))
    # every residual keeps the size of one link: nothing holds the chain above it
    assert max(sp.count_ops(r) for r in system.residuals) < 60
    # the rods' centres are dependent states (a run evaluates them: see the library test)
    assert {f"x{i}" for i in range(1, 13)} <= {s.name for s in system.dependent}


def test_the_small_swings_of_a_long_chain_have_the_frequencies_of_its_mass_and_stiffness(
        twelve):
    """Linearized at the hanging rest, the chain's mass matrix is m A'A + J I, with A the
    centres' horizontal offsets per absolute angle (l above a rod, l/2 at it), and its
    stiffness diagonal m g l (n - j + 1/2) for rod j (of n): the frequencies are the square
    roots of the eigenvalues of M^-1 K."""
    n = 12
    offsets = np.tril(np.full((n, n), LENGTH), -1) + np.eye(n) * LENGTH / 2
    mass = MASS * offsets.T @ offsets + INERTIA * np.eye(n)
    stiffness = np.diag([MASS * G * LENGTH * (n - j + 0.5) for j in range(1, n + 1)])
    expected = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(mass, stiffness)).real))
    ours = twelve.system().linearize(params={"m": MASS, "l": LENGTH, "J": INERTIA, "g": G})
    frequencies = np.sort(np.abs(np.linalg.eigvals(np.asarray(ours.A, dtype=float)).imag))[::2]
    np.testing.assert_allclose(frequencies, expected, rtol=1e-8)


def test_the_library_chain_moves_as_the_equation_chain_and_conserves_energy():
    n = 10
    t = np.linspace(0.0, 0.5, 26)
    library = library_chain(n).system()
    assert sorted(s.name for s in library.states) == sorted(
        f"j{i}_{v}" for i in range(1, n + 1) for v in ("phi", "w"))
    # the chain lifted straight at 0.5 rad: the first joint turned, the others straight
    ours = library.simulate(t, x0={"j1_phi": 0.5}, method="LSODA", rtol=1e-8, atol=1e-10)
    theirs = newton_euler_chain(n).system().simulate(
        t, x0={f"phi{i}": 0.5 for i in range(1, n + 1)}, method="LSODA", rtol=1e-8,
        atol=1e-10)
    absolute = np.cumsum([ours[f"j{i}_phi"] for i in range(1, n + 1)], axis=0)
    for i in range(n):
        np.testing.assert_allclose(absolute[i], theirs[f"phi{i + 1}"], atol=1e-6)
    np.testing.assert_allclose(ours["b10_x"], theirs["x10"], atol=1e-6)
    assert ours.energy_balance().relative_residual < 1e-6
    # IDA with the generated sparse Jacobian (358 unknowns) follows the same motion
    ida = library.simulate(t, x0={"j1_phi": 0.5}, method="IDA", rtol=1e-8, atol=1e-10)
    assert ida.stats["njev"] > 0
    np.testing.assert_allclose(ida["b10_x"], ours["b10_x"], atol=1e-5)


@pytest.mark.parametrize("make, n, start", [(newton_euler_chain, 2, "phi1"),
                                            (library_chain, 3, "j1_phi")])
def test_differentiating_the_equations_moves_a_short_chain_as_solving_them(monkeypatch, make,
                                                                            n, start):
    """A short chain reduced both ways: explicit dependent states (the default at this size)
    and, forced, the equations differentiated as they stand."""
    t = np.linspace(0.0, 0.5, 11)
    explicit = make(n).system()
    monkeypatch.setattr(config, "EXPLICIT_UP_TO", 0)
    differentiated = make(n).system()
    assert len(differentiated.states) == len(explicit.states) == 2 * n
    runs = [s.simulate(t, x0={start: 0.6}, method="LSODA", rtol=1e-9, atol=1e-11)
            for s in (explicit, differentiated)]
    for state in explicit.states:
        np.testing.assert_allclose(runs[1][state.name], runs[0][state.name], atol=1e-7)


def test_a_long_chain_whose_top_rod_must_keep_every_coordinate_is_an_error_naming_them():
    model = newton_euler_chain(12, {"x1": "always", "phi1": "always"})
    with pytest.raises(bs.ModelError, match=r"no state left .*phi1, x1 must stay states"):
        model.system()


def test_a_long_chain_driven_by_a_torque_stores_the_work_it_is_given():
    """A sine torque on the top rod of 12: the input reaches the reduced model, and the work
    it does equals the change of the stored energy (nothing dissipates)."""
    model = library_chain(12)
    source = model.add(pl.Torque("tau"))
    model.connect(source.frame_b, "b1.frame_a")
    system = model.system()
    assert [u.name for u in system.inputs] == ["tau"] and len(system.states) == 24
    runs = [system.simulate(np.linspace(0.0, 2.0, 201), inputs={"tau": "sine(2, 3)"},
                            method=method, rtol=1e-9, atol=1e-11) for method in ("LSODA", "IDA")]
    for res in runs:  # IDA from rest at tight tolerances: it starts from the algebraic rates
        audit = res.energy_balance()
        assert audit.supplied[-1] > 0.01
        assert audit.relative_residual < 1e-4  # the quadrature over the output times
    np.testing.assert_allclose(runs[1]["b12_x"], runs[0]["b12_x"], atol=1e-6)


def test_a_long_closed_chain_keeps_one_degree_of_freedom_less_and_both_solvers_agree():
    """12 rods whose lower end slides on a vertical guide through the hinge: the closure
    x_end = 0 leaves 11 degrees of freedom. Driven by a torque at the top, LSODA (Newton on
    the algebraic variables) and IDA follow the same motion, and the work is stored."""
    n = 12
    model = library_chain(n)
    guide, slide, pin = model.add(pl.Fixed("guide"), pl.Prismatic("slide", rx=0.0, ry=1.0),
                                  pl.Revolute("pin"))
    model.connect(guide.frame, slide.frame_a)
    model.connect(slide.frame_b, pin.frame_a)
    model.connect(pin.frame_b, f"c{n}.frame_b")
    source = model.add(pl.Torque("tau"))
    model.connect(source.frame_b, "b1.frame_a")
    system = model.system()
    assert len(system.states) == 2 * (n - 1)
    runs = [system.simulate(np.linspace(0.0, 1.0, 51), inputs={"tau": "sine(2, 3)"},
                            method=method, rtol=1e-9, atol=1e-11) for method in ("LSODA", "IDA")]
    for name in ("b1_phi", "b6_x", "b12_y"):
        np.testing.assert_allclose(runs[1][name], runs[0][name], atol=1e-7)
    assert abs(runs[0]["b12_phi"]).max() > 1e-3  # it moves
    assert runs[0].energy_balance().relative_residual < 3e-4  # quadrature over 51 outputs
