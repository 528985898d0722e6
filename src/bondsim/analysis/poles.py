"""Poles, invariant zeros and the DC gain of a linear system.

Poles are the eigenvalues of A (all of them, including modes that the transfer function
cancels; the poles of the transfer function are ``poles(minimal(lin))``). Zeros are the
invariant zeros: the values of s at which the Rosenbrock system matrix
``[[s I - A, -B], [C, D]]`` loses rank, as python-control and MATLAB's ``tzero`` compute them.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import scipy.linalg
import sympy

from .. import config
from ..core.errors import ModelError
from ..core.system import LinearSystem
from .arithmetic import (
    as_linear_system,
    det_s_minus,
    float_matrices,
    is_exact,
    numeric_system,
    s,
)

__all__ = ["poles", "zeros", "dcgain", "characteristic_polynomial"]



def characteristic_polynomial(lin: LinearSystem) -> sympy.Expr:
    """``det(s I - A)`` as an expanded polynomial in the symbol ``s``.

    Parameters
    ----------
    lin : LinearSystem
        Symbolic or numeric.

    Returns
    -------
    sympy.Expr

    Examples
    --------
    >>> lin = LinearSystem(sympy.Matrix([[0, 1], [-2, -3]]), [[0], [1]], [[1, 0]], [[0]])
    >>> characteristic_polynomial(lin)
    s**2 + 3*s + 2
    """
    lin = as_linear_system(lin, "characteristic_polynomial")
    return det_s_minus(sympy.Matrix(lin.A))


def _roots(poly: sympy.Expr, what: str) -> list[sympy.Expr]:
    if poly == 0:
        raise ModelError(f"the {what} polynomial vanishes identically")
    found = sympy.roots(sympy.Poly(poly, s))
    degree = sympy.degree(poly, s)
    if sum(found.values()) != degree:
        raise ModelError(
            f"no closed form for the roots of the {what} polynomial {poly}; "
            "pass params= to compute them numerically"
        )
    out = []
    for root, multiplicity in found.items():
        out += [sympy.simplify(root)] * multiplicity
    return sorted(out, key=sympy.default_sort_key)


def poles(lin: LinearSystem, params: Mapping | None = None) -> list[sympy.Expr] | np.ndarray:
    """Eigenvalues of A, each repeated by its algebraic multiplicity.

    Parameters
    ----------
    lin : LinearSystem
    params : mapping, optional
        Parameter values; with them (or for a numeric system) the poles are numbers.

    Returns
    -------
    list of sympy.Expr or numpy.ndarray
        A symbolic system without `params` gives exact roots of ``det(s I - A)`` (up to
        ``bondsim.config.EXACT_POLES_UP_TO`` states, else numbers from the parameter
        defaults); a numeric one a complex array.

    Raises
    ------
    ModelError
        When numbers are needed and a parameter has no value.

    Examples
    --------
    >>> m, b, k = sympy.symbols("m b k", positive=True)
    >>> lin = LinearSystem(sympy.Matrix([[0, 1], [-2, -3]]), [[0], [1]], [[1, 0]], [[0]])
    >>> poles(lin)
    [-2, -1]
    >>> poles(lin.numeric())
    array([-1.+0.j, -2.+0.j])
    """
    lin = as_linear_system(lin, "poles")
    if is_exact(lin, params) and len(lin.states) <= config.EXACT_POLES_UP_TO:
        if not lin.states:
            return []
        return _roots(characteristic_polynomial(lin), "characteristic")
    A = float_matrices(numeric_system(lin, params, "poles"))[0]
    return np.linalg.eigvals(A).astype(complex) if A.size else np.zeros(0, complex)


def _rosenbrock(lin: LinearSystem) -> sympy.Matrix:
    A, B, C, D = (sympy.Matrix(M) for M in lin)
    n = A.shape[0]
    return sympy.Matrix(sympy.BlockMatrix([[s * sympy.eye(n) - A, -B], [C, D]]))


def _exact_zeros(lin: LinearSystem) -> list[sympy.Expr]:
    R = _rosenbrock(lin)
    rank = R.rank(simplify=True)
    if rank == 0:
        return []
    rows, cols = R.shape
    minors = []
    from itertools import combinations

    for r in combinations(range(rows), rank):
        for c in combinations(range(cols), rank):
            minor = sympy.expand(R.extract(list(r), list(c)).det(method="berkowitz"))
            if minor != 0:
                minors.append(minor)
    divisor = minors[0]
    for minor in minors[1:]:
        divisor = sympy.gcd(divisor, minor)
    if not divisor.has(s):
        return []
    return _roots(divisor, "zero")


def _numeric_zeros(A, B, C, D) -> np.ndarray:
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    R = np.block([[A, B], [C, D]])
    E = np.block([[np.eye(n), np.zeros((n, m))], [np.zeros((p, n)), np.zeros((p, m))]])
    if n == 0:
        return np.zeros(0, complex)
    scale = max(1.0, np.linalg.norm(R, 2))
    s0 = 0.7071 + 1.2345j
    normal = np.linalg.matrix_rank(s0 * E - R)

    def finite(values: np.ndarray) -> np.ndarray:
        # infinite eigenvalues of the pencil come out as inf or as huge numbers
        return values[np.isfinite(values) & (np.abs(values) < 1e8 * scale)]

    if p == m and normal == n + m:
        return np.sort_complex(finite(scipy.linalg.eigvals(R, E))).astype(complex)
    # Square the pencil down to its normal rank with fixed random weights: the finite
    # eigenvalues of each squared-down pencil contain the zeros, and the others move with the
    # weights. Keep what two squarings share and where the Rosenbrock matrix drops rank.
    rng = np.random.default_rng(0)
    squarings = []
    for _ in range(2):
        L = rng.standard_normal((normal, n + p))
        Rt = rng.standard_normal((n + m, normal))
        squarings.append(finite(scipy.linalg.eigvals(L @ R @ Rt, L @ E @ Rt)))
    first, second = squarings
    out = [z for z in first
           if second.size and np.min(np.abs(second - z)) <= 1e-6 * (scale + abs(z))
           and np.linalg.matrix_rank(z * E - R, tol=1e-8 * (scale + abs(z))) < normal]
    return np.sort_complex(np.array(out, dtype=complex))


def zeros(lin: LinearSystem, params: Mapping | None = None) -> list[sympy.Expr] | np.ndarray:
    """Invariant zeros: where ``[[s I - A, -B], [C, D]]`` drops below its normal rank.

    For a minimal SISO system these are the roots of the numerator of the transfer function;
    for a non-minimal one they include the cancelled (decoupling) modes.

    Parameters
    ----------
    lin : LinearSystem
    params : mapping, optional
        Parameter values; with them (or for a numeric system) the zeros are numbers.

    Returns
    -------
    list of sympy.Expr or numpy.ndarray
        Exact roots for a symbolic system (the greatest common divisor of the maximal minors),
        a sorted complex array otherwise.

    Examples
    --------
    >>> A, B = sympy.Matrix([[0, 1], [-2, -3]]), sympy.Matrix([0, 1])
    >>> lin = LinearSystem(A, B, sympy.Matrix([[3, 2]]), sympy.zeros(1, 1))
    >>> zeros(lin)
    [-3/2]
    >>> zeros(lin.numeric())
    array([-1.5+0.j])
    """
    lin = as_linear_system(lin, "zeros")
    if is_exact(lin, params) and len(lin.states) <= 2 * config.EXACT_POLES_UP_TO:
        return _exact_zeros(lin)
    A, B, C, D = float_matrices(numeric_system(lin, params, "zeros"))
    return _numeric_zeros(A, B, C, D)


def dcgain(lin: LinearSystem, params: Mapping | None = None):
    """Steady-state gain ``G(0) = D - C A^-1 B``, from the minimal realization.

    A pole at s = 0 that the transfer function keeps gives an infinite entry (``sympy.zoo``
    or ``inf``); one that it cancels does not matter.

    Parameters
    ----------
    lin : LinearSystem
    params : mapping, optional

    Returns
    -------
    sympy.Matrix or numpy.ndarray
        Shape outputs x inputs.

    Examples
    --------
    >>> k, b = sympy.symbols("k b")
    >>> dcgain(LinearSystem(*(sympy.Matrix([[e]]) for e in (-b, k, 1, 0))))
    Matrix([[k/b]])
    >>> dcgain(LinearSystem([[-2.0]], [[1.0]], [[1.0]], [[0.5]]))
    array([[1.]])
    """
    lin = as_linear_system(lin, "dcgain")
    if is_exact(lin, params):
        from .transfer import transfer_function

        G = transfer_function(lin)
        return G.applyfunc(lambda g: sympy.cancel(g).subs(s, 0))
    from .realization import minimal

    num = numeric_system(lin, params, "dcgain")
    p, m = len(num.outputs), len(num.inputs)
    gain = np.zeros((p, m))
    for i in range(p):
        for j in range(m):
            channel = LinearSystem(num.A, num.B[:, [j]], num.C[[i], :], num.D[[i]][:, [j]])
            A, B, C, D = float_matrices(minimal(channel))
            if A.size == 0:
                gain[i, j] = D[0, 0]
            elif np.linalg.cond(A) > 1e12:  # a pole at the origin: an integrator
                gain[i, j] = np.inf * np.sign((C @ B)[0, 0] or 1.0)
            else:
                gain[i, j] = (D - C @ np.linalg.solve(A, B))[0, 0]
    return gain
