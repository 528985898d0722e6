"""Observers and the observer-based compensator, on the cart pendulum."""

import numpy as np
import pytest
import scipy.linalg

from bondsim import LinearSystem, ModelError
from bondsim.control import (
    compensator,
    interconnect,
    observer,
    observer_system,
    place,
    reduced_observer,
)
from bondsim.core.errors import DesignError

K_POLES = [-2, -3, -4, -5]
L_POLES = [-8, -9, -10, -11]


def test_observer_places_eigenvalues_of_A_minus_LC(pendulum):
    lin = pendulum.linearize().numeric()
    L = observer(lin, L_POLES)
    assert L.shape == (4, 2)
    A, _, C, _ = lin
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(A - L @ C).real), sorted(L_POLES),
                               atol=1e-8)


def test_compensator_formula_entry_by_entry():
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0, 0.0]])
    D = np.array([[0.5]])
    K = np.array([[4.0, 5.0]])
    L = np.array([[6.0], [7.0]])
    comp = compensator(LinearSystem(A, B, C, D), K, L)
    # A_c = A - BK - LC + LDK, by hand
    expected = np.array([[0 - 0 - 6 + 6 * 0.5 * 4, 1 - 0 - 0 + 6 * 0.5 * 5],
                         [-2 - 4 - 7 + 7 * 0.5 * 4, -3 - 5 - 0 + 7 * 0.5 * 5]])
    np.testing.assert_allclose(comp.A, expected)
    np.testing.assert_allclose(comp.B, L)
    np.testing.assert_allclose(comp.C, -K)
    np.testing.assert_allclose(comp.D, [[0.0]])


def test_compensator_stabilizes_nonlinear_pendulum_from_0_1_rad(pendulum):
    lin = pendulum.linearize()
    K, L = place(lin, K_POLES), observer(lin, L_POLES)
    comp = compensator(lin, K, L)
    assert [u.name for u in comp.inputs] == ["x_m", "theta_m"]  # only x and θ measured
    loop = interconnect([pendulum, comp], outputs=["x_m", "theta_m"])
    assert not loop.inputs
    res = loop.simulate(12, x0={"theta": 0.1}, rtol=1e-8, atol=1e-10)
    assert res.success
    assert np.max(np.abs(res["theta"])) < 0.3
    assert abs(res["theta"][-1]) < 1e-3 and abs(res["x"][-1]) < 1e-3
    # the linearized closed loop has the regulator and the observer poles (separation)
    poles = np.sort(loop.linearize().numeric().poles().real)
    np.testing.assert_allclose(poles, sorted(K_POLES + L_POLES), atol=1e-6)


def test_observer_error_decays_at_observer_poles(pendulum):
    lin = pendulum.linearize().numeric()
    L = observer(lin, L_POLES)
    est = observer_system(lin, L)
    loop = interconnect([lin, est], outputs=["x_m", "theta_m"])
    e0 = np.array([0.05, -0.1, 0.2, 0.3])
    res = loop.simulate(np.linspace(0, 1.0, 51), x0=dict(zip(["x", "theta", "x_dot",
                                                               "theta_dot"], e0)),
                        rtol=1e-10, atol=1e-12)
    error = np.vstack([res[x] - res[f"{x}_hat"] for x in ("x", "theta", "x_dot",
                                                            "theta_dot")])
    A, _, C, _ = lin
    expected = np.stack([scipy.linalg.expm((A - L @ C) * t) @ e0 for t in res.t], axis=1)
    np.testing.assert_allclose(error, expected, atol=1e-7)
    # slowest decay rate of the error is the slowest observer pole, -8
    late = np.linalg.norm(error[:, -1]) / np.linalg.norm(error[:, -11])
    assert late < np.exp(-8 * 0.2) * 10


def test_reduced_observer_estimates_the_velocities(pendulum):
    lin = pendulum.linearize().numeric()
    obs = reduced_observer(lin, [-6, -7])
    np.testing.assert_allclose(np.sort(obs.poles.real), [-7, -6], atol=1e-8)
    loop = interconnect([lin, obs.system], outputs=["theta_m", "theta_est", "theta_dot_est"])
    res = loop.simulate(np.linspace(0, 3, 31), x0={"theta": 0.01, "theta_dot": 0.02},
                        rtol=1e-10, atol=1e-12)
    # x_hat = x exactly for the measured states; velocities converge at -6 (growing plant)
    np.testing.assert_allclose(res["theta_est"], res["theta"], atol=1e-8)
    err = np.abs(res["theta_dot_est"] - res["theta_dot"])
    assert err[-1] < 1e-5 * max(1.0, np.abs(res["theta_dot"]).max())


def test_unobservable_mode_is_named(pendulum):
    # measuring only the angle leaves the cart position unobservable
    lin = pendulum.linearize().numeric()
    angle_only = LinearSystem(lin.A, lin.B, lin.C[1:], lin.D[1:], states=lin.states,
                              inputs=lin.inputs, outputs=["theta_m"])
    with pytest.raises(DesignError, match=r"unobservable mode\(s\) eigenvalue 0.*in x"):
        observer(angle_only, L_POLES)


def test_compensator_gain_shapes():
    lin = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(ModelError, match="K has shape"):
        compensator(lin, [[1.0, 2.0]], [[1.0]])
    with pytest.raises(ModelError, match="L has shape"):
        compensator(lin, [[1.0]], [[1.0, 2.0]])
