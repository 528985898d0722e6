"""Exact or floating-point arithmetic: which one an analysis of a `LinearSystem` runs in.

A `LinearSystem` whose matrices are sympy matrices is analysed exactly (rational numbers,
radicals, or parameters as symbols); one with numpy matrices, or a symbolic one given
``params=``, is analysed in floating point with tolerances.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import sympy

from ..core.errors import ModelError
from ..core.system import LinearSystem

__all__ = ["s", "as_linear_system", "is_exact", "numeric_system", "free_parameters"]

#: The Laplace variable of every symbolic transfer function.
s = sympy.Symbol("s")


def as_linear_system(lin: Any, what: str = "this analysis") -> LinearSystem:
    """`lin` itself when it is a `LinearSystem`, else a clear error.

    Parameters
    ----------
    lin : LinearSystem
        The system an analysis was given.
    what : str, optional
        The analysis, for the message.

    Returns
    -------
    LinearSystem
        `lin`.

    Raises
    ------
    TypeError
        For anything else, e.g. a `System` that has not been linearized.

    Examples
    --------
    >>> as_linear_system([[1.0]], "poles")
    Traceback (most recent call last):
    ...
    TypeError: poles needs a LinearSystem, got list; linearize a System first with \
sys.linearize()
    """
    if not isinstance(lin, LinearSystem):
        raise TypeError(
            f"{what} needs a LinearSystem, got {type(lin).__name__}; "
            "linearize a System first with sys.linearize()"
        )
    return lin


def free_parameters(lin: LinearSystem) -> list[sympy.Symbol]:
    """The symbols left in A, B, C, D (none for a numeric or an exact-number system).

    Parameters
    ----------
    lin : LinearSystem

    Returns
    -------
    list of sympy.Symbol
        Sorted by name.

    Examples
    --------
    >>> k, m = sympy.symbols("k m")
    >>> free_parameters(LinearSystem([[0, 1], [-k / m, 0]], [[0], [1]], [[1, 0]], [[0]]))
    [k, m]
    """
    if not lin.is_symbolic:
        return []
    free = set().union(*(M.free_symbols for M in lin))
    return sorted(free, key=lambda x: x.name)


def is_exact(lin: LinearSystem, params: Mapping[Any, Any] | None = None) -> bool:
    """True when the analysis can run in exact sympy arithmetic (no ``params`` given).

    Parameters
    ----------
    lin : LinearSystem
    params : mapping, optional
        Parameter values asked for; with them the analysis runs in floating point.

    Returns
    -------
    bool

    Examples
    --------
    >>> lin = LinearSystem(sympy.Matrix([[-1]]), [[1]], [[1]], [[0]])
    >>> is_exact(lin), is_exact(lin, {}), is_exact(lin.numeric())
    (True, False, False)
    """
    return lin.is_symbolic and params is None


def numeric_system(
    lin: LinearSystem, params: Mapping[Any, Any] | None = None, what: str = "this analysis"
) -> LinearSystem:
    """`lin` with float matrices, naming missing parameters in the error.

    Parameters
    ----------
    lin : LinearSystem
    params : mapping, optional
        Parameter values (names or symbols), over the defaults.
    what : str, optional
        The analysis asking, for the message.

    Returns
    -------
    LinearSystem
        With numpy matrices.

    Raises
    ------
    TypeError
        When `lin` is not a `LinearSystem`.
    ModelError
        When a parameter has neither a default nor a value in `params`.

    Examples
    --------
    >>> a = sympy.Symbol("a")
    >>> numeric_system(LinearSystem([[a]], [[1]], [[1]], [[0]]), {"a": -2}).A
    array([[-2.]])
    """
    lin = as_linear_system(lin, what)
    try:
        return lin.numeric(params)
    except ModelError as error:
        raise ModelError(f"{what} needs numbers: {error}") from None


def det_s_minus(M: sympy.Matrix) -> sympy.Expr:
    """``det(s I - M)``, expanded in ``s``.

    Computed as the characteristic polynomial of `M` (Berkowitz on the entries of `M`), not as
    the determinant of a matrix of polynomials in ``s``, which costs far more (a 20-state
    companion matrix: 0.1 s against 50 s).

    Parameters
    ----------
    M : sympy.Matrix
        Square.

    Returns
    -------
    sympy.Expr

    Examples
    --------
    >>> det_s_minus(sympy.Matrix([[0, 1], [-2, -3]]))
    s**2 + 3*s + 2
    """
    if M.rows == 0:
        return sympy.Integer(1)
    return sympy.expand(M.charpoly(sympy.Dummy("s")).as_expr(s))


def float_matrices(lin: LinearSystem) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A, B, C, D of a numeric system as float arrays.

    Parameters
    ----------
    lin : LinearSystem
        Numeric (see `numeric_system`).

    Returns
    -------
    tuple of numpy.ndarray

    Examples
    --------
    >>> [M.shape for M in float_matrices(LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]]))]
    [(1, 1), (1, 1), (1, 1), (1, 1)]
    """
    return tuple(np.asarray(M, dtype=float) for M in lin)  # type: ignore[return-value]
