"""Input signals for simulation: steps, pulses, ramps, sines, tables, noise, and sums of them.

A signal is a frozen, callable object: ``u(t)`` takes a time (a float, giving a float) or an
array of times (giving an array). Signals add, subtract, negate and multiply (by numbers and by
each other) into new signals, and know their :attr:`Signal.breakpoints`, the times where their
value or slope jumps, so that a solver can stop and restart there instead of smearing a step
over a few steps of its own.

The ``repr`` of a signal is its text form, e.g. ``0.5*sine(2, omega=3) + step(1, t0=1)``, which
:func:`parse_signal` reads back, safely, from model files written by other people.
"""

from __future__ import annotations

import inspect
import math
import numbers
import operator
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cache, reduce
from typing import Any, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bondsim import config
from bondsim.core.errors import ModelError, SimulationError
from bondsim.core.expressions import WhitelistParser

__all__ = [
    "Signal",
    "constant",
    "step",
    "impulse",
    "ramp",
    "sine",
    "damped_sine",
    "table",
    "white_noise",
    "parse_signal",
    "as_signal",
    "check_span",
]

Times = NDArray[np.float64]

_EXTRAPOLATIONS = ("hold", "linear", "zero")


class Signal:
    """A time signal ``u(t)``: the base of every signal; build signals with the factories.

    Signals are immutable and compare by value. ``+``, ``-``, unary ``-`` and ``*`` (by a
    number, on either side, or by another signal) and ``/`` (by a number) give new signals.

    Examples
    --------
    >>> u = 0.5*sine(2, omega=3) + step(1, t0=1)
    >>> u
    0.5*sine(2, omega=3) + step(1, t0=1)
    >>> u(1.0) == 0.5*2*math.sin(3.0) + 1
    True
    >>> u(np.array([0.0, 2.0])).shape
    (2,)
    >>> (step(2, t0=1) - ramp(1, t0=3)).breakpoints
    (1.0, 3.0)
    >>> parse_signal(repr(u)) == u
    True
    """

    __slots__ = ()
    # numpy scalars and arrays defer to our operators instead of making object arrays.
    __array_ufunc__ = None

    @overload
    def __call__(self, t: float) -> float: ...

    @overload
    def __call__(self, t: NDArray[Any]) -> Times: ...

    def __call__(self, t: float | ArrayLike) -> float | Times:
        """Value at time `t` (a float), or at each time of an array (an array of that shape)."""
        if isinstance(t, float | int) and not isinstance(t, bool):
            # The solver asks for one time at a time: plain floats skip numpy's overhead.
            return self._at(float(t))
        times = np.asarray(t, dtype=float)
        values = self._evaluate(times)
        if times.ndim == 0:
            return float(values)
        return np.array(np.broadcast_to(values, times.shape), dtype=float)

    def _evaluate(self, t: Times) -> Times:
        raise NotImplementedError

    def _at(self, t: float) -> float:
        return float(self._evaluate(np.asarray(t)))

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Sorted times where the value or the slope jumps (possibly by zero).

        A solver stops and restarts at each, so that a jump is met exactly. Noise and
        wrapped functions report none.

        Examples
        --------
        >>> (impulse(1, t0=2, width=0.5) + ramp(t0=1)).breakpoints
        (1.0, 2.0, 2.5)
        """
        return ()

    def __repr__(self) -> str:
        return _text(self)

    def __add__(self, other: Signal | float) -> Signal:
        other_signal = _operand(other)
        if other_signal is None:
            return NotImplemented
        return _Sum(_terms(self) + _terms(other_signal))

    def __radd__(self, other: float) -> Signal:
        other_signal = _operand(other)
        if other_signal is None:
            return NotImplemented
        return _Sum(_terms(other_signal) + _terms(self))

    def __sub__(self, other: Signal | float) -> Signal:
        other_signal = _operand(other)
        if other_signal is None:
            return NotImplemented
        return self + (-other_signal)

    def __rsub__(self, other: float) -> Signal:
        other_signal = _operand(other)
        if other_signal is None:
            return NotImplemented
        return other_signal + (-self)

    def __neg__(self) -> Signal:
        return _scale(-1.0, self)

    def __pos__(self) -> Signal:
        return self

    def __mul__(self, other: Signal | float) -> Signal:
        if isinstance(other, Signal):
            return _Product(_factors(self) + _factors(other))
        if _is_number(other):
            return _scale(_real(other, "a signal's factor"), self)
        return NotImplemented

    def __rmul__(self, other: float) -> Signal:
        if _is_number(other):
            return _scale(_real(other, "a signal's factor"), self)
        return NotImplemented

    def __truediv__(self, other: float) -> Signal:
        if _is_number(other):
            return _scale(1.0 / _real(other, "a signal's divisor"), self)
        return NotImplemented


# --- the leaves --------------------------------------------------------------------------------


@dataclass(frozen=True, repr=False)
class _Constant(Signal):
    value: float

    def _evaluate(self, t: Times) -> Times:
        return np.full(t.shape, self.value)

    def _at(self, t: float) -> float:
        return self.value

    def _text(self) -> str:
        return _call_text("constant", ("value", self.value, None))


@dataclass(frozen=True, repr=False)
class _Step(Signal):
    amplitude: float
    t0: float

    def _evaluate(self, t: Times) -> Times:
        return np.where(t >= self.t0, self.amplitude, 0.0)

    def _at(self, t: float) -> float:
        return self.amplitude if t >= self.t0 else 0.0

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return (self.t0,)

    def _text(self) -> str:
        return _call_text("step", ("amplitude", self.amplitude, None), ("t0", self.t0, 0.0))


@dataclass(frozen=True, repr=False)
class _Impulse(Signal):
    area: float
    t0: float
    width: float

    def _evaluate(self, t: Times) -> Times:
        on = (t >= self.t0) & (t < self.t0 + self.width)
        return np.where(on, self.area / self.width, 0.0)

    def _at(self, t: float) -> float:
        return self.area / self.width if self.t0 <= t < self.t0 + self.width else 0.0

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return (self.t0, self.t0 + self.width)

    def _text(self) -> str:
        return _call_text(
            "impulse", ("area", self.area, None), ("t0", self.t0, 0.0), ("width", self.width, 1e-3)
        )


@dataclass(frozen=True, repr=False)
class _Ramp(Signal):
    slope: float
    t0: float

    def _evaluate(self, t: Times) -> Times:
        return np.where(t >= self.t0, self.slope * (t - self.t0), 0.0)

    def _at(self, t: float) -> float:
        return self.slope * (t - self.t0) if t >= self.t0 else 0.0

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return (self.t0,)

    def _text(self) -> str:
        return _call_text("ramp", ("slope", self.slope, None), ("t0", self.t0, 0.0))


@dataclass(frozen=True, repr=False)
class _Sine(Signal):
    amplitude: float
    omega: float
    phase: float
    t0: float

    def _evaluate(self, t: Times) -> Times:
        wave = self.amplitude * np.sin(self.omega * (t - self.t0) + self.phase)
        return np.where(t >= self.t0, wave, 0.0)

    def _at(self, t: float) -> float:
        if t < self.t0:
            return 0.0
        angle = self.omega * (t - self.t0) + self.phase
        return self.amplitude * math.sin(angle) if math.isfinite(angle) else math.nan

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return (self.t0,)

    def _text(self) -> str:
        return _call_text(
            "sine",
            ("amplitude", self.amplitude, None),
            ("omega", self.omega, 1.0),
            ("phase", self.phase, 0.0),
            ("t0", self.t0, 0.0),
        )


@dataclass(frozen=True, repr=False)
class _DampedSine(Signal):
    amplitude: float
    omega: float
    m: float
    phase: float

    def _evaluate(self, t: Times) -> Times:
        return self.amplitude * np.exp(self.m * t) * np.sin(self.omega * t + self.phase)

    def _at(self, t: float) -> float:
        try:
            envelope = math.exp(self.m * t)
        except OverflowError:
            envelope = math.inf
        angle = self.omega * t + self.phase
        return self.amplitude * envelope * math.sin(angle) if math.isfinite(angle) else math.nan

    def _text(self) -> str:
        return _call_text(
            "damped_sine",
            ("amplitude", self.amplitude, None),
            ("omega", self.omega, 1.0),
            ("m", self.m, 0.0),
            ("phase", self.phase, 0.0),
        )


@dataclass(frozen=True, repr=False)
class _Table(Signal):
    times: tuple[float, ...]
    values: tuple[float, ...]
    extrapolate: str
    # numpy copies for fast evaluation; derived from the tuples, so not part of equality.
    _t: Times = field(init=False, compare=False)
    _v: Times = field(init=False, compare=False)

    def __post_init__(self) -> None:
        for name, data in (("_t", self.times), ("_v", self.values)):
            array = np.array(data, dtype=float)
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    def _evaluate(self, t: Times) -> Times:
        times, values = self._t, self._v
        if self.extrapolate == "zero":
            return np.interp(t, times, values, left=0.0, right=0.0)
        y = np.interp(t, times, values)
        if self.extrapolate == "linear":
            first = (values[1] - values[0]) / (times[1] - times[0])
            last = (values[-1] - values[-2]) / (times[-1] - times[-2])
            y = np.where(t < times[0], values[0] + first * (t - times[0]), y)
            y = np.where(t > times[-1], values[-1] + last * (t - times[-1]), y)
        return y

    @property
    def breakpoints(self) -> tuple[float, ...]:
        # Extended linearly, the end segments have no kink at the first and last times.
        return self.times[1:-1] if self.extrapolate == "linear" else self.times

    def _text(self) -> str:
        times = ", ".join(map(_number_text, self.times))
        values = ", ".join(map(_number_text, self.values))
        keyword = "" if self.extrapolate == "hold" else f", extrapolate={self.extrapolate!r}"
        return f"table([{times}], [{values}]{keyword})"


_GOLDEN, _MIX1, _MIX2 = 0x9E3779B97F4A7C15, 0xBF58476D1CE4E5B9, 0x94D049BB133111EB
_WORD = 2**64 - 1


def _mix64(z: NDArray[np.uint64]) -> NDArray[np.uint64]:
    """SplitMix64's finalizer: a bijection of 64-bit words with full avalanche.

    Works on arrays only: numpy wraps array arithmetic modulo 2**64 silently but warns on
    scalars.
    """
    z = (z ^ (z >> np.uint64(30))) * np.uint64(_MIX1)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(_MIX2)
    return z ^ (z >> np.uint64(31))


def _mix64_int(z: int) -> int:
    """:func:`_mix64` of one word, in Python integers."""
    z = ((z ^ (z >> 30)) * _MIX1) & _WORD
    z = ((z ^ (z >> 27)) * _MIX2) & _WORD
    return z ^ (z >> 31)


def _gauss(u1: float | Times, u2: float | Times) -> float | Times:
    """Box-Muller, with numpy's functions for scalars too, so both paths agree to the bit."""
    return np.sqrt(-2.0 * np.log(u1)) * np.cos(2.0 * np.pi * u2)


