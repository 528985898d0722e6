"""Transfer functions, poles and zeros against hand derivations (Mughal Ch. 1 and 7)."""

import control
import numpy as np
import pytest
import sympy as sp

import bondsim as bs
from bondsim import LinearSystem, ModelError
from bondsim.analysis import (
    characteristic_polynomial,
    dcgain,
    frequency_response,
    pole_zero_map,
    poles,
    s,
    to_transfer_function,
    transfer_function,
    zeros,
    zpk,
)

# Mughal Ex. 7.x: G(s), then its zeros and poles, written out by hand.
MUGHAL_7 = [
    pytest.param((2, 0), (1, 0, 1), 2 * s / (s**2 + 1), [0], [-sp.I, sp.I], id="2s/(s^2+1)"),
    pytest.param((2, 3), (1, 3, 2), (2 * s + 3) / (s**2 + 3 * s + 2), [sp.Rational(-3, 2)],
                 [-2, -1], id="(2s+3)/(s^2+3s+2)"),
    pytest.param((2, 3), (1, 2, 1), (2 * s + 3) / (s + 1) ** 2, [sp.Rational(-3, 2)], [-1, -1],
                 id="(2s+3)/(s+1)^2"),
    pytest.param((2, 2), (1, 2, 2), 2 * (s + 1) / (s**2 + 2 * s + 2), [-1],
                 [-1 - sp.I, -1 + sp.I], id="2(s+1)/(s^2+2s+2)"),
]


@pytest.mark.parametrize("num, den, G, z, p", MUGHAL_7)
def test_mughal_7_transfer_functions_from_state_space(num, den, G, z, p, companion):
    lin = companion(num, den)
    H = transfer_function(lin)
    assert H.shape == (1, 1)
    assert sp.simplify(H[0, 0] - G) == 0
    assert sorted(poles(lin), key=sp.default_sort_key) == sorted(p, key=sp.default_sort_key)
    assert zeros(lin) == z
    # the numeric path agrees
    assert np.allclose(np.sort_complex(poles(lin.numeric())),
                       np.sort_complex(np.array(p, dtype=complex)), atol=1e-7)
    assert np.allclose(zeros(lin.numeric()), np.array(z, dtype=complex))
    assert lin.transfer_function() == H


def test_mughal_7_double_pole_and_zero_in_zpk_form(companion):
    lin = companion((2, 3), (1, 2, 1))
    z, p, k = zpk(lin)
    assert z == (sp.Rational(-3, 2),) and p == (-1, -1) and k == 2
    zn, pn, kn = zpk(lin.numeric())
    np.testing.assert_allclose(np.real(zn), [-1.5])
    np.testing.assert_allclose(np.real(pn), [-1, -1], atol=1e-7)
    assert kn == pytest.approx(2)
    assert sp.simplify(zpk(lin).expression() - (2 * s + 3) / (s + 1) ** 2) == 0


def test_mughal_1_1_transfer_function_matrix_over_cubic(exact):
    # Coupled ODEs x1' = x2, x2' = x3 + u1, x3' = 10 x1 - 2 x2 - 2 x3 + u2, y = x: the
    # characteristic polynomial is s^3 + 2 s^2 + 2 s - 10. By hand, adj(sI - A) B is
    # [[s + 2, 1], [s^2 + 2 s, s], [10 - 2 s, s^2]].
    A = [[0, 1, 0], [0, 0, 1], [10, -2, -2]]
    lin = exact(A, [[0, 0], [1, 0], [0, 1]], sp.eye(3), sp.zeros(3, 2))
    delta = s**3 + 2 * s**2 + 2 * s - 10
    assert characteristic_polynomial(lin) == delta
    adjB = sp.Matrix([[s + 2, 1], [s**2 + 2 * s, s], [10 - 2 * s, s**2]])
    G = transfer_function(lin)
    assert G.shape == (3, 2)
    for i in range(3):
        for j in range(2):
            assert sp.simplify(G[i, j] - adjB[i, j] / delta) == 0, (i, j)
            assert sp.fraction(G[i, j])[1] == delta
    np.testing.assert_allclose(dcgain(lin.numeric()), np.array(adjB.subs(s, 0) / -10, float),
                               atol=1e-12)


