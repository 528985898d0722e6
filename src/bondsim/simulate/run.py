"""`simulate`: integrate a System with scipy's solvers or SUNDIALS (CVODE, IDA)."""

from __future__ import annotations

import math
import time
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from .. import config
from ..core.errors import ConvergenceError, ModelError, SimulationError
from ..core.expressions import as_expression
from ..core.structure import state_pivots
from ..core.system import System
from .choice import _rerun, _run_key, simulate_auto
from .compiled import CompiledSystem, NewtonODE, compile_system
from .delays import has_delays, simulate_delayed
from .events import EventRecord, accumulation, compile_events
from .options import AUTO, METHODS, SolverOptions
from .response import SolverStats, time_grid
from .result import SimResult
from .solvers import Problem, integrator
from .values import RunValues

__all__ = ["simulate", "solver_options", "METHODS"]

_KEYWORDS = ("method", "rtol", "atol", "max_step", "first_step", "max_steps")
_DEFAULT_OPTIONS = SolverOptions()


def solver_options(options: SolverOptions | Mapping[str, Any] | None = None,
                   **keywords: Any) -> SolverOptions:
    """One `SolverOptions` from ``options=`` or from loose keywords (``rtol=1e-8``).

    Parameters
    ----------
    options : SolverOptions or mapping, optional
    **keywords
        ``method``, ``rtol``, ``atol``, ``max_step``, ``first_step``, ``max_steps``; None
        values are ignored.

    Returns
    -------
    SolverOptions

    Raises
    ------
    TypeError
        When both `options` and keywords are given, or `options` is of the wrong type.
    ModelError
        For an unknown keyword or a bad value.

    Examples
    --------
    >>> solver_options(rtol=1e-8).rtol
    1e-08
    >>> solver_options(SolverOptions(method="BDF")).method
    'BDF'
    >>> solver_options(SolverOptions(), rtol=1e-8)
    Traceback (most recent call last):
    ...
    TypeError: give the solver settings either as options= or as keywords, not both \
(got options= and rtol=)
    """
    if options is None and all(v is None for v in keywords.values()):
        return _DEFAULT_OPTIONS  # frozen, and its defaults are fixed when the class is made
    given = {k: v for k, v in keywords.items() if v is not None}
    unknown = sorted(set(given) - set(_KEYWORDS))
    if unknown:
        raise ModelError(f"unknown solver option(s) {', '.join(unknown)}; known: "
                         f"{', '.join(_KEYWORDS)}")
    if options is None:
        return SolverOptions(**given)
    if given:
        raise TypeError("give the solver settings either as options= or as keywords, not "
                        f"both (got options= and {'=, '.join(sorted(given))}=)")
    if isinstance(options, SolverOptions):
        return options
    if isinstance(options, Mapping):
        return SolverOptions.from_mapping(dict(options), "options")
    raise TypeError(f"options must be a SolverOptions, got {type(options).__name__}")