@dataclass(frozen=True, repr=False)
class _WhiteNoise(Signal):
    power: float
    sample_time: float
    seed: int
    _key: int = field(init=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_key", _mix64_int((self.seed + _GOLDEN) & _WORD))

    def _sample_index(self, t: Times) -> Times:
        """k such that k*Ts <= t < (k+1)*Ts, with the products rounded as floats are."""
        ts = self.sample_time
        k = np.floor(t / ts)
        k = np.where(k * ts > t, k - 1, k)
        return np.where((k + 1) * ts <= t, k + 1, k)

    def _evaluate(self, t: Times) -> Times:
        k = np.atleast_1d(self._sample_index(t))
        valid = np.isfinite(k) & (np.abs(k) < 2.0**62)
        counter = np.where(valid, k, 0.0).astype(np.int64).view(np.uint64) * np.uint64(2)
        # Counter-based: sample k depends on (seed, k) only, so any evaluation order agrees.
        key, golden = np.uint64(self._key), np.uint64(_GOLDEN)
        bits1 = _mix64(_mix64(counter * golden + key) ^ key)
        bits2 = _mix64(_mix64((counter + np.uint64(1)) * golden + key) ^ key)
        u1 = ((bits1 >> np.uint64(11)).astype(float) + 1.0) * 2.0**-53  # in (0, 1]
        u2 = (bits2 >> np.uint64(11)).astype(float) * 2.0**-53  # in [0, 1)
        values = np.where(valid, math.sqrt(self.power / self.sample_time) * _gauss(u1, u2), np.nan)
        return values.reshape(t.shape)

    def _at(self, t: float) -> float:
        if not math.isfinite(t):
            return math.nan
        ts = self.sample_time
        k = float(math.floor(t / ts))
        k = k - 1 if k * ts > t else k + 1 if (k + 1) * ts <= t else k
        if not abs(k) < 2.0**62:
            return math.nan
        counter, key = (int(k) * 2) & _WORD, self._key
        bits1 = _mix64_int(_mix64_int((counter * _GOLDEN + key) & _WORD) ^ key)
        bits2 = _mix64_int(_mix64_int(((counter + 1) * _GOLDEN + key) & _WORD) ^ key)
        u1 = ((bits1 >> 11) + 1) * 2.0**-53
        u2 = (bits2 >> 11) * 2.0**-53
        return float(math.sqrt(self.power / self.sample_time) * _gauss(u1, u2))

    def _text(self) -> str:
        return _call_text(
            "white_noise",
            ("power", self.power, None),
            ("sample_time", self.sample_time, 0.01),
            ("seed", self.seed, 0),
        )


@dataclass(frozen=True, repr=False)
class _Function(Signal):
    function: Callable[[float], float]

    def _evaluate(self, t: Times) -> Times:
        # Called one time at a time: plain u(t) functions often use `if` or math.* on t.
        flat = [self._at(float(x)) for x in t.ravel()]
        return np.array(flat, dtype=float).reshape(t.shape)

    def _at(self, t: float) -> float:
        try:
            value = self.function(t)
        except (ModelError, SimulationError):
            raise
        except Exception as exc:  # the user's own code: say where it failed, keep its cause
            raise SimulationError(
                f"input function {self._name()} raised {type(exc).__name__} at t = {t:g}: {exc}"
            ) from exc
        try:
            return float(value)
        except (TypeError, ValueError):
            raise ModelError(
                f"input function {self._name()} returned {value!r} at t={t}, not a number"
            ) from None

    def _name(self) -> str:
        return getattr(self.function, "__qualname__", None) or repr(self.function)

    def _text(self) -> str:
        return f"<callable {self._name()}>"


# --- composites --------------------------------------------------------------------------------


@dataclass(frozen=True, repr=False)
class _Sum(Signal):
    terms: tuple[Signal, ...]

    def _evaluate(self, t: Times) -> Times:
        return reduce(operator.add, (term._evaluate(t) for term in self.terms))

    def _at(self, t: float) -> float:
        return reduce(operator.add, (term._at(t) for term in self.terms))

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return _union(self.terms)


@dataclass(frozen=True, repr=False)
class _Scaled(Signal):
    factor: float
    signal: Signal

    def _evaluate(self, t: Times) -> Times:
        return self.factor * self.signal._evaluate(t)

    def _at(self, t: float) -> float:
        return self.factor * self.signal._at(t)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return self.signal.breakpoints


@dataclass(frozen=True, repr=False)
class _Product(Signal):
    factors: tuple[Signal, ...]

    def _evaluate(self, t: Times) -> Times:
        return reduce(operator.mul, (factor._evaluate(t) for factor in self.factors))

    def _at(self, t: float) -> float:
        return reduce(operator.mul, (factor._at(t) for factor in self.factors))

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return _union(self.factors)


def _union(signals: Sequence[Signal]) -> tuple[float, ...]:
    return tuple(sorted({time for signal in signals for time in signal.breakpoints}))


def _terms(signal: Signal) -> tuple[Signal, ...]:
    return signal.terms if isinstance(signal, _Sum) else (signal,)


def _factors(signal: Signal) -> tuple[Signal, ...]:
    return signal.factors if isinstance(signal, _Product) else (signal,)


def _scale(factor: float, signal: Signal) -> Signal:
    # Factors fold into one and a factor of 1 disappears, so that every way of writing a
    # scaled signal, and the text it prints as, build the same object.
    if isinstance(signal, _Scaled):
        factor, signal = _real(factor * signal.factor, "a signal's factor"), signal.signal
    return signal if factor == 1.0 else _Scaled(factor, signal)


def _operand(value: object) -> Signal | None:
    if isinstance(value, Signal):
        return value
    return constant(value) if _is_number(value) else None


# --- text form ---------------------------------------------------------------------------------
#
# The text is what evaluating the printed expression with the operators above builds again:
# factors in a product are parenthesized unless they are leaves, a scaled sum or product is
# parenthesized, and a term with a negative factor prints as a subtraction.


def _text(signal: Signal) -> str:
    if isinstance(signal, _Sum):
        parts = [_text(signal.terms[0])]
        for term in signal.terms[1:]:
            if isinstance(term, _Scaled) and term.factor < 0:
                rest = _scale(-term.factor, term.signal)
                parts.append(f" - ({_text(rest)})" if isinstance(rest, _Sum) else f" - {rest!r}")
            else:
                parts.append(f" + {_text(term)}")
        return "".join(parts)
    if isinstance(signal, _Scaled):
        sign = "-" if signal.factor == -1.0 else _number_text(signal.factor) + "*"
        return sign + _operand_text(signal.signal)
    if isinstance(signal, _Product):
        return "*".join(map(_operand_text, signal.factors))
    return signal._text()


def _operand_text(signal: Signal) -> str:
    text = _text(signal)
    return f"({text})" if isinstance(signal, _Sum | _Scaled | _Product) else text


def _number_text(value: float) -> str:
    if isinstance(value, int):
        return str(value)
    return str(int(value)) if value.is_integer() and abs(value) < 1e16 else repr(value)


def _call_text(name: str, first: tuple[str, Any, Any], *rest: tuple[str, Any, Any]) -> str:
    """``name(first, key=value, ...)``, leaving out keywords that have their default value."""
    parts = [_number_text(first[1])]
    parts += [f"{key}={_number_text(value)}" for key, value, default in rest if value != default]
    return f"{name}({', '.join(parts)})"


# --- validation --------------------------------------------------------------------------------


def _is_number(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def _shown(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:20]}...{text[-8:]} ({len(text)} characters)"


def _real(value: object, what: str) -> float:
    if not _is_number(value):
        raise ModelError(f"{what} must be a real number, not {type(value).__name__} "
                         f"{_shown(value)}")
    try:
        number = float(value)  # type: ignore[arg-type]
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise ModelError(f"{what} must be finite, not {_shown(value)}")
    return number


def _positive(value: object, what: str) -> float:
    number = _real(value, what)
    if number <= 0:
        raise ModelError(f"{what} must be positive, not {_shown(value)}")
    return number


# --- factories ---------------------------------------------------------------------------------


def constant(value: float) -> Signal:
    """A signal that has the same value at all times.

    Parameters
    ----------
    value : float
        The value, finite.

    Returns
    -------
    Signal
        With no breakpoints.

    Raises
    ------
    ModelError
        If `value` is not a finite real number.

    Examples
    --------
    >>> u = constant(2.5)
    >>> u, u(7.0), u.breakpoints
    (constant(2.5), 2.5, ())
    """
    return _Constant(_real(value, "constant(): value"))


def step(amplitude: float = 1.0, t0: float = 0.0) -> Signal:
    """A step: `amplitude` for ``t >= t0``, 0 before.

    Parameters
    ----------
    amplitude : float, default 1
        The value after the step.
    t0 : float, default 0
        The time of the step; the signal already has its new value at `t0`.

    Returns
    -------
    Signal
        With the breakpoint `t0`.

    Raises
    ------
    ModelError
        If an argument is not a finite real number.

    Examples
    --------
    >>> u = step(2, t0=1)
    >>> u(0.999), u(1.0), u.breakpoints
    (0.0, 2.0, (1.0,))
    """
    return _Step(_real(amplitude, "step(): amplitude"), _real(t0, "step(): t0"))


def impulse(area: float = 1.0, t0: float = 0.0, width: float = 1e-3) -> Signal:
    """A short rectangular pulse of the given area: height ``area/width`` on ``[t0, t0+width)``.

    A time integration needs a finite pulse; as `width` shrinks (with ``max_step`` or the
    breakpoints keeping the solver from stepping over it) the response approaches the impulse
    response. Exact impulse responses of linear systems come from the analysis module
    (``LinearSystem.impulse_response``), not from simulation.

    Parameters
    ----------
    area : float, default 1
        The integral of the pulse over time.
    t0 : float, default 0
        The time the pulse starts.
    width : float, default 1e-3
        The duration of the pulse, positive.

    Returns
    -------
    Signal
        With the breakpoints `t0` and ``t0 + width``.

    Raises
    ------
    ModelError
        If an argument is not a finite real number, `width` is not positive or is too small
        to tell ``t0 + width`` from `t0`, or the height overflows.

    Examples
    --------
    >>> u = impulse(2, t0=1, width=0.5)
    >>> u(0.9), u(1.0), u(1.49), u(1.5), u.breakpoints
    (0.0, 4.0, 4.0, 0.0, (1.0, 1.5))
    """
    area = _real(area, "impulse(): area")
    t0 = _real(t0, "impulse(): t0")
    width = _positive(width, "impulse(): width")
    if t0 + width == t0:
        raise ModelError(f"impulse(): width {width!r} is too small to resolve at t0={t0!r}")
    _real(area / width, f"impulse(): the height area/width = {area!r}/{width!r}")
    return _Impulse(area, t0, width)


def ramp(slope: float = 1.0, t0: float = 0.0) -> Signal:
    """A ramp: ``slope*(t - t0)`` for ``t >= t0``, 0 before.

    Parameters
    ----------
    slope : float, default 1
        The rate of rise after `t0`.
    t0 : float, default 0
        The time the ramp starts.

    Returns
    -------
    Signal
        With the breakpoint `t0` (the slope jumps there).

    Raises
    ------
    ModelError
        If an argument is not a finite real number.

    Examples
    --------
    >>> u = ramp(2, t0=1)
    >>> u(0.0), u(3.0), u.breakpoints
    (0.0, 4.0, (1.0,))
    """
    return _Ramp(_real(slope, "ramp(): slope"), _real(t0, "ramp(): t0"))


def sine(amplitude: float = 1.0, omega: float = 1.0, phase: float = 0.0, t0: float = 0.0) -> Signal:
    """A sine switched on at `t0`: ``amplitude*sin(omega*(t - t0) + phase)`` for ``t >= t0``.

    The signal is 0 before `t0`, as for :func:`step` and :func:`ramp`, so that ``sine(t0=5)``
    starts at rest-like conditions at 5 s. With the default ``t0=0`` it is a plain sine over a
    simulation that starts at 0; to have the sine at earlier times too, give an earlier `t0`
    (and shift `phase` by ``omega*t0``) or use :func:`damped_sine`, which has no switch-on time.

    Parameters
    ----------
    amplitude : float, default 1
        Peak value.
    omega : float, default 1
        Angular frequency in rad/s.
    phase : float, default 0
        Phase in rad at `t0`.
    t0 : float, default 0
        The switch-on time.

    Returns
    -------
    Signal
        With the breakpoint `t0`.

    Raises
    ------
    ModelError
        If an argument is not a finite real number.

    Examples
    --------
    >>> u = sine(2, omega=np.pi, t0=1)
    >>> u(0.5), round(u(1.5), 12), u.breakpoints
    (0.0, 2.0, (1.0,))
    """
    return _Sine(
        _real(amplitude, "sine(): amplitude"),
        _real(omega, "sine(): omega"),
        _real(phase, "sine(): phase"),
        _real(t0, "sine(): t0"),
    )


def damped_sine(
    amplitude: float = 1.0, omega: float = 1.0, m: float = 0.0, phase: float = 0.0
) -> Signal:
    """An exponentially damped (or growing) sine: ``amplitude*exp(m*t)*sin(omega*t + phase)``.

    Defined by the formula at all times, negative ones too (there is no switch-on time). With
    ``omega=0`` and ``phase=pi/2`` it is the exponential ``amplitude*exp(m*t)``.

    Parameters
    ----------
    amplitude : float, default 1
        Value of the envelope at t = 0.
    omega : float, default 1
        Angular frequency in rad/s.
    m : float, default 0
        Exponential rate in 1/s: negative damps, positive grows.
    phase : float, default 0
        Phase in rad at t = 0.

    Returns
    -------
    Signal
        With no breakpoints.

    Raises
    ------
    ModelError
        If an argument is not a finite real number.

    Examples
    --------
    >>> u = damped_sine(3, omega=2, m=-0.5)
    >>> u
    damped_sine(3, omega=2, m=-0.5)
    >>> bool(np.isclose(u(1.0), 3*np.exp(-0.5)*np.sin(2.0)))
    True
    """
    return _DampedSine(
        _real(amplitude, "damped_sine(): amplitude"),
        _real(omega, "damped_sine(): omega"),
        _real(m, "damped_sine(): m"),
        _real(phase, "damped_sine(): phase"),
    )


def table(times: ArrayLike, values: ArrayLike, extrapolate: str = "hold") -> Signal:
    """A piecewise-linear signal through the points ``(times[i], values[i])``.

    Parameters
    ----------
    times : sequence of float
        At least two finite times, strictly increasing.
    values : sequence of float
        Finite values, one per time.
    extrapolate : {"hold", "linear", "zero"}, default "hold"
        Outside ``[times[0], times[-1]]``: ``"hold"`` keeps the first and last values,
        ``"linear"`` extends the first and last segments, ``"zero"`` gives 0.

    Returns
    -------
    Signal
        With a breakpoint at every time (for ``"linear"``: at every time but the first and the
        last, where nothing jumps).

    Raises
    ------
    ModelError
        If the times are not strictly increasing, the lengths differ, there are fewer than two
        points, a number is not finite, or `extrapolate` is not one of the choices.

    Examples
    --------
    >>> u = table([0, 1, 3], [0, 2, 0])
    >>> u(np.array([-1.0, 0.5, 2.0, 9.0]))
    array([0., 1., 1., 0.])
    >>> table([0, 1], [0, 2], extrapolate="linear")(3.0)
    6.0
    >>> table([0, 1, 1], [0, 1, 2])
    Traceback (most recent call last):
    ...
    bondsim.core.errors.ModelError: table(): times must be strictly increasing;
        times[2] = 1.0 follows 1.0
    """
    t = _real_array(times, "times")
    v = _real_array(values, "values")
    if len(t) != len(v):
        raise ModelError(f"table(): {len(t)} times but {len(v)} values")
    if len(t) < 2:
        raise ModelError(f"table(): needs at least two points, got {len(t)}")
    steps = np.diff(t)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0)) + 1
        later, earlier = float(t[i]), float(t[i - 1])
        raise ModelError(
            f"table(): times must be strictly increasing; "
            f"times[{i}] = {later!r} follows {earlier!r}"
        )
    if extrapolate not in _EXTRAPOLATIONS:
        choices = ", ".join(map(repr, _EXTRAPOLATIONS))
        raise ModelError(f"table(): extrapolate must be one of {choices}, not {extrapolate!r}")
    return _Table(tuple(map(float, t)), tuple(map(float, v)), extrapolate)


