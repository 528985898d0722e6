"""Events and switches on the CasADi route.

CasADi's integrators return the solution on a time grid and have no event location we can
rely on (their event support is experimental and reports no event times), so a run with
events (`bondsim.Event`) or with piecewise functions in its equations is integrated in
stretches here, each in one CasADi call without Python in the solver's loop:

1. a stretch (from the start or an input's jump to the next jump or the end; after a
   restart, twice as far as the last gap between restarts, doubling while it holds no
   event) is integrated onto its output times, refined to at least
   `bondsim.config.EVENT_SAMPLES` detection points over the run, and every event function
   (the users' conditions, then the switches of piecewise functions, as the Python route
   lists them) and its time derivative along the motion are evaluated at all of them in
   one call;
2. the detection intervals are scanned in time order: an interval in which a function
   crosses zero in its direction (scipy's rule), or in which a cubic through the function's
   values and rates at both ends dips across zero (a crossing and return within the
   interval; the function's value at the dip's extremum decides), holds an event. Its time
   is found by Newton's method on the function along the solution from the start of the
   interval, started at the cubic's root: each value is one short integration by an
   integrator in scaled time built once per model (`CasadiModel.span_solver`), composed
   with the event functions into one CasADi call; then moved past the crossing by a few
   units in the last place, as the Python route does;
3. an event that neither stops the run nor resets a state is recorded and the scan goes on
   over the same samples (the solution is the same on both sides); an event that resets
   states or stops the run, and a switch, end the stretch there: the run stops (terminal)
   or restarts there with the reset applied, so that the solver never steps across a jump.

A condition or a reset given as a Python callable is evaluated in numpy on the samples (its
rate is not known: no cubic check, and Brent's method locates its crossings). A model with
algebraic variables is integrated by IDAS, and an event function's rate there includes the
algebraic variables' rates (from the residuals' derivatives). A pair of crossings that the
cubic misses is not seen (the Python route checks at every solver step). Runs that fail here
(the solver, the event limit, a switch crossed again and again as in a sliding mode) go to
the Python route, which says what happened.
"""

from __future__ import annotations

import hashlib
import math
import threading
import time
import weakref
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import sympy

from .. import config
from ..core.errors import ModelError
from ..core.system import System
from .casadi_route import CasadiModel, Unsupported, short_of_jump
from .events import Event, EventRecord, _expression
from .options import SolverOptions
from .response import SolverStats
from .result import SimResult
from .values import RunValues

__all__ = ["EventFunctions", "run_with_events"]

_EPS = 4 * np.finfo(float).eps
_WINDOW = 32  # detection points of a stretch after a restart, at least


def _is_callable(value: Any) -> bool:
    return callable(value) and not isinstance(value, sympy.Basic)