def simulate(
    system: System,
    t: Any,
    x0: Mapping[Any, Any] | Sequence[float] | None = None,
    inputs: Mapping[Any, Any] | Sequence[Any] | None = None,
    params: Mapping[Any, Any] | None = None,
    method: str | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    max_step: float | None = None,
    events: Sequence[Any] | None = None,
    z0: Mapping[Any, Any] | Sequence[float] | None = None,
    backend: str = "python",
    *,
    options: SolverOptions | Mapping[str, Any] | None = None,
    first_step: float | None = None,
    max_steps: int | None = None,
    partial: bool = False,
) -> SimResult:
    """Integrate `system` over time.

    Parameters
    ----------
    system : System
    t : float or array_like
        A number ``T``: the interval [0, T] on `bondsim.config.GRID_POINTS` evenly spaced
        output times; an array: those output times (at least two, increasing). A run with
        events also holds each event's instant (the state just before its reset; the
        asked times are ``np.isin(res.t, t)``).
    x0 : mapping or sequence, optional
        Initial states by name, symbol or position; missing ones are zero.
    inputs : mapping or sequence, optional
        Input name -> number, callable ``u(t)``, signal (`bondsim.signals`) or signal text
        such as ``"step(1, t0=1)"``; missing inputs are zero. The run restarts at each
        jump of a signal; a sample at a jump's instant is on the new piece (the input's
        value there, and the algebraic variables and outputs consistent with it).
    params : mapping, optional
        Parameter values, overriding the defaults.
    method, rtol, atol, max_step, first_step, max_steps : optional
        Solver settings, merged into a `SolverOptions` (giving them and `options` is an
        error). ``method`` is ``"auto"`` (the default; None means the same): the route and
        the method are chosen from the model's size, stiffness and structure, CasADi's
        CVODES or IDAS with no Python in the loop where the model allows it (the ``[fast]``
        extra), see `bondsim.simulate.choice`; ``res.stats["route"]`` and
        ``res.stats["reason"]`` report the choice. Or one of ``RK45``, ``RK23``,
        ``DOP853``, ``Radau``, ``BDF``, ``LSODA`` (scipy), ``CVODE`` or ``IDA``
        (SUNDIALS, the ``[dae]`` extra) on the Python route. With any method but IDA, the
        algebraic variables are solved from the residuals by Newton's method at every
        evaluation (the model must be index 1, as `reduce` leaves it).
    events : list of `bondsim.Event`, optional
        Zero crossings that stop the run or reset states.
    z0 : mapping or sequence, optional
        Initial guess of the algebraic variables (IDA makes them consistent; Newton starts
        from it).
    backend : {"python"}
        The code back end of the Python route: generated Python code (the numba back end was
        removed, see ``benchmarks/README.md``).
    options : SolverOptions, optional
        All solver settings in one value.
    partial : bool
        On a solver failure, return what was integrated with ``success`` False instead of
        raising.

    Returns
    -------
    SimResult

    Raises
    ------
    ModelError
        For unknown names, missing or non-finite parameter values, a method the model
        cannot use, or a result too large to hold (the message gives the figure).
    SimulationError
        When the solver fails, exhausts `max_steps`, or the solution becomes NaN or infinite;
        the message names the time reached and the reason.
    TypeError
        For arguments of the wrong type, or `options` together with solver keywords.

    Examples
    --------
    >>> import sympy
    >>> x, k = sympy.symbols("x k")
    >>> res = simulate(System([x], [-k * x]), 1, x0={"x": 1}, params={"k": 2})
    >>> round(float(res["x"][-1]), 4), res.t.size  # exp(-2) on the default grid
    (0.1353, 1001)
    >>> res = simulate(System([x], [x**2]), 2, x0={"x": 1}, partial=True)
    >>> res.success, bool(res.t[-1] < 1.0)
    (False, True)
    """
    if not isinstance(system, System):
        raise TypeError(f"simulate needs a System, got {type(system).__name__}")
    nothing_set = options is None and method is None and rtol is None and atol is None and \
        max_step is None and first_step is None and max_steps is None
    if nothing_set:  # the common run; met before with these arguments, it is prepared
        res = _rerun(system, _run_key(t, x0, inputs, params, events, z0, backend,
                                      _DEFAULT_OPTIONS), t)
        if res is not None:
            return res
    if has_delays(system):  # delay(expr, T) terms: the method of steps, in simulate/delays.py
        return simulate_delayed(system, t, x0=x0, inputs=inputs, params=params, events=events,
                                method=method, rtol=rtol, atol=atol, max_step=max_step,
                                z0=z0, backend=backend, options=options,
                                first_step=first_step, max_steps=max_steps, partial=partial)
    if nothing_set:
        opts = _DEFAULT_OPTIONS
    else:
        opts = solver_options(options, method=method, rtol=rtol, atol=atol, max_step=max_step,
                              first_step=first_step, max_steps=max_steps)
    if opts.method == AUTO:
        res = simulate_auto(system, t, x0, inputs, params, events, z0, backend, opts, partial)
        return _past_accumulation(res, partial) if events else res
    compiled = compile_system(system, backend)
    width = (compiled.n_states + compiled.n_algebraic + compiled.n_inputs
             + len(system.outputs))
    times = time_grid(t, variables=width)
    if times.size < 2:
        raise ModelError("simulate needs an end time or at least two output times")
    values = RunValues.resolve(system, params=params, x0=x0, inputs=inputs, z0=z0,
                               compiled=compiled)
    res = _integrate(system, compiled, times, values, opts, events, partial)
    res = replace(res, stats=replace(res.stats, route="python",
                                     reason=f"method {opts.method!r} was asked for"))
    return _past_accumulation(res, partial) if events else res


