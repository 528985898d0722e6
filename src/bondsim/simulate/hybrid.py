"""Hybrid (variable-structure) models: modes, each a `System`, and guarded transitions.

A clutch that slips or sticks, a diode that conducts or blocks, a ball in flight or in contact:
each mode is a System of its own (the modes may differ in order), and a transition leaves a
mode when its guard expression crosses zero. The run is integrated mode by mode by the same
back end as `simulate` (each mode's values resolved once, one `SolverOptions` for all), with a
terminal event per guard, identified by the event object; the state is carried over (mapped)
at every switch, and the segments are joined into one `HybridResult` (a `TimeResponse`) with
the mode history.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import sympy

from ..core.errors import ModelError, SimulationError, optional_import
from ..core.expressions import as_expression, parse_expression
from ..core.symbols import resolve_values
from ..core.system import System
from .compiled import compile_system
from .events import Event
from .options import AUTO, SolverOptions
from .response import SolverStats, TimeResponse, time_grid
from .result import SimResult
from .run import _integrate, solver_options
from .values import RunValues

__all__ = ["HybridMode", "Transition", "HybridSystem", "HybridResult", "ModeSegment",
           "simulate_hybrid"]

_COMPARISON = re.compile(r"(<=|>=|<|>)")
_OPERATORS = {"<=": sympy.Le, ">=": sympy.Ge, "<": sympy.Lt, ">": sympy.Gt}


@dataclass(frozen=True)
class HybridMode:
    """A mode of a hybrid model: a `System`, and parameter values fixed in this mode.

    Parameters
    ----------
    name : str
    system : System
    params : mapping, optional
        Parameter name -> value in this mode (e.g. the sign of a friction torque), over the
        values the run is given.

    Examples
    --------
    >>> import bondsim as bs
    >>> slip = bs.EquationModel("J*der(w) = tau - s*mu*Fn", inputs=["tau"]).system()
    >>> HybridMode("slip+", slip, params={"s": 1}).params
    {'s': 1}
    """

    name: str
    system: System
    params: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ModelError(f"a mode name must be a non-empty string, got {self.name!r}")
        if not isinstance(self.system, System):
            raise ModelError(f"mode {self.name!r}: expected a System, got {self.system!r}")
        resolve_values(dict(self.params), list(self.system.params), f"parameter of mode "
                       f"{self.name!r}")


@dataclass(frozen=True)
class Transition:
    """A switch from mode `source` to mode `target` when `guard` crosses zero.

    Parameters
    ----------
    source, target : str
        Mode names.
    guard : str or sympy.Expr
        An expression of the source mode's states, inputs, parameters, outputs, dependent
        states and ``t``; the switch happens where it crosses zero.
    direction : {0, 1, -1}
        Only rising (+1) or falling (-1) crossings, or both (0).
    reset : mapping, optional
        Target state name -> its value at the switch, an expression of the source mode's
        variables (``{"w": "(J1*w1 + J2*w2)/(J1 + J2)"}``). Target states not listed take the
        value of the source's state (or dependent state) of the same name.
    when : str or sympy relational, optional
        A condition (``"abs(tau_c) <= mu_s*Fn"``) on the target mode's variables just after
        the switch (its states after the reset, inputs, parameters, outputs). Transitions of
        one source with the same guard and direction are alternatives, tried in the order
        given: the first whose condition holds is taken.
    name : str, optional
        For the history; default ``"source->target"``.

    Examples
    --------
    >>> Transition("slip+", "stick", guard="w1 - w2", direction=-1,
    ...            when="abs(tau_c) <= mu_s*Fn").label
    'slip+->stick'
    """

    source: str
    target: str
    guard: str | sympy.Expr
    direction: int = 0
    reset: Mapping[str, Any] | None = None
    when: str | sympy.Basic | None = None
    name: str | None = None

    def __post_init__(self):
        if self.direction not in (-1, 0, 1):
            raise ModelError(f"transition {self.label}: direction must be -1, 0 or 1, got "
                             f"{self.direction!r}")

    @property
    def label(self) -> str:
        """The transition's name, or ``source->target`` when it has none."""
        return self.name or f"{self.source}->{self.target}"


