"""Internal and external (BIBO) stability, and the modes the inputs or outputs cannot see.

Internal stability is decided by the eigenvalues of A: ``"stable"`` when every real part is
negative; ``"marginal"`` when none is positive and each eigenvalue on the imaginary axis has
as many eigenvectors as its multiplicity (no Jordan block, so no secular growth);
``"unstable"`` otherwise. BIBO stability is decided by the poles of the transfer function,
i.e. the eigenvalues of a minimal realization: bounded inputs give bounded outputs exactly
when each of them has a negative real part. The two differ by the uncontrollable and
unobservable modes, which `stability` names.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import sympy

from .. import config
from ..core.system import LinearSystem
from .arithmetic import as_linear_system, float_matrices, free_parameters, numeric_system
from .realization import (
    _complement,
    _orthonormal_krylov,
    _tolerance,
    controllability_matrix,
    observability_matrix,
)

__all__ = ["HiddenMode", "Stability", "stability"]

INTERNAL = ("stable", "marginal", "unstable")


@dataclass(frozen=True)
class HiddenMode:
    """An eigenvalue that an input cannot excite (uncontrollable) or an output cannot see
    (unobservable).

    Attributes
    ----------
    eigenvalue : complex
    multiplicity : int
        How many of the eigenvalue's modes are hidden.
    direction : tuple of complex
        For an unobservable mode, an eigenvector ``v`` with ``C v = 0`` (the motion the
        outputs do not see); for an uncontrollable one, a left eigenvector ``w`` with
        ``w B = 0`` (the combination of states the inputs cannot move). Largest component 1.
    states : tuple of str
        Names of the states in which `direction` has a nonzero component.

    Examples
    --------
    The input drives only x0, so the mode -2 of x1 is uncontrollable:

    >>> lin = LinearSystem([[1, 0], [0, -2]], [[1], [0]], [[1, 1]], [[0]])
    >>> print(stability(lin).uncontrollable[0])
    eigenvalue -2+0j in x1
    """

    eigenvalue: complex
    multiplicity: int
    direction: tuple[complex, ...]
    states: tuple[str, ...]

    def __str__(self) -> str:
        return f"eigenvalue {self.eigenvalue:g} in {', '.join(self.states)}"


@dataclass(frozen=True)
class Stability:
    """Result of `stability`.

    Attributes
    ----------
    internal : str
        ``"stable"``, ``"marginal"`` or ``"unstable"``.
    bibo : bool
        Bounded-input bounded-output stability of the transfer function.
    eigenvalues : tuple of complex
        Eigenvalues of A.
    poles : tuple of complex
        Poles of the transfer function (eigenvalues of a minimal realization).
    uncontrollable, unobservable : tuple of HiddenMode

    Examples
    --------
    >>> lin = LinearSystem([[1, 0], [0, -2]], [[1], [0]], [[1, 1]], [[0]])
    >>> result = stability(lin)
    >>> result.internal, result.bibo, len(result.hidden)
    ('unstable', False, 1)
    """

    internal: str
    bibo: bool
    eigenvalues: tuple[complex, ...]
    poles: tuple[complex, ...]
    uncontrollable: tuple[HiddenMode, ...]
    unobservable: tuple[HiddenMode, ...]

    @property
    def hidden(self) -> tuple[HiddenMode, ...]:
        """Every uncontrollable or unobservable mode."""
        return self.uncontrollable + self.unobservable


def _sign(value: complex, tiny: float) -> int:
    return 0 if abs(value.real) <= tiny else int(np.sign(value.real))


def _names(direction: tuple[complex, ...], states: list[sympy.Symbol]) -> tuple[str, ...]:
    return tuple(x.name for x, v in zip(states, direction) if abs(v) > 1e-9)


def _normalized(vector) -> tuple[complex, ...]:
    vector = np.asarray(vector, dtype=complex).ravel()
    vector = vector / vector[np.argmax(np.abs(vector))]
    vector[np.abs(vector) < 1e-14] = 0
    return tuple(complex(v) for v in vector)


def _exact(lin: LinearSystem) -> Stability:
    A, B, C = (sympy.Matrix(M) for M in (lin.A, lin.B, lin.C))
    n = A.shape[0]
    eig = A.eigenvals()
    internal = "stable"
    for lam, multiplicity in eig.items():
        re = sympy.simplify(sympy.re(lam))
        if re.is_positive or (re.is_number and float(re) > 0):
            internal = "unstable"
        elif re == 0:
            geometric = n - (A - lam * sympy.eye(n)).rank(simplify=True)
            if geometric < multiplicity:
                internal = "unstable"
            elif internal == "stable":
                internal = "marginal"
    # Uncontrollable eigenvalues: A on the quotient by the controllable subspace;
    # unobservable ones: A restricted to the unobservable subspace.
    Vc = controllability_matrix(lin).columnspace() if n else []
    units = [sympy.eye(n)[:, i] for i in range(n)]
    from .realization import _exact_extend

    rest = _exact_extend(Vc, units)
    uncontrollable: dict = {}
    if rest:
        T = sympy.Matrix.hstack(*(Vc + rest))
        block = (T.inv() * A * T)[len(Vc):, len(Vc):]
        uncontrollable = block.eigenvals()
    Vno = observability_matrix(lin).nullspace() if n else []
    unobservable: dict = {}
    if Vno:
        N = sympy.Matrix.hstack(*Vno)
        unobservable = ((N.T * N).inv() * N.T * A * N).eigenvals()

    def hidden(values: dict, pencil) -> tuple[HiddenMode, ...]:
        out = []
        for lam, multiplicity in sorted(values.items(), key=lambda kv: sympy.default_sort_key(
                kv[0])):
            vectors = pencil(lam).nullspace()
            direction = _normalized(np.array(sympy.N(vectors[0]), dtype=complex))
            out.append(HiddenMode(complex(sympy.N(lam)), multiplicity, direction,
                                  _names(direction, lin.states)))
        return tuple(out)

    unc = hidden(uncontrollable, lambda lam: sympy.Matrix.hstack(A - lam * sympy.eye(n), B).T)
    unobs = hidden(unobservable, lambda lam: sympy.Matrix.vstack(A - lam * sympy.eye(n), C))
    from .realization import minimal

    Am = sympy.Matrix(minimal(lin).A)
    poles = []
    for lam, multiplicity in Am.eigenvals().items():
        poles += [lam] * multiplicity
    bibo = all(float(sympy.N(sympy.re(p))) < 0 and sympy.simplify(sympy.re(p)) != 0
               for p in poles)
    eigenvalues = []
    for lam, multiplicity in eig.items():
        eigenvalues += [complex(sympy.N(lam))] * multiplicity
    return Stability(internal, bibo, tuple(sorted(eigenvalues, key=lambda z: (z.real, z.imag))),
                     tuple(sorted((complex(sympy.N(p)) for p in poles),
                                  key=lambda z: (z.real, z.imag))),
                     unc, unobs)


def _cluster(values: np.ndarray, scale: float, rtol: float) -> list[tuple[complex, int]]:
    from .modes import cluster_eigenvalues

    return [(complex(np.mean(g)), len(g)) for g in cluster_eigenvalues(values, scale, rtol)]


def _numeric(lin: LinearSystem, rtol: float) -> Stability:
    A, B, C, _ = float_matrices(lin)
    n = A.shape[0]
    scale = max(1.0, np.linalg.norm(A, 2))
    tiny = rtol * scale
    eig = np.linalg.eigvals(A).astype(complex) if n else np.zeros(0, complex)
    internal = "stable"
    for lam, multiplicity in _cluster(eig, scale, rtol):
        sign = _sign(lam, tiny)
        if sign > 0:
            internal = "unstable"
        elif sign == 0:
            sv = np.linalg.svd(A - lam * np.eye(n), compute_uv=False)
            if np.sum(sv <= 1e-8 * scale) < multiplicity:
                internal = "unstable"
            elif internal == "stable":
                internal = "marginal"
    tol = _tolerance(A, B, C) * max(n, 1)
    Qc = _orthonormal_krylov(A, B, tol)
    Qnc = _complement(Qc, np.eye(n), tol)
    Qo = _orthonormal_krylov(A.T, C.T, tol)
    Qno = _complement(Qo, np.eye(n), tol)

    def hidden(values: np.ndarray, pencil) -> tuple[HiddenMode, ...]:
        out = []
        for lam, multiplicity in _cluster(values, scale, rtol):
            if abs(lam.imag) <= tiny:
                lam = complex(lam.real, 0.0)
            _, _, Vh = np.linalg.svd(pencil(lam))
            direction = _normalized(Vh[-1].conj())
            out.append(HiddenMode(lam, multiplicity, direction, _names(direction, lin.states)))
        return tuple(sorted(out, key=lambda h: (h.eigenvalue.real, h.eigenvalue.imag)))

    unc = hidden(np.linalg.eigvals(Qnc.T @ A @ Qnc) if Qnc.size else np.zeros(0),
                 lambda lam: np.hstack([A - lam * np.eye(n), B]).T)
    unobs = hidden(np.linalg.eigvals(Qno.T @ A @ Qno) if Qno.size else np.zeros(0),
                   lambda lam: np.vstack([A - lam * np.eye(n), C]))
    from .realization import minimal

    Am = float_matrices(minimal(lin))[0]
    poles = np.linalg.eigvals(Am).astype(complex) if Am.size else np.zeros(0, complex)
    bibo = bool(np.all(poles.real < -tiny))
    order = lambda z: (z.real, z.imag)  # noqa: E731
    return Stability(internal, bibo, tuple(sorted(map(complex, eig), key=order)),
                     tuple(sorted(map(complex, poles), key=order)), unc, unobs)


def stability(lin: LinearSystem, params: Mapping | None = None,
              rtol: float = 1e-9) -> Stability:
    """Internal and BIBO stability, with the hidden (uncontrollable, unobservable) modes.

    Parameters
    ----------
    lin : LinearSystem
    params : mapping, optional
        Values for the parameters of a symbolic system (defaults otherwise). A system of
        exact numbers is decided exactly (up to ``bondsim.config.EXACT_POLES_UP_TO`` states,
        numerically beyond).
    rtol : float, optional
        Relative tolerance of the numeric decisions (zero real part, repeated eigenvalues).

    Returns
    -------
    Stability

    Raises
    ------
    ModelError
        When a parameter has no value.

    Examples
    --------
    The mode at +1 is not controllable, so the transfer function 1/(s + 1) hides it:

    >>> A = sympy.Matrix([[-1, 0], [0, 1]])
    >>> B, C, D = sympy.Matrix([1, 0]), sympy.Matrix([[1, 1]]), sympy.zeros(1, 1)
    >>> result = stability(LinearSystem(A, B, C, D))
    >>> result.internal, result.bibo, [str(m) for m in result.uncontrollable]
    ('unstable', True, ['eigenvalue 1+0j in x1'])
    """
    lin = as_linear_system(lin, "stability")
    if (lin.is_symbolic and params is None and not free_parameters(lin)
            and len(lin.states) <= config.EXACT_POLES_UP_TO):
        return _exact(lin)
    return _numeric(numeric_system(lin, params, "stability"), rtol)
