"""Controllability, observability, the Kalman decomposition and minimal realizations.

Exact (sympy) systems are decomposed exactly, with column spaces and null spaces of the
controllability and observability matrices; numeric ones with orthonormal Krylov bases
(a staircase of SVD rank decisions with a tolerance), which stays well conditioned where the
controllability matrix itself does not. Ranks of matrices with parameters are generic: they
hold for parameter values at which no pivot vanishes.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy

from ..core.errors import ModelError
from ..core.system import LinearSystem
from .arithmetic import as_linear_system, float_matrices, is_exact, numeric_system

__all__ = [
    "controllability_matrix",
    "observability_matrix",
    "controllability_rank",
    "observability_rank",
    "controllable",
    "observable",
    "KalmanDecomposition",
    "kalman_decomposition",
    "minimal",
]


def _pair(system_or_A: Any, other: Any, what: str):
    if isinstance(system_or_A, LinearSystem):
        if other is not None:
            raise ModelError(f"{what}: give a LinearSystem or two matrices, not both")
        return system_or_A
    if other is None:
        raise ModelError(f"{what}: give a LinearSystem, or the matrices A and {what[-1]}")
    return None


def _square(A: Any) -> Any:
    if isinstance(A, sympy.MatrixBase):
        shape = A.shape
    else:
        A = np.atleast_2d(np.asarray(A, dtype=float))
        shape = A.shape
    if len(shape) != 2 or shape[0] != shape[1]:
        raise ModelError(f"A must be square, got shape {tuple(shape)}")
    return A


def _krylov(A: Any, B: Any) -> Any:
    A = _square(A)
    n = A.shape[0]
    if isinstance(A, sympy.MatrixBase) or isinstance(B, sympy.MatrixBase):
        A, B = sympy.Matrix(A), sympy.Matrix(B)
        blocks, block = [], B
        for _ in range(n):
            blocks.append(block)
            block = A * block
        return sympy.Matrix.hstack(*blocks) if blocks else sympy.zeros(0, B.cols)
    B = np.atleast_2d(np.asarray(B, dtype=float))
    if B.shape[0] != n:
        raise ModelError(f"the input matrix has {B.shape[0]} rows, A has {n}")
    blocks, block = [], B
    for _ in range(n):
        blocks.append(block)
        block = A @ block
    return np.hstack(blocks) if blocks else np.zeros((0, B.shape[1]))


def controllability_matrix(system_or_A: Any, B: Any = None) -> Any:
    """``[B, AB, ..., A^(n-1) B]``.

    Parameters
    ----------
    system_or_A : LinearSystem or array_like
        A linear system, or its A matrix (then give `B`).
    B : array_like, optional

    Returns
    -------
    sympy.Matrix or numpy.ndarray
        Exact for sympy input, float otherwise; n rows and n*m columns.

    Examples
    --------
    >>> controllability_matrix(sympy.Matrix([[0, 1], [-2, -3]]), sympy.Matrix([0, 1]))
    Matrix([
    [0,  1],
    [1, -3]])
    """
    lin = _pair(system_or_A, B, "controllability_matrix needs B")
    if lin is not None:
        return _krylov(lin.A, lin.B)
    return _krylov(system_or_A, B)


def observability_matrix(system_or_A: Any, C: Any = None) -> Any:
    """``[C; CA; ...; C A^(n-1)]``.

    Parameters
    ----------
    system_or_A : LinearSystem or array_like
        A linear system, or its A matrix (then give `C`).
    C : array_like, optional

    Returns
    -------
    sympy.Matrix or numpy.ndarray
        n*p rows and n columns.

    Examples
    --------
    >>> observability_matrix(np.array([[0.0, 1.0], [-2.0, -3.0]]), np.array([[1.0, 0.0]]))
    array([[1., 0.],
           [0., 1.]])
    """
    lin = _pair(system_or_A, C, "observability_matrix needs C")
    A, C = (lin.A, lin.C) if lin is not None else (system_or_A, C)
    A = _square(A)
    if isinstance(A, sympy.MatrixBase) or isinstance(C, sympy.MatrixBase):
        return _krylov(sympy.Matrix(A).T, sympy.Matrix(C).T).T
    return _krylov(np.asarray(A, dtype=float).T, np.atleast_2d(np.asarray(C, dtype=float)).T).T


def _tolerance(*matrices: np.ndarray) -> float:
    scale = max([1.0] + [np.linalg.norm(M, 2) for M in matrices if M.size])
    return 1e-9 * scale


def controllability_rank(lin: LinearSystem, params: Mapping | None = None,
                         tol: float | None = None) -> int:
    """Rank of the controllability matrix (generic rank when entries hold parameters).

    Numeric systems use the orthonormal Krylov basis, not the controllability matrix, so
    that the rank does not suffer from the matrix's conditioning.

    Parameters
    ----------
    lin : LinearSystem
    params : mapping, optional
        Parameter values; with them (or for a numeric system) the rank is decided in
        floating point.
    tol : float, optional
        Singular values below it count as zero (numeric systems; default from the matrix
        norms).

    Returns
    -------
    int

    Examples
    --------
    >>> lin = LinearSystem([[-1, 0], [0, -2]], [[1], [0]], [[1, 1]], [[0]])
    >>> controllability_rank(lin)
    1
    """
    lin = as_linear_system(lin, "controllability_rank")
    if is_exact(lin, params):
        return controllability_matrix(lin).rank(simplify=True)
    A, B, _, _ = float_matrices(numeric_system(lin, params, "controllability_rank"))
    return _orthonormal_krylov(A, B, tol).shape[1]


def observability_rank(lin: LinearSystem, params: Mapping | None = None,
                       tol: float | None = None) -> int:
    """Rank of the observability matrix (generic rank when entries hold parameters).

    Parameters
    ----------
    lin : LinearSystem
    params : mapping, optional
        Parameter values; with them (or for a numeric system) the rank is decided in
        floating point.
    tol : float, optional
        Singular values below it count as zero (numeric systems; default from the matrix
        norms).

    Returns
    -------
    int

    Examples
    --------
    >>> lin = LinearSystem([[-1, 0], [0, -2]], [[1], [0]], [[1, 1]], [[0]])
    >>> observability_rank(lin)
    2
    """
    lin = as_linear_system(lin, "observability_rank")
    if is_exact(lin, params):
        return observability_matrix(lin).rank(simplify=True)
    A, _, C, _ = float_matrices(numeric_system(lin, params, "observability_rank"))
    return _orthonormal_krylov(A.T, C.T, tol).shape[1]


def controllable(lin: LinearSystem, params: Mapping | None = None,
                 tol: float | None = None) -> bool:
    """True when the controllability matrix has full rank n.

    Parameters
    ----------
    lin : LinearSystem
    params : mapping, optional
        Parameter values; with them (or for a numeric system) the rank is decided in
        floating point.
    tol : float, optional
        Singular values below it count as zero (numeric systems; default from the matrix
        norms).

    Returns
    -------
    bool

    Examples
    --------
    >>> controllable(LinearSystem([[0, 1], [-2, -3]], [[0], [1]], [[1, 0]], [[0]]))
    True
    """
    lin = as_linear_system(lin, "controllable")
    return controllability_rank(lin, params, tol) == len(lin.states)


def observable(lin: LinearSystem, params: Mapping | None = None,
               tol: float | None = None) -> bool:
    """True when the observability matrix has full rank n.

    Parameters
    ----------
    lin : LinearSystem
    params : mapping, optional
        Parameter values; with them (or for a numeric system) the rank is decided in
        floating point.
    tol : float, optional
        Singular values below it count as zero (numeric systems; default from the matrix
        norms).

    Returns
    -------
    bool

    Examples
    --------
    >>> observable(LinearSystem([[0, 1], [-2, -3]], [[0], [1]], [[1, 1]], [[0]]))
    False
    """
    lin = as_linear_system(lin, "observable")
    return observability_rank(lin, params, tol) == len(lin.states)


# --- numeric subspaces ------------------------------------------------------------------------

def _orth(M: np.ndarray, tol: float) -> np.ndarray:
    if M.size == 0 or M.shape[1] == 0:
        return np.zeros((M.shape[0], 0))
    U, sv, _ = np.linalg.svd(M, full_matrices=False)
    return U[:, : int(np.sum(sv > tol))]


def _orthonormal_krylov(A: np.ndarray, B: np.ndarray, tol: float | None) -> np.ndarray:
    """Orthonormal basis of the smallest A-invariant subspace containing range(B)."""
    n = A.shape[0]
    tol = tol if tol is not None else _tolerance(A, B) * max(n, 1)
    Q = np.zeros((n, 0))
    W = B
    while Q.shape[1] < n:
        for _ in range(2):  # twice is enough for Gram-Schmidt against Q
            W = W - Q @ (Q.T @ W)
        new = _orth(W, tol)
        if new.shape[1] == 0:
            break
        Q = np.hstack([Q, new])
        W = A @ new
    return Q


def _complement(Q: np.ndarray, within: np.ndarray, tol: float) -> np.ndarray:
    """Orthonormal basis of the part of span(within) orthogonal to span(Q)."""
    W = within - Q @ (Q.T @ within)
    return _orth(W, tol)


def _intersection(Q1: np.ndarray, Q2: np.ndarray, tol: float) -> np.ndarray:
    n = Q1.shape[0]
    if Q1.shape[1] == 0 or Q2.shape[1] == 0:
        return np.zeros((n, 0))
    M = np.hstack([Q1, -Q2])
    _, sv, Vt = np.linalg.svd(M)
    sv = np.concatenate([sv, np.zeros(M.shape[1] - sv.size)])
    null = Vt[sv <= tol].T
    return _orth(Q1 @ null[: Q1.shape[1]], tol)


# --- exact subspaces ---------------------------------------------------------------------------

def _exact_extend(basis: list, candidates: list) -> list:
    added: list = []
    for v in candidates:
        trial = basis + added + [v]
        if sympy.Matrix.hstack(*trial).rank(simplify=True) == len(trial):
            added.append(v)
    return added


def _units_first(space: list, n: int) -> list:
    """Unit vectors lying in span(space), then the basis itself: bases built from these keep
    states as coordinates wherever the subspaces allow."""
    if not space:
        return []
    rank = len(space)
    units = [sympy.eye(n)[:, i] for i in range(n)]
    inside = [e for e in units
              if sympy.Matrix.hstack(*space, e).rank(simplify=True) == rank]
    return inside + list(space)


@dataclass(frozen=True)
class KalmanDecomposition:
    """A system in Kalman canonical coordinates ``x = T z``.

    The new state ``z`` is ordered controllable-and-observable, controllable-unobservable,
    uncontrollable-observable, uncontrollable-unobservable, with `sizes` the four block
    dimensions. In these coordinates A, B, C have the block structure of Kalman's theorem
    and the transfer function is that of the first block alone.

    Attributes
    ----------
    T : sympy.Matrix or numpy.ndarray
        Columns: bases of the four parts, in the order above.
    system : LinearSystem
        ``T^-1 A T, T^-1 B, C T, D``.
    sizes : tuple of int
        ``(n_co, n_c_not_o, n_not_c_o, n_not_c_not_o)``.

    Examples
    --------
    >>> lin = LinearSystem([[-1, 0], [0, -2]], [[1], [0]], [[1, 1]], [[0]])
    >>> kalman_decomposition(lin).sizes
    (1, 0, 1, 0)
    """

    T: Any
    system: LinearSystem
    sizes: tuple[int, int, int, int]

    @property
    def minimal(self) -> LinearSystem:
        """The controllable and observable block: a minimal realization."""
        k = self.sizes[0]
        A, B, C, D = self.system
        lin = self.system
        return LinearSystem(A[:k, :k], B[:k, :], C[:, :k], D, states=lin.states[:k],
                            inputs=lin.inputs, outputs=lin.outputs, params=lin.params)


def _state_names(lin: LinearSystem, T: Any, exact: bool) -> list[sympy.Symbol]:
    """Keep a state's name where a new coordinate is that state alone, else ``xk_<i>``."""
    taken = {x.name for x in lin.inputs + lin.outputs + lin.states}
    names = []
    for j in range(T.shape[1]):
        column = [T[i, j] for i in range(T.shape[0])]
        nonzero = [i for i, v in enumerate(column) if (v != 0 if exact else abs(v) > 1e-12)]
        if len(nonzero) == 1 and lin.states[nonzero[0]] not in names:
            names.append(lin.states[nonzero[0]])
            continue
        k = j
        while f"xk_{k}" in taken:
            k += 1000
        names.append(sympy.Symbol(f"xk_{k}"))
    return names


