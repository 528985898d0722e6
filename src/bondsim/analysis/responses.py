"""Time responses of LTI systems, computed exactly with matrix exponentials.

No ODE integrator is involved. Each input is produced by a small linear exosystem (constant,
sinusoid, damped sinusoid) or is taken piecewise linear between its samples (a first-order
hold, as python-control's ``forced_response``); the system and the exosystem are advanced
together from sample to sample with ``expm`` of the augmented matrix, one exponential per
distinct time step. The results are exact up to rounding at the requested times.

Every response returns a `Response` that unpacks as ``t, y``. Shapes follow python-control:
``y`` is outputs x time, squeezed to 1-D for a single output; step and impulse responses of
a system with several inputs (and no ``input=`` chosen) have one experiment per input,
outputs x inputs x time. ``response["name"]`` gives the trajectory of an output or a state.

Linearity makes the total response the free one plus the forced one:
``forced_response(t, u, x0)`` = ``initial_response(t, x0)`` + ``forced_response(t, u)``
(`total_response` returns all three).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import scipy.linalg

from ..core.errors import ModelError
from ..core.system import LinearSystem
from ..simulate.response import SolverStats, TimeResponse, time_grid
from .arithmetic import as_linear_system, float_matrices, numeric_system

__all__ = [
    "Response",
    "initial_response",
    "impulse_response",
    "step_response",
    "sinusoidal_response",
    "damped_sinusoidal_response",
    "forced_response",
    "total_response",
]


@dataclass(frozen=True)
class Response(TimeResponse):
    """An exact time response of an LTI system: a `TimeResponse` that unpacks as ``t, y``.

    Attributes
    ----------
    t : numpy.ndarray
        Times (1-D).
    y : numpy.ndarray
        Outputs: outputs x time, or outputs x experiments x time for step and impulse
        responses of several inputs; axes of length one for the output or the experiment are
        squeezed, so a single-output single-experiment response is 1-D.
    x : numpy.ndarray
        States, with the same layout (states first).
    u : numpy.ndarray
        Inputs, inputs x time (or inputs x experiments x time).
    kind : str
        ``"initial"``, ``"impulse"``, ``"step"``, ``"sinusoidal"``, ``"damped sinusoidal"``,
        ``"forced"``, ``"total"``.
    output_names, state_names, input_names : tuple of str
        Names, in the order of the first axis of `y`, `x`, `u`. (``.outputs``, ``.states``
        and ``.inputs`` are name -> trajectory, as for every `TimeResponse`.)
    free, forced : Response or None
        The two parts of a total response (from `total_response`).
    status, message, stats
        Always a success; ``stats.method`` is ``"expm"`` (no integrator: ``steps`` counts
        the intervals between output times, and there are no function evaluations).

    Examples
    --------
    >>> lin = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    >>> t, y = step_response(lin, 5)
    >>> t.size, round(float(y[-1]), 4), sorted(step_response(lin, 5).outputs)
    (1001, 0.9933, ['y0'])
    """

    t: np.ndarray
    y: np.ndarray
    x: np.ndarray
    u: np.ndarray
    kind: str
    output_names: tuple[str, ...]
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    free: Response | None = field(default=None, repr=False)
    forced: Response | None = field(default=None, repr=False)
    status: int = 0
    message: str = "exact"
    stats: SolverStats = field(default_factory=lambda: SolverStats("expm"))

    _what = "output, state or input"

    def _full(self, values: np.ndarray, count: int) -> np.ndarray:
        return values.reshape(count, -1, self.t.size) if count else values

    def _groups(self) -> dict[str, dict[str, np.ndarray]]:
        groups = {}
        for kind, names, values in (("outputs", self.output_names, self.y),
                                    ("states", self.state_names, self.x),
                                    ("inputs", self.input_names, self.u)):
            full = self._full(np.asarray(values), len(names))
            groups[kind] = {name: (full[i][0] if full[i].shape[0] == 1 else full[i])
                            for i, name in enumerate(names)}
        groups["algebraic"] = {}
        return groups

    def _experiment_names(self) -> list[str]:
        return list(self.input_names)

    def plot(self, *names: str, **kwargs: Any):
        """Plot the named signals, or every output (see `bondsim.viz.plots.response_plot`).

        Parameters
        ----------
        *names : str
            Signals to plot on their own panels; none: every output in one panel.
        **kwargs
            Passed to `response_plot` (without names) or to `TimeResponse.plot`.

        Returns
        -------
        matplotlib Axes, or a list of them when names are given

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> lin = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
        >>> step_response(lin, 5).plot().get_title()
        'step response'
        """
        if names:
            return super().plot(*names, **kwargs)
        from ..viz.plots import response_plot

        return response_plot(self, **kwargs)


class _Propagator:
    """Advances ``z' = M z`` exactly over arbitrary steps, one ``expm`` per distinct step."""

    def __init__(self, M: np.ndarray):
        self.M = M
        self.cache: dict[float, np.ndarray] = {}

    def phi(self, h: float) -> np.ndarray:
        key = float(f"{h:.12e}")
        if key not in self.cache:
            self.cache[key] = scipy.linalg.expm(self.M * h)
        return self.cache[key]

    def run(self, z0: np.ndarray, taus: np.ndarray) -> np.ndarray:
        """``z(τ_k) = expm(M τ_k) z0`` for increasing ``τ_k ≥ 0``; z0 may have columns."""
        out = np.empty((taus.size,) + z0.shape)
        z, previous = z0, 0.0
        for k, tau in enumerate(taus):
            if tau != previous:
                z = self.phi(tau - previous) @ z
            out[k] = z
            previous = tau
        return out