def _past_accumulation(res: SimResult, partial: bool) -> SimResult:
    """`res`, or its part up to an accumulation of events that the run went past (a
    `SimulationError` unless `partial`): see `events.accumulation`."""
    found = accumulation(res.events, float(res.t[-1])) if res.success else None
    if found is None:
        return res
    last, message = found
    if not partial:
        raise SimulationError(message)
    keep = int(np.searchsorted(res.t, last, side="right"))
    return replace(res, t=res.t[:keep], x=res.x[:, :keep], u=res.u[:, :keep],
                   y=res.y[:, :keep], z=res.z[:, :keep], status=-1, message=message)


def _consistent_start(compiled: CompiledSystem, t0: float, y: np.ndarray, u, p) -> np.ndarray:
    """`y` with its algebraic part solved by Newton's method at `t0` (IDA's own initial
    correction gives up on strongly nonlinear loops that Newton solves from the same guess);
    `y` unchanged when Newton does not converge, for IDA to try."""
    try:
        z = compiled.solve_algebraic(t0, y, u(t0), p)
    except (ConvergenceError, SimulationError):
        return y
    return np.concatenate([y[: compiled.n_states], z])


def _short_of_jump(asked: np.ndarray, t_now: float, edge: float,
                   t_end: float) -> tuple[float, np.ndarray]:
    """Where a stretch from `t_now` to an input's breakpoint `edge` ends, and its output
    times: 1e-12 of the time short of the jump (`casadi_route.short_of_jump`, the CasADi
    route's rule), so that no step's corrector, error estimate or last stage evaluates the
    input's next piece; the output at `edge` itself is then the state there (continuous, it
    moves by 1e-12 of the time at most). `edge` itself at the run's end."""
    from .casadi_route import short_of_jump

    ends = asked.size and asked[-1] == edge
    grid = short_of_jump(asked if ends else np.append(asked, edge), t_now, edge, t_end)
    return float(grid[-1]), (grid if ends else grid[:-1])


def _check_signals(system: System, values: RunValues, t0: float, t1: float) -> None:
    """Refuse input signals whose sampling would need unbounded work over the run."""
    from . import signals as signal_module

    check = getattr(signal_module, "check_span", None)
    if check is None:
        return
    limits = (t0, t1, config.MAX_SIGNAL_TERMS, config.MAX_SIGNAL_SAMPLES,
              config.MAX_SIGNAL_BREAKPOINTS, config.SIGNAL_POINTS_PER_PERIOD)
    for symbol, signal in zip(system.inputs, values.signals):
        try:  # a signal found fine over this span before is fine again (signals are values)
            key = (signal, *limits)
            if key in _SPANS_CHECKED:
                continue
        except (TypeError, ValueError):  # a signal holding something unhashable: checked every time
            key = None
        check(signal, t0, t1, symbol.name)
        if key is not None:
            if len(_SPANS_CHECKED) >= 64:
                _SPANS_CHECKED.pop(next(iter(_SPANS_CHECKED)))
            _SPANS_CHECKED[key] = True


_SPANS_CHECKED: dict = {}  # (signal, t0, t1, limits...) -> True, for the inputs checked


