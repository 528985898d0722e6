"""Events: zero crossings of a condition, optionally stopping the run or resetting states."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import sympy

from ..core.errors import ModelError
from ..core.expressions import as_expression, parse_expression
from ..core.system import System

__all__ = ["Event", "EventRecord", "compile_events", "accumulation"]


@dataclass(frozen=True)
class Event:
    """A zero crossing of `condition` during a simulation.

    Parameters
    ----------
    condition : str, sympy.Expr or callable
        An expression of states, inputs, parameters and ``t`` (text is parsed safely), or a
        callable ``condition(t, x)`` of time and the state vector.
    direction : {0, 1, -1}
        Detect only rising (+1) or falling (-1) crossings, or both (0).
    terminal : bool
        Stop the simulation at the event.
    reset : mapping or callable, optional
        New state values at the event: state name -> expression of the values just before
        (e.g. ``{"p_m": "-0.8*p_m"}``), or a callable ``reset(t, x) -> new x``.
    name : str, optional
        For the result's event list.

    Examples
    --------
    >>> bounce = Event("q_h", direction=-1, reset={"p_m": "-0.9*p_m"}, name="impact")
    >>> bounce.direction
    -1
    """

    condition: str | sympy.Expr | Callable
    direction: int = 0
    terminal: bool = False
    reset: Mapping[str, Any] | Callable | None = None
    name: str | None = None

    def __post_init__(self):
        if self.direction not in (-1, 0, 1):
            raise ModelError(f"event direction must be -1, 0 or 1, got {self.direction!r}")

    @property
    def label(self) -> str:
        """The name, or the condition's text."""
        return self.name or str(self.condition)


class EventRecord(tuple):
    """One occurrence of an event in a run: unpacks as ``(name, time, state)``.

    Parameters
    ----------
    event : Event
        The event that occurred (``record.event``): runs identify events by object.
    t : float
        When.
    x : numpy.ndarray
        The state just before.

    Examples
    --------
    >>> import numpy as np
    >>> impact = Event("q_h", direction=-1, name="impact")
    >>> record = EventRecord(impact, 0.45, np.array([0.0]))
    >>> name, t, x = record
    >>> name, t, record.event is impact
    ('impact', 0.45, True)
    """

    event: Event

    def __new__(cls, event: Event, t: float, x: Any) -> EventRecord:
        record = super().__new__(cls, (event.label, float(t), x))
        record.event = event
        return record

    def __getnewargs__(self) -> tuple:
        return (self.event, self[1], self[2])

    @property
    def t(self) -> float:
        """The time of the occurrence."""
        return self[1]

    @property
    def x(self) -> Any:
        """The state just before it."""
        return self[2]


def _expression(system: System, value: Any, what: str) -> sympy.Expr:
    """An expression of the system's symbols from text, a sympy expression or a number;
    dependent states are replaced by what they depend on."""
    names = {s.name: s for s in [*system.states, *system.algebraic, *system.inputs,
                                 *system.params, *system.dependent, system.time]}
    if isinstance(value, str):
        expr = parse_expression(value, names)
    else:
        expr = as_expression(value)
        unknown = sorted(s.name for s in expr.free_symbols if s.name not in names)
        if unknown:
            raise ModelError(f"{what} uses {', '.join(unknown)}, which the model does not "
                             "have")
    return expr.xreplace(system.dependent)


