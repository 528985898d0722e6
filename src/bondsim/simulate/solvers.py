"""Integrators behind one protocol: scipy's methods, CVODE and IDA.

`simulate` drives every method the same way: it hands an `Integrator` a `Problem` (the
compiled model, its inputs, parameters and event functions) and one stretch ``[t0, t1]`` of
the run, and gets back one `Segment`: the samples at the requested output times, where and
why the integration stopped, and what it cost. Each adapter runs its solver one step at a time
in one loop, so the step count is bounded (``max_steps``), a non-finite state is seen at the
step that produced it, and the statistics are counted rather than guessed.

What each method counts (`SolverStats`):

============  =====  =====  =====  =====  ====================================================
method        nfev   njev   nlu    steps  rejected
============  =====  =====  =====  =====  ====================================================
RK23, RK45,   yes    0      0      yes    yes: evaluations in a step / stages, less one
DOP853
Radau         yes    yes    yes    yes    yes: distinct collocation times / 3, less one
BDF           yes    yes    yes    yes    yes: distinct trial times in a step, less one
LSODA         yes    yes    yes    yes    yes: distinct trial times in a step, less one
CVODE         yes    yes    None   yes    yes: distinct trial times in a step, less one
IDA           yes    yes    None   yes    yes: distinct trial times in a step, less one
============  =====  =====  =====  =====  ====================================================

A rejected step is an attempt that the method threw away and retried with a smaller step: an
error-test failure or, for the implicit methods, a Newton iteration that did not converge
(a retry with the same step and a fresh Jacobian is not a rejection). scikit-sundae does not
expose LU counts, so ``nlu`` is None for CVODE and IDA. CVODE is started from the same
initial-step estimate as scipy's methods (so that its step-size probes do not look like
rejected steps).

Events and restarts. Besides the user's events, `simulate` hands every adapter internal
terminal events (`bondsim.simulate.run`): one per pivot of the state selection that can vanish
(`bondsim.core.structure.state_pivots`; the run stops there with a `SimulationError`), and one
per switch of a piecewise function (`CompiledSystem.switches`: the arguments of
``heaviside``, ``sign``, ``abs``, the argument differences of ``min`` and ``max``,
``sin(pi*a)`` for ``floor(a)`` and ``ceiling(a)``). A switch's crossing ends the stretch and
the run restarts the integrator there, so that no step straddles a jump of the right-hand side
(the step control does not have to find it, and a restarted multistep method rebuilds its
history on the new branch). The scipy loop locates a crossing by Brent's method on the step's
dense output and then moves it, by a few units in the last place, to where the function has
taken its new sign (SUNDIALS' root finding reports that side too); an event function that is
zero at the start of a stretch (a reset that leaves the state on its guard) counts crossings
only once it has left zero, so a restart never meets the crossing it started from. A switch
whose motion turns straight back across it (a relay's sliding mode, Filippov's condition) is a
`SimulationError` at the first crossing; bursts of crossings at once
(`bondsim.config.CHATTER_SWITCHES`) and more than `bondsim.config.MAX_EVENTS` switches end a
run too. CVODE's implicit steps may approach a sliding surface without crossing it: such a run
ends at ``max_steps``.

A Newton failure on the algebraic variables (an ODE method on a DAE) inside a step ends the
stretch like any failure, its `ConvergenceError` kept as the `Segment`'s ``cause``.
"""

from __future__ import annotations

import bisect
import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..core.errors import ConvergenceError, ModelError, SimulationError, optional_import
from .options import SCIPY_METHODS, SUNDIALS_METHODS, SolverOptions

__all__ = ["Problem", "Segment", "Integrator", "ScipyIntegrator", "SundialsIntegrator",
           "integrator"]

_ARITHMETIC = (ValueError, ZeroDivisionError, OverflowError, ArithmeticError,
               FloatingPointError, np.linalg.LinAlgError, TypeError)
# what ends a stretch as a failure: the model's arithmetic, its diagnosed errors, and Newton
# on the algebraic variables (an ODE method on a DAE)
_FAILURES = _ARITHMETIC + (SimulationError, ConvergenceError)


@dataclass(frozen=True)
class Problem:
    """What an integrator integrates.

    Parameters
    ----------
    model : CompiledSystem or NewtonODE
        ``rhs(t, y, u, p)``, ``jac(t, y, u, p, sparse=)``, ``n_states``, ``n_algebraic``,
        ``sparse`` (and ``residuals``, ``jac_values``, ``jac_pattern``, ``solve_algebraic``
        for IDA).
    u : callable
        ``u(t) -> list of float``.
    p : sequence of float
        Parameter vector.
    events : sequence of callable
        ``g(t, y) -> float``, each with ``direction`` (-1, 0, 1) and ``terminal`` (bool).

    Examples
    --------
    >>> import sympy
    >>> from bondsim import System
    >>> from bondsim.simulate.compiled import compile_system
    >>> x = sympy.Symbol("x")
    >>> problem = Problem(compile_system(System([x], [-x])), lambda t: [], [])
    >>> problem.model.n_states
    1
    """

    model: Any
    u: Callable[[float], Sequence[float]]
    p: Sequence[float]
    events: tuple[Callable, ...] = ()


