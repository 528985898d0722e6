"""State feedback ``u = -K x (+ N r)``: pole placement, Ackermann, LQR, reference gain and
integral action.

python-control computes the gains (`control.place`, `control.acker`, `control.lqr`); this
module checks first that the design is possible and says why when it is not.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy

from ..core.errors import DesignError, ModelError, optional_import
from ..core.system import LinearSystem
from .feasibility import check_poles, gain_matrix, numeric_linear, require_controllable

__all__ = ["place", "acker", "lqr", "reference_gain", "state_feedback", "IntegralDesign",
           "integral_action"]


def _control(feature: str):
    return optional_import("control", "control", feature)


def _matrices(num: LinearSystem) -> tuple[np.ndarray, ...]:
    return tuple(np.asarray(M, dtype=float) for M in num)


def place(lin: LinearSystem, poles: Sequence[complex],
          params: Mapping[Any, Any] | None = None) -> np.ndarray:
    """Gain K placing the eigenvalues of ``A - B K`` at `poles`.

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
        K, inputs x states.

    Raises
    ------
    TypeError
        For a `lin` that is not a `LinearSystem`.
    DesignError
        For a wrong number of poles, an uncontrollable mode (named), or a pole repeated more
        often than the inputs allow.
    ModelError
        For a parameter of a symbolic `lin` without a value.
    MissingDependency
        Without python-control.

    Notes
    -----
    Uses `control.place` (the robust method of scipy's ``place_poles``); a single-input
    system with a pole repeated beyond the rank of B is placed with Ackermann's formula.

    Examples
    --------
    >>> lin = LinearSystem([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    >>> place(lin, [-1, -2])
    array([[2., 3.]])
    """
    num = numeric_linear(lin, params, "place")
    A, B, _, _ = _matrices(num)
    poles = check_poles(poles, A.shape[0], "place")
    require_controllable(num, "place")
    rank = np.linalg.matrix_rank(B)
    repeated = max((np.sum(np.isclose(poles, p)) for p in poles), default=0)
    if repeated > rank:
        if B.shape[1] == 1:
            return acker(num, poles)
        raise DesignError(f"place: a pole repeated {repeated} times needs rank(B) >= "
                         f"{repeated}, B has rank {rank}; spread the poles apart")
    return np.atleast_2d(np.asarray(_control("place").place(A, B, poles), dtype=float))


def acker(lin: LinearSystem, poles: Sequence[complex],
          params: Mapping[Any, Any] | None = None) -> np.ndarray:
    """Ackermann's formula for a single-input system: ``K = [0 ... 1] Wc^-1 phi(A)``.

    Parameters
    ----------
    lin : LinearSystem
        One input.
    poles : sequence of complex
        One per state; repeated poles are allowed.
    params : mapping, optional

    Returns
    -------
    numpy.ndarray
        K, 1 x states.

    Raises
    ------
    DesignError
        For several inputs (use `place`), a wrong number of poles, an uncontrollable mode.
    MissingDependency
        Without python-control.

    Examples
    --------
    >>> lin = LinearSystem([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    >>> acker(lin, [-1, -1])
    array([[1., 2.]])
    """
    num = numeric_linear(lin, params, "acker")
    A, B, _, _ = _matrices(num)
    if B.shape[1] != 1:
        raise DesignError(f"acker is for one input, the system has {B.shape[1]} "
                         f"({', '.join(u.name for u in num.inputs)}); use place")
    poles = check_poles(poles, A.shape[0], "acker")
    require_controllable(num, "acker")
    return np.atleast_2d(np.asarray(_control("acker").acker(A, B, poles), dtype=float))


def lqr(lin: LinearSystem, Q: Any, R: Any, N: Any = None,
        params: Mapping[Any, Any] | None = None) -> np.ndarray:
    """Linear-quadratic regulator: K minimizing ``∫ x'Qx + u'Ru + 2x'Nu dt``.

    Parameters
    ----------
    lin : LinearSystem
    Q : array_like
        States x states, positive semidefinite (a scalar or a vector is taken as a diagonal).
    R : array_like
        Inputs x inputs, positive definite (scalar or diagonal as for `Q`).
    N : array_like, optional
        States x inputs cross weight.
    params : mapping, optional

    Returns
    -------
    numpy.ndarray
        K, inputs x states, with ``u = -K x``.

    Raises
    ------
    ModelError
        For weights of the wrong shape.
    DesignError
        For a Q that is not positive semidefinite, an R that is not positive definite, an
        unstable uncontrollable mode (the system is not stabilizable), or a Riccati equation
        without a stabilizing solution.
    MissingDependency
        Without python-control.

    Examples
    --------
    ``dx/dt = x + u`` with q = r = 1: ``K = 1 + sqrt(2)``.

    >>> lin = LinearSystem([[1.0]], [[1.0]], [[1.0]], [[0.0]])
    >>> lqr(lin, 1, 1)
    array([[2.41421356]])
    """
    num = numeric_linear(lin, params, "lqr")
    A, B, _, _ = _matrices(num)
    n, m = B.shape
    Q, R = _weight(Q, n, "Q"), _weight(R, m, "R")
    if not np.allclose(Q, Q.T) or np.linalg.eigvalsh((Q + Q.T) / 2).min() < -1e-12:
        raise DesignError("lqr: Q must be symmetric positive semidefinite")
    if not np.allclose(R, R.T) or np.linalg.eigvalsh((R + R.T) / 2).min() <= 0:
        raise DesignError("lqr: R must be symmetric positive definite")
    require_controllable(num, "lqr", stabilizable=True)
    args = (A, B, Q, R) if N is None else (A, B, Q, R, np.asarray(N, dtype=float).reshape(n, m))
    control = _control("lqr")
    try:
        K, _, closed = control.lqr(*args)
    except (ValueError, np.linalg.LinAlgError, control.ControlArgument) as error:
        raise DesignError(f"lqr: the Riccati equation has no stabilizing solution ({error}); "
                          "check that (A, Q) has no unobservable mode on the imaginary axis"
                          ) from None
    if not np.all(np.isfinite(K)) or np.max(np.real(closed), initial=-1.0) >= 0:
        raise DesignError("lqr: the Riccati solution does not stabilize the loop (closed-loop "
                          f"eigenvalues {np.round(closed, 6).tolist()}); check the weights")
    return np.atleast_2d(np.asarray(K, dtype=float))


def _weight(W: Any, size: int, name: str) -> np.ndarray:
    try:
        W = np.asarray(W, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"lqr: {name} must be a number or an array of numbers, got {W!r}"
                        ) from None
    if W.ndim == 0:
        W = W * np.eye(size)
    elif W.ndim == 1:
        W = np.diag(W)
    return gain_matrix(W, (size, size), name, "lqr")


def _closed_dcgain(A, B, C, D, K) -> np.ndarray:
    Acl, Ccl = A - B @ K, C - D @ K
    try:
        return Ccl @ np.linalg.solve(-Acl, B) + D
    except np.linalg.LinAlgError:
        raise DesignError("reference_gain: A - B K is singular (a closed-loop pole at s = 0); "
                         "choose K that moves it") from None


def reference_gain(lin: LinearSystem, K: Any, params: Mapping[Any, Any] | None = None
                   ) -> np.ndarray:
    """Feed-forward gain N so that ``u = -K x + N r`` makes the outputs follow a constant r.

    ``N = G_K(0)^-1`` with ``G_K(0) = (C - D K)(B K - A)^-1 B + D`` the DC gain of the loop
    closed by K, so that ``y -> r`` without steady-state error (for as many inputs as
    outputs; a pseudo-inverse otherwise).

    Parameters
    ----------
    lin : LinearSystem
    K : array_like
        Inputs x states.
    params : mapping, optional

    Returns
    -------
    numpy.ndarray
        N, inputs x outputs.

    Raises
    ------
    DesignError
        When the closed loop has a pole or a zero at s = 0 (no gain can track).

    Examples
    --------
    >>> lin = LinearSystem([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    >>> reference_gain(lin, [[2.0, 3.0]])
    array([[2.]])
    """
    num = numeric_linear(lin, params, "reference_gain")
    A, B, C, D = _matrices(num)
    K = gain_matrix(K, (B.shape[1], A.shape[0]), "K", "reference_gain", "inputs x states")
    G0 = _closed_dcgain(A, B, C, D, K)
    if np.linalg.matrix_rank(G0) < min(G0.shape):
        raise DesignError("reference_gain: the loop closed by K has a zero at s = 0 (DC gain "
                         f"{G0.tolist()} is singular); the outputs cannot track a constant")
    return np.linalg.inv(G0) if G0.shape[0] == G0.shape[1] else np.linalg.pinv(G0)


def state_feedback(lin: LinearSystem, K: Any, N: Any = None,
                   params: Mapping[Any, Any] | None = None) -> LinearSystem:
    """The loop closed by ``u = -K x + N r``.

    Parameters
    ----------
    lin : LinearSystem
    K : array_like
        Inputs x states.
    N : array_like, optional
        Inputs x references (default identity: r enters where u did).
    params : mapping, optional

    Returns
    -------
    LinearSystem
        ``A - B K``, ``B N``, ``C - D K``, ``D N``; inputs ``r_<output>`` when `N` is given
        with one column per output, else the plant's input names.

    Examples
    --------
    >>> lin = LinearSystem([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    >>> K = place(lin, [-1, -2])
    >>> closed = state_feedback(lin, K, reference_gain(lin, K))
    >>> closed.inputs, float(closed.dcgain()[0, 0])
    ([r_y0], 1.0)
    """
    num = numeric_linear(lin, params, "state_feedback")
    A, B, C, D = _matrices(num)
    m, n = B.shape[1], A.shape[0]
    K = gain_matrix(K, (m, n), "K", "state_feedback", "inputs x states")
    if N is None:
        N, inputs = np.eye(m), num.inputs
    else:
        N = gain_matrix(N, (m, np.shape(np.atleast_2d(N))[1]), "N", "state_feedback",
                        "inputs x references")
        inputs = ([sympy.Symbol(f"r_{y.name}") for y in num.outputs]
                  if N.shape[1] == len(num.outputs) else
                  [sympy.Symbol(f"r{i}") for i in range(N.shape[1])])
    return LinearSystem(A - B @ K, B @ N, C - D @ K, D @ N, states=num.states, inputs=inputs,
                        outputs=num.outputs)


@dataclass(frozen=True)
class IntegralDesign:
    """State feedback with integral action, from `integral_action`.

    The control law is ``u = -K x - K_i ξ`` with ``dξ/dt = r - y``.

    Attributes
    ----------
    K : numpy.ndarray
        Inputs x states.
    K_i : numpy.ndarray
        Inputs x outputs (the integrators').
    augmented : LinearSystem
        The plant with the integrators: states ``[x, xi_<output>]``.
    closed_loop : LinearSystem
        Inputs ``[r_<output>..., d_<input>...]`` (references, and disturbances added to the
        plant inputs), the plant's outputs.

    Examples
    --------
    >>> design = integral_action(LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]]),
    ...                          poles=[-2, -3])
    >>> design.augmented.states, design.closed_loop.inputs
    ([x0, xi_y0], [r_y0, d_u0])
    """

    K: np.ndarray
    K_i: np.ndarray
    augmented: LinearSystem
    closed_loop: LinearSystem


def integral_action(lin: LinearSystem, poles: Sequence[complex] | None = None,
                    Q: Any = None, R: Any = None, params: Mapping[Any, Any] | None = None
                    ) -> IntegralDesign:
    """State feedback with an integrator of each output error, designed by `place` (give
    `poles`, one per state and output) or by `lqr` (give `Q` and `R` for the augmented
    states).

    Constant references are tracked and constant input disturbances rejected without
    steady-state error.

    Parameters
    ----------
    lin : LinearSystem
    poles : sequence of complex, optional
        ``n + p`` poles of the augmented loop.
    Q, R : array_like, optional
        LQR weights on ``[x, ξ]`` and u.
    params : mapping, optional

    Returns
    -------
    IntegralDesign

    Raises
    ------
    ModelError
        When neither or both of `poles` and `Q`/`R` are given.
    DesignError
        When the augmented system is not controllable (the plant has a zero at s = 0).

    Examples
    --------
    >>> lin = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    >>> design = integral_action(lin, poles=[-2, -3])
    >>> design.K, design.K_i
    (array([[4.]]), array([[-6.]]))
    >>> np.round(design.closed_loop.dcgain(), 12)  # r -> y is 1, d -> y is 0
    array([[1., 0.]])
    """
    num = numeric_linear(lin, params, "integral_action")
    A, B, C, D = _matrices(num)
    n, p = A.shape[0], C.shape[0]
    integrators = [sympy.Symbol(f"xi_{y.name}") for y in num.outputs]
    Aa = np.block([[A, np.zeros((n, p))], [-C, np.zeros((p, p))]])
    Ba = np.vstack([B, -D])
    Ca = np.hstack([C, np.zeros((p, p))])
    augmented = LinearSystem(Aa, Ba, Ca, D, states=[*num.states, *integrators],
                             inputs=num.inputs, outputs=num.outputs)
    if (poles is None) == (Q is None and R is None):
        raise ModelError("integral_action: give either poles= or the LQR weights Q= and R=")
    if poles is not None:
        Ka = place(augmented, check_poles(poles, n + p, "integral_action"))
    else:
        if Q is None or R is None:
            raise ModelError("integral_action: LQR design needs both Q= and R=")
        Ka = lqr(augmented, Q, R)
    K, K_i = Ka[:, :n], Ka[:, n:]
    # u = -K x - K_i xi + d at the plant input
    Acl = Aa - Ba @ Ka
    Bcl = np.hstack([np.vstack([np.zeros((n, p)), np.eye(p)]), Ba])
    Ccl = Ca - D @ Ka
    Dcl = np.hstack([np.zeros((p, p)), D])
    closed = LinearSystem(
        Acl, Bcl, Ccl, Dcl, states=augmented.states,
        inputs=[*(f"r_{y.name}" for y in num.outputs), *(f"d_{u.name}" for u in num.inputs)],
        outputs=num.outputs)
    return IntegralDesign(K, K_i, augmented, closed)
