"""Modes: natural frequency, damping ratio, damped frequency, time constant, class."""

import math

import numpy as np
import pytest
import sympy as sp

import bondsim as bs
from bondsim import LinearSystem, ModelError
from bondsim.analysis import MODE_KINDS, modes

# Mughal Ex. 7.x denominators and the damping class of each.
CLASSES = [
    pytest.param((1, 0, 1), ["undamped", "undamped"], 1.0, 0.0, id="s^2+1"),
    pytest.param((1, 3, 2), ["overdamped", "overdamped"], None, 1.0, id="s^2+3s+2"),
    pytest.param((1, 2, 1), ["critically damped", "critically damped"], 1.0, 1.0,
                 id="(s+1)^2"),
    pytest.param((1, 2, 2), ["underdamped", "underdamped"], math.sqrt(2), 1 / math.sqrt(2),
                 id="s^2+2s+2"),
]


@pytest.mark.parametrize("den, kinds, wn, zeta", CLASSES)
@pytest.mark.parametrize("numeric", [False, True], ids=["exact", "numeric"])
def test_mughal_7_damping_classes(den, kinds, wn, zeta, numeric, companion):
    lin = companion((0, 1), den)
    found = modes(lin.numeric() if numeric else lin)
    assert [m.kind for m in found] == kinds
    for m in found:
        assert m.kind in MODE_KINDS
        assert m.damping_ratio == pytest.approx(zeta)
        if wn is not None:
            assert m.natural_frequency == pytest.approx(wn)
        assert m.damped_frequency == pytest.approx(abs(m.eigenvalue.imag))


def test_underdamped_pair_by_hand():
    # s^2 + 2 s + 2: λ = -1 ± j, ωn = √2, ζ = 1/√2, ωd = 1, τ = 1
    lin = LinearSystem([[0.0, 1.0], [-2.0, -2.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    low, high = modes(lin)
    assert low.eigenvalue == pytest.approx(-1 - 1j) and high.eigenvalue == pytest.approx(-1 + 1j)
    assert low.time_constant == pytest.approx(1.0) and low.damped_frequency == pytest.approx(1)
    # shape: A v = λ v with the largest component 1; v ∝ (1, λ)
    v = np.array(high.shape)
    np.testing.assert_allclose(lin.A @ v, high.eigenvalue * v, atol=1e-12)
    assert max(abs(v)) == pytest.approx(1)
    assert high.states == ("x0", "x1") and high.oscillatory


def test_growing_integrator_and_real_kinds():
    lin = LinearSystem(np.diag([0.0, 2.0, -3.0]), np.ones((3, 1)), np.ones((1, 3)),
                       np.zeros((1, 1)))
    kinds = {m.eigenvalue.real: m for m in modes(lin)}
    assert kinds[0.0].kind == "integrator" and math.isinf(kinds[0.0].time_constant)
    assert math.isnan(kinds[0.0].damping_ratio)
    assert kinds[2.0].kind == "growing" and kinds[2.0].time_constant == pytest.approx(-0.5)
    assert kinds[2.0].damping_ratio == pytest.approx(-1)
    assert kinds[-3.0].kind == "real" and kinds[-3.0].time_constant == pytest.approx(1 / 3)
    osc = LinearSystem([[0.0, 1.0], [-5.0, 2.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    assert {m.kind for m in modes(osc)} == {"growing oscillation"}
    assert modes(osc)[0].damping_ratio == pytest.approx(-1 / math.sqrt(5))


def test_triple_root_is_critically_damped_numerically():
    # (s + 2)^3 in companion form: numeric eigenvalues split by ~1e-5 around -2
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-8.0, -12.0, -6.0]])
    found = modes(LinearSystem(A, np.zeros((3, 1)), np.zeros((1, 3)), np.zeros((1, 1))))
    assert [m.kind for m in found] == ["critically damped"] * 3
    assert all(m.eigenvalue == pytest.approx(-2) and m.multiplicity == 3 for m in found)


def test_bond_graph_mass_spring_damper_modes():
    bg = bs.BondGraph.from_text("""
        Se:F -> 1:v
        1:v -> I:m
        1:v -> R:b
        1:v -> C:k      compliance = 1/k
    """)
    lin = bg.state_equations().linearize()
    m, b, k = 2.0, 3.0, 50.0
    found = modes(lin, params={"m": m, "b": b, "k": k})
    for mode in found:
        assert mode.natural_frequency == pytest.approx(math.sqrt(k / m))
        assert mode.damping_ratio == pytest.approx(b / (2 * math.sqrt(k * m)))
        assert mode.kind == "underdamped"
    heavy = modes(lin, params={"m": 1.0, "b": 30.0, "k": 50.0})
    assert [x.kind for x in heavy] == ["overdamped", "overdamped"]
    with pytest.raises(ModelError, match="no value for parameter.*b"):
        modes(lin, params={"m": 1.0, "k": 2.0})


def test_symbolic_exact_modes():
    lin = LinearSystem(sp.Matrix([[-1, 0], [0, -1]]), sp.zeros(2, 1), sp.zeros(1, 2),
                       sp.zeros(1, 1))
    found = modes(lin)
    assert [m.kind for m in found] == ["critically damped"] * 2
    assert {m.shape for m in found} == {(1, 0), (0, 1)}