@dataclass(frozen=True)
class Segment:
    """One stretch of a run, as an integrator returns it.

    Attributes
    ----------
    t : numpy.ndarray
        The start, the requested output times reached, and the stopping time when a terminal
        event or a failure ended the stretch early.
    y : numpy.ndarray
        The solution at `t`, one row per time.
    t_end : float
        Where the integration stopped.
    y_end : numpy.ndarray
    status : int
        0: reached ``t1``; 1: a terminal event; -1: the solver failed; -2: the solution
        became NaN or infinite.
    message : str
        Why it stopped.
    event : int or None
        Index of the terminal event.
    passing : tuple of (int, float, ndarray)
        Non-terminal events: index, time and solution.
    nfev, njev, nlu, steps, rejected : int or None
        What the stretch cost (None where the method cannot count it).
    cause : Exception or None
        The exception that ended a failed stretch (a `ConvergenceError` of Newton on the
        algebraic variables, say), kept as the cause of the run's `SimulationError`.

    Examples
    --------
    >>> seg = Segment(np.array([0.0, 1.0]), np.array([[1.0], [0.5]]), 1.0, np.array([0.5]))
    >>> seg.status, seg.message
    (0, 'reached the end')
    """

    t: np.ndarray
    y: np.ndarray
    t_end: float
    y_end: np.ndarray
    status: int = 0
    message: str = "reached the end"
    event: int | None = None
    passing: tuple = ()
    nfev: int | None = 0
    njev: int | None = 0
    nlu: int | None = 0
    steps: int | None = 0
    rejected: int | None = 0
    cause: BaseException | None = None


@runtime_checkable
class Integrator(Protocol):
    """An integrator adapter: one method, one call per stretch of a run.

    Attributes
    ----------
    method : str
        The method's name, one of `bondsim.simulate.options.METHODS`.

    Examples
    --------
    >>> isinstance(integrator("RK45"), Integrator)
    True
    """

    method: str

    def integrate(self, problem: Problem, t0: float, t1: float, y0: np.ndarray,
                  t_out: np.ndarray, options: SolverOptions, max_steps: int) -> Segment:
        """Integrate `problem` from ``(t0, y0)`` to `t1`, sampling at `t_out`.

        Parameters
        ----------
        problem : Problem
        t0, t1 : float
            The stretch.
        y0 : numpy.ndarray
            The solution at `t0`.
        t_out : numpy.ndarray
            Output times in ``(t0, t1]``.
        options : SolverOptions
        max_steps : int
            Steps this stretch may take; running out is a failed `Segment` (status -1).

        Returns
        -------
        Segment

        Examples
        --------
        >>> import sympy
        >>> from bondsim import System
        >>> from bondsim.simulate.compiled import compile_system
        >>> x = sympy.Symbol("x")
        >>> problem = Problem(compile_system(System([x], [-x])), lambda t: [], [])
        >>> seg = integrator("BDF").integrate(problem, 0.0, 10.0, np.array([1.0]),
        ...                                   np.array([10.0]), SolverOptions(), 5)
        >>> seg.status, seg.steps, seg.message.split(":")[1].strip()
        (-1, 5, 'max_steps = 5 steps taken before the end time 10')
        """
        ...  # pragma: no cover


def integrator(method: str) -> Integrator:
    """The adapter for `method`.

    Parameters
    ----------
    method : str
        One of `bondsim.simulate.options.METHODS`.

    Returns
    -------
    Integrator

    Raises
    ------
    ModelError
        For an unknown method.

    Examples
    --------
    >>> integrator("CVODE").method
    'CVODE'
    """
    if method in SCIPY_METHODS:
        return ScipyIntegrator(method)
    if method in SUNDIALS_METHODS:
        return SundialsIntegrator(method)
    SolverOptions(method=method)  # raises the one message for an unknown method
    raise ModelError(f"method {method!r} is chosen by simulate (bondsim.simulate.choice); "
                     "an integrator needs one of its methods")