def kalman_decomposition(lin: LinearSystem, params: Mapping | None = None,
                         tol: float | None = None) -> KalmanDecomposition:
    """Split the state space into controllable/uncontrollable and observable/unobservable parts.

    Parameters
    ----------
    lin : LinearSystem
    params : mapping, optional
        Parameter values; when given, or when `lin` is numeric, the decomposition is numeric.
    tol : float, optional
        Rank tolerance of the numeric decomposition (default ``1e-9`` times the largest matrix
        norm times n).

    Returns
    -------
    KalmanDecomposition

    Examples
    --------
    >>> lin = LinearSystem([[-1, 0], [0, -2]], [[1], [0]], [[1, 1]], [[0]])
    >>> kalman_decomposition(lin).sizes
    (1, 0, 1, 0)
    """
    lin = as_linear_system(lin, "kalman_decomposition")
    n = len(lin.states)
    if is_exact(lin, params):
        A, B, C, D = (sympy.Matrix(M) for M in lin)
        Vc = controllability_matrix(lin).columnspace() if n else []
        Vno = observability_matrix(lin).nullspace() if n else []
        Vcno = []
        if Vc and Vno:
            Mc = sympy.Matrix.hstack(*Vc)
            Vcno = [Mc * a for a in (observability_matrix(lin) * Mc).nullspace()]
        Vcno = _exact_extend([], _units_first(Vcno, n))
        Vco = _exact_extend(Vcno, _units_first(Vc, n))
        Vncno = _exact_extend(Vcno, _units_first(Vno, n))
        units = [sympy.eye(n)[:, i] for i in range(n)]
        Vnco = _exact_extend(Vco + Vcno + Vncno, units)
        columns = Vco + Vcno + Vnco + Vncno
        T = sympy.Matrix.hstack(*columns) if columns else sympy.zeros(0, 0)
        Ti = T.inv() if n else T
        matrices = [(Ti * A * T), Ti * B, C * T, D]
        matrices = [M.applyfunc(sympy.cancel) for M in matrices]
        sizes = (len(Vco), len(Vcno), len(Vnco), len(Vncno))
        exact = True
    else:
        A, B, C, D = float_matrices(numeric_system(lin, params, "kalman_decomposition"))
        tol = tol if tol is not None else _tolerance(A, B, C) * max(n, 1)
        Qc = _orthonormal_krylov(A, B, tol)
        Qo = _orthonormal_krylov(A.T, C.T, tol)
        Qno = _complement(Qo, np.eye(n), tol)
        Qcno = _intersection(Qc, Qno, tol)
        Qco = _complement(Qcno, Qc, tol)
        Qncno = _complement(Qcno, Qno, tol)
        Qnco = _complement(np.hstack([Qc, Qncno]), np.eye(n), tol)
        T = np.hstack([Qco, Qcno, Qnco, Qncno])
        if T.shape[1] != n:  # pragma: no cover - only for tolerances that contradict
            raise ModelError(
                f"the numeric Kalman decomposition found {T.shape[1]} of {n} directions; "
                "try another tol="
            )
        matrices = [np.linalg.solve(T, A @ T), np.linalg.solve(T, B), C @ T, D]
        sizes = (Qco.shape[1], Qcno.shape[1], Qnco.shape[1], Qncno.shape[1])
        exact = False
    names = _state_names(lin, T, exact)
    system = LinearSystem(*matrices, states=names, inputs=lin.inputs, outputs=lin.outputs,
                          params=lin.params if exact else None)
    return KalmanDecomposition(T, system, sizes)