def _integrate(system: System, compiled: CompiledSystem, times: np.ndarray,
               values: RunValues, opts: SolverOptions, events: Any,
               partial: bool) -> SimResult:
    """The run proper, from resolved values: stretches between input breakpoints, restarted
    after every event that resets states."""
    _check_signals(system, values, float(times[0]), float(times[-1]))
    u, p = values.u, list(values.params)
    compiled_events = compile_events(events, system, compiled)
    model, y_now = compiled, np.concatenate([values.x0, values.z0])
    if system.is_dae and opts.method != "IDA":  # ODE methods: Newton on the residuals
        model, y_now = NewtonODE(compiled, values.z0), values.x0.copy()
        compiled_events = [(spec, *_along_residuals(model, condition, reset))
                           for spec, condition, reset in compiled_events]
    elif system.is_dae:  # IDA: start from the residuals' root, not only from the guess
        y_now = _consistent_start(compiled, float(times[0]), y_now, u, p)
    user = _event_functions(compiled_events, u, p)
    internal = _internal_events(system, compiled, model, u, p)
    problem = Problem(model, u, p, tuple(user + internal))
    solver = integrator(opts.method)
    n = compiled.n_states
    span = float(times[-1] - times[0])
    if internal:
        _check_start_pivots(internal, float(times[0]), y_now, partial)
    switching = _Chatter(span)

    start = time.perf_counter()
    counts = {"nfev": 0, "njev": 0, "nlu": 0, "steps": 0, "rejected": 0}
    edges = [b for b in values.breakpoints if times[0] < b < times[-1]] + [times[-1]]
    t_now = float(times[0])
    out_t: list = []
    out_y: list = []
    log: list[EventRecord] = []
    status, message = 0, "reached the end"
    failed = None
    t_end = float(times[-1])
    for edge in edges:
        while status == 0 and t_now < edge:
            segment = times[(times > t_now) & (times <= edge)]
            stop, asked = _short_of_jump(segment, t_now, float(edge), t_end)
            budget = opts.max_steps - counts["steps"]
            seg = solver.integrate(problem, t_now, stop, y_now, asked, opts, budget)
            for key in counts:
                value = getattr(seg, key)
                counts[key] = None if value is None or counts[key] is None else \
                    counts[key] + value
            first = 0 if not out_t else 1  # each stretch repeats its starting point
            reached = seg.status == 0 and seg.event is None and seg.t_end == stop
            out_t.extend(seg.t[first:] if stop == edge or not reached else
                         np.where(seg.t[first:] == stop, float(edge), seg.t[first:]))
            out_y.extend(seg.y[first:])
            log.extend(EventRecord(compiled_events[i][0], te, ye[:n]) for i, te, ye
                       in seg.passing)
            t_now, y_now = seg.t_end, np.array(seg.y_end, dtype=float)
            if reached and stop < edge:  # the jump's instant: the next piece starts there
                t_now = float(edge)
                if model is compiled and system.is_dae:  # IDA: z on the new piece
                    y_now = _consistent_start(compiled, t_now, y_now, u, p)
                    if out_t[-1] == t_now:
                        out_y[-1] = y_now.copy()
            if seg.status < 0:
                status, message = -1, _failure(seg, compiled, model, u, p)
                failed = seg
                break
            if seg.event is None:
                continue
            if seg.event >= len(user):  # a vanishing pivot, or a jump of the equations
                kind = internal[seg.event - len(user)]
                if kind.pivot is not None:
                    status, message = -1, _pivot_message(kind.pivot, t_now)
                else:
                    _drop_switch_sample(out_t, out_y, seg, times)
                    status, message = switching.crossed(kind, t_now, y_now, model, u, p)
                if status and not partial:
                    raise SimulationError(message)
                continue
            spec, _, reset = compiled_events[seg.event]
            log.append(EventRecord(spec, t_now, y_now[:n].copy()))
            if spec.terminal:
                status, message = 1, f"stopped by event {spec.label!r} at t = {t_now:g}"
            elif len(log) >= config.MAX_EVENTS:  # a truncated run is not a success
                status, message = -1, (f"stopped at t = {t_now:g} after {config.MAX_EVENTS} "
                                       "events (bondsim.config.MAX_EVENTS; is an event "
                                       "chattering?)")
                if not partial:
                    raise SimulationError(message)
            else:
                y_now[:n] = reset(t_now, y_now, u(t_now), p)[:n]
        if status:
            break
    wall = time.perf_counter() - start
    turn = None
    if model is not compiled:
        model.guess = values.z0.copy()
        out_y = _full_samples(model, out_t, out_y, u, p)
    if internal:
        turn = _pivot_turn(internal, out_t, out_y)
        if turn is not None:  # the samples after it are on a wrong branch
            keep = int(np.searchsorted(out_t, turn[1], side="right"))
            out_t, out_y = out_t[:keep], out_y[:keep]
            status, message = -1, _pivot_message(turn[0].pivot, turn[1])
            if failed is None and not partial:
                raise SimulationError(message)
        elif failed is not None:
            message = _failure_at_pivot(internal, out_t, out_y, failed, message)
    if failed is not None:
        if (isinstance(failed.cause, ConvergenceError) and failed.t_end == times[0]
                and not counts["steps"] and turn is None):
            raise failed.cause  # Newton fails on the initial values: z0 is at fault
        if turn is not None:
            message = f"{message} (then {failed.message})"
        if not partial:
            raise SimulationError(message) from failed.cause
    stats = SolverStats(opts.method, counts["nfev"], counts["njev"], counts["nlu"],
                        counts["steps"], counts["rejected"], len(log), wall)
    res = _result(system, compiled, np.array(out_t, dtype=float),
                  np.array(out_y, dtype=float).reshape(len(out_t), -1), u, p, status,
                  message, stats, log)
    if res.success and not _finite(res):
        name, where = _first_nonfinite(res)
        message = f"{name} is not finite at t = {where:g}"
        k = int(np.searchsorted(res.t, where))
        reason = _diagnose(compiled, where, np.concatenate([res.x[:, k], res.z[:, k]]),
                           res.u[:, k], p)
        if reason:
            message += f": {reason}"
        if not partial:
            raise SimulationError(message)
        res = replace(res, status=-1, message=message)
    return res