@dataclass(frozen=True)
class ModeSegment:
    """One stretch of a hybrid run in one mode.

    Attributes
    ----------
    mode : str
    t_start, t_end : float
    result : SimResult
        The mode's own simulation over the stretch (its first sample is the state just after
        the switch into it, its last the state just before the switch out).

    Examples
    --------
    >>> import bondsim as bs
    >>> tank = bs.EquationModel("der(h) = 1").system()
    >>> res = HybridSystem({"fill": tank}, [Transition("fill", "fill", "h - 1", 1,
    ...                    reset={"h": 0})]).simulate(1.5, "fill")
    >>> segment = res.segments[0]
    >>> segment.mode, round(segment.t_end, 6), round(float(segment.result["h"][-1]), 6)
    ('fill', 1.0, 1.0)
    """

    mode: str
    t_start: float
    t_end: float
    result: SimResult = field(repr=False)


@dataclass(frozen=True)
class HybridResult(TimeResponse):
    """A hybrid run: the segments joined, with the mode at every sample.

    At a switch the time appears twice: the last sample of the old mode and the first of the
    new one (after the reset), so `t` is non-decreasing.

    Attributes
    ----------
    t : ndarray
    mode : ndarray of str
        The mode of each sample.
    segments : tuple of ModeSegment
    transitions : tuple of (float, str, str, str)
        Time, label, source and target of every switch, in order.
    status : int
        0 when the end time was reached; -1 when a mode's integration failed (with
        ``partial=True``; otherwise the run raises).
    message : str
    stats : SolverStats
        The costs of all segments together.

    Examples
    --------
    >>> import bondsim as bs
    >>> tank = bs.EquationModel("der(h) = 1").system()
    >>> res = HybridSystem({"fill": tank}, [Transition("fill", "fill", "h - 1", 1,
    ...                    reset={"h": 0})]).simulate([0, 0.5, 1.5], "fill")
    >>> res.t, res["h"].round(6)
    (array([0. , 0.5, 1. , 1. , 1.5]), array([0. , 0.5, 1. , 0. , 0.5]))
    >>> print(res)
    mode                 from           to
    fill                    0            1
    fill                    1          1.5
    """

    t: np.ndarray
    mode: np.ndarray
    segments: tuple[ModeSegment, ...]
    transitions: tuple[tuple[float, str, str, str], ...]
    status: int = 0
    message: str = ""
    stats: SolverStats = field(default_factory=SolverStats)

    @property
    def history(self) -> tuple[tuple[str, float, float], ...]:
        """(mode, start, end) for each segment."""
        return tuple((s.mode, s.t_start, s.t_end) for s in self.segments)

    def _groups(self) -> dict[str, dict[str, np.ndarray]]:
        """Each kind's names over all modes, in order of appearance; NaN in modes that do
        not have a variable."""
        groups: dict[str, dict[str, np.ndarray]] = {}
        for kind in ("states", "inputs", "outputs", "algebraic"):
            names: dict[str, None] = {}
            for segment in self.segments:
                names |= dict.fromkeys(getattr(segment.result, kind))
            groups[kind] = {name: self[name] for name in names}
        return groups

    def _stack(self, kind: str) -> np.ndarray:
        rows = list(self._groups()[kind].values())
        return np.array(rows).reshape(len(rows), self.t.size)

    @property
    def x(self) -> np.ndarray:
        """The states of all modes, one row each (NaN where a mode lacks one)."""
        return self._stack("states")

    @property
    def u(self) -> np.ndarray:
        """The inputs, one row each."""
        return self._stack("inputs")

    @property
    def y(self) -> np.ndarray:
        """The outputs of all modes, one row each (NaN where a mode lacks one)."""
        return self._stack("outputs")

    @property
    def z(self) -> np.ndarray:
        """The algebraic variables of all modes, one row each."""
        return self._stack("algebraic")

    def __getitem__(self, name: Any) -> np.ndarray:
        """A signal by name over the whole run (NaN in modes that do not have it): a state,
        dependent state, input, output or algebraic variable of the modes."""
        key = getattr(name, "name", name)
        parts, found = [], False
        for segment in self.segments:
            try:
                parts.append(np.asarray(segment.result[key], dtype=float))
                found = True
            except KeyError:
                parts.append(np.full(segment.result.t.size, np.nan))
        if not found:
            raise KeyError(f"no mode has a signal {key!r}")
        return np.concatenate(parts) if parts else np.zeros(0)

    def plot(self, *names: str, ax: Any = None):
        """Plot the named signals against time, each mode's stretches shaded in its own
        color (needs the ``[plot]`` extra).

        Parameters
        ----------
        *names : str
            Signals to plot.
        ax : matplotlib.axes.Axes, optional

        Returns
        -------
        matplotlib.axes.Axes

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> import bondsim as bs
        >>> tank = bs.EquationModel("der(h) = 1").system()
        >>> res = HybridSystem({"fill": tank}, [Transition("fill", "fill", "h - 1", 1,
        ...                    reset={"h": 0})]).simulate(1.5, "fill")
        >>> res.plot("h").get_xlabel()
        't [s]'
        """
        plt = optional_import("matplotlib.pyplot", "plot", "plotting")
        if not names:
            raise ModelError("name the signals to plot, e.g. res.plot('w1', 'w2')")
        if ax is None:
            _, ax = plt.subplots()
        for name in names:
            ax.plot(self.t, self[name], label=name)
        shades: dict[str, str] = {}
        for mode, start, end in self.history:
            first = mode not in shades
            color = shades.setdefault(mode, f"C{(len(names) + len(shades)) % 10}")
            ax.axvspan(start, end, color=color, alpha=0.15, lw=0,
                       label=f"mode {mode}" if first else None)
        ax.set_xlabel("t [s]")
        ax.legend()
        return ax

    def __str__(self) -> str:
        lines = [f"{'mode':<12} {'from':>12} {'to':>12}"]
        lines += [f"{m:<12} {a:>12.6g} {b:>12.6g}" for m, a, b in self.history]
        return "\n".join(lines)


