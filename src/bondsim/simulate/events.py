"""Events: zero crossings of a condition, optionally stopping the run or resetting states."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import sympy

from ..core.errors import ModelError
from ..core.expressions import as_expression, parse_expression
from ..core.system import System

__all__ = ["Event", "EventRecord", "compile_events"]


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