def _times(t: Any) -> np.ndarray:
    """The one time rule (`bondsim.simulate.response.time_grid`): a number T is [0, T] on
    the default grid, an array exactly those times."""
    return time_grid(t)


def _prepare(lin: LinearSystem, params: Mapping | None, what: str):
    lin = as_linear_system(lin, what)
    num = numeric_system(lin, params, what)
    return (num, *float_matrices(num))


def _state(x0: Any, lin: LinearSystem) -> np.ndarray:
    n = len(lin.states)
    if x0 is None:
        return np.zeros(n)
    if isinstance(x0, Mapping):
        from ..core.symbols import resolve_values

        values = resolve_values(x0, lin.states, "state")
        return np.array([float(values.get(x, 0.0)) for x in lin.states])
    x0 = np.asarray(x0, dtype=float).ravel()
    if x0.size == 1 and n != 1:
        x0 = np.full(n, x0[0])
    if x0.size != n:
        raise ModelError(f"x0 has {x0.size} values for {n} states "
                         f"({', '.join(x.name for x in lin.states)})")
    return x0


def _input_index(input: Any, lin: LinearSystem) -> list[int]:
    names = [u.name for u in lin.inputs]
    if input is None:
        return list(range(len(names)))
    key = getattr(input, "name", input)
    if isinstance(key, str):
        if key not in names:
            raise ModelError(f"unknown input {key!r}; known inputs: {', '.join(names)}")
        return [names.index(key)]
    if not 0 <= int(key) < len(names):
        raise ModelError(f"input index {key} out of range for {len(names)} inputs")
    return [int(key)]


def _squeeze(values: np.ndarray) -> np.ndarray:
    """values: rows x experiments x time -> drop axes of length one (keep time)."""
    if values.shape[1] == 1:
        values = values[:, 0, :]
        return values[0] if values.shape[0] == 1 else values
    return values[0] if values.shape[0] == 1 else values


def _result(num: LinearSystem, t, X, U, kind: str) -> Response:
    """X: states x experiments x time, U: inputs x experiments x time."""
    _, _, C, D = float_matrices(num)
    Y = np.einsum("ij,jkt->ikt", C, X) + np.einsum("ij,jkt->ikt", D, U)
    return Response(t, _squeeze(Y), _squeeze(X), _squeeze(U), kind,
                    tuple(x.name for x in num.outputs), tuple(x.name for x in num.states),
                    tuple(x.name for x in num.inputs), stats=_exact_stats(t))


def _exact_stats(t: np.ndarray) -> SolverStats:
    return SolverStats("expm", nfev=0, njev=0, nlu=0, steps=max(t.size - 1, 0), rejected=0)