def minimal(lin: LinearSystem, params: Mapping | None = None,
            tol: float | None = None) -> LinearSystem:
    """A minimal realization: the controllable and observable part, same transfer function.

    Exact systems use the exact Kalman decomposition; numeric ones the orthogonal
    projection on the controllable subspace followed by the quotient by the unobservable one.
    A state keeps its name where the new coordinate is that state alone.

    Parameters
    ----------
    lin : LinearSystem
    params : mapping, optional
        Values that make the computation numeric.
    tol : float, optional
        Numeric rank tolerance.

    Returns
    -------
    LinearSystem

    Examples
    --------
    >>> A, B = sympy.Matrix([[-1, 0], [0, -2]]), sympy.Matrix([1, 0])
    >>> m = minimal(LinearSystem(A, B, sympy.Matrix([[1, 1]]), sympy.zeros(1, 1)))
    >>> m.A, m.states
    (Matrix([[-1]]), [x0])
    >>> minimal(LinearSystem(A, B, sympy.Matrix([[1, 1]]), sympy.zeros(1, 1)).numeric()).A
    array([[-1.]])
    """
    lin = as_linear_system(lin, "minimal")
    if is_exact(lin, params):
        return kalman_decomposition(lin).minimal
    A, B, C, D = float_matrices(numeric_system(lin, params, "minimal"))
    n = A.shape[0]
    tol = tol if tol is not None else _tolerance(A, B, C) * max(n, 1)
    Qc = _orthonormal_krylov(A, B, tol)
    Ac, Bc, Cc = Qc.T @ A @ Qc, Qc.T @ B, C @ Qc
    Qo = _orthonormal_krylov(Ac.T, Cc.T, tol)
    T = Qc @ Qo
    names = _state_names(lin, T, exact=False)
    return LinearSystem(Qo.T @ Ac @ Qo, Qo.T @ Bc, Cc @ Qo, D, states=names,
                        inputs=lin.inputs, outputs=lin.outputs)