def test_transfer_function_with_parameters_and_params_substitution():
    m, b, k = sp.symbols("m b k")
    lin = LinearSystem(sp.Matrix([[-b / m, -k], [1 / m, 0]]), sp.Matrix([1, 0]),
                       sp.Matrix([[0, k]]), sp.zeros(1, 1))
    assert sp.simplify(transfer_function(lin)[0, 0] - k / (m * s**2 + b * s + k)) == 0
    half = transfer_function(lin, params={"m": 1})[0, 0]
    assert sp.simplify(half - k / (s**2 + b * s + k)) == 0


def test_dcgain_exact_numeric_and_cancelled_integrator(exact, companion):
    lin = companion((2, 3), (1, 3, 2))
    assert dcgain(lin) == sp.Matrix([[sp.Rational(3, 2)]])
    np.testing.assert_allclose(dcgain(lin.numeric()), [[1.5]])
    np.testing.assert_allclose(dcgain(lin.numeric()), control.dcgain(lin.to_control()))
    # an integrator that the output does not see does not make the gain infinite
    hidden = exact([[-1, 0], [0, 0]], [1, 1], [[1, 0]], [[0]])
    assert dcgain(hidden) == sp.Matrix([[1]])
    np.testing.assert_allclose(dcgain(hidden.numeric()), [[1.0]])
    integrator = exact([[0]], [1], [[1]], [[0]])
    assert dcgain(integrator)[0, 0] in (sp.zoo, sp.oo)
    assert np.isinf(dcgain(integrator.numeric())[0, 0])


def test_numeric_transfer_function_and_frequency_response_match_python_control(companion):
    lin = companion((2, 2), (1, 2, 2)).numeric()
    G = to_transfer_function(lin)
    np.testing.assert_allclose(G.num[0][0], [2, 2])
    np.testing.assert_allclose(G.den[0][0], [1, 2, 2])
    w = np.logspace(-2, 2, 50)
    data = frequency_response(lin, w)
    exact_values = (2j * w + 2) / ((1j * w) ** 2 + 2j * w + 2)
    np.testing.assert_allclose(data.magnitude, np.abs(exact_values))
    np.testing.assert_allclose(data.phase, np.unwrap(np.angle(exact_values)))
    mag, phase, omega = data
    ref = control.frequency_response(lin.to_control(), w)
    np.testing.assert_allclose(mag, ref.magnitude)
    assert data.omega is omega
    default = frequency_response(lin)
    assert default.omega[0] <= 0.1 and default.omega[-1] >= 10


def test_pole_zero_map(companion):
    p, z = pole_zero_map(companion((2, 3), (1, 3, 2)))
    np.testing.assert_allclose(np.sort(p.real), [-2, -1])
    np.testing.assert_allclose(z.real, [-1.5])


def test_mimo_zeros_square_and_non_square(exact):
    # Diagonal 2x2 system diag((s+3)/(s+1), (s+4)/(s+2)) (D = I): zeros -3 and -4.
    lin = exact([[-1, 0], [0, -2]], [[1, 0], [0, 1]], [[2, 0], [0, 2]], sp.eye(2))
    assert zeros(lin) == [-4, -3]
    np.testing.assert_allclose(zeros(lin.numeric()).real, [-4, -3])
    # A tall system [1/(s+1); (s+2)/(s+1)]... (s+2)/(s+1) = 1 + 1/(s+1): no common zero.
    tall = exact([[-1]], [1], [[1], [1]], [[0], [1]])
    assert zeros(tall) == []
    assert zeros(tall.numeric()).size == 0
    # both channels vanish at s = -3: [(s+3)/(s+1); 2(s+3)/(s+1)]
    both = exact([[-1]], [1], [[2], [4]], [[1], [2]])
    assert zeros(both) == [-3]
    np.testing.assert_allclose(zeros(both.numeric()), [-3])