def _finite(res: SimResult) -> bool:
    return all(np.all(np.isfinite(a)) for a in (res.x, res.u, res.y, res.z))


def _first_nonfinite(res: SimResult) -> tuple[str, float]:
    """The first signal (in time, then in order) that is NaN or infinite, and when."""
    names = list(res._rows())
    values = np.vstack([res.x, res.u, res.y, res.z])
    bad = ~np.isfinite(values)
    k = int(np.argmax(bad.any(axis=0)))
    return f"the {_kind(res, names[int(np.argmax(bad[:, k]))])}", float(res.t[k])


def _kind(res: SimResult, name: str) -> str:
    for kind, label in (("states", "state"), ("inputs", "input"), ("outputs", "output"),
                        ("algebraic", "algebraic variable")):
        if name in res._groups()[kind]:
            return f"{label} {name}"
    return name  # pragma: no cover


def _diagnose(compiled: CompiledSystem, t: float, y: np.ndarray, u_values, p) -> str | None:
    """The compiled code's account of a non-finite value (the expression and its zero
    divisor), where it offers one."""
    diagnose = getattr(compiled, "diagnose", None)
    if diagnose is None:
        return None
    try:
        return diagnose(t, np.asarray(y, dtype=float), list(u_values), p)
    except Exception:  # noqa: BLE001 - a diagnosis that fails must not hide the failure
        return None


def _failure(seg, compiled: CompiledSystem, model, u, p) -> str:
    """The message of a failed stretch, with the expression at fault for a non-finite
    solution when the compiled code can name it."""
    if seg.status != -2:
        return seg.message
    y = np.asarray(seg.y_end, dtype=float)
    if model is not compiled:
        y = np.concatenate([y[: compiled.n_states], model.guess])
    reason = _diagnose(compiled, seg.t_end, y, u(seg.t_end), p)
    if reason:
        return f"{seg.message}: {reason}"
    return f"{seg.message} (a state grows without bound or an expression divides by zero)"


