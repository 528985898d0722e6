"""Algebraic variables solved by Newton's method in the generated code, so every ODE method
integrates the DAEs the structural engine leaves (torn nonlinear loops, mass-matrix forms)."""

import numpy as np
import pytest
import sympy as sp

import bondsim as bs
from bondsim.core.errors import ConvergenceError
from bondsim.lagrange import PointMass, gravity, lagrangian


def four_link_chain():
    qs = sp.symbols("q1:5")
    X = Y = 0
    bodies = []
    for q in qs:
        X, Y = X + sp.sin(q), Y - sp.cos(q)
        bodies.append(PointMass(1, x=X, y=Y))
    return lagrangian(list(qs), T=bodies, V=[gravity(*bodies)])


def test_four_link_chain_in_mass_matrix_form_on_an_explicit_method_conserves_energy():
    """The accelerations are algebraic (M(q) q_ddot = ...); DOP853 with Newton on them
    agrees with IDA and keeps the total energy of the frictionless chain."""
    sys = four_link_chain()
    assert sys.is_dae and len(sys.algebraic) == 4
    x0, params = {"q1": 0.3, "q3": -0.2}, {"g": 9.81}
    newton = sys.simulate(1, x0=x0, params=params, method="DOP853", rtol=1e-10, atol=1e-12)
    ida = sys.simulate(1, x0=x0, params=params, method="IDA", rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(newton.x, ida.x, atol=1e-5)
    E = newton.evaluate(sum(sys.energy.stored.values()))
    assert np.max(np.abs(E - E[0])) < 1e-8
    # the algebraic variables in the result satisfy the residuals at every output time
    compiled = bs.simulate.compiled.compile_system(sys)
    worst = max(np.max(np.abs(compiled.residuals(tk, np.concatenate([newton.x[:, k],
                                                                      newton.z[:, k]]),
                                                   [], newton.params)))
                for k, tk in enumerate(newton.t))
    assert worst < 1e-9


def test_a_torn_nonlinear_loop_matches_its_explicit_solution():
    """z**3 + z = x with dx/dt = -z: the loop kept algebraic, against the real root of the
    cubic (Cardano) written out by hand."""
    x, z = sp.symbols("x z")
    dae = bs.System([x], [-z], algebraic=[z], residuals=[z**3 + z - x])
    root = sp.cbrt(x / 2 + sp.sqrt(x**2 / 4 + sp.Rational(1, 27))) \
        - sp.cbrt(-x / 2 + sp.sqrt(x**2 / 4 + sp.Rational(1, 27)))
    ode = bs.System([x], [-root])
    a = dae.simulate(3, x0=[10.0], method="RK45", rtol=1e-10, atol=1e-12)
    b = ode.simulate(3, x0=[10.0], method="RK45", rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(a.x, b.x, rtol=1e-7)
    np.testing.assert_allclose(a.z[0], b.evaluate(root), rtol=1e-9)


def test_events_see_the_algebraic_variables_under_newton():
    """An event on the algebraic variable stops the run where z reaches 1, that is where
    x = 1**3 + 1 = 2."""
    x, z = sp.symbols("x z")
    dae = bs.System([x], [-z], algebraic=[z], residuals=[z**3 + z - x])
    res = dae.simulate(10, x0=[10.0], method="LSODA", rtol=1e-10, atol=1e-12,
                       events=[bs.Event("z - 1", terminal=True)])
    assert res.status == 1
    assert res.x[0, -1] == pytest.approx(2.0, rel=1e-8)
    assert res.z[0, -1] == pytest.approx(1.0, rel=1e-8)


def test_newton_without_a_real_solution_is_a_clear_error():
    x, z = sp.symbols("x z")
    dae = bs.System([x], [-z], algebraic=[z], residuals=[z**2 + 1 + x**2])
    with pytest.raises(ConvergenceError, match="Newton on the algebraic variables z") as error:
        dae.simulate(1, x0=[1.0], method="LSODA")
    assert not isinstance(error.value, bs.SimulationError)