def _relation(text: Any, what: str) -> sympy.Basic:
    """A condition from text ``a <= b`` or a sympy relational."""
    if isinstance(text, sympy.Basic):
        if not isinstance(text, sympy.core.relational.Relational):
            raise ModelError(f"{what}: expected a comparison (a <= b), got {text}")
        return text
    parts = _COMPARISON.split(str(text))
    if len(parts) != 3:
        raise ModelError(f"{what}: expected one comparison 'a <= b' (<, <=, >, >=), got "
                         f"{text!r}")
    lhs, op, rhs = parts
    return _OPERATORS[op](parse_expression(lhs), parse_expression(rhs))


class _Compiled:
    """A mode's namespace: names the guards and resets may use, with outputs and dependent
    states substituted so that everything is an expression of states, inputs, parameters
    and time."""

    def __init__(self, mode: HybridMode):
        system = mode.system
        self.mode, self.system = mode, system
        self.names: dict[str, sympy.Basic] = {
            s.name: s for s in [*system.states, *system.inputs, *system.params,
                                *system.outputs, *system.dependent, system.time]}
        self.substitute = dict(zip(system.outputs, system.g)) | dict(system.dependent)

    def expression(self, value: Any, what: str) -> sympy.Expr:
        """`value` in the mode's symbols; other names are shared parameters of the run."""
        try:
            expr = (parse_expression(value) if isinstance(value, str)
                    else as_expression(value))
        except Exception as error:  # noqa: BLE001 - reported with the transition's name
            raise ModelError(f"{what}: {error}") from None
        for _ in range(3):  # outputs may use dependent states
            expr = expr.xreplace(self.substitute)
        return expr

    def shared(self, expr: sympy.Basic) -> set[sympy.Symbol]:
        """Names in `expr` the mode's System does not have: parameters given to the run."""
        return {s for s in expr.free_symbols if s.name not in self.names}