class EventFunctions:
    """The event functions and resets of a run, as CasADi functions of ``(t, x, z, p)``
    (Python callables evaluated in numpy).

    Parameters
    ----------
    model : CasadiModel
    system : System
    events : sequence of Event

    Attributes
    ----------
    specs : list of Event
        The user's events; the switches follow them as event functions.
    directions : ndarray
        The direction of each function (0 for the switches).
    count : int
        How many functions.

    Raises
    ------
    Unsupported
        For an expression without a CasADi counterpart.
    ModelError
        For a condition or reset that uses names the model lacks.

    Examples
    --------
    >>> x = sympy.Symbol("x")
    >>> system = System([x], [-1.0 + 0 * x])
    >>> functions = EventFunctions(CasadiModel(system, []), system, [Event("x - 0.5")])
    >>> functions.values(np.array([0.0, 1.0]), np.array([[1.0], [0.25]]), []).ravel().tolist()
    [0.5, -0.25]
    """

    def __init__(self, model: CasadiModel, system: System, events: Sequence[Event]):
        self.model, self.specs = model, list(events)
        self.n, self.m = model.n_states, model.n_algebraic
        exprs, self.resets = [], []
        self.columns: list[int] = []  # the function's column of each expression
        self.callables: list[tuple[int, Any]] = []  # (column, condition(t, y))
        index = {s.name: i for i, s in enumerate(system.states)}
        for k, event in enumerate(self.specs):
            if _is_callable(event.condition):
                self.callables.append((k, event.condition))
            else:
                self.columns.append(k)
                exprs.append(_expression(system, event.condition, f"event {event.label!r}"))
            if event.reset is None:
                self.resets.append(None)
            elif callable(event.reset):
                self.resets.append(("callable", event.reset))
            else:
                targets, values = [], []
                for name, value in event.reset.items():
                    key = name.name if isinstance(name, sympy.Symbol) else name
                    if key not in index:
                        raise ModelError(f"event {event.label!r} resets unknown state "
                                         f"{key!r}")
                    targets.append(index[key])
                    values.append(_expression(system, value, f"reset of {key}"))
                self.resets.append(("expression", targets,
                                    model.function(values, "bondsim_reset")))
        self.switches = list(model.switches)
        first = len(self.specs)
        self.columns += list(range(first, first + len(self.switches)))
        self.count = first + len(self.switches)
        self.directions = np.array([e.direction for e in self.specs] + [0] * len(self.switches))
        every = exprs + self.switches
        if not every:
            self.function = None
        elif not exprs and model.switching is not None:
            self.function = model.switching
        else:
            self.function = _with_rates(model, every)
        self._local = threading.local()  # the mapped functions and their buffers

    def values(self, t: np.ndarray, y: np.ndarray, p: Sequence[float]) -> np.ndarray:
        """The event functions at each time (one row per time; `y` the states, then the
        algebraic variables, one row per time).

        Parameters
        ----------
        t : ndarray
        y : ndarray
        p : sequence of float

        Returns
        -------
        ndarray

        Examples
        --------
        >>> x = sympy.Symbol("x")
        >>> system = System([x], [-1.0 + 0 * x])
        >>> functions = EventFunctions(CasadiModel(system, []), system, [Event("2*x")])
        >>> functions.values(np.array([0.0]), np.array([[1.5]]), []).tolist()
        [[3.0]]
        """
        return self.values_and_rates(t, y, p)[0]

    def values_and_rates(self, t: np.ndarray, y: np.ndarray,
                         p: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """The event functions and their time derivatives along the motion at each time
        (NaN for the rate of a callable condition).

        Parameters
        ----------
        t : ndarray
        y : ndarray
        p : sequence of float

        Returns
        -------
        ndarray

        Examples
        --------
        >>> x = sympy.Symbol("x")
        >>> system = System([x], [-1.0 + 0 * x])
        >>> functions = EventFunctions(CasadiModel(system, []), system, [Event("2*x")])
        >>> values, rates = functions.values_and_rates(np.array([0.0]), np.array([[1.5]]), [])
        >>> values.tolist(), rates.tolist()  # d(2x)/dt = 2 * (-1)
        ([[3.0]], [[-2.0]])
        """
        count = t.size
        values = np.empty((count, self.count))
        rates = np.full((count, self.count), np.nan)
        if self.function is not None:
            size = 1 << max(count - 1, 0).bit_length()  # maps of a few sizes, padded
            maps = self._local.__dict__.setdefault("maps", {})
            call = maps.get(size)
            if call is None:
                call = maps[size] = _Mapped(self.function, size, self.n, self.m,
                                            len(p), 2 * len(self.columns))
            both = call(t, y, p)[:count]
            k = len(self.columns)
            values[:, self.columns], rates[:, self.columns] = both[:, :k], both[:, k:]
        for column, condition in self.callables:
            values[:, column] = [float(condition(s, row)) for s, row in zip(t, y)]
        return values, rates

    def reset(self, i: int, t: float, y: np.ndarray, p: Sequence[float]) -> np.ndarray:
        """The states (then the algebraic variables) after event `i` at ``(t, y)``
        (unchanged without a reset).

        Parameters
        ----------
        i : int
        t : float
        y : ndarray
        p : sequence of float

        Returns
        -------
        ndarray

        Examples
        --------
        >>> x, v = sympy.symbols("x v")
        >>> system = System([x, v], [v, -9.81 + 0 * x])
        >>> bounce = Event("x", direction=-1, reset={"v": "-0.5*v"})
        >>> functions = EventFunctions(CasadiModel(system, []), system, [bounce])
        >>> functions.reset(0, 0.45, np.array([0.0, -4.0]), []).tolist()
        [0.0, 2.0]
        """
        new = np.array(y, dtype=float)
        reset = self.resets[i] if i < len(self.resets) else None
        if reset is None:
            return new
        if reset[0] == "callable":
            changed = np.asarray(reset[1](t, np.array(y, dtype=float)), dtype=float).reshape(-1)
            if changed.size < self.n:
                raise ModelError(f"the reset of event {self.specs[i].label!r} returned "
                                 f"{changed.size} values for {self.n} states")
            new[:self.n] = changed[:self.n]
            return new
        _, targets, fn = reset
        y = np.asarray(y, dtype=float)
        new[targets] = np.asarray(fn(t, y[:self.n], y[self.n:], np.asarray(p, dtype=float)),
                                  dtype=float).reshape(-1)
        return new

    def grid(self, times: np.ndarray, edges: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """The detection points of a run (its output times, at least
        `bondsim.config.EVENT_SAMPLES` intervals and the inputs' jumps `edges`) and which of
        them are output times; kept for a run met again.

        Parameters
        ----------
        times : ndarray
        edges : sequence of float

        Returns
        -------
        grid : ndarray
        output : ndarray of bool

        Examples
        --------
        >>> x = sympy.Symbol("x")
        >>> system = System([x], [-x])
        >>> functions = EventFunctions(CasadiModel(system, []), system, [Event("x - 0.5")])
        >>> grid, output = functions.grid(np.array([0.0, 1.0]), [0.3001, 1.0])
        >>> grid.size, int(output.sum())  # 500 intervals and the jump at 0.3001
        (502, 2)
        """
        key = (times.size, hashlib.sha1(times.tobytes()).digest(), tuple(edges),
               config.EVENT_SAMPLES)
        grids = self._local.__dict__.setdefault("grids", {})
        found = grids.get(key)
        if found is None:
            detect = np.linspace(float(times[0]), float(times[-1]), config.EVENT_SAMPLES + 1)
            grid = np.union1d(np.union1d(times, detect), np.asarray(edges, dtype=float))
            if len(grids) >= 16:
                grids.pop(next(iter(grids)))
            found = grids[key] = (grid, np.isin(grid, times))
        return found

    def probe(self, options: SolverOptions, stiff: bool) -> _Probe:
        """The state at a time from a start, and the event functions and rates there, in one
        CasADi call (the span integrator composed with the functions).

        Parameters
        ----------
        options : SolverOptions
        stiff : bool

        Returns
        -------
        callable
            ``probe(t0, y0, t1, p) -> (y, values, rates)``.

        Examples
        --------
        >>> x = sympy.Symbol("x")
        >>> system = System([x], [-x])
        >>> functions = EventFunctions(CasadiModel(system, []), system, [Event("x - 0.5")])
        >>> y, values, rates = functions.probe(SolverOptions(), False)(0.0, [1.0], 1.0, [])
        >>> round(float(values[0]), 6), round(float(rates[0]), 6)  # e^-1 - 0.5, -e^-1
        (-0.132121, -0.367879)
        """
        probes = self._local.__dict__.setdefault("probes", {})
        key = (options.rtol, options.atol, options.max_step, options.first_step,
               options.max_steps, stiff)
        found = probes.get(key)
        if found is None:
            found = probes[key] = _Probe(self, options, stiff)
        return found


class _Mapped:
    """A function of ``(t, x, z, p)`` mapped over `size` times (p shared), called through
    CasADi's numeric buffers: the arrays are read and written in place."""

    def __init__(self, function: Any, size: int, n: int, m: int, n_params: int, rows: int):
        mapped = function.map("bondsim_events_map", "serial", size, [3], [])
        self.t, self.x = np.zeros(size), np.zeros((size, n))
        self.z, self.p = np.zeros((size, m)), np.zeros(n_params)
        self.out = np.zeros((size, rows))
        self.buffer, self.evaluate = mapped.buffer()
        for i, array in enumerate((self.t, self.x, self.z, self.p)):
            self.buffer.set_arg(i, memoryview(array))
        self.buffer.set_res(0, memoryview(self.out))
        self.n, self.function = n, mapped

    def __call__(self, t: np.ndarray, y: np.ndarray, p: Sequence[float]) -> np.ndarray:
        count, n = t.size, self.n
        self.t[:count], self.t[count:] = t, t[-1]
        self.x[:count], self.x[count:] = y[:, :n], y[-1, :n]
        if self.z.shape[1]:
            self.z[:count], self.z[count:] = y[:, n:], y[-1, n:]
        self.p[:] = p
        self.evaluate()
        return self.out


class _Probe:
    """``(t0, y0, t1, p) -> (y, values, rates)``: the span integrator, then the event
    functions, in one call through CasADi's buffers."""

    def __init__(self, functions: EventFunctions, options: SolverOptions, stiff: bool):
        model = functions.model
        ca = model.ca
        n, m = functions.n, functions.m
        self.functions, self.n, self.m = functions, n, m
        solver = model.span_solver(options, stiff)
        x0, z0 = ca.MX.sym("x0", n), ca.MX.sym("z0", m)
        q, p = ca.MX.sym("q", model.n_hoisted + 2), ca.MX.sym("p", model.n_params)
        found = solver(x0=x0, z0=z0, p=q) if m else solver(x0=x0, p=q)
        xf, zf = found["xf"], (found["zf"] if m else ca.MX(0, 1))
        rows = 2 * len(functions.columns)
        if functions.function is not None:
            t1 = q[model.n_hoisted] + q[model.n_hoisted + 1]
            both = functions.function(t1, xf, zf, p)
        else:
            both = ca.MX(0, 1)
        self.model = model
        fn = ca.Function("bondsim_probe", [x0, z0, q, p], [xf, zf, both])
        self.x0, self.z0 = np.zeros(n), np.zeros(m)
        self.q, self.p = np.zeros(model.n_hoisted + 2), np.zeros(model.n_params)
        self.xf, self.zf, self.both = np.zeros(n), np.zeros(m), np.zeros(rows)
        self.buffer, self.evaluate = fn.buffer()
        for i, array in enumerate((self.x0, self.z0, self.q, self.p)):
            self.buffer.set_arg(i, memoryview(array))
        for i, array in enumerate((self.xf, self.zf, self.both)):
            self.buffer.set_res(i, memoryview(array))
        self.fn = fn

    def __call__(self, t0: float, y0: Any, t1: float, p: Sequence[float]):
        functions, n = self.functions, self.n
        y0 = np.asarray(y0, dtype=float)
        self.x0[:] = y0[:n]
        self.z0[:] = y0[n:]
        self.q[:] = self.model.span_parameters(p, t0, t1)
        self.p[:] = p
        self.evaluate()
        if self.buffer.ret():
            raise RuntimeError(f"CasADi's {'IDAS' if self.m else 'CVODES'} failed")
        y = np.concatenate([self.xf, self.zf])
        values = np.empty(functions.count)
        rates = np.full(functions.count, np.nan)
        k = len(functions.columns)
        values[functions.columns], rates[functions.columns] = self.both[:k], self.both[k:]
        for column, condition in functions.callables:
            values[column] = float(condition(t1, y))
        return y, values, rates


def _with_rates(model: CasadiModel, exprs: Sequence[Any]) -> Any:
    """`exprs` and their time derivatives along the motion as one CasADi function of
    ``(t, x, z, p)``; with algebraic variables, their rates from the residuals' derivatives
    (``r_z z' = -(r_t + r_x x')``)."""
    if not model.n_algebraic:
        return model.function(exprs, "bondsim_events", rates=True)
    ca = model.ca
    plain = model.function(exprs, "bondsim_events")
    t, x, z, p = model._symbols
    g = plain(t, x, z, p)
    ode, alg = model.dae.call([t, x, z, model.hoist.call([p])[0], ca.SX(0, 1)])[:2]
    z_rate = -ca.solve(ca.jacobian(alg, z), ca.jacobian(alg, t) + ca.jtimes(alg, x, ode))
    rate = ca.jacobian(g, t) + ca.jtimes(g, x, ode) + ca.jtimes(g, z, z_rate)
    return ca.Function("bondsim_events", [t, x, z, p], [ca.vertcat(g, rate)])


# The event functions of a model and a list of events (the same Event objects), kept for a
# run met again: building the CasADi functions costs milliseconds.
_FUNCTIONS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _event_functions(model: CasadiModel, system: System,
                     events: Sequence[Event]) -> EventFunctions:
    kept = _FUNCTIONS.setdefault(model, {})
    # an Event is frozen, but the mapping of its reset is the user's (it may change)
    key = tuple((id(e), tuple((str(k), str(v)) for k, v in e.reset.items())
                 if isinstance(e.reset, Mapping) else None) for e in events)
    found = kept.get(key)
    if found is not None and all(a is b for a, b in zip(found.specs, events)):
        return found
    functions = EventFunctions(model, system, events)
    if len(kept) >= 16:
        kept.pop(next(iter(kept)))
    kept[key] = functions
    return functions


def run_with_events(system: System, model: CasadiModel, times: np.ndarray, values: RunValues,
                    options: SolverOptions, choice: Any,
                    events: Sequence[Event] | None) -> SimResult | str:
    """The run on the CasADi route with its events and switches located; the reason for the
    Python route instead when the route does not cover it or the run fails.

    Parameters
    ----------
    system : System
    model : CasadiModel
    times : ndarray
        The output times.
    values : RunValues
    options : SolverOptions
    choice : bondsim.simulate.choice.Choice
    events : sequence of Event or None

    Returns
    -------
    SimResult or str

    Examples
    --------
    >>> x, v = sympy.symbols("x v")
    >>> ball = System([x, v], [v, -9.81 + 0 * x])
    >>> res = ball.simulate(1, x0={"x": 1.0}, events=[Event("x", direction=-1, terminal=True)])
    >>> round(float(res.t[-1]), 6), res.stats["route"]  # sqrt(2/9.81)
    (0.451524, 'casadi')
    """
    if isinstance(events, Event):
        events = [events]
    events = list(events or ())
    for event in events:
        if not isinstance(event, Event):
            raise TypeError(f"events must be bondsim Event objects, got {event!r}")
    try:
        functions = _event_functions(model, system, events)
    except Unsupported as why:
        return str(why)
    try:
        return _Run(system, model, times, values, options, choice, functions).result()
    except RuntimeError as error:
        lines = [line for line in str(error).strip().splitlines() if line.strip()]
        solver = "IDAS" if model.n_algebraic else "CVODES"
        return f"CasADi's {solver} failed ({lines[-1].strip() if lines else 'no message'})"
    except _Fallback as why:
        return str(why)


class _Fallback(Exception):
    """The run leaves the CasADi route (the message says why)."""


class _Interval:
    """One detection interval being scanned: its start (moved to each passing event found
    in it) and its end, with the states, function values and rates at both."""

    __slots__ = ("t_a", "y_a", "g_a", "r_a", "t_b", "y_b", "g_b", "r_b")

    def __init__(self, t_a, y_a, g_a, r_a, t_b, y_b, g_b, r_b):
        self.t_a, self.y_a, self.g_a, self.r_a = t_a, y_a, g_a, r_a
        self.t_b, self.y_b, self.g_b, self.r_b = t_b, y_b, g_b, r_b


class _Run:
    def __init__(self, system, model, times, values, options, choice, functions):
        self.system, self.model, self.times = system, model, times
        self.values, self.options, self.choice = values, options, choice
        self.functions = functions
        self.p = list(values.params)
        t0, t1 = float(times[0]), float(times[-1])
        self.edges = [b for b in values.breakpoints if t0 < b < t1] + [t1]
        self.grid, self.output = functions.grid(times, self.edges)
        self.counts = {"nfev": 0, "njev": 0, "nlu": 0, "steps": 0, "rejected": 0}
        self.span = t1 - t0
        self.probe = functions.probe(options, choice.stiff)
        self.restarted = False  # whether a stretch has ended at an event

    def result(self) -> SimResult:
        start = time.perf_counter()
        functions = self.functions
        n, specs = self.model.n_states, functions.specs
        t_now = float(self.times[0])
        y_now = np.concatenate([self.values.x0, self.values.z0]).astype(float)
        y_now = self._consistent(t_now, y_now)
        out_t, out_y = [np.array([t_now])], [y_now[None, :].copy()]
        log: list[EventRecord] = []
        status, message = 0, "reached the end"
        g_now, r_now = (a[0] for a in functions.values_and_rates(
            np.array([t_now]), y_now[None, :], self.p))
        on_grid = True
        first = 1  # the grid index of the first point after t_now
        occurrences, rapid, last_switch = 0, 0, None
        t_end = float(self.times[-1])
        window, since = None, 0  # detection points a stretch takes after a restart
        while t_now < t_end and status == 0:
            edge = next(e for e in self.edges if e > t_now)
            last = int(np.searchsorted(self.grid, edge)) + 1
            stop = edge
            if window is not None and first + window < last:
                last = first + window
                stop = float(self.grid[last - 1])
            grid = self.grid[first:last]
            with np.errstate(all="ignore"):
                ends = short_of_jump(grid, t_now, edge, t_end) if stop == edge else grid
                samples = self._stretch(t_now, ends, y_now, on_grid)
            if self.counts["steps"] > self.options.max_steps:
                raise _Fallback(f"the run needs more than max_steps = "
                                f"{self.options.max_steps} steps")
            if g_now is None:  # after a reset: its values in the same call
                g, r = functions.values_and_rates(np.concatenate([[t_now], grid]),
                                                  np.vstack([y_now[None, :], samples]),
                                                  self.p)
                g_now, r_now, g, r = g[0], r[0], g[1:], r[1:]
            else:
                g, r = functions.values_and_rates(grid, samples, self.p)
            found = self._scan(t_now, y_now, g_now, r_now, grid, samples, g, r, log)
            occurrences += found[0]
            if occurrences > config.MAX_EVENTS:
                raise _Fallback(f"more than {config.MAX_EVENTS} events and switches")
            if found[1] is None:
                self._keep(first, last, samples, out_t, out_y)
                t_now, y_now, g_now, r_now = float(stop), samples[-1], g[-1], r[-1]
                first, on_grid = last, True
                window = None if window is None else 2 * window
                continue
            k, t_star, i, y_star, g_star, r_star = found[1]
            self._keep(first, first + k, samples[:k], out_t, out_y)
            occurrences += 1
            if occurrences > config.MAX_EVENTS:
                raise _Fallback(f"more than {config.MAX_EVENTS} events and switches")
            if i >= len(specs):  # a switch: restart on its new branch
                gap = np.inf if last_switch is None else t_star - last_switch
                rapid = rapid + 1 if gap <= config.CHATTER_GAP * max(
                    self.span, abs(t_star)) else 0
                last_switch = t_star
                if rapid >= config.CHATTER_SWITCHES:
                    switch = functions.switches[i - len(specs)]
                    raise _Fallback(f"the switch {switch} is crossed again and again "
                                    f"near t = {t_star:.6g}; the Python route checks "
                                    "for a sliding mode")
                at = int(np.searchsorted(self.grid, t_star))
                if at < self.grid.size and self.grid[at] == t_star and self.output[at]:
                    out_t.append(np.array([t_star]))
                    out_y.append(y_star[None, :].copy())
            else:
                spec = specs[i]
                log.append(EventRecord(spec, t_star, y_star[:n].copy()))
                out_t.append(np.array([t_star]))
                out_y.append(y_star[None, :].copy())
                if spec.terminal:
                    status = 1
                    message = f"stopped by event {spec.label!r} at t = {t_star:g}"
                else:
                    y_star = self._consistent(
                        t_star, functions.reset(i, t_star, y_star, self.p))
                    g_star = r_star = None
            t_now, y_now, g_now, r_now = t_star, y_star, g_star, r_star
            first = int(np.searchsorted(self.grid, t_now, side="right"))
            on_grid = bool(self.grid[first - 1] == t_now)
            # the next stretch goes twice as far as the last gap between restarts
            # (twice as far each time it holds no event), not to the next jump: what lies
            # after the next restart is integrated again from there
            # (a window that ends without an event restarts the solver there, which costs
            # steps and, at tight tolerances, some accuracy: windows are generous)
            window, since = max(_WINDOW, 2 * (first - since)), first
        return self._result(out_t, out_y, log, status, message, time.perf_counter() - start)

    def _consistent(self, t: float, y: np.ndarray) -> np.ndarray:
        """`y` with its algebraic variables solved from the residuals at `t` (IDAS's
        consistent initial values over a vanishing span); `y` itself without them."""
        if not self.model.n_algebraic:
            return y
        tiny = self.span * 1e-12
        solved = self.model.state_at(t, y, t + tiny, self.p, self.options, True)
        return np.concatenate([y[:self.model.n_states], solved[self.model.n_states:]])

    def _stretch(self, t_now: float, grid: np.ndarray, y_now: np.ndarray,
                 on_grid: bool) -> np.ndarray:
        """The states at `grid` from ``(t_now, y_now)``. After an event (a start between
        grid points) the step to the first point is taken by the integrator in scaled time,
        and the rest from that point, by an integrator that a repeated run finds again in
        the model's cache (building one costs milliseconds). Until a stretch ends at an
        event, the run is the run without events, compiled to C when met again (as
        `bondsim.simulate.casadi_route` does); after, on CasADi's virtual machine (compiling
        each restart's new grid would cost more than it saves)."""
        from .casadi_route import without_compilation

        if not self.restarted:  # the run so far is the run without events: as it is
            return self._integrate(t_now, grid, y_now, on_grid)
        with without_compilation():  # not after an event: each restart's grid is new
            return self._integrate(t_now, grid, y_now, on_grid)

    def _integrate(self, t_now, grid, y_now, on_grid) -> np.ndarray:
        model, options, stiff = self.model, self.options, self.choice.stiff
        if on_grid:
            samples, spent = model.integrate(t_now, grid, y_now, self.p, options, stiff)
        else:
            first = self.probe(t_now, y_now, float(grid[0]), self.p)[0]
            if grid.size == 1:
                return first[None, :]
            rest, spent = model.integrate(float(grid[0]), grid[1:], first, self.p, options,
                                          stiff)
            samples = np.vstack([first[None, :], rest])
        for key in self.counts:
            self.counts[key] += spent[key]
        return samples

    def _scan(self, t_now, y_now, g_now, r_now, grid, samples, g, r, log):
        """Scan a stretch's detection intervals for events in time order. Passing events
        (no reset, not terminal) are recorded in `log` and the scan goes on; returns
        ``(passing events found, None)``, or ``(passing, (k, t, i, y, values, rates))`` for
        the first event that ends the stretch, in the interval ending at ``grid[k]``."""
        functions = self.functions
        before = np.vstack([g_now[None, :], g[:-1]])
        rate_before = np.vstack([r_now[None, :], r[:-1]])
        guard = g_now == 0
        if guard.any():  # a function zero at the start counts from where it goes
            before[0] = np.where(guard, g[0], before[0])
        starts = np.concatenate([[t_now], grid[:-1]])
        mask = _crossing(before, g, functions.directions[None, :])
        dips, _ = _dips(before, g, rate_before * (grid - starts)[:, None],
                        r * (grid - starts)[:, None])
        passing = 0
        n = self.model.n_states
        for k in np.flatnonzero(mask.any(axis=1) | dips.any(axis=1)):
            y_a = y_now if k == 0 else samples[k - 1]
            span = _Interval(float(starts[k]), y_a, before[k], rate_before[k],
                             float(grid[k]), samples[k], g[k], r[k])
            while span.t_a < span.t_b:
                brackets = self._brackets(span)
                if not brackets:
                    break
                # every crossing of the interval, in time order: the passing events up to
                # the first event that ends the stretch are all recorded (functions that
                # cross at the same instant are all events of the run, scipy's rule)
                found = sorted((self._locate(span, *bracket) for bracket in brackets),
                               key=lambda located: (located[0], located[1]))
                ending = next((f for f in found if self._ends(f[1])), None)
                kept = [f for f in found if not self._ends(f[1])
                        and (ending is None or f[0] <= ending[0])]
                for t_star, i, y_star, _, _ in kept:
                    log.append(EventRecord(functions.specs[i], t_star, y_star[:n].copy()))
                passing += len(kept)
                if passing > config.MAX_EVENTS:
                    raise _Fallback(f"more than {config.MAX_EVENTS} events and switches")
                if ending is not None:
                    t_star, i, y_star, g_star, r_star = ending
                    return passing, (int(k), t_star, i, y_star, g_star, r_star)
                at_end = [f[1] for f in kept if f[0] >= span.t_b]
                if at_end and k + 1 < len(grid):
                    # found on the sample itself (zero there): the next interval starts
                    # from that zero, which counts from where the function goes
                    before[k + 1, at_end] = g[k + 1, at_end]
                t_star, i, y_star, g_star, r_star = kept[-1]
                g_star = np.where(g_star == 0, span.g_b, g_star)
                span = _Interval(t_star, y_star, g_star, r_star, span.t_b, span.y_b,
                                 span.g_b, span.r_b)
        return passing, None

    def _ends(self, i: int) -> bool:
        """Whether function `i`'s crossing ends the stretch (a switch, a terminal event, an
        event that resets states)."""
        functions = self.functions
        return i >= len(functions.specs) or functions.specs[i].terminal \
            or functions.resets[i] is not None

    def _brackets(self, span: _Interval) -> list:
        """Each function's crossing in the interval in its direction, as ``(i, lo, hi,
        value at lo, value at hi)``: a change of sign between the ends, or a cubic through
        the values and rates at both ends that dips across zero between them (a function
        that crosses and comes back), checked by the function's value at the cubic's
        extremum."""
        functions = self.functions
        g_a, g_b = span.g_a[None, :], span.g_b[None, :]
        mask = _crossing(g_a, g_b, functions.directions[None, :])[0]
        width = span.t_b - span.t_a
        dips, where = _dips(g_a, g_b, span.r_a[None, :] * width, span.r_b[None, :] * width)
        dips = dips[0] & ~mask
        brackets = [(int(i), span.t_a, span.t_b, float(span.g_a[i]), float(span.g_b[i]))
                    for i in np.flatnonzero(mask)]
        for i in np.flatnonzero(dips):
            t_mid = span.t_a + float(where[0, i]) * width
            _, g_mid_all, _ = self.probe(span.t_a, span.y_a, t_mid, self.p)
            g_mid, g_a = float(g_mid_all[i]), float(span.g_a[i])
            if g_mid * g_a >= 0:
                continue  # the cubic was wrong: no crossing
            first = 1 if g_a < 0 else -1  # the first crossing's direction
            if functions.directions[i] in (0, first):
                brackets.append((int(i), span.t_a, t_mid, g_a, g_mid))
            else:
                brackets.append((int(i), t_mid, span.t_b, g_mid, float(span.g_b[i])))
        return brackets

    def _locate(self, span: _Interval, i: int, lo: float, hi: float, g_lo: float,
                g_hi: float):
        """``(time, i, states, values, rates)`` at the crossing of function `i` in
        ``(lo, hi]`` (the solution integrated from the interval's start), just past it:
        Newton's method on the function along the solution (its rate is known), started at
        the root of the cubic through the interval's ends and kept inside the shrinking
        bracket; Brent's method on what is left of the bracket should Newton not settle,
        and for a callable condition (whose rate is not known)."""
        from .solvers import _past

        seen: dict = {}

        def at(s: float):
            found = seen.get(s)
            if found is None:
                found = seen[s] = self.probe(span.t_a, span.y_a, s, self.p)
            return found

        def along(s: float) -> float:
            return float(at(s)[1][i])

        def done(s: float):
            y, values, rates = at(s)
            return s, i, y, values, rates

        a, b = g_lo, g_hi
        if a == 0:
            return done(lo) if lo != span.t_a else (lo, i, span.y_a, span.g_a, span.r_a)
        if b == 0 or a * b > 0:
            return done(hi)
        low, high, g_low = lo, hi, a
        rate_a, rate_b = float(span.r_a[i]), float(span.r_b[i])
        root = None
        if np.isfinite(rate_a) and np.isfinite(rate_b):
            s = _cubic_root(span, i, lo, hi, a, b)
            bend = _cubic_bend(span, i, s)
            # how close a time counts as the crossing: far below what the solver's
            # tolerance makes of the solution over the interval, and never below the last
            # place (the event is then at most this late)
            close = max(_EPS * max(abs(lo), abs(hi), 1.0),
                        1e-3 * self.options.rtol * (span.t_b - span.t_a))
            for _ in range(8):
                y, values, rates = at(s)
                g, rate = float(values[i]), float(rates[i])
                if g == 0:
                    root = s
                    break
                if g * g_low > 0:
                    low, g_low = s, g
                else:
                    high = s
                step = -g / rate if rate != 0 and np.isfinite(rate) else np.nan
                tiny = _EPS * max(abs(s), 1.0)
                if abs(step) <= tiny or (abs(step) <= 0.25 * close and g * a < 0):
                    if g * a < 0:  # already just past the crossing
                        return done(s)
                    root = s + step
                    break
                new = s + step
                if low < new < high and abs(bend / rate) * step * step <= 0.25 * close:
                    # Newton's next error (the cubic's curvature times the step squared)
                    # is below `close`: the root is `new`; a point just past it is checked
                    # (and gives the states there)
                    past = min(new + max(0.5 * close, _EPS * max(abs(new), abs(hi))), hi)
                    if along(past) * a < 0:
                        return done(past)
                    bend = np.inf  # the check failed: plain Newton steps from here on
                    s = past
                    continue
                s = new if low < new < high else 0.5 * (low + high)
        if root is None:
            if high == hi and along(hi) * g_low > 0:
                # the end's sample (from the stretch's run) and the solution from the
                # interval's start disagree on the sign there: the crossing is at the end
                return done(hi)
            from scipy.optimize import brentq  # imported when needed: it takes a while

            root = brentq(along, low, high, xtol=_EPS, rtol=_EPS)
        return done(float(_past(along, a, min(max(root, lo), hi), hi)))

    def _keep(self, first: int, last: int, samples, out_t, out_y) -> None:
        """The samples at output times (the detection points are left out)."""
        keep = self.output[first:last]
        out_t.append(self.grid[first:last][keep])
        out_y.append(np.asarray(samples, dtype=float)[keep])

    def _result(self, out_t, out_y, log, status, message, wall) -> SimResult:
        model, system = self.model, self.system
        n = model.n_states
        t = np.concatenate(out_t)
        y = np.vstack(out_y)
        if not np.all(np.isfinite(y)):
            raise _Fallback("the solution is not finite")
        inputs = np.empty((len(self.values.signals), t.size))
        for row, signal in zip(inputs, self.values.signals):
            row[:] = signal(t)
        outputs = model.outputs_at(t, y, self.p)
        if not np.all(np.isfinite(inputs)) or not np.all(np.isfinite(outputs)):
            raise _Fallback("an input or an output is not finite")
        c = self.counts
        stats = SolverStats(self.choice.method, c["nfev"], c["njev"], c["nlu"], c["steps"],
                            c["rejected"], len(log), wall, route="casadi",
                            reason=f"{self.choice.reason}; events located between "
                                   f"{model.reason}'s runs")
        return SimResult(t=t, x=y[:, :n].T, u=inputs, y=outputs.T, z=y[:, n:].T,
                         system=system, params=self.p, status=status, message=message,
                         stats=stats, events=log)


def _crossing(before: np.ndarray, after: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Where a function changes sign in its direction between two samples (scipy's rule;
    a function zero at both is not crossing)."""
    up = (before <= 0) & (after >= 0)
    down = (before >= 0) & (after <= 0)
    mask = (up & (direction > 0)) | (down & (direction < 0)) | ((up | down) & (direction == 0))
    return mask & ~((before == 0) & (after == 0))


def _cubic_root(span: _Interval, i: int, lo: float, hi: float, g_lo: float,
                g_hi: float) -> float:
    """The zero in ``(lo, hi)`` of the cubic Hermite interpolant of function `i` through
    the interval's ends (values and rates), by safeguarded Newton's method on the cubic;
    the secant's zero when the cubic does not settle."""
    width = span.t_b - span.t_a
    g0, g1 = float(span.g_a[i]), float(span.g_b[i])
    m0, m1 = float(span.r_a[i]) * width, float(span.r_b[i]) * width
    secant = lo + (hi - lo) * g_lo / (g_lo - g_hi)
    if width <= 0:
        return secant

    def cubic(s: float) -> tuple[float, float]:
        s2, s3 = s * s, s * s * s
        value = ((2 * s3 - 3 * s2 + 1) * g0 + (s3 - 2 * s2 + s) * m0
                 + (-2 * s3 + 3 * s2) * g1 + (s3 - s2) * m1)
        slope = ((6 * s2 - 6 * s) * g0 + (3 * s2 - 4 * s + 1) * m0
                 + (-6 * s2 + 6 * s) * g1 + (3 * s2 - 2 * s) * m1)
        return value, slope

    low, high = (lo - span.t_a) / width, (hi - span.t_a) / width
    v_low = cubic(low)[0]
    if not np.isfinite(v_low) or v_low * cubic(high)[0] > 0:
        return secant
    s = (secant - span.t_a) / width
    for _ in range(16):
        value, slope = cubic(s)
        if value == 0:
            break
        if value * v_low > 0:
            low, v_low = s, value
        else:
            high = s
        new = s - value / slope if slope != 0 else np.nan
        if not low < new < high:
            new = 0.5 * (low + high)
        if abs(new - s) <= 1e-13:
            s = new
            break
        s = new
    guess = span.t_a + s * width
    return guess if lo < guess < hi else secant


def _cubic_bend(span: _Interval, i: int, t: float) -> float:
    """Half the second time derivative at `t` of the cubic Hermite interpolant of function
    `i` through the interval's ends (Newton's error after a step h is about
    ``bend / rate * h**2``); infinite when the interval has no width."""
    width = span.t_b - span.t_a
    if width <= 0:
        return np.inf
    s = (t - span.t_a) / width
    g0, g1 = float(span.g_a[i]), float(span.g_b[i])
    m0, m1 = float(span.r_a[i]) * width, float(span.r_b[i]) * width
    second = (12 * s - 6) * (g0 - g1) + (6 * s - 4) * m0 + (6 * s - 2) * m1
    return 0.5 * second / (width * width)


def _dips(g0: np.ndarray, g1: np.ndarray, m0: np.ndarray, m1: np.ndarray):
    """Where the cubic Hermite interpolant through values `g0`, `g1` and scaled slopes
    `m0`, `m1` on [0, 1] takes the sign opposite to both ends (which have the same sign),
    and the position of its extremum there (`_dip` on each candidate)."""
    found = np.zeros(g0.shape, dtype=bool)
    where = np.full(g0.shape, 0.5)
    with np.errstate(all="ignore"):
        # a dip across zero moves toward zero at the start or comes back from it at the
        # end, and comes closer to zero than the linear interpolant by at most a quarter
        # of the larger difference between an end's slope and the secant's
        secant = g1 - g0
        reach = 0.25 * np.maximum(np.abs(m0 - secant), np.abs(m1 - secant))
        same = (g0 * g1 > 0) & ((g0 * m0 < 0) | (g1 * m1 > 0))
        same &= np.minimum(np.abs(g0), np.abs(g1)) <= reach
    for index in zip(*np.nonzero(same)):
        hit, at = _dip(float(g0[index]), float(g1[index]), float(m0[index]),
                       float(m1[index]))
        found[index], where[index] = hit, at
    return found, where


def _dip(g0: float, g1: float, m0: float, m1: float) -> tuple[bool, float]:
    """`_dips` for one function on one interval."""
    if not (g0 * g1 > 0 and (g0 * m0 < 0 or g1 * m1 > 0)):
        return False, 0.5
    a = 6 * g0 + 3 * m0 - 6 * g1 + 3 * m1  # p'(s) = a s^2 + b s + c
    b = -6 * g0 - 4 * m0 + 6 * g1 - 2 * m1
    c = m0
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
        return False, 0.5
    if abs(a) > 1e-12 * (abs(b) + abs(c)):
        discriminant = b * b - 4 * a * c
        if discriminant < 0:
            return False, 0.5
        root = math.sqrt(discriminant)
        candidates = ((-b + root) / (2 * a), (-b - root) / (2 * a))
    elif b != 0:
        candidates = (-c / b,)
    else:
        return False, 0.5
    for s in candidates:
        if 0 < s < 1:
            value = ((2 * s**3 - 3 * s**2 + 1) * g0 + (s**3 - 2 * s**2 + s) * m0
                     + (-2 * s**3 + 3 * s**2) * g1 + (s**3 - s**2) * m1)
            if value * g0 < 0:
                return True, s
    return False, 0.5