def _along_residuals(model: NewtonODE, condition, reset):
    """An event's condition and reset for the states alone, the algebraic variables solved."""
    def along(t, x, u, p):
        return condition(t, model.full(t, x, u, p), u, p)

    if reset is None:
        return along, None

    def reset_states(t, x, u, p):
        return reset(t, model.full(t, x, u, p), u, p)[: model.n_states]

    return along, reset_states


def _result(system, compiled: CompiledSystem, t, y, u, p, status, message, stats, log):
    """The output times (and event instants) with inputs and outputs computed."""
    n = compiled.n_states
    inputs = np.array([u(tk) for tk in t], dtype=float).reshape(t.size, compiled.n_inputs)
    outputs = np.zeros((t.size, len(system.outputs)))
    if system.outputs:
        with np.errstate(all="ignore"):
            for k, tk in enumerate(t):
                try:
                    outputs[k] = compiled.outputs(tk, y[k], inputs[k], p)
                except (ZeroDivisionError, OverflowError, ValueError, SimulationError):
                    outputs[k] = np.nan  # reported, with its diagnosis, by the caller
    return SimResult(t=t, x=y[:, :n].T.copy(), u=inputs.T.copy(), y=outputs.T.copy(),
                     z=y[:, n:].T.copy(), system=system, params=p, status=status,
                     message=message, stats=stats, events=log)


class _Memo:
    """The values of several expressions at one point, computed once for all the event
    functions that read one of them (a solver asks each event at the same point in turn)."""

    def __init__(self, values):
        self.values = values
        self.key: tuple | None = None
        self.last: np.ndarray = np.zeros(0)

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        key = (t, np.asarray(y, dtype=float).tobytes())
        if key != self.key:
            self.last = np.asarray(self.values(t, y), dtype=float)
            self.key = key
        return self.last


class _InternalEvent:
    """An event the run adds of itself: a pivot of the state selection that must not
    vanish (terminal), or a switch of a piecewise function whose crossing restarts the
    solver (terminal for the solver, not for the run)."""

    terminal = True
    direction = 0

    def __init__(self, memo: _Memo, index: int, pivot=None, switch=None):
        self.memo, self.index, self.pivot, self.switch = memo, index, pivot, switch

    def __call__(self, t: float, y: np.ndarray) -> float:
        return float(self.memo(t, y)[self.index])


_PIVOTS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _pivots_of(system: System, compiled: CompiledSystem):
    """The pivots of the state selection and one compiled function of them, once per
    System (none: nothing is compiled, nothing checked)."""
    entry = _PIVOTS.setdefault(system, {})  # weakly keyed: nothing here holds the System
    if compiled.backend not in entry:
        # Pivots that hold an algebraic variable: Newton or IDA keeps that variable on its
        # branch, so past the pivot's zero the run goes on wrong. A pivot in the states alone
        # (cos(theta) of a cart pendulum) is a removable 0/0 that the solvers step across.
        algebraic = set(system.algebraic)
        pivots = tuple(pair for pair in (state_pivots(system) if system.dependent else ())
                       if as_expression(pair[1]).free_symbols & algebraic)
        fn = compiled.function([pivot for _, pivot in pivots], "_pivots") if pivots else None
        entry[compiled.backend] = (pivots, fn)
    return entry[compiled.backend]


def _internal_events(system: System, compiled: CompiledSystem, model, u, p) -> list:
    """Terminal events at each zero of a pivot, then at each switch of the equations."""
    if model is compiled:
        def full(t, y):
            return y
    else:
        def full(t, y):
            return model.full(t, y, u(t), p)

    events: list[_InternalEvent] = []
    pivots, fn = _pivots_of(system, compiled)
    if pivots:
        memo = _Memo(lambda t, y: fn(t, full(t, y), u(t), p))
        memo.values_full = lambda t, y: fn(t, y, u(t), p)
        events.extend(_InternalEvent(memo, i, pivot=pair) for i, pair in enumerate(pivots))
    switches = compiled.switches
    if switches:
        memo = _Memo(lambda t, y: compiled.switching(t, full(t, y), u(t), p))
        events.extend(_InternalEvent(memo, i, switch=expr) for i, expr in enumerate(switches))
    return events