def _exosystem_response(num, A, B, t, start, S, w0, H, x0, experiments):
    """Responses to inputs ``u = H w`` with ``w' = S w``, ``w(start) = w0``, zero before
    `start`, one experiment per input column in `experiments`; x(start) = x0."""
    n, m, q = A.shape[0], B.shape[1], S.shape[0]
    X = np.zeros((n, len(experiments), t.size))
    U = np.zeros((m, len(experiments), t.size))
    after = t >= start
    taus = t[after] - start
    if taus.size:
        for e, j in enumerate(experiments):
            M = np.zeros((n + q, n + q))
            M[:n, :n] = A
            M[:n, n:] = np.outer(B[:, j], H)
            M[n:, n:] = S
            Z = _Propagator(M).run(np.concatenate([x0, w0]), taus)
            X[:, e, after] = Z[:, :n].T
            U[j, e, after] = Z[:, n:] @ H
    if np.any(~after) and np.any(x0):
        raise ModelError("times before the start of the response need a zero initial state")
    return X, U


def initial_response(lin: LinearSystem, t: Sequence[float], x0: Any,
                     params: Mapping | None = None) -> Response:
    """Free response ``x(t) = e^{A t} x0``, ``y = C x``, from ``x(0) = x0``.

    Parameters
    ----------
    lin : LinearSystem
    t : float or sequence of float
        An end time T (then [0, T] on `bondsim.config.GRID_POINTS` points) or increasing
        times ``t >= 0``.
    x0 : mapping or sequence
        Initial state, by name or in state order; missing names are zero.
    params : mapping, optional

    Returns
    -------
    Response

    Examples
    --------
    >>> lin = LinearSystem([[-2.0]], [[1.0]], [[1.0]], [[0.0]])
    >>> t, y = initial_response(lin, [0.0, 0.5], {"x0": 3.0})
    >>> np.allclose(y, 3 * np.exp(-2 * t))
    True
    """
    num, A, B, _, _ = _prepare(lin, params, "initial_response")
    t = _times(t)
    if t[0] < 0:
        raise ModelError("initial_response starts at t = 0; give times t >= 0")
    x0 = _state(x0, num)
    X = _Propagator(A).run(x0, t).T[:, None, :]
    U = np.zeros((B.shape[1], 1, t.size))
    return _result(num, t, X, U, "initial")


def impulse_response(lin: LinearSystem, t: Sequence[float], t0: float = 0.0,
                     input: Any = None, params: Mapping | None = None) -> Response:
    """Response to a unit impulse at ``t0``: ``y(t) = C e^{A (t - t0)} B`` for ``t >= t0``.

    A nonzero D would add ``D δ(t - t0)``, which samples cannot hold; it is left out with a
    warning.

    Parameters
    ----------
    lin : LinearSystem
    t : float or sequence of float
        An end time T (then [0, T] on `bondsim.config.GRID_POINTS` points) or the times.
    t0 : float, optional
        Time of the impulse; the system is at rest before it.
    input : str or int, optional
        The input that receives the impulse; default one experiment per input.
    params : mapping, optional

    Returns
    -------
    Response

    Examples
    --------
    >>> lin = LinearSystem([[-2.0]], [[1.0]], [[3.0]], [[0.0]])
    >>> t, y = impulse_response(lin, [0.0, 1.0])
    >>> np.allclose(y, 3 * np.exp(-2 * t))
    True
    """
    num, A, B, _, D = _prepare(lin, params, "impulse_response")
    t = _times(t)
    index = _input_index(input, num)
    if np.any(D[:, index]):
        warnings.warn("impulse_response leaves out the impulse D δ(t - t0) of the "
                      "direct feedthrough", stacklevel=2)
    n = A.shape[0]
    X = np.zeros((n, len(index), t.size))
    after = t >= t0
    if np.any(after):
        Z = _Propagator(A).run(B[:, index], t[after] - t0)  # time x n x experiments
        X[:, :, after] = np.transpose(Z, (1, 2, 0))
    U = np.zeros((B.shape[1], len(index), t.size))
    return _result(num, t, X, U, "impulse")


