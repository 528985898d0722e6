"""Whether a design is possible: numbers for the matrices, controllable and observable modes.

Every design function of `bondsim.control` starts here, so that an impossible design fails
with the same clear message: which parameters lack values, which modes no input can move or
no output can see (from `bondsim.analysis.stability`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..core.errors import DesignError, ModelError
from ..core.system import LinearSystem, System

__all__ = ["numeric_linear", "require_controllable", "require_observable", "check_poles",
           "gain_matrix"]


def numeric_linear(lin: Any, params: Mapping[Any, Any] | None, what: str) -> LinearSystem:
    """`lin` with float matrices, or an error that says how to get them.

    Parameters
    ----------
    lin : LinearSystem
    params : mapping, optional
        Values for the parameters of a symbolic system.
    what : str
        The design asking, for the message.

    Returns
    -------
    LinearSystem
        Numeric.

    Raises
    ------
    TypeError
        For a `System` (linearize it first) or anything else that is not a `LinearSystem`.
    ModelError
        For a parameter without a value.

    Examples
    --------
    >>> import sympy
    >>> a = sympy.Symbol("a")
    >>> numeric_linear(LinearSystem([[a]], [[1]], [[1]], [[0]]), {"a": -1}, "place").A
    array([[-1.]])
    """
    if isinstance(lin, System):
        raise TypeError(f"{what} needs a LinearSystem, got a System; linearize it first "
                        "with sys.linearize(x0=..., u0=...)")
    if not isinstance(lin, LinearSystem):
        raise TypeError(f"{what} needs a LinearSystem, got {type(lin).__name__}")
    try:
        return lin.numeric(params)
    except ModelError as error:
        raise ModelError(f"{what} designs on numbers: {error} (symbolic LinearSystems need "
                         "params=, or call lin.numeric(params) first)") from None


def _hidden(lin: LinearSystem, kind: str) -> tuple:
    from ..analysis.stability import stability

    result = stability(lin)
    return result.uncontrollable if kind == "uncontrollable" else result.unobservable


def _describe(modes) -> str:
    return "; ".join(
        f"eigenvalue {m.eigenvalue.real:.6g}{m.eigenvalue.imag:+.6g}j"
        f"{f' (x{m.multiplicity})' if m.multiplicity > 1 else ''} in {', '.join(m.states)}"
        for m in modes
    )


def require_controllable(lin: LinearSystem, what: str, stabilizable: bool = False) -> None:
    """Raise unless every mode of a numeric `lin` can be moved by its inputs.

    Parameters
    ----------
    lin : LinearSystem
        Numeric.
    what : str
        The design asking, for the message.
    stabilizable : bool, optional
        Accept uncontrollable modes that are already stable (enough for LQR).

    Raises
    ------
    DesignError
        Naming each uncontrollable mode (eigenvalue and the states it lives in).

    Examples
    --------
    >>> lin = LinearSystem([[1.0, 0.0], [0.0, 2.0]], [[1.0], [0.0]], [[1.0, 1.0]], [[0.0]])
    >>> try:
    ...     require_controllable(lin, "place")
    ... except DesignError as error:
    ...     print(error)
    place: the inputs [u0] cannot move the uncontrollable mode(s) eigenvalue 2+0j in x1;
    no state feedback can place that pole
    """
    modes = _hidden(lin, "uncontrollable")
    if stabilizable:
        modes = tuple(m for m in modes if m.eigenvalue.real >= 0)
    if modes:
        inputs = ", ".join(u.name for u in lin.inputs)
        cure = ("it is not stabilizable" if stabilizable
                else "no state feedback can place that pole")
        raise DesignError(f"{what}: the inputs [{inputs}] cannot move the uncontrollable "
                         f"mode(s) {_describe(modes)}; {cure}")


def require_observable(lin: LinearSystem, what: str, detectable: bool = False) -> None:
    """Raise unless every mode of a numeric `lin` shows in its outputs.

    Parameters
    ----------
    lin : LinearSystem
        Numeric.
    what : str
        The design asking, for the message.
    detectable : bool, optional
        Accept unobservable modes that are already stable.

    Raises
    ------
    DesignError
        Naming each unobservable mode.

    Examples
    --------
    >>> lin = LinearSystem([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[0.0, 1.0]], [[0.0]])
    >>> try:
    ...     require_observable(lin, "observer")
    ... except DesignError as error:
    ...     print(error)
    observer: the outputs [y0] do not see the unobservable mode(s) eigenvalue 0+0j in x0;
    no observer can place that pole (measure more outputs)
    """
    modes = _hidden(lin, "unobservable")
    if detectable:
        modes = tuple(m for m in modes if m.eigenvalue.real >= 0)
    if modes:
        outputs = ", ".join(y.name for y in lin.outputs)
        raise DesignError(f"{what}: the outputs [{outputs}] do not see the unobservable "
                         f"mode(s) {_describe(modes)}; no observer can place that pole "
                         "(measure more outputs)")


def gain_matrix(value: Any, shape: tuple[int, int], name: str, what: str, meaning: str = ""
                ) -> np.ndarray:
    """A gain or weight matrix as a finite float array of the expected shape.

    Parameters
    ----------
    value : array_like
        The matrix as given (a scalar or a 1-D array is taken as one row).
    shape : tuple of int
        Rows and columns expected.
    name : str
        The argument's name, e.g. ``"K"``, for the message.
    what : str
        The function asking, for the message.
    meaning : str, optional
        What the rows and columns are, e.g. ``"inputs x states"``, for the message.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    TypeError
        For entries that are not numbers.
    ModelError
        For a wrong shape, or entries that are NaN or infinite.

    Examples
    --------
    >>> gain_matrix([2.0, 3.0], (1, 2), "K", "state_feedback")
    array([[2., 3.]])
    >>> try:
    ...     gain_matrix([[1.0]], (1, 2), "K", "state_feedback")
    ... except ModelError as error:
    ...     print(error)
    state_feedback: K has shape (1, 1), expected (1, 2)
    """
    try:
        matrix = np.atleast_2d(np.asarray(value, dtype=float))
    except (TypeError, ValueError):
        raise TypeError(f"{what}: {name} must be a matrix of numbers, got {value!r}") from None
    if matrix.shape != tuple(shape):
        raise ModelError(f"{what}: {name} has shape {matrix.shape}, expected {tuple(shape)}"
                         + (f" ({meaning})" if meaning else ""))
    if not np.all(np.isfinite(matrix)):
        raise ModelError(f"{what}: {name} has entries that are NaN or infinite: "
                         f"{matrix.tolist()}")
    return matrix


def check_poles(poles: Any, n: int, what: str) -> np.ndarray:
    """The desired poles as a complex array of length `n`, closed under conjugation.

    Parameters
    ----------
    poles : sequence of complex
        The poles asked for.
    n : int
        How many there must be.
    what : str
        The design asking, for the message.

    Returns
    -------
    numpy.ndarray
        Complex, of length `n`.

    Raises
    ------
    TypeError
        For poles that are not numbers.
    DesignError
        For a wrong number of poles, a pole that is not finite, or a complex pole without its
        conjugate.

    Examples
    --------
    >>> try:
    ...     check_poles([-1, -2], 3, "place")
    ... except DesignError as error:
    ...     print(error)
    place: 2 poles given for 3 states; give exactly 3
    """
    try:
        poles = np.atleast_1d(np.asarray(poles, dtype=complex)).ravel()
    except (TypeError, ValueError):
        raise TypeError(f"{what}: the poles must be a sequence of numbers, got {poles!r}"
                        ) from None
    if not np.all(np.isfinite(poles)):
        raise DesignError(f"{what}: every pole must be finite, got {poles.tolist()}")
    if poles.size != n:
        raise DesignError(f"{what}: {poles.size} poles given for {n} states; give exactly {n}")
    remaining = list(poles)
    while remaining:
        p = remaining.pop(0)
        if abs(p.imag) > 1e-12 * max(1.0, abs(p)):
            match = [k for k, q in enumerate(remaining) if abs(q - p.conjugate()) <= 1e-9 *
                     max(1.0, abs(p))]
            if not match:
                raise DesignError(f"{what}: the complex pole {p:g} needs its conjugate "
                                 f"{p.conjugate():g} too (the gains are real)")
            remaining.pop(match[0])
    return poles
