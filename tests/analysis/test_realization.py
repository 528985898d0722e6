"""Controllability, observability, Kalman decomposition and minimal realizations
(Mughal Ex. 7.7 and hand-built cases)."""

import numpy as np
import pytest
import sympy as sp

from bondsim import LinearSystem, ModelError
from bondsim.analysis import (
    controllability_matrix,
    controllability_rank,
    controllable,
    frequency_response,
    kalman_decomposition,
    minimal,
    observability_matrix,
    observability_rank,
    observable,
    s,
    stability,
    transfer_function,
    zeros,
)

# Mughal Ex. 7.7 made concrete: G(s) = (2s + 3)(s - 1) / ((s + 1)(s - 1)) = (2s + 3)/(s + 1)
# = 2 + 1/(s + 1), the unstable mode at +1 hidden. By hand:
# - "uncontrollable": x1' = -x1 + x2 + u, x2' = x2; y = x1 + x2 + 2u (u never reaches x2);
# - "unobservable":   x1' = -x1 + u, x2' = x1 + x2 + u; y = x1 + 2u (x2 never reaches y);
# - "both": a third state x2' = -2 x2 + u that y does not see, x3' = x3 that u cannot move.
EX_7_7 = {
    "uncontrollable": ([[-1, 1], [0, 1]], [1, 0], [[1, 1]], [[2]]),
    "unobservable": ([[-1, 0], [1, 1]], [1, 1], [[1, 0]], [[2]]),
    "both": ([[-1, 0, 1], [0, -2, 0], [0, 0, 1]], [1, 1, 0], [[1, 0, 1]], [[2]]),
}


@pytest.mark.parametrize("case", EX_7_7)
def test_mughal_7_7_minimal_transfer_function(case, exact):
    lin = exact(*EX_7_7[case])
    G = transfer_function(lin)[0, 0]
    assert sp.simplify(G - (2 * s + 3) / (s + 1)) == 0
    assert sp.fraction(G)[1] == s + 1  # the (s - 1) factor is cancelled
    small = minimal(lin)
    assert len(small.states) == 1
    assert sp.simplify(transfer_function(small)[0, 0] - (2 * s + 3) / (s + 1)) == 0
    numeric = minimal(lin.numeric())
    assert len(numeric.states) == 1
    w = np.logspace(-1, 1, 7)
    np.testing.assert_allclose(frequency_response(numeric, w).response[0, 0],
                               (2j * w + 3) / (1j * w + 1))
    # invariant zeros keep the cancelled mode: roots of (2s + 3)(s - 1) [and (s + 2)]
    assert 1 in zeros(lin) and sp.Rational(-3, 2) in zeros(lin)


def test_mughal_7_7_kalman_decomposition_blocks(exact):
    lin = exact(*EX_7_7["both"])
    for decomposition in (kalman_decomposition(lin), kalman_decomposition(lin.numeric())):
        assert decomposition.sizes == (1, 1, 1, 0)
        A, B, C, _ = (np.array(M, dtype=float) for M in decomposition.system)
        # z = (co, c-not-o, not-c-o): B has no uncontrollable part, C no unobservable part,
        # and the uncontrollable state is not driven by the controllable ones.
        np.testing.assert_allclose(B[2], 0, atol=1e-12)
        np.testing.assert_allclose(C[0, 1], 0, atol=1e-12)
        np.testing.assert_allclose(A[2, :2], 0, atol=1e-12)
        np.testing.assert_allclose(A[0, 1], 0, atol=1e-12)
        np.testing.assert_allclose(np.sort(np.linalg.eigvals(A).real), [-2, -1, 1])
        assert np.array(decomposition.minimal.A, dtype=float) == pytest.approx(-1)
    names = kalman_decomposition(lin).system.states
    assert [x.name for x in names] == ["x0", "x1", "x2"]


def test_matrices_and_ranks_by_hand(exact):
    lin = exact([[0, 1], [-2, -3]], [0, 1], [[1, 1]], [[0]])
    assert controllability_matrix(lin) == sp.Matrix([[0, 1], [1, -3]])
    assert observability_matrix(lin) == sp.Matrix([[1, 1], [-2, -2]])
    assert controllability_rank(lin) == 2 and observability_rank(lin) == 1
    assert controllable(lin) and not observable(lin)
    assert lin.controllable() and not lin.observable()
    num = lin.numeric()
    np.testing.assert_allclose(controllability_matrix(num), [[0, 1], [1, -3]])
    np.testing.assert_allclose(observability_matrix(num.A, num.C), [[1, 1], [-2, -2]])
    assert controllable(num) and not observable(num)


def test_generic_rank_with_parameters():
    m, k, b = sp.symbols("m k b", positive=True)
    lin = LinearSystem(sp.Matrix([[-b / m, -k], [1 / m, 0]]), sp.Matrix([1, 0]),
                       sp.Matrix([[0, k]]), sp.zeros(1, 1))
    assert controllable(lin) and observable(lin)
    assert not observable(lin, params={"m": 1, "k": 0, "b": 1})


def test_numeric_minimal_of_a_larger_system_keeps_the_transfer_function():
    rng = np.random.default_rng(3)
    A1 = -np.diag([1.0, 2.0, 3.0]) + 0.3 * rng.standard_normal((3, 3))
    B1, C1 = rng.standard_normal((3, 2)), rng.standard_normal((2, 3))
    # append an uncontrollable and an unobservable state, then mix all coordinates
    A = np.zeros((5, 5))
    A[:3, :3], A[3, 3], A[4, 4] = A1, 5.0, -7.0
    A[:3, 3] = 1.0  # the uncontrollable state drives the others
    A[4, :3] = 1.0  # the unobservable one is driven by them
    B = np.vstack([B1, [[0, 0]], [[1, 1]]])
    C = np.hstack([C1, [[1], [1]], [[0], [0]]])
    T = rng.standard_normal((5, 5))
    Ti = np.linalg.inv(T)
    lin = LinearSystem(Ti @ A @ T, Ti @ B, C @ T, np.zeros((2, 2)))
    small = minimal(lin)
    assert len(small.states) == 3
    w = np.logspace(-1, 1, 9)
    np.testing.assert_allclose(frequency_response(small, w).response,
                               frequency_response(lin, w).response, rtol=1e-8, atol=1e-10)
    result = stability(lin)
    assert [h.eigenvalue.real for h in result.uncontrollable] == pytest.approx([5.0])
    assert [h.eigenvalue.real for h in result.unobservable] == pytest.approx([-7.0])


def test_error_paths():
    with pytest.raises(ModelError, match="A must be square"):
        controllability_matrix(np.ones((2, 3)), np.ones((2, 1)))
    with pytest.raises(ModelError, match="A has shape"):
        LinearSystem(np.ones((2, 3)), np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1)))
    with pytest.raises(ModelError, match="give a LinearSystem, or the matrices"):
        observability_matrix(np.eye(2))
    with pytest.raises(TypeError):
        minimal(LinearSystem([[1.0]], [[1.0]], [[1.0]], [[0.0]]), tolerance=1e-3)