class HybridSystem:
    """Modes (each a `System`) and the transitions between them.

    Parameters
    ----------
    modes : sequence of HybridMode, or mapping of name -> System or HybridMode
    transitions : sequence of Transition
    name : str, optional

    Raises
    ------
    ModelError
        For unknown modes, guards or resets that use names the source mode lacks, target
        states that get no value at a switch, or conditions that use names the target lacks.

    Examples
    --------
    A ball that bounces: one mode, a transition to itself that reverses the velocity.

    >>> import bondsim as bs
    >>> fall = bs.EquationModel("der(h) = v\\nder(v) = -g", params={"g": 9.81}).system()
    >>> ball = HybridSystem([HybridMode("flight", fall)],
    ...                     [Transition("flight", "flight", "h", direction=-1,
    ...                                 reset={"v": "-0.5*v"}, name="bounce")])
    >>> res = ball.simulate(1.0, "flight", x0={"h": 1.0})
    >>> round(res.transitions[0][0], 4)  # sqrt(2 h / g)
    0.4515
    """

    def __init__(self, modes: Sequence[HybridMode] | Mapping[str, Any],
                 transitions: Sequence[Transition], name: str | None = None):
        if isinstance(modes, Mapping):
            modes = [m if isinstance(m, HybridMode) else HybridMode(k, m)
                     for k, m in modes.items()]
        self.modes: dict[str, HybridMode] = {}
        for mode in modes:
            if not isinstance(mode, HybridMode):
                raise ModelError(f"modes must be HybridMode objects, got {mode!r}")
            if mode.name in self.modes:
                raise ModelError(f"two modes are named {mode.name!r}")
            self.modes[mode.name] = mode
        self.name = name
        self.transitions = list(transitions)
        self._ns = {k: _Compiled(m) for k, m in self.modes.items()}
        # per source mode: [(guard expression, direction, [(transition, resets, condition)])]
        self._groups: dict[str, list[tuple[sympy.Expr, int, list]]] = {k: [] for k in self.modes}
        #: names in guards, resets and conditions that no mode's System has: parameters of
        #: the run, to be given in ``params=``
        self.shared_params: set[sympy.Symbol] = set()
        for tr in self.transitions:
            if not isinstance(tr, Transition):
                raise ModelError(f"transitions must be Transition objects, got {tr!r}")
            for end in (tr.source, tr.target):
                if end not in self.modes:
                    raise ModelError(f"transition {tr.label}: no mode {end!r}; the modes are "
                                     f"{', '.join(self.modes)}")
            src, dst = self._ns[tr.source], self._ns[tr.target]
            guard = src.expression(tr.guard, f"guard of transition {tr.label}")
            resets = self._resets(tr, src, dst)
            condition = None
            if tr.when is not None:
                relation = _relation(tr.when, f"condition of transition {tr.label}")
                condition = relation.func(dst.expression(relation.lhs, tr.label),
                                          dst.expression(relation.rhs, tr.label))
            self.shared_params |= src.shared(guard) | set().union(
                *(src.shared(e) for e in resets))
            if condition is not None:
                self.shared_params |= dst.shared(condition)
            for g, d, members in self._groups[tr.source]:
                if d == tr.direction and sympy.simplify(g - guard) == 0:
                    members.append((tr, resets, condition))
                    break
            else:
                self._groups[tr.source].append((guard, tr.direction, [(tr, resets, condition)]))

    @staticmethod
    def _resets(tr: Transition, src: _Compiled, dst: _Compiled) -> list[sympy.Expr]:
        given = {}
        for key, value in (tr.reset or {}).items():
            key = getattr(key, "name", key)
            if key not in {x.name for x in dst.system.states}:
                raise ModelError(f"transition {tr.label}: reset of {key!r}, which is not a "
                                 f"state of mode {tr.target!r}")
            given[key] = src.expression(value, f"reset of {key} in transition {tr.label}")
        out = []
        for x in dst.system.states:
            if x.name in given:
                out.append(given[x.name])
            elif x.name in src.names and x.name not in {u.name for u in src.system.inputs}:
                out.append(src.expression(x.name, tr.label))
            else:
                raise ModelError(f"transition {tr.label}: state {x.name} of mode "
                                 f"{tr.target!r} gets no value; mode {tr.source!r} has no "
                                 f"variable of that name: give it in reset=")
        return out

    def guards(self, mode: str) -> tuple[tuple[sympy.Expr, int, tuple], ...]:
        """The switching surfaces of a mode, as the run watches them.

        Parameters
        ----------
        mode : str

        Returns
        -------
        tuple of (guard, direction, alternatives)
            The guard as an expression of the mode's states, inputs, parameters and ``t``
            (outputs and dependent states substituted), its crossing direction, and the
            transitions sharing it as ``(transition, resets, condition)``: `resets` the
            target's states in their order, as expressions of the source's variables;
            `condition` a relational in the target's variables, or None. The first
            alternative whose condition holds is taken.

        Examples
        --------
        >>> import bondsim as bs
        >>> tank = bs.EquationModel("der(h) = 1").system()
        >>> hybrid = HybridSystem({"fill": tank}, [Transition("fill", "fill", "h - 1", 1,
        ...                       reset={"h": 0})])
        >>> [(g, d, [r for _, r, _ in alternatives]) for g, d, alternatives
        ...  in hybrid.guards("fill")]
        [(h - 1, 1, [[0]])]
        """
        if mode not in self.modes:
            raise ModelError(f"no mode {mode!r}; the modes are {', '.join(self.modes)}")
        return tuple((g, d, tuple(members)) for g, d, members in self._groups[mode])

    def __repr__(self) -> str:
        name = f"{self.name!r}, " if self.name else ""
        return (f"HybridSystem({name}modes {', '.join(self.modes)}; "
                f"{len(self.transitions)} transitions)")

    def simulate(self, t: Any, mode: str, x0: Mapping[Any, Any] | None = None,
                 inputs: Mapping[Any, Any] | None = None,
                 params: Mapping[Any, Any] | None = None, method: str | None = None,
                 rtol: float | None = None, atol: float | None = None,
                 max_step: float | None = None, max_transitions: int = 1000, *,
                 options: SolverOptions | None = None, first_step: float | None = None,
                 max_steps: int | None = None, partial: bool = False) -> HybridResult:
        """Integrate mode by mode from `mode`, switching where guards cross zero.

        Parameters
        ----------
        t : float or array_like
            A number ``T``: [0, T] on the default grid; an array: exactly those (absolute)
            output times, as for `bondsim.simulate.run.simulate`.
        mode : str
            The initial mode.
        x0 : mapping, optional
            Initial states of the initial mode (missing ones are zero).
        inputs, params : mapping, optional
            By name, for all modes; each mode takes the ones it has. Inputs are functions of
            absolute time (numbers, callables, signals or signal text).
        method, rtol, atol, max_step, first_step, max_steps, options
            Solver settings, as for `simulate` (one `SolverOptions`, with its defaults; the
            switching times and the states carried over follow the tolerances).
        max_transitions : int
            Stop with an error after this many switches (chattering).
        partial : bool
            On a solver failure, return the run so far with ``success`` False.

        Returns
        -------
        HybridResult

        Raises
        ------
        ModelError
            For an unknown mode, input or parameter name.
        SimulationError
            When no alternative's condition holds at a switch, on chattering, or when a
            mode's integration fails.

        Examples
        --------
        >>> import bondsim as bs
        >>> tank = bs.EquationModel("der(h) = 1").system()
        >>> res = HybridSystem({"fill": tank}, [Transition("fill", "fill", "h - 1", 1,
        ...                    reset={"h": 0})]).simulate(2.5, "fill")
        >>> [round(switch[0], 6) for switch in res.transitions], res.success
        ([1.0, 2.0], True)
        """
        if mode not in self.modes:
            raise ModelError(f"no mode {mode!r}; the modes are {', '.join(self.modes)}")
        opts = solver_options(options, method=method, rtol=rtol, atol=atol,
                              max_step=max_step, first_step=first_step, max_steps=max_steps)
        times = time_grid(t)
        inputs, params = dict(inputs or {}), dict(params or {})
        for what, given, attr in (("input", inputs, "inputs"), ("parameter", params, "params")):
            known = {s.name for m in self.modes.values() for s in getattr(m.system, attr)}
            if attr == "params":
                known |= {s.name for s in self.shared_params}
            unknown = sorted(str(getattr(k, "name", k)) for k in given
                             if getattr(k, "name", k) not in known)
            if unknown:
                raise ModelError(f"unknown {what}(s) {', '.join(unknown)}; the modes have "
                                 f"{', '.join(sorted(known)) or 'none'}")
        by_name = {getattr(k, "name", k): v for k, v in params.items()}
        missing = sorted(p.name for p in self.shared_params if p.name not in by_name)
        if missing:
            raise ModelError(f"the transitions use {', '.join(missing)}, which no mode's "
                             "System has: give their values in params=")
        shared = {p: float(by_name[p.name]) for p in self.shared_params}
        resolved: dict[str, tuple[Any, RunValues]] = {}

        def values_of(name: str) -> tuple[Any, RunValues]:
            """The mode's compiled code and values, resolved once per run."""
            if name not in resolved:
                current = self.modes[name]
                system = current.system
                compiled = compile_system(system)
                resolved[name] = (compiled, RunValues.resolve(
                    system, params=_subset(params, list(system.params)) | dict(current.params),
                    inputs=_subset(inputs, system.inputs), compiled=compiled))
            return resolved[name]

        x = values_of(mode)[1].with_states(self.modes[mode].system, x0).x0

        t_now, t_end = float(times[0]), float(times[-1])
        self._check_start(mode, t_now, x, values_of(mode)[1], shared)
        segments: list[ModeSegment] = []
        switches: list[tuple[float, str, str, str]] = []
        stats: SolverStats | None = None
        span = max(t_end - t_now, 1.0)
        status, message = 0, "reached the end"
        while True:
            current = self.modes[mode]
            system = current.system
            compiled, values = values_of(mode)
            groups = self._groups[mode]
            events = [Event(g.xreplace(shared), direction=d, terminal=True,
                            name=f"guard of {', '.join(tr.label for tr, _, _ in members)}")
                      for g, d, members in groups]
            index = {id(event): k for k, event in enumerate(events)}
            keep = times[(times > t_now) & (times <= t_end)]
            grid = np.union1d(np.concatenate([[t_now], keep]),
                              np.linspace(t_now, t_end, 3))
            segment_opts, reason = _segment_options(opts, system, compiled, values, t_now, x,
                                                    t_end - t_now)
            res = _integrate(system, compiled, grid, replace(values, x0=np.array(x, float)),
                             segment_opts, events, partial)
            res = replace(res, stats=replace(res.stats, route="python", reason=reason))
            stats = res.stats if stats is None else stats + res.stats
            guard = (res.events[-1].event if res.status == 1 and res.events else None)
            stopped = guard is not None and id(guard) in index
            t_stop = float(res.t[-1]) if res.status < 0 else (
                float(res.events[-1].t) if stopped else t_end)
            mask = np.isin(res.t, keep) | (res.t == t_now) | (res.t == t_stop)
            res = _slice(res, mask)
            segments.append(ModeSegment(mode, t_now, t_stop, res))
            if res.status < 0:
                status, message = -1, f"mode {mode!r}: {res.message}"
                break
            if not stopped:
                break
            group = groups[index[id(guard)]]
            x_before = res.x[:, -1]
            chosen = None
            for tr, resets, condition in group[2]:
                src_values = shared | self._values(current, t_stop, x_before, values)
                x_new = np.array([float(e.xreplace(src_values)) for e in resets])
                if condition is None:
                    chosen = (tr, x_new)
                    break
                target = self.modes[tr.target]
                dst_values = shared | self._values(target, t_stop, x_new,
                                                   values_of(tr.target)[1])
                if bool(condition.xreplace(dst_values)):
                    chosen = (tr, x_new)
                    break
            if chosen is None:
                labels = ", ".join(tr.label for tr, _, _ in group[2])
                raise SimulationError(f"mode {mode!r} at t = {t_stop:g}: the guard of "
                                      f"{labels} crossed zero but no condition holds")
            tr, x = chosen
            switches.append((t_stop, tr.label, tr.source, tr.target))
            mode, t_now = tr.target, t_stop
            if len(switches) > max_transitions:
                raise SimulationError(f"more than {max_transitions} transitions by t = "
                                      f"{t_now:g} (chattering?); the last was {tr.label}")
            if t_end - t_now <= 1e-12 * span:  # switched at the very end
                break
        t_all = np.concatenate([s.result.t for s in segments])
        modes = np.concatenate([np.full(s.result.t.size, s.mode, dtype=object)
                                for s in segments])
        return HybridResult(t_all, modes, tuple(segments), tuple(switches), status, message,
                            stats)

    def _check_start(self, mode: str, t0: float, x: np.ndarray, values: RunValues,
                     shared: Mapping) -> None:
        """Warn when a directed guard of the initial mode is already past its crossing: a
        stuck clutch whose torque is above the static limit never sees the limit crossed."""
        current = self.modes[mode]
        numbers = shared | self._values(current, t0, x, values)
        for guard, direction, members in self._groups[mode]:
            value = float(guard.xreplace(numbers))
            if direction * value > 0:
                labels = ", ".join(tr.label for tr, _, _ in members)
                warnings.warn(f"the initial mode {mode!r} starts past the guard of {labels} "
                              f"({guard} = {value:g}, crossing direction {direction:+d}): "
                              "that transition cannot happen first; is the initial mode "
                              "consistent?", stacklevel=3)

    @staticmethod
    def _values(mode: HybridMode, t: float, x: np.ndarray,
                values: RunValues) -> dict[sympy.Symbol, float]:
        """Numbers for every symbol of the mode at one instant, from its resolved values."""
        system = mode.system
        numbers: dict[sympy.Basic, float] = {system.time: t}
        numbers |= dict(zip(system.states, map(float, x)))
        numbers |= dict(zip(system.inputs, map(float, values.u(t))))
        numbers |= dict(zip(system.params, values.params))
        return numbers


