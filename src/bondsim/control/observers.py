"""State observers: the full-order Luenberger observer and the reduced-order observer.

The full-order observer ``dx̂/dt = A x̂ + B u + L (y - C x̂ - D u)`` makes the estimation error
``e = x - x̂`` obey ``de/dt = (A - L C) e``; L places those eigenvalues, by duality with state
feedback (``place(Aᵀ, Cᵀ)ᵀ``). The reduced-order observer estimates only what the outputs do
not give directly.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
import sympy

from ..core.errors import DesignError
from ..core.system import LinearSystem
from .feasibility import check_poles, gain_matrix, numeric_linear, require_observable
from .statefeedback import place

__all__ = ["observer", "observer_system", "ReducedObserver", "reduced_observer"]


def _dual(A: np.ndarray, C: np.ndarray, poles: np.ndarray) -> np.ndarray:
    dual = LinearSystem(A.T, C.T, np.zeros((0, A.shape[0])), np.zeros((0, C.shape[0])))
    return place(dual, poles).T


def observer(lin: LinearSystem, poles: Sequence[complex],
             params: Mapping[Any, Any] | None = None) -> np.ndarray:
    """Luenberger observer gain L placing the eigenvalues of ``A - L C`` at `poles`.

    Parameters
    ----------
    lin : LinearSystem
    poles : sequence of complex
        One per state; complex ones in conjugate pairs.
    params : mapping, optional
        Parameter values for a symbolic `lin`.

    Returns
    -------
    numpy.ndarray
        L, states x outputs.

    Raises
    ------
    DesignError
        For a wrong number of poles or an unobservable mode (named).
    ModelError
        For a parameter of a symbolic `lin` without a value.

    Examples
    --------
    >>> lin = LinearSystem([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    >>> observer(lin, [-4, -5])
    array([[ 9.],
           [20.]])
    """
    num = numeric_linear(lin, params, "observer")
    A, _, C, _ = (np.asarray(M, dtype=float) for M in num)
    poles = check_poles(poles, A.shape[0], "observer")
    require_observable(num, "observer")
    return _dual(A, C, poles)


def observer_system(lin: LinearSystem, L: Any, params: Mapping[Any, Any] | None = None
                    ) -> LinearSystem:
    """The full-order observer as a system: inputs ``[u..., y...]``, outputs the estimates.

    ``dx̂/dt = (A - L C) x̂ + (B - L D) u + L y``, outputs ``x̂``.

    Parameters
    ----------
    lin : LinearSystem
    L : array_like
        States x outputs, e.g. from `observer`.
    params : mapping, optional

    Returns
    -------
    LinearSystem
        States ``<state>_hat``, outputs the estimates ``<state>_est``; inputs named as the
        plant's inputs and outputs, so that `interconnect` joins it to the plant by name.

    Examples
    --------
    >>> lin = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]], states=["v"])
    >>> est = observer_system(lin, [[3.0]])
    >>> est.A, est.inputs, est.outputs
    (array([[-4.]]), [u0, y0], [v_est])
    """
    num = numeric_linear(lin, params, "observer_system")
    A, B, C, D = (np.asarray(M, dtype=float) for M in num)
    n, p = A.shape[0], C.shape[0]
    L = gain_matrix(L, (n, p), "L", "observer_system", "states x outputs")
    return LinearSystem(A - L @ C, np.hstack([B - L @ D, L]), np.eye(n),
                        np.zeros((n, B.shape[1] + p)),
                        states=[f"{x.name}_hat" for x in num.states],
                        inputs=[*num.inputs, *num.outputs],
                        outputs=[f"{x.name}_est" for x in num.states])


@dataclass(frozen=True)
class ReducedObserver:
    """A reduced-order (Luenberger–Gopinath) observer, from `reduced_observer`.

    With new coordinates ``[y_m; w] = T x`` (``y_m = C x``, the measured part), the observer
    estimates ``w`` as ``ŵ = z + L y_m`` with ``dz/dt = F z + G y_m + H u``, and
    ``x̂ = T⁻¹ [y_m; ŵ]``.

    Attributes
    ----------
    L : numpy.ndarray
        (states - outputs) x outputs; the eigenvalues of ``F`` are the observer poles.
    T : numpy.ndarray
        The change of coordinates, states x states.
    system : LinearSystem
        States ``z0, z1, ...``, inputs ``[u..., y...]``, outputs ``<state>_est``.

    Examples
    --------
    >>> lin = LinearSystem([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    >>> obs = reduced_observer(lin, [-3])
    >>> obs.system.inputs, obs.system.outputs
    ([u0, y0], [x0_est, x1_est])
    """

    L: np.ndarray
    T: np.ndarray
    system: LinearSystem

    @property
    def poles(self) -> np.ndarray:
        """Eigenvalues of the observer's state matrix F."""
        return np.linalg.eigvals(np.asarray(self.system.A, dtype=float))


def reduced_observer(lin: LinearSystem, poles: Sequence[complex],
                     params: Mapping[Any, Any] | None = None) -> ReducedObserver:
    """Reduced-order observer of the ``n - p`` states the ``p`` outputs do not measure.

    Parameters
    ----------
    lin : LinearSystem
        C of full row rank.
    poles : sequence of complex
        ``n - p`` observer poles.
    params : mapping, optional

    Returns
    -------
    ReducedObserver

    Raises
    ------
    DesignError
        For dependent outputs (C not of full row rank), a wrong number of poles, or an
        unobservable mode.

    Examples
    --------
    A double integrator with its position measured; the velocity estimate converges at -3:

    >>> lin = LinearSystem([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    >>> obs = reduced_observer(lin, [-3])
    >>> obs.L, obs.poles
    (array([[3.]]), array([-3.]))
    """
    num = numeric_linear(lin, params, "reduced_observer")
    A, B, C, D = (np.asarray(M, dtype=float) for M in num)
    n, p = A.shape[0], C.shape[0]
    if np.linalg.matrix_rank(C) < p:
        raise DesignError(f"reduced_observer: the outputs {', '.join(y.name for y in num.outputs)}"
                         " are linearly dependent (C is not of full row rank); drop one")
    poles = check_poles(poles, n - p, "reduced_observer")
    require_observable(num, "reduced_observer")
    V = scipy.linalg.null_space(C).T  # rows complete C to a basis
    T = np.vstack([C, V])
    Ti = np.linalg.inv(T)
    Ab, Bb = T @ A @ Ti, T @ B
    A11, A12, A21, A22 = Ab[:p, :p], Ab[:p, p:], Ab[p:, :p], Ab[p:, p:]
    B1, B2 = Bb[:p], Bb[p:]
    L = _dual(A22, A12, poles) if n > p else np.zeros((0, p))
    F = A22 - L @ A12
    G = F @ L + A21 - L @ A11
    H = B2 - L @ B1
    # the observer sees y_m = y - D u
    Pz = Ti[:, p:]
    Py = Ti[:, :p] + Ti[:, p:] @ L
    system = LinearSystem(
        F, np.hstack([H - G @ D, G]), Pz, np.hstack([-Py @ D, Py]),
        states=[sympy.Symbol(f"z{i}") for i in range(n - p)],
        inputs=[*num.inputs, *num.outputs], outputs=[f"{x.name}_est" for x in num.states])
    return ReducedObserver(L, T, system)