def compile_events(events, system: System, compiled) -> list[tuple[Event, Callable, Callable]]:
    """Each event's condition and reset as functions of the run's vectors.

    Parameters
    ----------
    events : sequence of Event or None
    system : System
    compiled : CompiledSystem

    Returns
    -------
    list of (Event, callable, callable or None)
        The event, ``condition(t, x, u, p)`` and ``reset(t, x, u, p)``.

    Raises
    ------
    TypeError
        For an object that is not an `Event`.
    ModelError
        For a condition or reset that uses names the model lacks.

    Examples
    --------
    >>> import numpy as np
    >>> from bondsim.simulate.compiled import compile_system
    >>> x = sympy.Symbol("x")
    >>> system = System([x], [-x])
    >>> [(event, condition, reset)] = compile_events([Event("x - 1")], system,
    ...                                              compile_system(system))
    >>> condition(0.0, np.array([3.0]), [], [])
    2.0
    """
    out = []
    if isinstance(events, Event):
        events = [events]
    for event in events or ():
        if not isinstance(event, Event):
            raise TypeError(f"events must be bondsim Event objects, got {event!r}")
        if callable(event.condition) and not isinstance(event.condition, sympy.Basic):
            user = event.condition

            def condition(t, x, u, p, user=user):
                return float(user(t, x))
        else:
            expr = _expression(system, event.condition, f"event {event.label!r}")
            fn = compiled.function([expr])

            def condition(t, x, u, p, fn=fn):
                return fn(t, x.tolist(), u, p)[0]

        reset = None
        if callable(event.reset):
            user_reset = event.reset

            def reset(t, x, u, p, user_reset=user_reset):
                return user_reset(t, x)
        elif event.reset is not None:
            index = {s.name: i for i, s in enumerate(system.states)}
            targets, exprs = [], []
            for name, value in event.reset.items():
                key = name.name if isinstance(name, sympy.Symbol) else name
                if key not in index:
                    raise ModelError(f"event {event.label!r} resets unknown state {key!r}")
                targets.append(index[key])
                exprs.append(_expression(system, value, f"reset of {key}"))
            fn = compiled.function(exprs)

            def reset(t, x, u, p, fn=fn, targets=targets):
                new = x.copy()
                new[targets] = fn(t, x.tolist(), u, p)
                return new

        out.append((event, condition, reset))
    return out


def accumulation(records: list, t_end: float) -> tuple[float, str] | None:
    """Where a run went past an accumulation of events (Zeno behaviour), or None.

    An event whose occurrences come closer and closer (a ball bouncing with restitution
    ``e``: each spacing ``e`` times the one before) occurs infinitely often before a limit
    ``t*``; a solver loses such occurrences once their spacing falls below its resolution,
    and a run that goes on past ``t*`` is wrong after it (the ball falls through the floor).
    Looked for when the last `config.ZENO_OCCURRENCES` occurrences of one event have each
    spacing at most 0.95 of the one before: with ``r`` the largest such ratio, ``t*`` is at
    most ``t_last + d_last r / (1 - r)``.

    Parameters
    ----------
    records : list of EventRecord
        The run's event occurrences, in time order.
    t_end : float
        The end of the run.

    Returns
    -------
    (float, str) or None
        The last trustworthy time (the last occurrence) and the message.

    Examples
    --------
    >>> import numpy as np
    >>> bounce = Event("h", direction=-1, name="impact")
    >>> times = np.cumsum(0.8 ** np.arange(30))  # the limit is 5
    >>> records = [EventRecord(bounce, t, np.zeros(2)) for t in times]
    >>> accumulation(records, 5.0) is None, bool(accumulation(records, 10.0)[0] == times[-1])
    (True, True)
    """
    from .. import config

    by_event: dict[int, list] = {}
    for record in records:
        by_event.setdefault(id(getattr(record, "event", record[0])), []).append(record)
    for found in by_event.values():
        if len(found) < config.ZENO_OCCURRENCES:
            continue
        times = [record.t for record in found[-config.ZENO_OCCURRENCES:]]
        gaps = [b - a for a, b in zip(times, times[1:])]
        if min(gaps) <= 0:
            continue
        r = max(b / a for a, b in zip(gaps, gaps[1:]))
        if r > 0.95:
            continue
        limit = times[-1] + gaps[-1] * r / (1 - r)
        if t_end <= limit + 10 * gaps[-1]:
            continue
        label = found[-1][0]
        return times[-1], (
            f"event {label!r} accumulates at t = {limit:.6g} (Zeno behaviour: {len(found)} "
            f"occurrences, each spacing at most {r:.3g} of the one before) and the run cannot "
            "go past it; the result ends at its last occurrence: make the event terminal "
            "there, or switch to a resting mode (a HybridSystem)")
    return None
