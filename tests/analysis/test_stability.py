"""Internal and BIBO stability, naming hidden modes (Mughal Ex. 7.7)."""

import numpy as np
import pytest
import sympy as sp

from bondsim import LinearSystem, ModelError
from bondsim.analysis import stability


@pytest.mark.parametrize("numeric", [False, True], ids=["exact", "numeric"])
def test_mughal_7_7_internally_unstable_but_bibo_stable(numeric, exact):
    # x1' = -x1 + x2 + u, x2' = x2, y = x1 + x2 + 2u: G = (2s + 3)/(s + 1), mode +1 in x2
    lin = exact([[-1, 1], [0, 1]], [1, 0], [[1, 1]], [[2]])
    result = stability(lin.numeric() if numeric else lin)
    assert result.internal == "unstable"
    assert result.bibo is True
    assert [h.states for h in result.uncontrollable] == [("x1",)]
    assert result.uncontrollable[0].eigenvalue == pytest.approx(1)
    assert result.unobservable == ()
    assert result.poles == pytest.approx((-1,))
    assert np.allclose(sorted(z.real for z in result.eigenvalues), [-1, 1])
    assert "x1" in str(result.hidden[0])


def test_unobservable_mode_is_named(exact):
    # x1' = -x1 + u, x2' = x1 + x2 + u, y = x1 + 2u: the +1 mode moves x2 alone, unseen
    lin = exact([[-1, 0], [1, 1]], [1, 1], [[1, 0]], [[2]], states=["q_c", "p_m"])
    for result in (stability(lin), stability(lin.numeric())):
        assert result.internal == "unstable" and result.bibo
        (hidden,) = result.unobservable
        assert hidden.states == ("p_m",) and hidden.eigenvalue == pytest.approx(1)
        assert hidden.direction == pytest.approx((0, 1))
        assert result.uncontrollable == ()


CASES = [
    # A, internal, bibo: with B = [0, 1]^T, C = [1, 0] (controllable canonical forms)
    ([[0, 1], [-2, -3]], "stable", True),
    ([[0, 1], [-1, 0]], "marginal", False),      # ±j: bounded free response, unbounded G
    ([[0, 1], [0, 0]], "unstable", False),       # double integrator: Jordan block at 0
    ([[0, 1], [0, -1]], "marginal", False),      # simple integrator and -1
    ([[0, 1], [2, -1]], "unstable", False),      # roots 1 and -2
]


@pytest.mark.parametrize("A, internal, bibo", CASES)
def test_stability_classes(A, internal, bibo, exact):
    lin = exact(A, [0, 1], [[1, 0]], [[0]])
    for result in (stability(lin), stability(lin.numeric())):
        assert (result.internal, result.bibo) == (internal, bibo)


def test_marginal_repeated_but_not_defective():
    # two decoupled integrators: eigenvalue 0 twice with two eigenvectors -> marginal
    lin = LinearSystem(np.zeros((2, 2)), np.eye(2), np.eye(2), np.zeros((2, 2)))
    assert stability(lin).internal == "marginal"
    lin = LinearSystem(sp.zeros(2, 2), sp.eye(2), sp.eye(2), sp.zeros(2, 2))
    assert stability(lin).internal == "marginal"


def test_parameters_need_values():
    b = sp.Symbol("b")
    lin = LinearSystem(sp.Matrix([[-b]]), sp.Matrix([1]), sp.Matrix([[1]]), sp.zeros(1, 1))
    with pytest.raises(ModelError, match="stability needs numbers.*b"):
        stability(lin)
    assert stability(lin, params={"b": 2}).internal == "stable"
    assert stability(lin, params={"b": -2}).internal == "unstable"