def _real_array(data: ArrayLike, what: str) -> Times:
    if isinstance(data, str | bytes) or not np.iterable(data):
        raise ModelError(f"table(): {what} must be a sequence of numbers, not {_shown(data)}")
    items = list(data) if isinstance(data, list | tuple) else None
    if items is not None and all(_is_number(item) for item in items):
        # Python integers beyond a double's range would make an object array: name the item.
        return np.array([_real(item, f"table(): {what}[{i}]") for i, item in enumerate(items)],
                        dtype=float)
    try:
        array = np.asarray(data)
        if array.dtype == bool or not np.issubdtype(array.dtype, np.number):
            raise TypeError
        array = array.astype(float)
    except (TypeError, ValueError, OverflowError):
        raise ModelError(f"table(): {what} must be a sequence of numbers, not "
                         f"{_shown(data)}") from None
    if array.ndim != 1:
        raise ModelError(f"table(): {what} must be one-dimensional, not of shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ModelError(f"table(): {what} must be finite, got {array[~np.isfinite(array)][0]}")
    return array


def white_noise(power: float = 1.0, sample_time: float = 0.01, seed: int = 0) -> Signal:
    """Band-limited white noise as Simulink defines it: a zero-order hold of Gaussian samples.

    On each interval ``[k*sample_time, (k+1)*sample_time)`` the signal holds an independent
    normal sample of mean 0 and variance ``power/sample_time``, so that its power spectral
    density is about `power` at frequencies well below ``1/sample_time``. Sample k is computed
    from `(seed, k)` alone (a counter-based generator built from SplitMix64 and Box-Muller, in
    plain numpy integer arithmetic, so it does not change with the numpy version): the same
    seed gives the same signal however often and in whatever order it is evaluated.

    The signal jumps at every sample time, but it reports no breakpoints (there would be too
    many): simulate it with ``max_step <= sample_time``.

    Parameters
    ----------
    power : float, default 1
        The noise power (the height of the power spectral density), non-negative.
    sample_time : float, default 0.01
        The hold time of each sample, positive; it should be well below the fastest time
        constant of the model.
    seed : int, default 0
        Selects the realization; any integer in [0, 2**64).

    Returns
    -------
    Signal
        With no breakpoints; NaN at non-finite times.

    Raises
    ------
    ModelError
        If `power` is negative or not finite, `sample_time` is not positive and finite, or
        `seed` is not an integer in range.

    Examples
    --------
    >>> u = white_noise(power=0.1, sample_time=0.5, seed=7)
    >>> u
    white_noise(0.1, sample_time=0.5, seed=7)
    >>> u(0.1) == u(0.4) != u(0.6)
    True
    >>> bool(np.all(u(np.array([2.2, 0.3])) == [u(2.2), u(0.3)]))
    True
    """
    power = _real(power, "white_noise(): power")
    if power < 0:
        raise ModelError(f"white_noise(): power must not be negative, not {power!r}")
    sample_time = _positive(sample_time, "white_noise(): sample_time")
    if not isinstance(seed, numbers.Integral) or isinstance(seed, bool | np.bool_):
        raise ModelError(f"white_noise(): seed must be an integer, not {seed!r}")
    if not 0 <= int(seed) < 2**64:
        raise ModelError(f"white_noise(): seed must be in [0, 2**64), not {seed!r}")
    return _WhiteNoise(power, sample_time, int(seed))


_FACTORIES: dict[str, Callable[..., Signal]] = {
    "constant": constant,
    "step": step,
    "impulse": impulse,
    "ramp": ramp,
    "sine": sine,
    "damped_sine": damped_sine,
    "table": table,
    "white_noise": white_noise,
}
_ALLOWED = ", ".join(_FACTORIES)


# --- conversion and parsing --------------------------------------------------------------------


def as_signal(value: object) -> Signal:
    """Turn what a user gives as an input into a :class:`Signal`.

    Parameters
    ----------
    value : Signal, float, str or callable
        A signal is returned as it is; a number becomes :func:`constant`; text is read by
        :func:`parse_signal`; a function ``u(t)`` of one float returning a float is wrapped
        (it prints as ``<callable name>``, cannot be parsed back and has no breakpoints; on an
        array of times it is called once per time).

    Returns
    -------
    Signal

    Raises
    ------
    ModelError
        For any other type, or a non-finite number.
    ParseError
        If text cannot be read.

    Examples
    --------
    >>> as_signal(2), as_signal("step(1, t0=2)"), as_signal(step())
    (constant(2), step(1, t0=2), step(1))
    >>> def u(t):
    ...     return 1.0 if t < 1 else -1.0
    >>> as_signal(u)(np.array([0.0, 2.0]))
    array([ 1., -1.])
    >>> as_signal([1, 2])
    Traceback (most recent call last):
    ...
    bondsim.core.errors.ModelError: cannot use a list as an input signal; give a number, a signal
        such as step(1), its text, or a function u(t) (for sampled data, table(times, values))
    """
    if isinstance(value, Signal):
        return value
    if isinstance(value, str):
        return parse_signal(value)
    if _is_number(value):
        return constant(value)  # type: ignore[arg-type]
    if callable(value):
        return _Function(value)
    raise ModelError(
        f"cannot use a {type(value).__name__} as an input signal; give a number, a signal such "
        "as step(1), its text, or a function u(t) (for sampled data, table(times, values))"
    )


def check_span(signal: Signal, t0: float, t1: float, name: str) -> None:
    """Refuse an input that cannot be resolved over ``[t0, t1]`` with bounded work.

    A solver has to follow every period of a sine, every sample of noise and every jump of an
    input. Before a run starts, this estimates that work and the size of the values, so that a
    run that would take hours or overflow is refused at once:

    - samples: ``span/sample_time`` for :func:`white_noise`, periods times
      `bondsim.config.SIGNAL_POINTS_PER_PERIOD` for :func:`sine` and :func:`damped_sine`,
      summed over the terms; at most `bondsim.config.MAX_SIGNAL_SAMPLES`;
    - breakpoints inside the span (each restarts the solver): at most
      `bondsim.config.MAX_SIGNAL_BREAKPOINTS`; tables count theirs too;
    - elementary signals in the input (each is evaluated at every step): at most
      `bondsim.config.MAX_SIGNAL_TERMS`;
    - values: a bound of the signal over the span must stay within a double's range (a
      growing :func:`damped_sine`, a steep :func:`ramp`, sums of huge steps).

    Functions wrapped by :func:`as_signal` are not inspected.

    Parameters
    ----------
    signal : Signal
        The input, as :func:`as_signal` gives it.
    t0, t1 : float
        The time span of the run, finite, ``t0 <= t1``.
    name : str
        The input's name, for the message.

    Returns
    -------
    None

    Raises
    ------
    ModelError
        Naming the input and giving the estimated figure and the limit.
    TypeError
        If `signal` is not a Signal.

    Examples
    --------
    >>> check_span(sine(1, omega=100), 0.0, 10.0, "F")  # 159 periods: fine
    >>> check_span(white_noise(1, sample_time=1e-300), 0.0, 4.0, "F")
    Traceback (most recent call last):
    ...
    bondsim.core.errors.ModelError: input F = white_noise(1, sample_time=1e-300) needs about
        4e+300 samples over [0, 4], more than bondsim.config.MAX_SIGNAL_SAMPLES = 1e+07; use a
        coarser sample time, a lower frequency or a shorter run
    """
    if not isinstance(signal, Signal):
        raise TypeError(f"check_span() takes a Signal, not {type(signal).__name__}")
    t0, t1 = float(t0), float(t1)
    if not (math.isfinite(t0) and math.isfinite(t1) and t0 <= t1):
        raise ModelError(f"input {name}: the time span [{t0:g}, {t1:g}] must be finite and "
                         "increasing")
    span = f"[{t0:g}, {t1:g}]"
    leaves = list(_leaves(signal))
    if len(leaves) > config.MAX_SIGNAL_TERMS:
        raise ModelError(
            f"input {name} is made of {len(leaves)} signals, more than "
            f"bondsim.config.MAX_SIGNAL_TERMS = {config.MAX_SIGNAL_TERMS}; for sampled data use "
            "table(times, values)"
        )
    def shown() -> str:  # only for a message: the text of a long table takes a while
        text = _text(signal)
        return text if len(text) <= 80 else text[:77] + "..."

    def _count(n: float) -> str:
        return "an unbounded number of" if math.isinf(n) else f"about {n:.3g}"

    samples = sum(_samples(leaf, t0, t1) for leaf in leaves)  # inf, never an OverflowError
    if not samples <= config.MAX_SIGNAL_SAMPLES:
        raise ModelError(
            f"input {name} = {shown()} needs {_count(samples)} samples over {span}, more than "
            f"bondsim.config.MAX_SIGNAL_SAMPLES = {config.MAX_SIGNAL_SAMPLES:.3g}; use a coarser "
            "sample time, a lower frequency or a shorter run"
        )
    inside = sum(t0 < b < t1 for b in signal.breakpoints)
    if inside > config.MAX_SIGNAL_BREAKPOINTS:
        raise ModelError(
            f"input {name} = {shown()} jumps {inside} times inside {span}, more than "
            f"bondsim.config.MAX_SIGNAL_BREAKPOINTS = {config.MAX_SIGNAL_BREAKPOINTS}; resample "
            "it more coarsely or shorten the run"
        )
    bound = _bound(signal, t0, t1)
    if not bound <= _LARGEST:
        raise ModelError(
            f"input {name} = {shown()} reaches values beyond 1.8e308 over {span}; scale it down "
            "or shorten the run"
        )


_LARGEST = 1.7976931348623157e308
_GAUSS_PEAK = math.sqrt(-2.0 * math.log(2.0**-53))  # the largest |sample| Box-Muller gives


def _leaves(signal: Signal):
    """The elementary signals of `signal`, walked without recursion."""
    stack = [signal]
    while stack:
        node = stack.pop()
        if isinstance(node, _Sum):
            stack.extend(node.terms)
        elif isinstance(node, _Product):
            stack.extend(node.factors)
        elif isinstance(node, _Scaled):
            stack.append(node.signal)
        else:
            yield node


def _samples(leaf: Signal, t0: float, t1: float) -> float:
    if isinstance(leaf, _WhiteNoise):
        return (t1 - t0) / leaf.sample_time
    if isinstance(leaf, _Sine | _DampedSine):
        start = max(t0, leaf.t0) if isinstance(leaf, _Sine) else t0
        periods = abs(leaf.omega) * max(t1 - start, 0.0) / (2 * math.pi)
        return periods * config.SIGNAL_POINTS_PER_PERIOD
    return 0.0


def _bound(signal: Signal, t0: float, t1: float) -> float:
    """An upper bound of ``|signal(t)|`` on ``[t0, t1]`` (inf when it overflows)."""
    if isinstance(signal, _Sum):
        return sum(_bound(term, t0, t1) for term in signal.terms)
    if isinstance(signal, _Product):
        return math.prod(_bound(factor, t0, t1) for factor in signal.factors)
    if isinstance(signal, _Scaled):
        return abs(signal.factor) * _bound(signal.signal, t0, t1)
    if isinstance(signal, _Constant):
        return abs(signal.value)
    if isinstance(signal, _Step | _Sine):
        return abs(signal.amplitude)
    if isinstance(signal, _Impulse):
        return abs(signal.area / signal.width)
    if isinstance(signal, _Ramp):
        return abs(signal.slope) * max(t1 - signal.t0, 0.0)
    if isinstance(signal, _DampedSine):
        try:
            return abs(signal.amplitude) * math.exp(max(signal.m * t0, signal.m * t1))
        except OverflowError:
            return math.inf
    if isinstance(signal, _Table):
        ends = [abs(signal._at(t0)), abs(signal._at(t1))] if signal.extrapolate == "linear" \
            else []
        return max([*map(abs, signal.values), *ends])
    if isinstance(signal, _WhiteNoise):
        return math.sqrt(signal.power / signal.sample_time) * _GAUSS_PEAK
    return 0.0  # a wrapped function: unknown


def parse_signal(text: str) -> Signal:
    """Read the text form of a signal (its ``repr``) without executing it.

    The grammar is a whitelist: numbers, unary ``-`` and ``+``, ``+ - *`` between signals and
    numbers, parentheses, and calls of the factories ``constant, step, impulse, ramp, sine,
    damped_sine, table, white_noise`` with numeric arguments, positional or by keyword.
    ``table`` takes two lists of numbers and, as its ``extrapolate`` keyword only, a quoted
    word. Nothing else is accepted: no other names, attributes, strings, lambdas or operators.
    A bare number reads as ``constant(number)``.

    Parameters
    ----------
    text : str
        E.g. ``"0.5*sine(2, omega=3) + step(1, t0=1)"``. Line breaks count as spaces, so columns
        count characters from the start of `text`.

    Returns
    -------
    Signal
        Equal to the signal whose ``repr`` is `text`.

    Raises
    ------
    ParseError
        With the column at fault, if the text is empty, longer than
        `bondsim.config.MAX_SIGNAL_LENGTH`, nested deeper than
        `bondsim.config.MAX_EXPRESSION_DEPTH`, not valid
        syntax, or uses anything outside the whitelist, or if a factory refuses its arguments.
    ModelError
        If `text` is not a str.

    Examples
    --------
    >>> parse_signal("0.5*sine(2, omega=3) + step(1, t0=1)")
    0.5*sine(2, omega=3) + step(1, t0=1)
    >>> parse_signal("-2")
    constant(-2)
    >>> parse_signal("step(1).__class__")
    Traceback (most recent call last):
    ...
    bondsim.core.errors.ParseError: column 1: attribute access is not allowed: 'step(1).__class__';
        a signal is a number or a call of constant, step, impulse, ramp, sine, damped_sine, table,
        white_noise
    """
    if not isinstance(text, str):
        raise ModelError(f"parse_signal() reads text, not {type(text).__name__}")
    return _SignalParser(text).parse()


_KINDS = {"table": {"times": "list", "values": "list", "extrapolate": "word"}}


@cache
def _signature(factory: Callable[..., Signal]) -> inspect.Signature:
    return inspect.signature(factory)  # once per factory: it costs more than the parse itself

Number = int | float


class _SignalParser(WhitelistParser):
    """The signal dialect of the shared whitelist parser: calls of the factories, + - *."""

    noun = "signal text"
    within = "a signal"
    length_limit = "MAX_SIGNAL_LENGTH"
    operators = {"+": operator.add, "-": operator.sub, "*": operator.mul}
    # Every binary operator is walked along the left spine, so that a long sum does not count
    # as deep nesting; the ones outside `operators` are refused on the way.
    chains = (("+", "-", "*", "/", "**", "//", "%", "@", "<<", ">>", "|", "&", "^"),)
    keywords = True
    hint = f"a signal is a number or a call of {_ALLOWED}"
    callee_message = "only the signal factories can be called, by name"
    forbidden = {
        "conditional": "conditional expressions are not allowed",
        "list": "lists are allowed only as table(times, values)",
        "tuple": "lists are allowed only as table(times, values)",
    }

    def quote(self, node: Any) -> str:
        """The text of `node`, shortened and quoted for a message."""
        text = self.fragment(node)
        text = text if len(text) <= 60 else text[:57] + "..."
        return f'"{text}"' if "'" in text else f"'{text}'"

    def finish(self, value: Signal | Number, node: Any) -> Signal:
        return value if isinstance(value, Signal) else self.build(constant, (value,), {}, node)

    def name(self, ident: str, node: Any) -> Signal:
        if ident in _FACTORIES:
            raise self.error(node, f"'{ident}' is a signal; call it, e.g. {ident}(1)")
        raise self.refuse(node, f"unknown name '{ident}'")

    def operator_message(self, symbol: str, unary: bool) -> str:
        if unary:
            return "only unary minus is allowed"
        return "only + - * are allowed between signals and numbers"

    def arguments_message(self, ident: str) -> str:
        return "* and ** arguments are not allowed"

    def constant_message(self, value: object, kind: str | None) -> str:
        return f"{kind or 'constants like this'} are not allowed"

    def combine(self, symbol: str, left: Signal | Number, right: Signal | Number, node: Any):
        apply = self.operators[symbol]
        if isinstance(left, Signal) or isinstance(right, Signal):
            try:
                value = apply(left, right)
            except ModelError as exc:
                raise self.error(node, f"{exc} in {self.quote(node)}") from None
            # Refused as soon as it is too long: each sum copies its terms, so an unbounded
            # one costs quadratic time.
            if len(_terms(value)) > config.MAX_SIGNAL_TERMS:
                raise self.error(node, f"a sum of more than {config.MAX_SIGNAL_TERMS} "
                                 "signals; for sampled data use table(times, values)")  # fmt: skip
            return value
        try:
            value = apply(float(left), float(right))
        except OverflowError:
            value = math.inf
        if not math.isfinite(value):
            raise self.error(node, f"number out of range: {self.quote(node)}")
        return value

    def number(self, value: Number, node: Any) -> Number:
        if not self.finite_double(value):
            raise self.error(node, f"number out of range: {self.quote(node)}")
        return value

    def function(self, ident: str, node: Any) -> Callable[..., Signal]:
        if ident not in _FACTORIES:
            raise self.error(
                node, f"unknown signal '{ident}' in {self.quote(node)}; allowed: {_ALLOWED}"
            )
        return _FACTORIES[ident]

    def call(self, name: str, factory: Callable[..., Signal], args: list, kwargs: dict,
             node: Any, depth: int) -> Signal:  # fmt: skip
        try:
            bound = _signature(factory).bind(*args, **kwargs)
        except TypeError as exc:
            raise self.error(node, f"{name}(): {exc}: {self.quote(node)}") from None
        for parameter, argument in bound.arguments.items():
            kind = _KINDS.get(name, {}).get(parameter, "number")
            bound.arguments[parameter] = self.argument(name, parameter, kind, argument, depth)
        return self.build(factory, bound.args, bound.kwargs, node)

    def argument(self, name: str, parameter: str, kind: str, node: Any, depth: int) -> Any:
        where = f"{name}(): {parameter} must be"
        if kind == "list":
            items = self.items(node)
            if items is None:
                raise self.error(node, f"{where} a list of numbers: {self.quote(node)}")
            return [self.argument(name, parameter, "number", item, depth) for item in items]
        word = self.word(node)
        if kind == "word":
            if word is None:
                raise self.error(node, f"{where} a quoted word: {self.quote(node)}")
            return word
        if word is not None:
            raise self.error(node, f"{where} a number, not a string: {self.quote(node)}")
        value = self.visit(node, depth + 1)
        if isinstance(value, Signal):
            raise self.error(node, f"{where} a number, not a signal: {self.quote(node)}")
        return value

    def build(self, factory: Callable[..., Signal], args, kwargs, node: Any) -> Signal:
        try:
            return factory(*args, **kwargs)
        except ModelError as exc:
            raise self.error(node, f"{exc} in {self.quote(node)}") from None
