"""State feedback: place, acker, LQR, reference gain, integral action."""

import numpy as np
import pytest
import sympy

from bondsim import LinearSystem, ModelError
from bondsim.control import (
    acker,
    integral_action,
    lqr,
    place,
    reference_gain,
    state_feedback,
)
from bondsim.core.errors import DesignError

# Linearized cart pendulum at the upright position (M = 1, m = 0.1, l = 0.5, g = 9.81),
# written out by hand: x'' = (F - m g θ)/M, θ'' = ((M + m) g θ - F)/(M l).
M, m, l, g = 1.0, 0.1, 0.5, 9.81
A_PEND = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [0, -m * g / M, 0, 0],
                   [0, (M + m) * g / (M * l), 0, 0]])
B_PEND = np.array([[0], [0], [1 / M], [-1 / (M * l)]])
C_PEND = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])


def test_linearized_pendulum_matches_hand_derivation(pendulum):
    A, B, C, D = pendulum.linearize().numeric()
    np.testing.assert_allclose(A, A_PEND, atol=1e-12)
    np.testing.assert_allclose(B, B_PEND, atol=1e-12)
    np.testing.assert_allclose(C, C_PEND)


@pytest.mark.parametrize("poles", [[-1, -2, -3, -4], [-2 + 1j, -2 - 1j, -5, -6]])
def test_place_pendulum_puts_eigenvalues_of_A_minus_BK(pendulum, poles):
    K = place(pendulum.linearize(), poles)
    assert K.shape == (1, 4)
    eig = np.linalg.eigvals(A_PEND - B_PEND @ K)
    np.testing.assert_allclose(np.sort_complex(eig), np.sort_complex(np.array(poles, complex)),
                               atol=1e-8)


def test_acker_equals_place_for_single_input(pendulum):
    lin = pendulum.linearize()
    poles = [-1.5, -2.5, -3.5, -4.5]
    np.testing.assert_allclose(acker(lin, poles), place(lin, poles), rtol=1e-8)


def test_acker_repeated_poles_double_integrator():
    # (s + 1)^2 = s^2 + 2 s + 1 -> K = [1, 2] for x'' = u
    lin = LinearSystem([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    np.testing.assert_allclose(acker(lin, [-1, -1]), [[1.0, 2.0]])
    np.testing.assert_allclose(place(lin, [-1, -1]), [[1.0, 2.0]])


@pytest.mark.parametrize("a, b, q, r", [(1.0, 1.0, 1.0, 1.0), (-2.0, 0.5, 3.0, 0.2),
                                        (0.3, 2.0, 10.0, 4.0)])
def test_lqr_scalar_riccati(a, b, q, r):
    # 2 a P - P^2 b^2 / r + q = 0, P > 0:  P = r (a + sqrt(a^2 + b^2 q / r)) / b^2,
    # K = b P / r = (a + sqrt(a^2 + b^2 q / r)) / b
    K = lqr(LinearSystem([[a]], [[b]], [[1.0]], [[0.0]]), q, r)
    np.testing.assert_allclose(K, [[(a + np.sqrt(a**2 + b**2 * q / r)) / b]], rtol=1e-10)


def test_lqr_symbolic_needs_params():
    k = sympy.Symbol("k")
    lin = LinearSystem(sympy.Matrix([[k]]), sympy.Matrix([[1]]), sympy.Matrix([[1]]),
                       sympy.Matrix([[0]]))
    with pytest.raises(ModelError, match="params="):
        lqr(lin, 1, 1)
    np.testing.assert_allclose(lqr(lin, 1, 1, params={"k": 1}), [[1 + np.sqrt(2)]])


def test_reference_gain_gives_unit_dc_gain(pendulum):
    lin = pendulum.linearize()
    single = LinearSystem(A_PEND, B_PEND, C_PEND[:1], [[0.0]], states=lin.states,
                          inputs=lin.inputs, outputs=["x_m"])
    K = place(single, [-2, -3, -4, -5])
    N = reference_gain(single, K)
    closed = state_feedback(single, K, N)
    np.testing.assert_allclose(closed.dcgain(), [[1.0]], rtol=1e-10)
    t, y = closed.step_response(np.linspace(0, 15, 301))
    assert abs(y[-1] - 1.0) < 1e-6


def test_integral_action_rejects_constant_disturbance():
    # mass-damper x'' = -x' + u + d, output x; integral of the error removes the offset
    lin = LinearSystem([[0.0, 1.0], [0.0, -1.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    design = integral_action(lin, poles=[-2, -3, -4])
    Aa = np.asarray(design.augmented.A)
    Ka = np.hstack([design.K, design.K_i])
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(Aa - np.asarray(design.augmented.B)
                                                         @ Ka).real), [-4, -3, -2], atol=1e-8)
    np.testing.assert_allclose(design.closed_loop.dcgain(), [[1.0, 0.0]], atol=1e-10)
    t = np.linspace(0, 20, 401)
    _, y = design.closed_loop.forced_response(t, np.vstack([np.ones_like(t), 5 * np.ones_like(t)]))
    assert abs(y[-1] - 1.0) < 1e-6


def test_integral_action_lqr_variant():
    lin = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    design = integral_action(lin, Q=np.diag([1.0, 10.0]), R=1.0)
    assert np.all(np.linalg.eigvals(np.asarray(design.closed_loop.A)).real < 0)
    with pytest.raises(ModelError, match="either poles="):
        integral_action(lin)


def test_uncontrollable_mode_is_named():
    # the second state is decoupled from the input: eigenvalue 2 cannot move
    lin = LinearSystem([[1.0, 0.0], [0.0, 2.0]], [[1.0], [0.0]], [[1.0, 1.0]], [[0.0]],
                       states=["q_a", "q_b"])
    with pytest.raises(DesignError, match=r"uncontrollable mode\(s\) eigenvalue 2\+0j in q_b"):
        place(lin, [-1, -2])
    with pytest.raises(DesignError, match="not stabilizable"):
        lqr(lin, 1, 1)


def test_stable_uncontrollable_mode_is_fine_for_lqr():
    lin = LinearSystem([[1.0, 0.0], [0.0, -2.0]], [[1.0], [0.0]], [[1.0, 1.0]], [[0.0]])
    K = lqr(lin, np.eye(2), 1)
    assert np.all(np.linalg.eigvals(np.asarray(lin.A) - np.asarray(lin.B) @ K).real < 0)


@pytest.mark.parametrize("poles, message", [([-1, -2, -3], "3 poles given for 4 states"),
                                            ([-1, -2, -3 + 1j, -4], "needs its conjugate")])
def test_wrong_poles(pendulum, poles, message):
    with pytest.raises(DesignError, match=message):
        place(pendulum.linearize(), poles)


def test_acker_refuses_several_inputs():
    lin = LinearSystem(np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2)))
    with pytest.raises(DesignError, match="use place"):
        acker(lin, [-1, -2])


def test_design_needs_linear_system(pendulum):
    with pytest.raises(TypeError, match="linearize it first"):
        place(pendulum, [-1, -2, -3, -4])


def test_unknown_keyword_is_rejected(pendulum):
    with pytest.raises(TypeError):
        place(pendulum.linearize(), [-1, -2, -3, -4], method="fast")