def test_bond_graph_mass_spring_damper_poles():
    bg = bs.BondGraph.from_text("""
        Se:F -> 1:v
        1:v -> I:m
        1:v -> R:b
        1:v -> C:k      compliance = 1/k
    """)
    lin = bg.state_equations(outputs={"Fk": "e(k)"}).linearize()
    m, b, k = sp.symbols("m b k")
    assert sp.expand(m * characteristic_polynomial(lin)) == m * s**2 + b * s + k
    roots = poles(lin)
    assert all(sp.simplify(m * r**2 + b * r + k) == 0 for r in roots)
    assert sp.simplify(lin.transfer_function()[0, 0] - k / (m * s**2 + b * s + k)) == 0
    numbers = {"m": 2.0, "b": 3.0, "k": 50.0}
    np.testing.assert_allclose(np.sort_complex(lin.poles(numbers)),
                               np.sort_complex(np.roots([2.0, 3.0, 50.0])))
    assert lin.dcgain(numbers) == pytest.approx(1.0)


def test_missing_parameters_are_named():
    b = sp.Symbol("b")
    lin = LinearSystem(sp.Matrix([[-b]]), sp.Matrix([1]), sp.Matrix([[1]]), sp.zeros(1, 1))
    with pytest.raises(ModelError, match="no value for parameter.*b"):
        pole_zero_map(lin)
    with pytest.raises(ModelError, match="unknown parameter 'c'"):
        poles(lin, params={"c": 1})


def test_needs_a_linear_system():
    with pytest.raises(TypeError, match="needs a LinearSystem"):
        poles([[1, 2], [3, 4]])


def test_numeric_zeros_of_larger_systems_agree_with_python_control():
    rng = np.random.default_rng(1)
    n = 30
    A = rng.standard_normal((n, n)) - 6 * np.eye(n)
    B, C = rng.standard_normal((n, 3)), rng.standard_normal((3, n))
    square = LinearSystem(A, B, C, np.zeros((3, 3)))
    ref = control.ss(A, B, C, np.zeros((3, 3))).zeros()
    np.testing.assert_allclose(np.sort_complex(zeros(square)), np.sort_complex(ref),
                               rtol=1e-6)
    # a generic tall or wide system has no invariant zeros at all
    assert zeros(LinearSystem(A, B[:, :2], C, np.zeros((3, 2)))).size == 0
    assert zeros(LinearSystem(A, B, C[:2], np.zeros((2, 3)))).size == 0


def test_a_long_chain_of_lags_is_derived_from_characteristic_polynomials():
    """1/(s + 1)^30 in controllable canonical form: the transfer function comes back exactly
    (det(sI - A) is the characteristic polynomial of A; the determinant of the polynomial
    matrix sI - A took minutes at this size)."""
    from bondsim.control import transfer_function_system

    s = sp.Symbol("s")
    lin = transfer_function_system("1/(s + 1)^30").linearize()
    G = transfer_function(lin)[0, 0]
    num, den = sp.fraction(G)
    assert num == 1 and sp.expand(den - (s + 1) ** 30) == 0


def test_frequency_response_at_a_pole_on_the_imaginary_axis_names_it():
    """1/s at ω = 0 and 1/(s² + 4) at ω = 2 have no finite value."""
    from bondsim.analysis import frequency_response

    integrator = LinearSystem([[0.0]], [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(ModelError, match="leave ω = 0 out of omega"):
        frequency_response(integrator, [0.0, 1.0])
    oscillator = LinearSystem([[0.0, 1.0], [-4.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    with pytest.raises(ModelError, match="leave ω = 2 out of omega"):
        frequency_response(oscillator, [2.0])
    assert abs(frequency_response(oscillator, [1.0]).magnitude[0] - 1 / 3) < 1e-12
    with pytest.raises(ModelError, match="must be finite"):
        frequency_response(integrator, [np.nan])
    with pytest.raises(TypeError, match="omega must be numbers"):
        frequency_response(integrator, ["fast"])
