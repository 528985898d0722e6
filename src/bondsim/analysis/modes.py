"""Modes of a linear system: each eigenvalue of A with its textbook characteristics.

For an eigenvalue ``λ = σ + jω``:

- natural frequency ``ωn = |λ|``; damping ratio ``ζ = -σ / |λ|`` (1 for a stable real
  eigenvalue, negative for growing modes, NaN for λ = 0); damped frequency ``ωd = |ω|``;
  time constant ``τ = -1/σ`` (positive for decaying modes, negative for growing ones, the
  e-folding time of the growth, infinite when σ = 0);
- `kind`, the second-order class of the mode:

  ======================  ===================================================================
  ``"undamped"``          σ = 0, ω ≠ 0: a sustained oscillation (ζ = 0)
  ``"underdamped"``       σ < 0, ω ≠ 0: a decaying oscillation (0 < ζ < 1)
  ``"critically damped"`` a repeated stable real eigenvalue (ζ = 1, multiplicity ≥ 2)
  ``"overdamped"``        a simple stable real eigenvalue of a system with more than one
                          stable real eigenvalue (they pair into an overdamped factor)
  ``"real"``              the only stable real eigenvalue: a first-order lag
  ``"integrator"``        λ = 0
  ``"growing oscillation"``  σ > 0, ω ≠ 0 (ζ < 0)
  ``"growing"``           a real λ > 0
  ======================  ===================================================================

- `shape`, the mode shape: an eigenvector scaled so that its largest component is 1. A
  repeated eigenvalue with fewer eigenvectors than its multiplicity (a Jordan block) repeats
  its eigenvector.

Exact (sympy) systems are classified exactly; numeric ones with a relative tolerance, and
eigenvalues that agree within it are taken as one repeated eigenvalue (their mean, which is
accurate where each one of them is not).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import sympy

from .. import config
from ..core.system import LinearSystem
from .arithmetic import as_linear_system, float_matrices, free_parameters, numeric_system

__all__ = ["Mode", "modes", "MODE_KINDS"]

MODE_KINDS = (
    "undamped", "underdamped", "critically damped", "overdamped", "real", "integrator",
    "growing oscillation", "growing",
)


@dataclass(frozen=True)
class Mode:
    """One eigenvalue of A and what it means for the response (see the module docstring).

    Attributes
    ----------
    eigenvalue : complex
    natural_frequency : float
        ``|λ|`` in rad/s.
    damping_ratio : float
    damped_frequency : float
        ``|Im λ|`` in rad/s.
    time_constant : float
        ``-1 / Re λ`` in s.
    shape : tuple of complex
        Eigenvector, largest component 1, in the order of `states`.
    kind : str
        One of `MODE_KINDS`.
    multiplicity : int
        Algebraic multiplicity of the eigenvalue.
    states : tuple of str
        The state names, for reading `shape`.

    Examples
    --------
    ``x'' + 2 x' + 4 x = 0``: natural frequency 2 rad/s, damping ratio 0.5.

    >>> from bondsim import LinearSystem
    >>> mode = modes(LinearSystem([[0.0, 1.0], [-4.0, -2.0]], [[0.0], [1.0]], [[1.0, 0.0]],
    ...                           [[0.0]]))[0]
    >>> mode.kind, round(mode.natural_frequency, 12), round(mode.damping_ratio, 12)
    ('underdamped', 2.0, 0.5)
    """

    eigenvalue: complex
    natural_frequency: float
    damping_ratio: float
    damped_frequency: float
    time_constant: float
    shape: tuple[complex, ...]
    kind: str
    multiplicity: int = 1
    states: tuple[str, ...] = ()

    @property
    def oscillatory(self) -> bool:
        """True for a mode with a nonzero imaginary part."""
        return self.damped_frequency > 0


def _kind(real: int, oscillates: bool, multiplicity: int, stable_real_count: int) -> str:
    """`real` is the sign of Re λ (-1, 0, 1)."""
    if oscillates:
        return {-1: "underdamped", 0: "undamped", 1: "growing oscillation"}[real]
    if real == 0:
        return "integrator"
    if real > 0:
        return "growing"
    if multiplicity > 1:
        return "critically damped"
    return "overdamped" if stable_real_count > 1 else "real"


def _normalized(vector: np.ndarray) -> tuple[complex, ...]:
    vector = np.asarray(vector, dtype=complex).ravel()
    if vector.size == 0:
        return ()
    big = vector[np.argmax(np.abs(vector))]
    vector = vector / big
    vector[np.abs(vector) < 1e-14] = 0
    return tuple(complex(v) for v in vector)


def _record(lam: complex, real: int, oscillates: bool, multiplicity: int, count: int,
            shape: tuple, states: tuple[str, ...]) -> Mode:
    wn = abs(lam)
    sigma = lam.real if real else 0.0
    zeta = -sigma / wn if wn > 0 else math.nan
    tau = -1.0 / sigma if sigma else math.inf
    wd = abs(lam.imag) if oscillates else 0.0
    if not oscillates:
        lam = complex(lam.real, 0.0)
    return Mode(complex(lam), wn, zeta, wd, tau, shape,
                _kind(real, oscillates, multiplicity, count), multiplicity, states)


def _exact_modes(A: sympy.Matrix, states: tuple[str, ...]) -> list[Mode]:
    found = []
    for lam, multiplicity, vectors in A.eigenvects(simplify=True):
        value = complex(sympy.N(lam, 30))
        re, im = sympy.re(lam), sympy.im(lam)
        re_sign = 0 if sympy.simplify(re) == 0 else (1 if float(sympy.N(re)) > 0 else -1)
        oscillates = sympy.simplify(im) != 0
        shapes = [_normalized(np.array(sympy.N(v), dtype=complex)) for v in vectors]
        found.append((value, re_sign, oscillates, multiplicity, shapes))
    count = sum(m for _, sign, osc, m, _ in found if sign < 0 and not osc)
    out = []
    for value, sign, osc, multiplicity, shapes in found:
        out.extend(_record(value, sign, osc, multiplicity, count,
                           shapes[min(i, len(shapes) - 1)], states) for i in range(multiplicity))
    return out


def cluster_eigenvalues(values: np.ndarray, scale: float, rtol: float) -> list[list[complex]]:
    """Group computed eigenvalues that are one repeated eigenvalue.

    A k-fold eigenvalue of a Jordan block is computed as k values spread over about
    ``eps^(1/k) * scale`` around it; a group of k values counts as one eigenvalue when its
    spread is within ``max(rtol, 10 eps^(1/k)) * scale`` (k up to 8).
    """
    eps = np.finfo(float).eps
    remaining = np.asarray(values, dtype=complex)
    clusters: list[list[complex]] = []
    while remaining.size:
        order = np.argsort(np.abs(remaining - remaining[0]))
        take = 1
        for k in range(min(remaining.size, 8), 1, -1):
            members = remaining[order[:k]]
            spread = np.max(np.abs(members - members.mean()))
            if spread <= max(rtol, 10 * eps ** (1 / k)) * max(scale, abs(members.mean())):
                take = k
                break
        clusters.append([complex(v) for v in remaining[order[:take]]])
        remaining = remaining[np.sort(order[take:])]
    return clusters


def _numeric_modes(A: np.ndarray, states: tuple[str, ...], rtol: float) -> list[Mode]:
    n = A.shape[0]
    values = np.linalg.eigvals(A).astype(complex)
    scale = max(1.0, np.linalg.norm(A, 2))
    clusters = cluster_eigenvalues(values, scale, rtol)
    found = []
    for cluster in clusters:
        lam = complex(np.mean(cluster))
        tiny = rtol * max(scale, abs(lam))
        oscillates = abs(lam.imag) > tiny
        re_sign = 0 if abs(lam.real) <= tiny else int(np.sign(lam.real))
        if not oscillates:
            lam = complex(lam.real, 0.0)
        _, sv, Vh = np.linalg.svd(A - lam * np.eye(n))
        geometric = max(1, min(len(cluster), int(np.sum(sv <= 1e-8 * scale))))
        shapes = [_normalized(Vh[-1 - min(i, geometric - 1)].conj())
                  for i in range(len(cluster))]
        found.append((lam, re_sign, oscillates, len(cluster), shapes))
    count = sum(m for _, sign, osc, m, _ in found if sign < 0 and not osc)
    out = []
    for lam, sign, osc, multiplicity, shapes in found:
        out.extend(_record(lam, sign, osc, multiplicity, count, shape, states)
                   for shape in shapes)
    return out


def modes(lin: LinearSystem, params: Mapping | None = None, rtol: float = 1e-6) -> list[Mode]:
    """Every eigenvalue of A as a `Mode`, sorted by natural frequency, then imaginary part.

    Parameters
    ----------
    lin : LinearSystem
    params : mapping, optional
        Parameter values for a symbolic system with free parameters (defaults are used
        otherwise). A system of exact numbers is classified exactly (up to
        ``bondsim.config.EXACT_POLES_UP_TO`` states; larger ones numerically).
    rtol : float, optional
        Relative tolerance of the numeric classification (zero real or imaginary part,
        repeated eigenvalues).

    Returns
    -------
    list of Mode

    Raises
    ------
    ModelError
        When a parameter has no value.

    Examples
    --------
    >>> lin = LinearSystem([[0.0, 1.0], [-4.0, -2.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    >>> [(m.kind, round(m.natural_frequency, 3), round(m.damping_ratio, 3)) for m in modes(lin)]
    [('underdamped', 2.0, 0.5), ('underdamped', 2.0, 0.5)]
    """
    lin = as_linear_system(lin, "modes")
    states = tuple(x.name for x in lin.states)
    if (lin.is_symbolic and params is None and not free_parameters(lin)
            and len(lin.states) <= config.EXACT_POLES_UP_TO):
        found = _exact_modes(sympy.Matrix(lin.A), states)
    else:
        A = float_matrices(numeric_system(lin, params, "modes"))[0]
        found = _numeric_modes(A, states, rtol)
    return sorted(found, key=lambda m: (round(m.natural_frequency, 12),
                                        round(m.eigenvalue.imag, 12), m.eigenvalue.real))