def step_response(lin: LinearSystem, t: Sequence[float], t0: float = 0.0,
                  amplitude: float = 1.0, input: Any = None,
                  params: Mapping | None = None) -> Response:
    """Response to a step ``u = amplitude`` for ``t >= t0`` (zero before), from rest.

    Parameters
    ----------
    lin : LinearSystem
    t : float or sequence of float
        An end time T (then [0, T] on `bondsim.config.GRID_POINTS` points) or the times.
    t0 : float, optional
        Step time.
    amplitude : float, optional
    input : str or int, optional
        The input that steps; default one experiment per input.
    params : mapping, optional

    Returns
    -------
    Response

    Examples
    --------
    >>> lin = LinearSystem([[-2.0]], [[1.0]], [[4.0]], [[0.0]])
    >>> t, y = step_response(lin, [0.0, 1.0, 2.0], t0=1.0)
    >>> np.allclose(y, [0.0, 0.0, 2 * (1 - np.exp(-2))])
    True
    """
    num, A, B, _, _ = _prepare(lin, params, "step_response")
    t = _times(t)
    index = _input_index(input, num)
    X, U = _exosystem_response(num, A, B, t, t0, np.zeros((1, 1)), np.array([amplitude]),
                               np.array([1.0]), np.zeros(A.shape[0]), index)
    return _result(num, t, X, U, "step")


def sinusoidal_response(lin: LinearSystem, t: Sequence[float], omega: float,
                        amplitude: float = 1.0, phase: float = 0.0, input: Any = None,
                        x0: Any = None, params: Mapping | None = None) -> Response:
    """Response to ``u = amplitude sin(omega t + phase)`` applied from ``t = 0``.

    Transient and steady state together; with `x0` the free response is included.

    Parameters
    ----------
    lin : LinearSystem
    t : float or sequence of float
        An end time T (then [0, T] on the default grid) or times ``>= 0``.
    omega : float
        Angular frequency in rad/s.
    amplitude, phase : float, optional
        Phase in radians.
    input : str or int, optional
        The driven input; required when there are several.
    x0 : mapping or sequence, optional
    params : mapping, optional

    Returns
    -------
    Response

    Examples
    --------
    A pure integrator driven by sin t gives 1 - cos t:

    >>> lin = LinearSystem([[0.0]], [[1.0]], [[1.0]], [[0.0]])
    >>> t, y = sinusoidal_response(lin, [0.0, 1.0, 2.0], omega=1.0)
    >>> np.allclose(y, 1 - np.cos(t))
    True
    """
    return _damped(lin, t, omega, 0.0, amplitude, phase, input, x0, params, "sinusoidal")


def damped_sinusoidal_response(lin: LinearSystem, t: Sequence[float], omega: float,
                               m: float, amplitude: float = 1.0, phase: float = 0.0,
                               input: Any = None, x0: Any = None,
                               params: Mapping | None = None) -> Response:
    """Response to ``u = amplitude e^{m t} sin(omega t + phase)`` applied from ``t = 0``.

    Parameters
    ----------
    lin : LinearSystem
    t : float or sequence of float
        An end time T (then [0, T] on the default grid) or times ``>= 0``.
    omega : float
        Angular frequency in rad/s.
    m : float
        Exponential rate (negative for a decaying input), as ``damped_sine(amplitude, omega,
        m)`` of `bondsim.signals`.
    amplitude, phase : float, optional
    input : str or int, optional
    x0 : mapping or sequence, optional
    params : mapping, optional

    Returns
    -------
    Response

    Examples
    --------
    >>> lin = LinearSystem([[0.0]], [[1.0]], [[1.0]], [[0.0]])
    >>> t, y = damped_sinusoidal_response(lin, [0.0, 1.0], omega=1.0, m=-1.0)
    >>> exact = 0.5 * (1 - np.exp(-t) * (np.cos(t) + np.sin(t)))
    >>> np.allclose(y, exact)
    True
    """
    return _damped(lin, t, omega, m, amplitude, phase, input, x0, params, "damped sinusoidal")


def _damped(lin, t, omega, m, amplitude, phase, input, x0, params, kind) -> Response:
    num, A, B, _, _ = _prepare(lin, params, f"{kind.replace(' ', '_')}_response")
    t = _times(t)
    if t[0] < 0:
        raise ModelError(f"the {kind} input starts at t = 0; give times t >= 0")
    index = _input_index(input, num)
    if len(index) != 1:
        raise ModelError(f"the system has {len(index)} inputs; choose one with input=")
    S = np.array([[m, omega], [-omega, m]], dtype=float)
    w0 = amplitude * np.array([np.sin(phase), np.cos(phase)])
    X, U = _exosystem_response(num, A, B, t, 0.0, S, w0, np.array([1.0, 0.0]),
                               _state(x0, num), index)
    return _result(num, t, X, U, kind)