def simulate_hybrid(modes: Sequence[HybridMode] | Mapping[str, Any],
                    transitions: Sequence[Transition], t: Any, mode: str,
                    **options: Any) -> HybridResult:
    """``HybridSystem(modes, transitions).simulate(t, mode, **options)``.

    Parameters
    ----------
    modes : sequence of HybridMode, or mapping of name -> System or HybridMode
    transitions : sequence of Transition
    t : float or array_like
        End time or output times.
    mode : str
        The initial mode.
    **options
        As for `HybridSystem.simulate`.

    Returns
    -------
    HybridResult

    Examples
    --------
    >>> import bondsim as bs
    >>> tank = bs.EquationModel("der(h) = q_in", inputs=["q_in"]).system()
    >>> res = simulate_hybrid({"fill": tank}, [Transition("fill", "fill", "h - 1",
    ...                       direction=1, reset={"h": "0"}, name="empty")], 2.5, "fill",
    ...                       inputs={"q_in": 1.0})
    >>> [round(s[0], 6) for s in res.transitions]
    [1.0, 2.0]
    """
    return HybridSystem(modes, transitions).simulate(t, mode, **options)


def _segment_options(opts: SolverOptions, system: System, compiled: Any, values: RunValues,
                     t0: float, x: Any, span: float) -> tuple[SolverOptions, str]:
    """The options of one mode's stretch, with ``"auto"`` chosen as `simulate` chooses on
    the Python route (from the mode's Jacobian where the stretch starts: a stiff mode never
    runs on an explicit method or LSODA by default), and the account of the choice."""
    if opts.method != AUTO:
        return opts, f"method {opts.method!r} was asked for"
    if system.is_dae:
        resolved = opts.resolved(True)
        return resolved, f"a mode with algebraic variables: {resolved.method}"
    from .choice import choose_method

    try:
        jac = compiled.jac(t0, np.asarray(x, float), values.u(t0), list(values.params),
                           sparse=True)
    except Exception:  # noqa: BLE001 - a mode that fails at its start fails in the run
        jac = np.full((1, 1), np.inf)
    choice = choose_method(system, jac, max(span, 0.0), "python")
    return replace(opts, method=choice.method), choice.reason


def _subset(values: Mapping, symbols: Sequence[sympy.Symbol]) -> dict:
    names = {s.name for s in symbols}
    return {k: v for k, v in values.items() if getattr(k, "name", k) in names}


def _slice(res: SimResult, mask: np.ndarray) -> SimResult:
    return replace(res, t=res.t[mask], x=res.x[:, mask], u=res.u[:, mask], y=res.y[:, mask],
                   z=res.z[:, mask])