@dataclass
class _Trace:
    """Evaluation times inside one step, to count the attempts the step needed."""

    recording: bool = False
    t_old: float = 0.0
    times: set = field(default_factory=set)
    evals: int = 0

    def start(self, t_old: float) -> None:
        self.recording, self.t_old, self.evals = True, t_old, 0
        self.times.clear()

    def note(self, t: float) -> None:
        if self.recording:
            self.evals += 1
            if t > self.t_old:
                self.times.add(t)

    def attempts(self, method: str, stages: int) -> int:
        self.recording = False
        if method in ("RK23", "RK45", "DOP853"):
            return max(self.evals // stages, 1)
        if method == "Radau":
            return max(round(len(self.times) / 3), 1)
        return max(len(self.times), 1)


class _StepLimit(Exception):
    """Raised from the model's function when a stretch has used its steps."""


@dataclass
class _Attempts:
    """Accepted and rejected steps of a solver that is not stepped one at a time, from the
    times at which it evaluates the model: every evaluation of one attempt is at its trial
    time ``tn + h``; an attempt followed by one at an earlier time was rejected, one followed
    by a later time was accepted (evaluations at the last accepted time, as CVODE makes
    after repeated failures and IDA at its initial condition, belong to no attempt)."""

    accepted_end: float
    limit: int
    current: float | None = None
    steps: int = 0
    rejected: int = 0

    def note(self, t: float) -> None:
        if t == self.current or t == self.accepted_end:
            return
        if self.current is None:
            self.current = t
        elif t < self.current:
            self.rejected += 1
            self.current = t
        else:
            self.steps += 1
            self.accepted_end, self.current = self.current, t
            if self.steps >= self.limit:
                raise _StepLimit

    def finish(self) -> None:
        if self.current is not None:
            self.steps += 1
            self.accepted_end, self.current = self.current, None


# steps in a row that do not advance the time: the step size fell to zero
_STALL_STEPS = 100


def _stall(method: str, problem: Problem, t: float, y: np.ndarray) -> str:
    """The message of a run whose steps no longer advance the time."""
    try:
        with np.errstate(all="ignore"):
            rate = float(np.max(np.abs(problem.model.rhs(t, y, problem.u(t), problem.p))))
        scale = f" (the largest rate is {rate:.3g}: rescale the model or check its parameters)"
    except _FAILURES:
        scale = ""
    return f"{method} failed at t = {t:.6g}: the step size fell to zero{scale}"


def _raised(method: str, t: float, error: Exception) -> tuple[int, str]:
    """Status and message for an exception out of the model's code during a step: a
    division by zero or an overflow is a non-finite solution (-2), anything else a failure."""
    if isinstance(error, SimulationError):
        return -1, str(error)
    if isinstance(error, ConvergenceError):
        return -1, f"{method} failed at t = {t:.6g}, in a step from there: {error}"
    if isinstance(error, ZeroDivisionError):
        return -2, f"the solution is not finite at t = {t:.6g}: a division by zero"
    if isinstance(error, OverflowError):
        return -2, f"the solution is not finite at t = {t:.6g}: a value overflows"
    return -1, f"{method} failed at t = {t:.6g}: {error}"


def _active(g_old: np.ndarray, g_new: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Events whose function crossed zero in the direction asked for (scipy's rule)."""
    up = (g_old <= 0) & (g_new >= 0)
    down = (g_old >= 0) & (g_new <= 0)
    either = up | down
    mask = (up & (direction > 0)) | (down & (direction < 0)) | (either & (direction == 0))
    return np.flatnonzero(mask)


def _locate(events, indices, t_old, t_new, dense) -> list[tuple[float, int]]:
    """(time, index) of each crossing inside the step, by Brent's method on the dense
    output, in time order."""
    from scipy.optimize import brentq

    found = []
    for i in indices:
        g = events[i]

        def along(s, g=g):
            return g(s, dense(s))

        a, b = along(t_old), along(t_new)
        if a == 0:
            root = t_old
        elif b == 0 or a * b > 0:
            root = t_new
        else:
            root = _past(along, a, brentq(along, t_old, t_new, xtol=4 * np.finfo(float).eps,
                                          rtol=4 * np.finfo(float).eps), t_new)
        found.append((float(root), int(i)))
    return sorted(found)


def _past(along, before: float, root: float, t_new: float) -> float:
    """The root moved, by a few units in the last place, to where the function has taken
    the sign opposite to the one it had before the crossing: a run restarted there (after a
    reset, or at a switch) does not meet the same crossing again at its start, and a
    piecewise function is evaluated on its new branch (on the switch itself, ``heaviside``
    is 1/2, a value no side has: Radau's error estimate, which takes the right-hand side at
    the start of a step, then fails)."""
    value = along(root)
    step = 4 * np.finfo(float).eps * max(abs(root), abs(t_new), 1e-300)
    for _ in range(60):
        if value * before < 0 or root >= t_new:  # on zero itself: a jump takes its mean
            break
        root = min(root + step, t_new)
        step *= 2
        value = along(root)
    return root


def _finish(times: list, values: list, t_end: float, y_end: np.ndarray, status: int,
            message: str, event: int | None, passing: list, counts: dict,
            cause: BaseException | None = None) -> Segment:
    return Segment(np.array(times, dtype=float), np.array(values, dtype=float).reshape(
        len(times), -1), float(t_end), np.array(y_end, dtype=float), status, message, event,
        tuple(passing), **counts, cause=cause)


class ScipyIntegrator:
    """scipy's `OdeSolver` methods (RK45, RK23, DOP853, Radau, BDF, LSODA), stepped in one
    loop with event location on each step's dense output.

    Parameters
    ----------
    method : str

    Examples
    --------
    >>> import sympy
    >>> from bondsim import System
    >>> from bondsim.simulate.compiled import compile_system
    >>> x = sympy.Symbol("x")
    >>> problem = Problem(compile_system(System([x], [-x])), lambda t: [], [])
    >>> seg = ScipyIntegrator("RK45").integrate(problem, 0.0, 1.0, np.array([1.0]),
    ...                                         np.array([1.0]), SolverOptions(), 10_000)
    >>> round(float(seg.y[-1, 0]), 4), seg.status, seg.steps > 0, seg.rejected
    (0.3679, 0, True, 0)
    """

    def __init__(self, method: str):
        self.method = method

    def integrate(self, problem: Problem, t0: float, t1: float, y0: np.ndarray,
                  t_out: np.ndarray, options: SolverOptions, max_steps: int) -> Segment:
        """Integrate one stretch; see `Integrator.integrate`.

        Parameters
        ----------
        problem : Problem
        t0, t1 : float
        y0 : numpy.ndarray
        t_out : numpy.ndarray
            Output times in ``(t0, t1]``.
        options : SolverOptions
        max_steps : int

        Returns
        -------
        Segment

        Examples
        --------
        >>> import sympy
        >>> from bondsim import System
        >>> from bondsim.simulate.compiled import compile_system
        >>> x = sympy.Symbol("x")
        >>> problem = Problem(compile_system(System([x], [x**2])), lambda t: [], [])
        >>> seg = ScipyIntegrator("RK45").integrate(problem, 0.0, 2.0, np.array([1.0]),
        ...                                         np.array([2.0]), SolverOptions(), 10_000)
        >>> seg.status, round(seg.t_end, 2)  # 1/(1 - t) blows up at t = 1
        (-1, 1.0)
        """
        import scipy.integrate as integrate

        model, u, p = problem.model, problem.u, problem.p
        trace = _Trace()

        def fun(t, y):
            trace.note(t)
            return model.rhs(t, y, u(t), p)

        kwargs: dict[str, Any] = {"rtol": options.rtol, "atol": options.atol,
                                  "max_step": options.max_step}
        if options.first_step is not None:
            kwargs["first_step"] = min(options.first_step, t1 - t0)
        if self.method in ("Radau", "BDF", "LSODA"):
            sparse = model.sparse and self.method != "LSODA"

            def jac(t, y):
                return model.jac(t, y, u(t), p, sparse=sparse)

            kwargs["jac"] = jac
        counts = {"nfev": 0, "njev": 0, "nlu": 0, "steps": 0, "rejected": 0}
        times, values = [t0], [np.array(y0, dtype=float)]
        try:
            with np.errstate(all="ignore"):  # a huge rate overflows the first-step estimate
                solver = getattr(integrate, self.method)(fun, t0, np.array(y0, dtype=float),
                                                         t1, **kwargs)
            events = problem.events
            g_old = np.array([g(t0, solver.y) for g in events], dtype=float)
        except _FAILURES as error:
            return _finish(times, values, t0, y0, -1, f"{self.method} failed to start at "
                           f"t = {t0:g}: {error}", None, [], counts, error)
        stages = getattr(solver, "n_stages", 1)
        directions = np.array([g.direction for g in events], dtype=float)
        on_guard = g_old == 0
        k = 0
        status, message, event, passing = 0, "reached the end", None, []
        cause = None
        stalled = 0
        t_end, y_end = t0, np.array(y0, dtype=float)

        def tally():
            counts["nfev"] = int(solver.nfev)
            counts["njev"] = int(getattr(solver, "njev", 0))
            counts["nlu"] = int(getattr(solver, "nlu", 0))

        out_list = t_out.tolist()
        with np.errstate(all="ignore"):  # overflow is seen in the solution, not warned
            while solver.status == "running":
                if counts["steps"] >= max_steps:
                    status, message = -1, (f"{self.method} stopped at t = {solver.t:.6g}: "
                                           f"max_steps = {max_steps} steps taken before the "
                                           f"end time {t1:g}")
                    break
                t_old = solver.t
                trace.start(t_old)
                try:
                    reason = solver.step()
                except _FAILURES as error:
                    trace.recording = False
                    status, message = _raised(self.method, t_old, error)
                    cause = error
                    break
                attempts = trace.attempts(self.method, stages)
                if solver.status == "failed":
                    status, message = -1, f"{self.method} failed at t = {t_old:.6g}: {reason}"
                    break
                counts["steps"] += 1
                counts["rejected"] += attempts - 1
                t_new, y_new = solver.t, solver.y
                # neither the time nor the solution moves (a solution that grows at a fixed
                # time is a blow-up, seen when it overflows)
                stalled = stalled + 1 if t_new == t_old and np.array_equal(y_new, y_end) else 0
                t_end, y_end = t_new, y_new  # each step makes a new array
                if stalled >= _STALL_STEPS:
                    status, message = -1, _stall(self.method, problem, t_new, y_new)
                    break
                if not math.isfinite(y_new.sum()) and not np.isfinite(y_new).all():
                    status, message = -2, f"the solution is not finite at t = {t_new:.6g}"
                    break
                dense = None
                stop_at = None
                if events:
                    try:
                        g_new = np.array([g(t_new, y_new) for g in events], dtype=float)
                        if on_guard.any():
                            # a function zero at the start (a reset that left the state on
                            # its guard) counts crossings from the side it moves to
                            g_old = np.where(on_guard, g_new, g_old)
                            on_guard &= g_new == 0
                        indices = _active(g_old, g_new, directions)
                        indices = indices[~on_guard[indices]]
                        found = []
                        if indices.size:
                            dense = solver.dense_output()
                            found = _locate(events, indices, t_old, t_new, dense)
                    except _FAILURES as error:
                        status, message = _raised(self.method, t_old, error)
                        cause = error
                        break
                    for te, i in found:
                        if events[i].terminal:
                            stop_at, event = te, i
                            break
                        passing.append((i, te, dense(te)))
                    g_old = g_new
                if stop_at is None:
                    upto = bisect.bisect_right(out_list, t_new, k)
                else:
                    upto = bisect.bisect_left(out_list, stop_at, k)
                if upto > k:  # the step's outputs, from its dense output at once
                    chunk = t_out[k:upto]
                    if upto - k == 1 and out_list[k] == t_new:
                        samples = y_new[None, :].copy()
                    else:
                        dense = dense or solver.dense_output()
                        samples = np.asarray(dense(chunk), dtype=float).reshape(
                            y_new.size, chunk.size).T
                        if out_list[upto - 1] == t_new:
                            samples[-1] = y_new
                    times.extend(out_list[k:upto])
                    values.extend(samples)
                    k = upto
                if stop_at is not None:
                    y_stop = y_new.copy() if stop_at == t_new else (dense or
                                                                     solver.dense_output())(stop_at)
                    times.append(stop_at)
                    values.append(y_stop)
                    t_end, y_end = stop_at, y_stop
                    status, message = 1, f"stopped by an event at t = {stop_at:.6g}"
                    break
        tally()
        return _finish(times, values, t_end, y_end, status, message, event, passing, counts,
                       cause)


def _initial_step(fun, t0: float, y0: np.ndarray, t1: float, order: int, rtol: float,
                  atol: float) -> float:
    """Hairer, Nørsett & Wanner's estimate of a first step (Solving ODEs I, II.4), the one
    scipy's methods start from."""
    with np.errstate(all="ignore"):
        return _estimate_step(fun, t0, y0, t1, order, rtol, atol)


def _estimate_step(fun, t0: float, y0: np.ndarray, t1: float, order: int, rtol: float,
                   atol: float) -> float:
    f0 = fun(t0, y0)
    scale = atol + np.abs(y0) * rtol
    d0, d1 = np.linalg.norm(y0 / scale) / math.sqrt(y0.size), \
        np.linalg.norm(f0 / scale) / math.sqrt(y0.size)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, t1 - t0)
    f1 = fun(t0 + h0, y0 + h0 * f0)
    d2 = np.linalg.norm((f1 - f0) / scale) / math.sqrt(y0.size) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1 / (order + 1))
    h = float(min(100 * h0, h1, t1 - t0))
    if not h > 0:  # rates that overflow the estimate: start small rather than at zero
        h = max(64 * np.finfo(float).eps * max(abs(t0), abs(t1)), 1e-12 * (t1 - t0))
    return h


class SundialsIntegrator:
    """CVODE (BDF) and IDA from SUNDIALS through scikit-sundae (the ``[dae]`` extra), stepped
    one internal step at a time; output times are interpolated by the solver itself.

    The solver runs its own loop over the output times (fast); steps and rejections are
    then read from the times at which it evaluates the model (see `_Attempts`). A stretch
    that fails or runs out of steps is integrated again one internal step at a time, which
    gives the time reached and the samples up to it; ``one_step=True`` always does so.

    Parameters
    ----------
    method : {"CVODE", "IDA"}
    one_step : bool
        Step one internal step at a time from Python (slower; the counts are then read from
        each step).

    Examples
    --------
    >>> import sympy
    >>> from bondsim import System
    >>> from bondsim.simulate.compiled import compile_system
    >>> x = sympy.Symbol("x")
    >>> problem = Problem(compile_system(System([x], [-x])), lambda t: [], [])
    >>> seg = SundialsIntegrator("CVODE").integrate(problem, 0.0, 1.0, np.array([1.0]),
    ...                                             np.array([1.0]), SolverOptions(), 10_000)
    >>> round(float(seg.y[-1, 0]), 5), seg.steps > 0, seg.rejected is not None
    (0.36788, True, True)
    """

    def __init__(self, method: str, one_step: bool = False):
        self.method = method
        self.one_step = one_step

    def integrate(self, problem: Problem, t0: float, t1: float, y0: np.ndarray,
                  t_out: np.ndarray, options: SolverOptions, max_steps: int) -> Segment:
        """Integrate one stretch; see `Integrator.integrate`.

        Parameters
        ----------
        problem : Problem
        t0, t1 : float
        y0 : numpy.ndarray
        t_out : numpy.ndarray
            Output times in ``(t0, t1]``.
        options : SolverOptions
        max_steps : int

        Returns
        -------
        Segment

        Raises
        ------
        MissingDependency
            Without scikit-sundae.

        Examples
        --------
        >>> import sympy
        >>> from bondsim import System
        >>> from bondsim.simulate.compiled import compile_system
        >>> x, z = sympy.symbols("x z")
        >>> dae = System([x], [-z], algebraic=[z], residuals=[z - 2 * x])
        >>> problem = Problem(compile_system(dae), lambda t: [], [])
        >>> seg = SundialsIntegrator("IDA").integrate(problem, 0.0, 1.0, np.array([1.0, 0.0]),
        ...                                           np.array([1.0]), SolverOptions(), 10_000)
        >>> np.round(seg.y[-1], 4).tolist()  # exp(-2), 2 exp(-2)
        [0.1353, 0.2707]
        """
        # the package first: a cached submodule would hide that the package is gone
        optional_import("sksundae", "dae", f"method {self.method!r}")
        y0 = np.array(y0, dtype=float)
        if not self.one_step:
            segment = self._solve(problem, t0, t1, y0, t_out, options, max_steps)
            if segment is not None:
                return segment
        return self._stepped(problem, t0, t1, y0, t_out, options, max_steps)

    def _build(self, problem: Problem, t0: float, t1: float, y0: np.ndarray,
               options: SolverOptions, max_steps: int, note: Callable, counts: dict,
               terminal: Sequence[bool]):
        """A solver whose model calls `note(t)` at each evaluation, and IDA's start rates
        (None for CVODE)."""
        model, u, p = problem.model, problem.u, problem.p
        kwargs: dict[str, Any] = {"rtol": options.rtol, "atol": options.atol,
                                  "max_num_steps": max(int(max_steps), 1)}
        if math.isfinite(options.max_step):
            kwargs["max_step"] = options.max_step
        events = problem.events
        if events:
            if self.method == "IDA":  # sksundae reads the signature: no *args
                def eventsfn(t, y, yp, out):
                    values = np.asarray(y)
                    out[:] = [g(t, values) for g in events]
            else:
                def eventsfn(t, y, out):
                    values = np.asarray(y)
                    out[:] = [g(t, values) for g in events]

            eventsfn.terminal = list(terminal)
            eventsfn.direction = [g.direction for g in events]
            kwargs["eventsfn"], kwargs["num_events"] = eventsfn, len(events)
        if self.method == "IDA":
            return self._ida(model, u, p, t0, t1, y0, note, counts, options, kwargs)
        cvode = optional_import("sksundae.cvode", "dae", "method 'CVODE'")

        def rhsfn(t, y, yp):
            counts["nfev"] += 1
            note(t)
            yp[:] = model.rhs(t, np.asarray(y), u(t), p)

        def jacfn(t, y, yp, JJ):
            counts["njev"] += 1
            JJ[:, :] = model.jac(t, np.asarray(y), u(t), p, sparse=False)

        first = options.first_step
        if first is None:  # the estimate scipy's methods use; CVODE's own probes the model
            first = _initial_step(lambda t, y: model.rhs(t, y, u(t), p), t0, y0, t1, 1,
                                  options.rtol, options.atol)
            counts["nfev"] += 2
        return cvode.CVODE(rhsfn, jacfn=jacfn, first_step=min(first, t1 - t0), **kwargs), None

    def _solve(self, problem: Problem, t0: float, t1: float, y0: np.ndarray,
               t_out: np.ndarray, options: SolverOptions, max_steps: int) -> Segment | None:
        """The stretch in the solver's own loop; None when it did not end well (the caller
        then steps it one step at a time for the time reached and the samples)."""
        counts = {"nfev": 0, "njev": 0, "nlu": None, "steps": 0, "rejected": 0}
        log = _Attempts(accepted_end=t0, limit=max_steps)
        events = problem.events
        try:
            solver, yp0 = self._build(problem, t0, t1, y0, options, max_steps, log.note,
                                      counts, [bool(g.terminal) for g in events])
            tspan = np.concatenate([[t0], t_out[t_out < t1], [t1]])
            with np.errstate(all="ignore"):
                sol = solver.solve(tspan, y0) if yp0 is None else solver.solve(tspan, y0, yp0)
        except _FAILURES + (RuntimeError, _StepLimit):
            return None
        times, values = np.asarray(sol.t, dtype=float), np.asarray(sol.y, dtype=float)
        if not sol.success or not np.isfinite(values).all():
            return None
        log.finish()
        event, passing = None, []
        if sol.t_events is not None:
            for te, fired, ye in zip(sol.t_events, sol.i_events, sol.y_events):
                for i in np.flatnonzero(fired):
                    if events[i].terminal and event is None and te == times[-1]:
                        event = int(i)
                    else:
                        passing.append((int(i), float(te), np.asarray(ye, dtype=float)))
        if tspan.size == 2:  # the solver returned every internal step: keep the ends
            times, values = times[[0, -1]], values[[0, -1]]
        counts["steps"], counts["rejected"] = log.steps, log.rejected
        status, message = 0, "reached the end"
        if event is not None:
            status, message = 1, f"stopped by an event at t = {times[-1]:.6g}"
        t_end, y_end = times[-1], values[-1]
        if event is None and times.size > 1 and not (t_out.size and t_out[-1] == t1):
            times, values = times[:-1], values[:-1]  # the stretch's end, not an output time
        return _finish(list(times), list(values), t_end, y_end, status, message,
                       event, passing, counts)

    def _stepped(self, problem: Problem, t0: float, t1: float, y0: np.ndarray,
                 t_out: np.ndarray, options: SolverOptions, max_steps: int) -> Segment:
        """The stretch one internal step at a time: the counts are read off each step, a
        failure or a non-finite solution is seen at the step that makes it."""
        trace = _Trace()
        counts = {"nfev": 0, "njev": 0, "nlu": None, "steps": 0, "rejected": 0}
        events = problem.events
        try:
            # every event stops the solver's own loop; this loop decides which are terminal
            solver, yp0 = self._build(problem, t0, t1, y0, options, max_steps, trace.note,
                                      counts, [True] * len(events))
            start = solver.init_step(t0, y0) if yp0 is None else solver.init_step(t0, y0, yp0)
        except _FAILURES + (RuntimeError,) as error:
            return _finish([t0], [y0], t0, y0, -1, f"{self.method} failed to start at "
                           f"t = {t0:g}: {error}", None, [], counts, error)
        if not start.success:
            return _finish([t0], [y0], t0, y0, -1, f"{self.method} failed to start at "
                           f"t = {t0:g}: {start.message}", None, [], counts)
        first_y = np.asarray(start.y, dtype=float)  # IDA: consistent initial values
        times, values = [t0], [first_y.copy()]
        k = 0
        t_now, y_now = t0, first_y.copy()
        status, message, event, passing = 0, "reached the end", None, []
        cause = None
        stalled = 0
        seen_events = 0
        t_step = t0
        while True:
            if counts["steps"] >= max_steps:
                status, message = -1, (f"{self.method} stopped at t = {t_now:.6g}: "
                                       f"max_steps = {max_steps} steps taken before the "
                                       f"end time {t1:g}")
                break
            trace.start(t_now)
            try:
                with np.errstate(all="ignore"):
                    sol = solver.step(t1, method="onestep", tstop=t1)
            except _FAILURES as error:
                trace.recording = False
                status, message = _raised(self.method, t_now, error)
                cause = error
                break
            attempts = trace.attempts(self.method, 1)
            if not sol.success:
                status, message = -1, (f"{self.method} failed at t = {t_now:.6g}: "
                                       f"{sol.message}")
                break
            t_new, y_new = float(sol.t), np.asarray(sol.y, dtype=float)
            root = sol.status == 2
            counts["rejected"] += attempts - 1
            # One accepted internal step per return of a new step end: a root return lies
            # inside a step, and after an interpolated output the solver first hands back
            # the end of its last step again.
            if not root and t_new != t_step:
                counts["steps"] += 1
                t_step = t_new
                stalled = 0
            elif not root and np.array_equal(y_new, y_now):
                stalled += 1
                if stalled >= _STALL_STEPS:
                    t_now, y_now = t_new, y_new
                    status, message = -1, _stall(self.method, problem, t_new, y_new)
                    break
            if not np.all(np.isfinite(y_new)):
                t_now, y_now = t_new, y_new
                status, message = -2, f"the solution is not finite at t = {t_new:.6g}"
                break
            stop = False
            if root:
                fired = np.asarray(sol.i_events)[seen_events:]
                seen_events = len(np.asarray(sol.i_events))
                for row in fired:
                    for i in np.flatnonzero(row):
                        if events[i].terminal and not stop:
                            stop, event = True, int(i)
                        elif not events[i].terminal:
                            passing.append((int(i), t_new, y_new.copy()))
            limit = t_new
            while k < t_out.size and (t_out[k] <= limit if not stop else t_out[k] < limit):
                if t_out[k] == t_new:
                    sample = y_new.copy()
                else:
                    sample = np.asarray(solver.step(float(t_out[k]), method="normal",
                                                    tstop=None).y, dtype=float)
                times.append(float(t_out[k]))
                values.append(sample)
                k += 1
            t_now, y_now = t_new, y_new
            if stop:
                counts["steps"] += 1  # the step that holds the root was taken
                times.append(t_new)
                values.append(y_new.copy())
                status, message = 1, f"stopped by an event at t = {t_new:.6g}"
                break
            if t_new >= t1:
                break
        return _finish(times, values, t_now, y_now, status, message, event, passing, counts,
                       cause)

    def _ida(self, model, u, p, t0, t1, y0, note, counts, options, kwargs):
        """An IDA solver of ``F = [x' - f; r] = 0`` and its start rates."""
        ida = optional_import("sksundae.ida", "dae", "method 'IDA'")
        n, m = model.n_states, model.n_algebraic

        def resfn(t, y, yp, res):
            counts["nfev"] += 1
            note(t)
            y = np.asarray(y)
            res[:n] = np.asarray(yp[:n]) - model.rhs(t, y, u(t), p)
            res[n:] = model.residuals(t, y, u(t), p)

        positions, diagonal, sparsity = _ida_pattern(model)
        signs = np.where(model.jac_pattern[0] < n, -1.0, 1.0)  # F = [x' - f; r]

        def jacfn(t, y, yp, res, cj, JJ):
            counts["njev"] += 1
            values = np.zeros((n + m) ** 2 if sparsity is None else sparsity.nnz)
            values[positions] = signs * model.jac_values(t, np.asarray(y), u(t), p)
            values[diagonal] += cj
            if sparsity is None:
                JJ[:, :] = values.reshape(n + m, n + m, order="F")
            else:
                JJ[:] = values

        if sparsity is not None:
            kwargs = kwargs | {"linsolver": "sparse", "sparsity": sparsity}
        if options.first_step is not None:
            kwargs = kwargs | {"first_step": min(options.first_step, t1 - t0)}
        yp0 = np.concatenate([model.rhs(t0, y0, u(t0), p), _algebraic_rates(
            model, t0, (t1 - t0) * 1e-7, y0, u, p)])
        with warnings.catch_warnings():  # sksundae notes that its difference Jacobian over
            warnings.simplefilter("ignore", UserWarning)  # the sparsity yields to jacfn
            if m:
                kwargs = kwargs | {"algebraic_idx": list(range(n, n + m)),
                                   "calc_initcond": "yp0", "calc_init_dt": (t1 - t0) * 1e-3}
            solver = ida.IDA(resfn, jacfn=jacfn, **kwargs)
        return solver, yp0


def _ida_pattern(model):
    """Where IDA's Jacobian ``dF/dy + cj dF/dy'`` of ``F = [x' - f; r]`` takes the entries
    of the model's Jacobian and the ``cj`` of the states' diagonal: positions in its
    column-major dense array (small models) or in the column-major nonzeros of its sparsity
    pattern (returned too, for the sparse solver; None when dense)."""
    from scipy.sparse import csc_matrix

    size, n = model.n_states + model.n_algebraic, model.n_states
    rows, cols = model.jac_pattern
    keys = cols.astype(np.int64) * size + rows
    diagonal = np.arange(n, dtype=np.int64) * (size + 1)
    if not model.sparse:
        return keys, diagonal, None
    union = np.union1d(keys, diagonal)  # sorted: by column, then by row
    sparsity = csc_matrix((np.ones(len(union)), (union % size, union // size)),
                          shape=(size, size))
    sparsity.sort_indices()
    return np.searchsorted(union, keys), np.searchsorted(union, diagonal), sparsity


def _algebraic_rates(model, t0: float, dt: float, y0: np.ndarray, u, p) -> np.ndarray:
    """dz/dt at the start, by a difference: z solved at the start (from the guess in `y0`)
    and a small step `dt` along the state equations. IDA starts its first step from these;
    zeros, while the inputs or the motion already move the algebraic variables, fail its
    error test at tight tolerances. Zeros when Newton fails (IDA corrects the start)."""
    n, m = model.n_states, model.n_algebraic
    if not m:
        return np.zeros(0)
    try:
        start = np.array(y0, dtype=float)
        start[n:] = model.solve_algebraic(t0, start, u(t0), p)
        ahead = start.copy()
        ahead[:n] += dt * model.rhs(t0, start, u(t0), p)
        return (model.solve_algebraic(t0 + dt, ahead, u(t0 + dt), p) - start[n:]) / dt
    except (SimulationError, ConvergenceError):
        return np.zeros(m)