def _pivot_message(pivot, t: float) -> str:
    dependent, divisor = pivot
    return (f"the state selection divides by {divisor} (to compute the dependent state "
            f"{dependent}), which vanished at t = {t:.6g}: the model is singular there; no "
            "state with a constant pivot exists for this constraint, so write it in "
            "coordinates that stay independent, or give another state priority "
            "(state_select)")


def _check_start_pivots(internal: list, t0: float, y0: np.ndarray, partial: bool) -> None:
    """A pivot that is zero at the start: the run cannot begin."""
    for event in internal:
        if event.pivot is not None and event(t0, y0) == 0:
            raise SimulationError(_pivot_message(event.pivot, t0))


class _Chatter:
    """Counts the restarts at switches, and tells a sliding mode (a switch crossed again
    and again at once, which exact switching cannot follow) from ordinary jumps."""

    def __init__(self, span: float):
        self.span = span
        self.total = 0
        self.rapid = 0
        self.last: float | None = None
        self.since: float = 0.0

    def crossed(self, event: _InternalEvent, t: float, y: np.ndarray, model, u,
                p) -> tuple[int, str]:
        """Status and message after a restart at `event`'s switch, at ``(t, y)`` just past
        it: a failure for a sliding mode or too many switches."""
        self.total += 1
        if self._slides(event, t, y, model, u, p):
            return -1, (f"the switch {event.switch} starts a sliding mode at t = {t:.6g}: on "
                        f"either side the motion drives {event.switch} back to zero, which "
                        "exact switching cannot follow; smooth the function (e.g. "
                        "tanh(x/eps) for sign(x)) or model the sliding (sticking) as a mode "
                        "of a HybridSystem")
        gap = math.inf if self.last is None else t - self.last
        if gap <= config.CHATTER_GAP * max(self.span, abs(t)):
            self.rapid += 1
        else:
            self.rapid, self.since = 0, t
        self.last = t
        if self.rapid >= config.CHATTER_SWITCHES:
            return -1, (f"the switch {event.switch} chatters at t = {t:.6g}: its sign changed "
                        f"{self.rapid + 1} times within {t - self.since:.3g} s, a sliding "
                        "mode that exact switching cannot follow; smooth the function (e.g. "
                        "tanh(x/eps) for sign(x)) or model the sliding as a mode of its own")
        if self.total >= config.MAX_EVENTS:
            return -1, (f"stopped at t = {t:.6g} after {config.MAX_EVENTS} switches of "
                        f"piecewise functions, the last of {event.switch} "
                        "(bondsim.config.MAX_EVENTS)")
        return 0, "reached the end"

    def _slides(self, event: _InternalEvent, t: float, y: np.ndarray, model, u, p) -> bool:
        """Whether the motion just past the switch turns straight back across it (Filippov's
        sliding condition): an Euler probe of `bondsim.config.CHATTER_GAP` times the span
        ends on the side the run came from."""
        try:
            before = event(t, y)
            rate = np.asarray(model.rhs(t, y, u(t), p), dtype=float)
            h = config.CHATTER_GAP * max(self.span, abs(t))
            probe = np.array(y, dtype=float)
            probe[: rate.size] += h * rate
            after = event(t + h, probe)
        except (ArithmeticError, ValueError, SimulationError, ConvergenceError):
            return False
        return before * after < 0


def _full_samples(model, out_t, out_y, u, p) -> list:
    """The samples of an ODE method on a DAE with the algebraic variables solved (NaN where
    Newton fails: the sample then is where a failed run stopped)."""
    model.guess = model.guess.copy()
    full = []
    for tk, yk in zip(out_t, out_y):
        try:
            full.append(model.full(tk, yk, u(tk), p))
        except (ConvergenceError, SimulationError):
            full.append(np.concatenate([yk, np.full(model.compiled.n_algebraic, np.nan)]))
    return full