def _samples(u: Any, t: np.ndarray, m: int) -> np.ndarray:
    if callable(u):
        values = np.array([np.atleast_1d(np.asarray(u(tk), dtype=float)) for tk in t]).T
    else:
        values = np.asarray(u, dtype=float)
    if values.ndim == 0:
        values = np.full((m, t.size), float(values))
    elif values.ndim == 1:
        if m == 1 and values.size == t.size:
            values = values[None, :]
        elif values.size == m:
            values = np.repeat(values[:, None], t.size, axis=1)
        else:
            raise ModelError(f"u has {values.size} values; give {t.size} samples per input "
                             f"for {m} input(s)")
    if values.shape != (m, t.size):
        raise ModelError(f"u has shape {values.shape}, expected ({m}, {t.size}): "
                         "inputs x samples")
    return values


def forced_response(lin: LinearSystem, t: Sequence[float],
                    u: Any | Callable[[float], Any] = 0.0, x0: Any = None,
                    params: Mapping | None = None) -> Response:
    """Response to a sampled input, taken piecewise linear between the samples.

    Over each interval ``[t_k, t_k+1]`` the input is the straight line between its samples
    and the state is advanced exactly (first-order hold), so ramps and piecewise-linear
    inputs are reproduced exactly; other inputs are approximated to second order in the
    step. ``x(t[0]) = x0``.

    Parameters
    ----------
    lin : LinearSystem
    t : float or sequence of float
        An end time T (then [0, T] on the default grid) or increasing sample times; need
        not be uniform.
    u : array_like or callable, optional
        Inputs x samples (1-D for a single input), a constant or one constant per input,
        or a function of time that is sampled at `t`.
    x0 : mapping or sequence, optional
        State at ``t[0]``; zero by default (then the response is the forced one alone).
    params : mapping, optional

    Returns
    -------
    Response

    Examples
    --------
    A ramp through an integrator gives t²/2 exactly:

    >>> lin = LinearSystem([[0.0]], [[1.0]], [[1.0]], [[0.0]])
    >>> t = np.array([0.0, 1.0, 3.0])
    >>> np.allclose(forced_response(lin, t, t).y, t**2 / 2)
    True
    """
    num, A, B, _, _ = _prepare(lin, params, "forced_response")
    t = _times(t)
    n, m = A.shape[0], B.shape[1]
    U = _samples(u, t, m)
    x = _state(x0, num)
    X = np.empty((n, t.size))
    X[:, 0] = x
    cache: dict[float, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    for k in range(t.size - 1):
        h = t[k + 1] - t[k]
        key = float(f"{h:.12e}")
        if key not in cache:
            M = np.zeros((n + 2 * m, n + 2 * m))
            M[:n, :n] = A * h
            M[:n, n:n + m] = B * h
            M[n:n + m, n + m:] = np.eye(m)
            E = scipy.linalg.expm(M)
            cache[key] = (E[:n, :n], E[:n, n:n + m], E[:n, n + m:])
        Phi, G0, G1 = cache[key]
        x = Phi @ x + G0 @ U[:, k] + G1 @ (U[:, k + 1] - U[:, k])
        X[:, k + 1] = x
    return _result(num, t, X[:, None, :], U[:, None, :], "forced")


def total_response(lin: LinearSystem, t: Sequence[float], u: Any = 0.0, x0: Any = None,
                   params: Mapping | None = None) -> Response:
    """Total response = free response (from `x0`) + forced response (from rest).

    Parameters
    ----------
    lin, t, u, x0, params
        As `forced_response`.

    Returns
    -------
    Response
        The total, with the two parts in ``.free`` and ``.forced``.

    Examples
    --------
    >>> lin = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    >>> res = total_response(lin, [0.0, 1.0], u=1.0, x0=[2.0])
    >>> np.allclose(res.y, res.free.y + res.forced.y)
    True
    """
    t = _times(t)
    free = forced_response(lin, t - t[0], 0.0, x0, params)
    free = replace(free, t=t, kind="initial")
    forced = forced_response(lin, t, u, None, params)
    total = forced_response(lin, t, u, x0, params)
    return replace(total, kind="total", free=free, forced=forced)