def _pivot_table(internal, out_t, out_y) -> tuple[list, np.ndarray]:
    """The pivot events, and their values (one column each) at the samples of a run whose
    samples hold states and algebraic variables."""
    pivots = [event for event in internal if event.pivot is not None]
    if not pivots or not out_t:
        return pivots, np.zeros((0, len(pivots)))
    fn = pivots[0].memo.values_full
    table = np.array([fn(tk, yk) for tk, yk in zip(out_t, out_y)], dtype=float)
    return pivots, table.reshape(len(out_t), -1)


def _pivot_turn(internal, out_t, out_y):
    """The first sample where a pivot's magnitude turns in a V (its value at the turn below
    the mean of its rises to the neighbours, and within `bondsim.config.PIVOT_FAILURE_NEAR`
    of its largest value): an ODE method keeps the algebraic variables on their branch and
    turns back where the true motion crosses the pivot's zero. A smooth turn (a pendulum
    that only nears the horizontal) is U-shaped and passes. Returns (event, the time of the
    zero, extrapolated along the V) or None."""
    pivots, table = _pivot_table(internal, out_t, out_y)
    if table.shape[0] < 3:
        return None
    size = np.abs(table)
    with np.errstate(invalid="ignore"):
        scale = np.nanmax(np.where(np.isfinite(size), size, np.nan), axis=0)
        mid, before, after = size[1:-1], size[:-2], size[2:]
        rise = (before - mid) + (after - mid)
        turns = ((mid <= before) & (mid < after) & (2 * mid <= rise)
                 & (mid <= config.PIVOT_FAILURE_NEAR * scale))
    found = None
    for j, event in enumerate(pivots):
        hits = np.flatnonzero(turns[:, j])
        if not hits.size:
            continue
        k = int(hits[0]) + 1
        t = np.asarray(out_t, dtype=float)
        steep = max((size[k - 1, j] - size[k, j]) / (t[k] - t[k - 1]),
                    (size[k + 1, j] - size[k, j]) / (t[k + 1] - t[k]))
        side = -1.0 if size[k - 1, j] < size[k + 1, j] else 1.0
        when = float(t[k] + side * size[k, j] / steep) if steep > 0 else float(t[k])
        when = min(max(when, float(t[k - 1])), float(t[k + 1]))
        if found is None or when < found[1]:
            found = (event, when)
    return found


def _failure_at_pivot(internal, out_t, out_y, failed, message) -> str:
    """A failure where a pivot is near zero (within `bondsim.config.PIVOT_FAILURE_NEAR` of
    its largest value) is the pivot's: the model is singular there."""
    pivots, table = _pivot_table(internal, out_t, out_y)
    if table.shape[0] == 0:
        return message
    size = np.abs(table)
    scale = np.nanmax(np.where(np.isfinite(size), size, np.nan), axis=0)
    last = size[np.isfinite(size).all(axis=1)]
    if last.shape[0] == 0:
        return message
    for j, event in enumerate(pivots):
        if last[-1, j] <= config.PIVOT_FAILURE_NEAR * scale[j]:
            return f"{_pivot_message(event.pivot, failed.t_end)} ({message})"
    return message


def _drop_switch_sample(out_t: list, out_y: list, seg, times: np.ndarray) -> None:
    """A restart at a switch adds its time to the output only when it was asked for, and
    once."""
    if not out_t or out_t[-1] != seg.t_end:
        return
    k = int(np.searchsorted(times, seg.t_end))
    asked = k < times.size and times[k] == seg.t_end
    if not asked or (len(out_t) > 1 and out_t[-2] == seg.t_end):
        out_t.pop()
        out_y.pop()


def _event_functions(events, u, p):
    functions = []
    for spec, condition, reset in events:
        def g(t, x, condition=condition):
            return condition(t, x, u(t), p)

        g.direction = spec.direction
        g.terminal = spec.terminal or reset is not None
        functions.append(g)
    return functions
