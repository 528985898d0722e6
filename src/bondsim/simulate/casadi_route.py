"""The fast route: a System integrated by CasADi's CVODES or IDAS, with no Python in the loop.

The state equations, residuals and outputs are translated once from sympy to CasADi's scalar
expressions (SX), with every input signal written as an expression of time (`step`, `sine`,
`table`, ... and their sums and products) and the parameters kept as a run-time vector, so
that one translation serves a whole sweep. CasADi differentiates the translation itself (a
sparse Jacobian) and hands it to SUNDIALS' CVODES (explicit state equations) or IDAS (models
that keep algebraic variables). From `bondsim.config.JIT_FROM` unknowns on, a run met again
has its integrator compiled to machine code with the system's C compiler, in the background
(`bondsim.simulate.jit`: the runs take CasADi's virtual machine until the library is ready);
the compiled integrator is kept in an in-process cache weakly keyed by the System and, when
`bondsim.config.JIT_CACHE` names a folder, the library on disk under a hash of the model's
translated content, so that a later process loads it instead of compiling again.

What the route does not cover, it declines with a reason (`Unsupported`), and `simulate` then
takes the Python route and records the reason in ``res.stats["reason"]``: pivots of the
state selection that hold an algebraic variable, inputs that are Python callables or noise,
functions without a CasADi counterpart, a non-default code back end. Events and the switches
of piecewise functions are located between this route's runs
(`bondsim.simulate.casadi_events`). A run that fails on this route (a solver
error, a non-finite value, the step limit) is repeated on the Python route, which names the
time and the expression at fault.
"""

from __future__ import annotations

import contextlib
import contextvars
import functools
import hashlib
import itertools
import math
import os
import shlex
import shutil
import tempfile
import weakref
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np
import sympy
from sympy.functions.elementary.piecewise import ExprCondPair

from .. import config
from ..core.errors import optional_import
from ..core.expressions import as_expression
from ..core.system import System
from .options import SolverOptions

__all__ = ["CasadiModel", "Unsupported", "casadi_model", "register", "short_of_jump",
           "without_compilation"]


class Unsupported(Exception):
    """Why a model or a run cannot take the CasADi route (the message says it).

    Parameters
    ----------
    reason : str

    Examples
    --------
    >>> str(Unsupported("events are located by the Python route"))
    'events are located by the Python route'
    """


# --- sympy -> CasADi SX ------------------------------------------------------------------------

_UNARY = {
    sympy.sin: "sin", sympy.cos: "cos", sympy.tan: "tan", sympy.asin: "asin",
    sympy.acos: "acos", sympy.atan: "atan", sympy.sinh: "sinh", sympy.cosh: "cosh",
    sympy.tanh: "tanh", sympy.asinh: "asinh", sympy.acosh: "acosh", sympy.atanh: "atanh",
    sympy.exp: "exp", sympy.log: "log", sympy.erf: "erf",
}

class _Translation:
    """sympy expressions as CasADi SX, with every sub-expression of the parameters alone
    hoisted out: computed once per run (`hoisted`, in terms of the parameter vector) and read
    by the right-hand side as one number each (``R1/L1`` is a single value, not a division
    at every evaluation). Iterative, one translation per distinct sub-expression."""

    def __init__(self, ca: Any, leaves: dict, params: dict):
        self.ca, self.leaves, self.params = ca, leaves, params
        self.pure: dict = {}  # parameter-only node -> its SX in the parameters
        self.run: dict = {}  # any other node -> its SX in t, x, z, the hoisted values
        self.hoisted: list = []  # SX of the parameters, one per hoisted value
        self.symbols: list = []  # the hoisted values as symbols of the right-hand side
        self._index: dict = {}  # sympy expression -> its hoisted symbol

    def __call__(self, root: sympy.Basic) -> Any:
        self._walk(root)
        return self.value(root)

    def _walk(self, root: sympy.Basic) -> None:
        stack = [(root, False)]
        while stack:
            node, ready = stack.pop()
            if node in self.pure or node in self.run:
                continue
            if node.is_Symbol or node.is_Number or node.is_NumberSymbol or not node.args:
                if node in self.params:
                    self.pure[node] = self.params[node]
                elif node.is_Number or node.is_NumberSymbol:
                    self.pure[node] = _leaf(node, self.leaves)
                else:
                    self.run[node] = _leaf(node, self.leaves)
                continue
            if not ready:
                stack.append((node, True))
                stack.extend((a, False) for a in node.args
                             if a not in self.pure and a not in self.run)
                continue
            if isinstance(node, ExprCondPair):  # a pair, never a hoisted value
                self.run[node] = tuple(self.value(a) for a in node.args)
            elif all(a in self.pure for a in node.args):
                self.pure[node] = _operation(node, [self.pure[a] for a in node.args], self.ca)
            elif node.is_Add or node.is_Mul:
                fixed = [a for a in node.args if a in self.pure]
                moving = [self.run[a] for a in node.args if a not in self.pure]
                if fixed:
                    moving.insert(0, self._hoist(node.func(*fixed)))
                self.run[node] = _operation(node, moving, self.ca)
            else:
                self.run[node] = _operation(node, [self.value(a) for a in node.args], self.ca)

    def value(self, node: sympy.Basic) -> Any:
        """The node as the right-hand side reads it."""
        if node in self.run:
            return self.run[node]
        return self._hoist(node)

    def _hoist(self, node: sympy.Basic) -> Any:
        if node.is_Number:
            return _leaf(node, self.leaves)
        found = self._index.get(node)
        if found is None:
            if node not in self.pure:
                self._walk(node)
            found = self.ca.SX.sym(f"h{len(self.symbols)}")
            self._index[node] = found
            self.symbols.append(found)
            self.hoisted.append(self.pure[node])
        return found


def _leaf(node: sympy.Basic, leaves: dict) -> Any:
    if node in leaves:
        return leaves[node]
    if node is sympy.true or node is sympy.false:
        return 1.0 if node is sympy.true else 0.0
    if node.is_Symbol:
        raise Unsupported(f"the symbol {node} has no value")  # pragma: no cover - validated
    if node.is_Number or node.is_NumberSymbol:
        value = complex(node)
        if value.imag != 0 or not math.isfinite(value.real):
            raise Unsupported(f"the constant {node} is not a finite real number")
        return float(value.real)
    raise Unsupported(f"no CasADi counterpart for {node}")


def _operation(node: sympy.Basic, args: list, ca: Any) -> Any:
    if node.is_Add:
        total = args[0]
        for a in args[1:]:
            total = total + a
        return total
    if node.is_Mul:
        product = args[0]
        for a in args[1:]:
            product = product * a
        return product
    if node.is_Pow:
        base, exponent = args
        if node.exp == sympy.S.Half:
            return ca.sqrt(base)
        if node.exp.is_Integer and int(node.exp) == -1:
            return 1.0 / base
        if node.exp.is_Integer and abs(int(node.exp)) <= 8:
            k = int(node.exp)
            power = base
            for _ in range(abs(k) - 1):
                power = power * base
            return power if k > 0 else 1.0 / power
        return ca.power(base, exponent)
    piecewise = _piecewise(node, args, ca)
    if piecewise is not None:
        return piecewise
    name = _UNARY.get(node.func)
    if name is not None and len(args) == 1:
        return getattr(ca, name)(args[0])
    if node.func == sympy.atan2:
        return ca.atan2(*args)
    raise Unsupported(f"the function {node.func.__name__} in {_short(node)} has no CasADi "
                      "counterpart here")


def _piecewise(node: sympy.Basic, args: list, ca: Any) -> Any:
    """A piecewise function, a condition or a branch of a Piecewise in CasADi's terms
    (``if_else``, ``fmin``, ...), or None for any other node. Their switches are located as
    events by the run (`bondsim.simulate.casadi_events`), as on the Python route."""
    if isinstance(node, sympy.Heaviside):
        h0 = args[1] if len(args) > 1 else 0.5
        return ca.if_else(args[0] > 0, 1.0, ca.if_else(args[0] < 0, 0.0, h0))
    if isinstance(node, sympy.sign):
        return ca.sign(args[0])
    if isinstance(node, sympy.Abs):
        return ca.fabs(args[0])
    if isinstance(node, sympy.Min | sympy.Max):
        pick = ca.fmin if isinstance(node, sympy.Min) else ca.fmax
        value = args[0]
        for a in args[1:]:
            value = pick(value, a)
        return value
    if isinstance(node, sympy.floor):
        return ca.floor(args[0])
    if isinstance(node, sympy.ceiling):
        return ca.ceil(args[0])
    if isinstance(node, sympy.Piecewise):
        value = 0.0  # no branch taken: sympy's Piecewise is undefined there; never reached
        for expr, condition in reversed(args):
            value = ca.if_else(condition, expr, value)
        return value
    if isinstance(node, ExprCondPair):
        return tuple(args)
    relations = {sympy.StrictGreaterThan: "__gt__", sympy.StrictLessThan: "__lt__",
                 sympy.GreaterThan: "__ge__", sympy.LessThan: "__le__"}
    if type(node) in relations:
        return getattr(args[0], relations[type(node)])(args[1])
    if isinstance(node, sympy.And):
        value = args[0]
        for a in args[1:]:
            value = ca.logic_and(value, a)
        return value
    if isinstance(node, sympy.Or):
        value = args[0]
        for a in args[1:]:
            value = ca.logic_or(value, a)
        return value
    if isinstance(node, sympy.Not):
        return ca.logic_not(args[0])
    return None


def _short(expr: Any, limit: int = 60) -> str:
    text = str(expr)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def short_of_jump(grid: np.ndarray, t_now: float, edge: float, t_end: float) -> np.ndarray:
    """`grid` (output times of the stretch from `t_now` to `edge`, ending at `edge`) with its
    end moved 1e-12 of the time short of `edge` when `edge` is an input's jump before
    `t_end`: the last step's corrector then never evaluates the next piece (an error of the
    step's size times the jump, 1e-4 at rtol 1e-6 after a pulse), and the state moves on by
    1e-12 of the time at most.

    Parameters
    ----------
    grid : ndarray
    t_now, edge, t_end : float
        The stretch's start and end, and the run's end.

    Returns
    -------
    ndarray
        `grid` itself, or a copy with its last time moved.

    Examples
    --------
    >>> bool(short_of_jump(np.array([0.5, 1.0]), 0.0, 1.0, 2.0)[-1] < 1.0)
    True
    >>> float(short_of_jump(np.array([1.0, 2.0]), 0.0, 2.0, 2.0)[-1])  # the run's end stays
    2.0
    """
    short = max(np.nextafter(edge, t_now), edge - 1e-12 * max(1.0, abs(edge)))
    if edge >= t_end or short <= max(t_now, grid[-2] if grid.size > 1 else t_now):
        return grid
    moved = grid.copy()
    moved[-1] = short
    return moved


# --- input signals -> expressions of t ----------------------------------------------------------

_STEPS_PER_INTERVAL = 5000  # CVODES steps an output interval may take at least
_TABLE_POINTS = 1000  # table points written out as an expression; longer tables fall back


def _signal(signal: Any, t: Any, ca: Any, name: str) -> Any:
    """An input signal of `bondsim.signals` as a CasADi expression of `t`."""
    from . import signals as s

    if isinstance(signal, s._Constant):
        return signal.value
    if isinstance(signal, s._Step):
        return ca.if_else(t >= signal.t0, signal.amplitude, 0.0)
    if isinstance(signal, s._Impulse):
        on = ca.logic_and(t >= signal.t0, t < signal.t0 + signal.width)
        return ca.if_else(on, signal.area / signal.width, 0.0)
    if isinstance(signal, s._Ramp):
        return ca.if_else(t >= signal.t0, signal.slope * (t - signal.t0), 0.0)
    if isinstance(signal, s._Sine):
        wave = signal.amplitude * ca.sin(signal.omega * (t - signal.t0) + signal.phase)
        return ca.if_else(t >= signal.t0, wave, 0.0)
    if isinstance(signal, s._DampedSine):
        return (signal.amplitude * ca.exp(signal.m * t)
                * ca.sin(signal.omega * t + signal.phase))
    if isinstance(signal, s._Table):
        return _table(signal, t, ca, name)
    if isinstance(signal, s._Sum):
        parts = [_signal(term, t, ca, name) for term in signal.terms]
        total = parts[0]
        for part in parts[1:]:
            total = total + part
        return total
    if isinstance(signal, s._Scaled):
        return signal.factor * _signal(signal.signal, t, ca, name)
    if isinstance(signal, s._Product):
        parts = [_signal(factor, t, ca, name) for factor in signal.factors]
        product = parts[0]
        for part in parts[1:]:
            product = product * part
        return product
    if isinstance(signal, s._Function):
        raise Unsupported(f"input {name} is a Python callable, not an expression of t")
    raise Unsupported(f"input {name} is a {type(signal).__name__} signal, which has no "
                      "expression of t here")


def _table(signal: Any, t: Any, ca: Any, name: str) -> Any:
    """Linear interpolation through a table as a sum of clamped ramps (held, zero or extended
    linearly beyond its ends, as `bondsim.signals.table`)."""
    times, values = np.asarray(signal.times, float), np.asarray(signal.values, float)
    if times.size > _TABLE_POINTS:
        raise Unsupported(f"input {name} is a table of {times.size} points (more than "
                          f"{_TABLE_POINTS} are left to the Python route)")
    if times.size < 2 or np.any(np.diff(times) <= 0):
        raise Unsupported(f"input {name} is a table whose times do not increase strictly")
    slopes = np.diff(values) / np.diff(times)
    linear = signal.extrapolate == "linear"
    last = times.size - 2
    value = values[0]
    for k, slope in enumerate(slopes):
        low = t if (linear and k == last) else ca.fmin(t, times[k + 1])
        clamped = low if (linear and k == 0) else ca.fmax(low, times[k])
        value = value + slope * (clamped - times[k])
    if signal.extrapolate == "zero":
        inside = ca.logic_and(t >= times[0], t <= times[-1])
        value = ca.if_else(inside, value, 0.0)
    return value


# --- the compiled model ---------------------------------------------------------------------


@functools.lru_cache(maxsize=1)
def _compiler() -> str | None:
    for name in (os.environ.get("CC"), "gcc", "cc", "clang"):
        if name and shutil.which(name):
            return name
    return None


# Whether runs met again may be compiled to C (a sweep turns it off: its runs differ in
# their parameters, and one compilation costs more than many runs of the virtual machine).
_COMPILING = contextvars.ContextVar("bondsim_casadi_compiling", default=True)


# The run (1: the first, 2: the first met again) of a model, parameters and times from which
# its integrator is compiled to C in the background; at most _MAX_PENDING compilations run
# at once; gcc's flags besides -fPIC -shared (its default -O0: -O1 and -O2 took 2-8 s on the
# 256-state ladder for no measurable gain).
_COMPILE_FROM_RUN = 2
_MAX_PENDING = 2
_FLAGS: tuple[str, ...] = ()
_LOADS = itertools.count()


class without_compilation:  # noqa: N801 - a context manager read as a phrase
    """Runs inside this context take CasADi's virtual machine only (no C compilation, no
    disk cache), as a sweep's runs do.

    Examples
    --------
    >>> with without_compilation():
    ...     pass
    """

    def __enter__(self) -> None:
        self._token = _COMPILING.set(False)

    def __exit__(self, *exc: Any) -> None:
        _COMPILING.reset(self._token)


class CasadiModel:
    """A System's equations, inputs and outputs as CasADi functions, ready to integrate.

    Parameters
    ----------
    system : System
    signals : sequence of Signal
        The input signals of the runs (`bondsim.simulate.values.RunValues.signals`), written
        into the equations as expressions of time.
    jit : bool, optional
        Compile repeated runs to machine code; default from `bondsim.config.JIT_FROM`
        unknowns on (and only when a C compiler is found).

    Attributes
    ----------
    jit : bool
        Whether runs may be compiled to C: a run whose model, parameters, output times and
        options are met a second time (or are found in the disk cache) runs in an
        integrator compiled with the parameters folded in as constants.
    reason : str
        How the last run's integrator was made.

    Raises
    ------
    Unsupported
        When something of the model has no CasADi expression (the message says what).
    MissingDependency
        Without casadi (the ``[fast]`` extra).

    Examples
    --------
    >>> x, k = sympy.symbols("x k")
    >>> model = CasadiModel(System([x], [-k * x]), [])
    >>> model.jit, model.n_states
    (False, 1)
    """

    def __init__(self, system: System, signals: Sequence[Any], jit: bool | None = None):
        ca = optional_import("casadi", "fast", "the CasADi route")
        self.ca = ca
        self._system = weakref.ref(system)
        self.n_states, self.n_algebraic = len(system.states), len(system.algebraic)
        self.n_params = len(system.params)
        t = ca.SX.sym("t")
        x = ca.SX.sym("x", self.n_states)
        z = ca.SX.sym("z", self.n_algebraic)
        p = ca.SX.sym("p", self.n_params)
        leaves: dict = {system.time: t}
        leaves |= {s: x[i] for i, s in enumerate(system.states)}
        leaves |= {s: z[i] for i, s in enumerate(system.algebraic)}
        for symbol, signal in zip(system.inputs, signals):
            leaves[symbol] = _signal(signal, t, ca, symbol.name)
        translation = _Translation(ca, leaves, {s: p[i] for i, s in enumerate(system.params)})
        exprs = [*system.f, *system.residuals, *system.g]
        translated = [translation(as_expression(e)) for e in exprs]
        h = ca.vertcat(*translation.symbols) if translation.symbols else ca.SX.sym("h", 0)
        self.hoist = ca.Function("bondsim_hoist", [p], [ca.vertcat(*translation.hoisted)
                                                       if translation.hoisted else ca.SX(0, 1)])
        self.n_hoisted = len(translation.symbols)
        n, m = self.n_states, self.n_algebraic
        ode = ca.vertcat(*translated[:n]) if n else ca.SX(0, 1)
        alg = ca.vertcat(*translated[n:n + m]) if m else ca.SX(0, 1)
        outputs = translated[n + m:]
        u = ca.SX.sym("u", 0)
        empty = ca.SX(0, 1)
        plain = ca.Function("bondsim_dae", [t, x, z, h, u], [ode, alg, empty, empty],
                            ca.dyn_in(), ca.dyn_out())
        self.size = n + m
        self.dae = plain
        self.jit = self.size >= config.JIT_FROM if jit is None else jit
        self.reason = "CasADi's virtual machine"
        self._digest = hashlib.sha256(plain.serialize().encode() + ca.__version__.encode())
        self.outputs = ca.Function("bondsim_outputs", [t, x, z, h],
                                   [ca.vertcat(*outputs) if outputs else empty])
        self.jacobian = ca.Function("bondsim_jac", [t, x, z, h],
                                    [ca.jacobian(ca.vertcat(ode, alg), ca.vertcat(x, z))])
        self._integrators: dict = {}
        self._compiled: dict = {}
        self._seen: dict = {}
        self._jobs: dict = {}  # compilations to C running in the background, by run
        self._failed: dict = {}  # why a run's compilation failed (not tried again)
        self._last: tuple = (None, np.zeros(0))
        self._pattern: tuple | None = None
        self._translation: _Translation | None = translation
        self._located: dict = {}
        from .compiled import _switching_expressions

        self._switches = _switching_expressions([as_expression(e) for e in
                                                 [*system.f, *system.residuals]])
        # the switches' values as one function, kept when the model is shipped to a worker
        self._symbols = (t, x, z, p)
        self.switching = self.function(self._switches, "bondsim_switches", rates=True) \
            if self._switches and not self.n_algebraic else None

    @property
    def switches(self) -> list:
        """The expressions whose zeros are the jumps and kinks of the state equations (as
        `bondsim.simulate.compiled.CompiledSystem.switches` lists them).

        Examples
        --------
        >>> x = sympy.Symbol("x")
        >>> CasadiModel(System([x], [-sympy.sign(x - 1)]), []).switches
        [x - 1]
        >>> CasadiModel(System([x], [-x]), []).switches
        []
        """
        return self._switches

    def function(self, exprs: Sequence[Any], name: str = "bondsim_custom",
                 rates: bool = False) -> Any:
        """More expressions of the model's symbols as one CasADi function of
        ``(t, x, z, p)`` (p the parameter vector), returning a column.

        Parameters
        ----------
        exprs : sequence of sympy.Expr
        name : str, optional
        rates : bool, optional
            Return the expressions' time derivatives along the motion after them (the
            column then has twice their number of rows; an explicit model).

        Returns
        -------
        casadi.Function

        Raises
        ------
        Unsupported
            For an expression without a CasADi counterpart, or a model received by a worker
            process (whose translation was not shipped).

        Examples
        --------
        >>> x, k = sympy.symbols("x k")
        >>> fn = CasadiModel(System([x], [-k * x]), []).function([k * x**2])
        >>> float(fn(0.0, 3.0, [], 2.0))
        18.0
        """
        ca, translation = self.ca, self._translation
        if translation is None:
            raise Unsupported("the model's translation stayed in the process that made it")
        values = [translation(as_expression(e)) for e in exprs]
        column = ca.vertcat(*values) if values else ca.SX(0, 1)
        if translation.symbols:  # the hoisted values, as expressions of the parameters
            column = ca.substitute(column, ca.vertcat(*translation.symbols),
                                   ca.vertcat(*translation.hoisted))
        if rates and values:
            t, x, z, p = self._symbols
            ode = self.dae.call([t, x, z, self.hoist.call([p])[0], ca.SX(0, 1)])[0]
            column = ca.vertcat(column, ca.jacobian(column, t) + ca.jtimes(column, x, ode))
        return ca.Function(name, list(self._symbols), [column])

    @property
    def system(self) -> System | None:
        """The System this model was translated from, or None once nothing else holds it.

        Examples
        --------
        >>> x = sympy.Symbol("x")
        >>> system = System([x], [-x])
        >>> CasadiModel(system, []).system is system
        True
        """
        return self._system()

    def jacobian_at(self, t: float, y: np.ndarray, p: Sequence[float]):
        """The Jacobian of ``[f; r]`` in ``[x; z]`` at a point, as a scipy CSC matrix.

        Parameters
        ----------
        t : float
        y : ndarray
            States, then algebraic variables.
        p : sequence of float
            The parameter vector.

        Returns
        -------
        scipy.sparse.csc_matrix

        Examples
        --------
        >>> x, k = sympy.symbols("x k")
        >>> model = CasadiModel(System([x], [-k * x**2]), [])
        >>> model.jacobian_at(0.0, np.array([3.0]), [2.0]).toarray()
        array([[-12.]])
        """
        from scipy.sparse import csc_matrix

        rows, cols, values, size = self.jacobian_entries(t, y, p)
        return csc_matrix((values, (rows, cols)), shape=(size, size))

    def jacobian_entries(self, t: float, y: np.ndarray, p: Sequence[float]) -> tuple:
        """The structurally nonzero entries of the Jacobian of ``[f; r]`` in ``[x; z]``.

        Parameters
        ----------
        t, y, p
            As for `jacobian_at`.

        Returns
        -------
        tuple
            ``(rows, cols, values, size)``.

        Examples
        --------
        >>> x, v = sympy.symbols("x v")
        >>> rows, cols, values, size = CasadiModel(System([x, v], [v, -x]), []).jacobian_entries(
        ...     0.0, np.zeros(2), [])
        >>> rows.tolist(), cols.tolist(), values.tolist(), size
        ([1, 0], [0, 1], [-1.0, 1.0], 2)
        """
        if self._pattern is None:
            rows, cols = self.jacobian.sparsity_out(0).get_triplet()
            self._pattern = (np.asarray(rows, dtype=int), np.asarray(cols, dtype=int))
        n = self.n_states
        buffer, evaluate = self.jacobian.buffer()
        arguments = [np.array([float(t)]), np.ascontiguousarray(y[:n], dtype=float),
                     np.ascontiguousarray(y[n:], dtype=float), self.hoisted(p).copy()]
        for i, array in enumerate(arguments):
            buffer.set_arg(i, memoryview(array))
        values = np.zeros(self._pattern[0].size)
        buffer.set_res(0, memoryview(values))
        evaluate()
        return self._pattern[0], self._pattern[1], values, self.size

    def hoisted(self, p: Sequence[float]) -> np.ndarray:
        """The values the right-hand side reads for a parameter vector (each sub-expression of
        the parameters alone, computed once).

        Parameters
        ----------
        p : sequence of float
            The parameter vector, in the order of the System's parameters.

        Returns
        -------
        ndarray

        Examples
        --------
        >>> x, R, L = sympy.symbols("x R L")
        >>> system = System([x], [-R / L * x])
        >>> [s.name for s in system.params]
        ['L', 'R']
        >>> CasadiModel(system, []).hoisted([0.5, 2.0]).tolist()
        [-4.0]
        """
        key = tuple(p)
        if key != self._last[0]:
            values = self.hoist(np.asarray(p, dtype=float).reshape(-1))
            self._last = (key, np.asarray(values, dtype=float).reshape(-1))
        return self._last[1]

    def integrate(self, t0: float, times: np.ndarray, y0: np.ndarray, p: Sequence[float],
                  options: SolverOptions, stiff: bool,
                  out: np.ndarray | None = None) -> tuple[np.ndarray, dict]:
        """The states (and algebraic variables) at `times`, from `y0` at `t0`.

        Parameters
        ----------
        t0 : float
        times : ndarray
            Output times after `t0`, increasing.
        y0 : ndarray
            States, then the first guess of the algebraic variables.
        p : sequence of float
            The parameter vector.
        options : SolverOptions
            Tolerances and step limits.
        stiff : bool
            BDF (stiff) or Adams (non-stiff) formulas for CVODES.
        out : ndarray, optional
            Where to write the states of a model without algebraic variables (one row per
            time, C-contiguous), saving a copy.

        Returns
        -------
        values : ndarray
            One row per time.
        counts : dict
            ``nfev``, ``njev``, ``nlu``, ``steps``, ``rejected`` of the solver.

        Raises
        ------
        RuntimeError
            When the solver fails (CasADi's message).

        Examples
        --------
        >>> x = sympy.Symbol("x")
        >>> model = CasadiModel(System([x], [-x]), [])
        >>> values, counts = model.integrate(0.0, np.array([1.0]), np.array([1.0]), [],
        ...                                  SolverOptions(), stiff=False)
        >>> round(float(values[-1, 0]), 6), counts["steps"] > 0
        (0.367879, True)
        """
        n = self.n_states
        h = self.hoisted(p)
        solver, folded = self._integrator(float(t0), np.asarray(times, dtype=float), options,
                                          stiff, h)
        # CasADi's numeric buffers: the arrays are read and written in place, with no
        # conversion of the results through CasADi's matrix type
        buffer, evaluate = solver.buffer()
        arguments = [np.ascontiguousarray(y0[:n], dtype=float),
                     np.ascontiguousarray(y0[n:], dtype=float),
                     np.zeros(0) if folded else h.copy()]
        for i, array in enumerate(arguments):
            buffer.set_arg(i, memoryview(array))
        direct = (out is not None and not self.n_algebraic and out.shape == (times.size, n)
                  and out.flags.c_contiguous)
        xf = out if direct else np.empty((times.size, n))  # column-major n x times
        zf = np.empty((times.size, self.n_algebraic))
        buffer.set_res(0, memoryview(xf))
        buffer.set_res(1, memoryview(zf))
        evaluate()
        if buffer.ret():
            raise RuntimeError(f"CasADi's {'IDAS' if self.n_algebraic else 'CVODES'} failed")
        stats = buffer.stats()
        counts = {"nfev": int(stats.get("nfevals", 0)), "njev": int(stats.get("n_call_jacF", 0)),
                  "nlu": int(stats.get("nlinsetups", 0)), "steps": int(stats.get("nsteps", 0)),
                  "rejected": int(stats.get("netfails", 0)) + int(stats.get("nncfails", 0))}
        return (xf if direct or not self.n_algebraic else np.hstack([xf, zf])), counts

    def state_at(self, t0: float, y0: np.ndarray, t1: float, p: Sequence[float],
                 options: SolverOptions, stiff: bool) -> np.ndarray:
        """The states (then the algebraic variables) at `t1` from `y0` at `t0`, by the one
        integrator of `span_solver` for every such span. Event location calls it often.

        Parameters
        ----------
        t0 : float
        y0 : ndarray
            States, then (a model with algebraic variables) a guess of those.
        t1 : float
        p : sequence of float
        options : SolverOptions
        stiff : bool

        Returns
        -------
        ndarray

        Raises
        ------
        RuntimeError
            When the solver fails.

        Examples
        --------
        >>> x = sympy.Symbol("x")
        >>> model = CasadiModel(System([x], [-x]), [])
        >>> y = model.state_at(0.0, np.array([1.0]), 2.0, [], SolverOptions(), False)
        >>> round(float(y[0]), 6)
        0.135335
        """
        if t1 == t0:
            return np.array(y0, dtype=float)
        n = self.n_states
        solver = self.span_solver(options, stiff)
        y0 = np.asarray(y0, dtype=float)
        q = self.span_parameters(p, t0, t1)
        if not self.n_algebraic:
            return np.asarray(solver(x0=y0[:n], p=q)["xf"], dtype=float).reshape(-1)
        found = solver(x0=y0[:n], z0=y0[n:], p=q)
        return np.concatenate([np.asarray(found["xf"], dtype=float).reshape(-1),
                               np.asarray(found["zf"], dtype=float).reshape(-1)])

    def span_parameters(self, p: Sequence[float], t0: float, t1: float) -> np.ndarray:
        """The parameter vector of `span_solver` for the span from `t0` to `t1`.

        Parameters
        ----------
        p : sequence of float
        t0, t1 : float

        Returns
        -------
        ndarray
            The hoisted values, then the span's start and length.

        Examples
        --------
        >>> x, k = sympy.symbols("x k")
        >>> CasadiModel(System([x], [-2 * k * x]), []).span_parameters([3.0], 1.0, 1.5).tolist()
        [-6.0, 1.0, 0.5]
        """
        return np.concatenate([self.hoisted(p), [float(t0), float(t1) - float(t0)]])

    def span_solver(self, options: SolverOptions, stiff: bool) -> Any:
        """One CasADi integrator for any span: the equations in the scaled time
        ``s = (t - t0)/(t1 - t0)`` from 0 to 1, the span's start and length the last two
        entries of its parameters (`span_parameters`); CVODES, or IDAS for a model with
        algebraic variables (inputs ``x0``, ``z0``, ``p``; outputs ``xf``, ``zf``). Built
        once per model and options.

        Parameters
        ----------
        options : SolverOptions
        stiff : bool

        Returns
        -------
        casadi.Function

        Examples
        --------
        >>> x = sympy.Symbol("x")
        >>> model = CasadiModel(System([x], [-x]), [])
        >>> solver = model.span_solver(SolverOptions(), False)
        >>> found = solver(x0=1.0, p=model.span_parameters([], 0.0, 1.0))["xf"]
        >>> round(float(found), 6)
        0.367879
        """
        ca = self.ca
        key = (options.rtol, options.atol, options.max_step, options.first_step,
               options.max_steps, stiff)
        solver = self._located.get(key)
        if solver is None:
            s = ca.SX.sym("s")
            x = ca.SX.sym("x", self.n_states)
            z = ca.SX.sym("z", self.n_algebraic)
            q = ca.SX.sym("q", self.n_hoisted + 2)
            start, length = q[self.n_hoisted], q[self.n_hoisted + 1]
            ode, alg = self.dae.call([start + s * length, x, z, q[:self.n_hoisted],
                                      ca.SX(0, 1)])[:2]
            opts = self._options(replace(options, max_step=math.inf, first_step=None), stiff,
                                 1)
            dae = {"t": s, "x": x, "p": q, "ode": length * ode}
            if self.n_algebraic:
                dae |= {"z": z, "alg": alg}
            solver = _bounded(self._located)[key] = ca.integrator(
                "bondsim_locate", self._plugin, dae, 0.0, [1.0], opts)
        return solver

    def _integrator(self, t0: float, times: np.ndarray, options: SolverOptions, stiff: bool,
                    h: np.ndarray) -> tuple[Any, bool]:
        """A CasADi integrator for one grid, and whether its parameters are folded in.

        The first run of a grid gets an integrator of CasADi's virtual machine, with the
        parameters as an input (cached: a sweep reuses it run after run). A run met again
        with the same parameters starts compiling an integrator with them as constants to C
        in the background, and the runs after it take that integrator once it is ready
        (also kept on disk, where the next process finds it at its first run)."""
        key = (t0, hashlib.sha1(times.tobytes()).hexdigest(), times.size, options.rtol,
               options.atol, options.max_step, options.first_step, options.max_steps, stiff)
        if self.jit and _COMPILING.get():  # `_folded` says which integrator runs, and why
            folded_key = key + (h.tobytes(),)
            found = self._compiled.get(folded_key)
            if found is not None:
                return found, True
            seen = self._seen.pop(folded_key, 0) + 1
            _bounded(self._seen)[folded_key] = seen
            solver = self._folded(folded_key, t0, times, options, stiff, h,
                                  compile=seen >= _COMPILE_FROM_RUN)
            if solver is not None:
                _bounded(self._compiled)[folded_key] = solver
                return solver, True
        else:
            self.reason = "CasADi's virtual machine"
        found = self._integrators.get(key)
        if found is not None:
            return found, False
        solver = self.ca.integrator("bondsim", self._plugin, self.dae, t0, times,
                                    self._options(options, stiff, times.size))
        _bounded(self._integrators)[key] = solver
        return solver, False

    @property
    def _plugin(self) -> str:
        return "idas" if self.n_algebraic else "cvodes"

    def _options(self, options: SolverOptions, stiff: bool, intervals: int) -> dict[str, Any]:
        # CVODES counts its steps per output interval: the run's budget spread over them (at
        # least _STEPS_PER_INTERVAL each), so that a solution running away fails soon; the
        # run then goes to the Python route, which counts the whole run's steps.
        per_interval = max(_STEPS_PER_INTERVAL, -(-int(options.max_steps) // max(intervals, 1)))
        opts: dict[str, Any] = {"abstol": options.atol, "reltol": options.rtol,
                                "max_num_steps": min(per_interval, int(options.max_steps)),
                                "disable_internal_warnings": True}
        if math.isfinite(options.max_step):
            opts["max_step_size"] = float(options.max_step)
        if options.first_step is not None:
            opts["step0"] = float(options.first_step)
        if not self.n_algebraic and not stiff:
            opts["linear_multistep_method"] = "adams"
        return opts

    def _folded(self, key: tuple, t0: float, times: np.ndarray, options: SolverOptions,
                stiff: bool, h: np.ndarray, compile: bool) -> Any:
        """The compiled integrator with the parameters folded in: from the disk cache, or
        from a compilation in the background once it is done; None until then (and without
        a compiler). With `compile`, a compilation not yet started is started: its C source
        written here, the compiler run as a child process (`bondsim.simulate.jit`)."""
        digest = self._digest.copy()
        digest.update(repr(key[:1] + key[2:-1]).encode() + times.tobytes() + h.tobytes())
        name = digest.hexdigest()[:32]
        folder = _cache_folder()
        path = os.path.join(folder, f"casadi-{name}.so") if folder else None
        job = self._jobs.get(key)
        if job is None and path and os.path.exists(path):
            solver = self._load(path, self._folded_dae(h), t0, times,
                                self._options(options, stiff, times.size))
            if solver is not None:
                with contextlib.suppress(OSError):
                    os.utime(path)  # recently used: kept when the cache is pruned
                self.reason = "an integrator compiled to C, loaded from the disk cache"
                return solver
            # a damaged entry is compiled again
        compiler = _compiler()
        if key in self._failed or compiler is None or (job is None and not compile):
            self.reason = self._failed.get(key) or (
                "CasADi's virtual machine (" + ("no C compiler found" if compiler is None
                else "compiled to C in the background when run again with the same "
                "parameters and times") + ")")
            return None
        opts = self._options(options, stiff, times.size)
        if job is None:
            self._start_compiling(key, name, compiler, self._folded_dae(h), t0, times, opts)
            return None
        done = job.poll()
        if done is None:
            self.reason = ("CasADi's virtual machine (the integrator is being compiled to C "
                           "in the background)")
            return None
        del self._jobs[key]
        solver = self._load(job.library, self._folded_dae(h), t0, times, opts) if done \
            else None
        if solver is None:
            error = job.error or "the compiled library could not be loaded"
            job.remove()
            _bounded(self._failed)[key] = f"CasADi's virtual machine (the C compiler " \
                                          f"failed: {error})"
            self.reason = self._failed[key]
            return None
        self.reason = (f"an integrator compiled to C with {compiler} in the background "
                       f"({job.elapsed:.2f} s)")
        if path:
            _store(folder, path, job.library)
        job.remove()  # loaded: CasADi keeps a copy of the library
        return solver

    def _folded_dae(self, h: np.ndarray) -> Any:
        """The DAE function with the hoisted parameter values as constants."""
        ca = self.ca
        args = self.dae.sx_in()
        values = self.dae.call([args[0], args[1], args[2], ca.DM(h), args[4]])
        return ca.Function("bondsim_dae", [args[0], args[1], args[2], ca.SX.sym("p", 0),
                                           args[4]], values, ca.dyn_in(), ca.dyn_out())

    def _start_compiling(self, key: tuple, name: str, compiler: str, dae: Any, t0: float,
                         times: np.ndarray, opts: dict) -> None:
        """Write the C source of the integrator's functions (what CasADi's JIT would compile)
        and start the compiler on it in a child process."""
        from .jit import Compilation, running, without_duplicates, work_folder

        if running() >= _MAX_PENDING:
            self.reason = (f"CasADi's virtual machine ({_MAX_PENDING} compilations to C "
                           "already running in this process)")
            return
        ca = self.ca
        try:
            integrator = ca.integrator("bondsim", self._plugin, dae, t0, times, opts)
            generator = ca.CodeGenerator(f"bondsim_{name}")
            for function in integrator.get_function():
                generator.add(integrator.get_function(function))
            source = generator.generate(work_folder() + os.sep)
            with open(source, encoding="utf-8") as handle:
                text = without_duplicates(handle.read())
            with open(source, "w", encoding="utf-8") as handle:
                handle.write(text)
            library = os.path.join(work_folder(), f"bondsim_{name}.so")
            _bounded(self._jobs)[key] = Compilation(source, library, compiler, _FLAGS)
        except (RuntimeError, OSError) as error:
            text = str(error).strip().splitlines()
            _bounded(self._failed)[key] = (f"CasADi's virtual machine (the C compiler could "
                                           f"not start: {text[-1] if text else 'no message'})")
            self.reason = self._failed[key]
            return
        self.reason = ("CasADi's virtual machine (the integrator is being compiled to C in "
                       "the background)")

    def _load(self, library: str, dae: Any, t0: float, times: np.ndarray,
              opts: dict) -> Any:
        """The integrator of CasADi's JIT on a compiled `library` (made from the source that
        `_start_compiling` wrote for the same `dae`, times and options): CasADi writes that
        source again, its "compiler" does nothing and its "linker" copies the library; None
        when the library does not load."""
        from .jit import work_folder

        name = f"bondsim_{os.getpid()}_{next(_LOADS)}"
        opts = opts | {
            "jit": True, "compiler": "shell", "jit_name": name, "jit_temp_suffix": False,
            "jit_cleanup": False,
            "jit_options": {"compiler": "true", "verbose": False, "cleanup": False,
                            "linker": "sh -c 'cp \"$0\" \"$3\"' " + shlex.quote(library),
                            "directory": work_folder() + os.sep}}
        try:
            return self.ca.integrator("bondsim", self._plugin, dae, t0, times, opts)
        except RuntimeError:
            return None
        finally:  # CasADi's copy of the source, in the current folder: not needed
            with contextlib.suppress(OSError):
                os.remove(f"{name}.c")

    def outputs_at(self, t: np.ndarray, y: np.ndarray, p: Sequence[float]) -> np.ndarray:
        """The outputs at each time (one row per time), in one call of the mapped function.

        Parameters
        ----------
        t : ndarray
        y : ndarray
            States then algebraic variables, one row per time.
        p : sequence of float

        Returns
        -------
        ndarray

        Examples
        --------
        >>> x, y = sympy.symbols("x y")
        >>> model = CasadiModel(System([x], [-x], outputs=[y], g=[2 * x]), [])
        >>> model.outputs_at(np.array([0.0, 1.0]), np.array([[1.0], [3.0]]), []).tolist()
        [[2.0], [6.0]]
        """
        count = t.size
        n = self.n_states
        width = int(self.outputs.size1_out(0))
        if not width or not count:
            return np.zeros((count, width))
        mapped = self.outputs.map(count)
        p_all = np.repeat(self.hoisted(p).reshape(-1, 1), count, axis=1)
        value = mapped(t.reshape(1, -1), y[:, :n].T, y[:, n:].T, p_all)
        return np.asarray(value, dtype=float).reshape(width, count).T

    _TRANSIENT = ("ca", "_integrators", "_compiled", "_seen", "_jobs", "_failed", "_last",
                  "_pattern", "_digest", "_translation", "_symbols", "_located", "choices")

    def __getstate__(self) -> dict:
        state = {k: v for k, v in self.__dict__.items() if k not in self._TRANSIENT}
        state["_system"] = None  # the worker's own System is the one to keep it for
        state["_digest"] = self._digest.hexdigest()
        return state

    def __setstate__(self, state: dict) -> None:
        digest = state.pop("_digest")
        self.__dict__.update(state)
        self.ca = optional_import("casadi", "fast", "the CasADi route")
        self._digest = hashlib.sha256(digest.encode())
        self._system = lambda: None
        self._integrators, self._compiled, self._seen = {}, {}, {}
        self._jobs, self._failed = {}, {}
        self._last = (None, np.zeros(0))
        self._pattern = None
        self._translation, self._symbols, self._located = None, None, {}


def _bounded(cache: dict, size: int = 16) -> dict:
    """`cache`, its oldest entry dropped when it holds `size` entries."""
    if len(cache) >= size:
        cache.pop(next(iter(cache)))
    return cache


def _store(folder: str, path: str, library: str) -> None:
    """Copy a compiled library into the disk cache (atomically), then prune the cache to
    `bondsim.config.JIT_CACHE_MB`, least recently used first."""
    try:
        os.makedirs(folder, mode=0o700, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=folder, suffix=".tmp")
        os.close(handle)
        try:
            shutil.copyfile(library, temporary)
            os.replace(temporary, path)
        except OSError:
            os.remove(temporary)
            raise
        entries = [os.path.join(folder, f) for f in os.listdir(folder)
                   if f.startswith("casadi-") and f.endswith((".so", ".bin"))]
        entries.sort(key=os.path.getmtime)
        total = sum(os.path.getsize(f) for f in entries)
        while entries and total > config.JIT_CACHE_MB * 2**20:
            oldest = entries.pop(0)
            total -= os.path.getsize(oldest)
            os.remove(oldest)
    except OSError:
        pass  # no disk cache: the next process compiles again


def _cache_folder() -> str | None:
    folder = config.JIT_CACHE
    if not folder:
        return None
    return os.path.expanduser(str(folder))


# Models by System, then by the input signals they were translated with; weakly keyed. A
# model that cannot be translated is kept as its `Unsupported`, so it is not tried again.
_MODELS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def casadi_model(system: System, signals: Sequence[Any]) -> CasadiModel:
    """The CasADi translation of `system` with these input signals, cached per System.

    Parameters
    ----------
    system : System
    signals : sequence of Signal
        One per input of the System.

    Returns
    -------
    CasadiModel

    Raises
    ------
    Unsupported
        When the model or an input cannot be written for CasADi.
    MissingDependency
        Without casadi.

    Examples
    --------
    >>> x = sympy.Symbol("x")
    >>> system = System([x], [-x])
    >>> casadi_model(system, []) is casadi_model(system, [])
    True
    """
    entry = _MODELS.setdefault(system, {})
    try:
        key: Any = tuple(signals)
        hash(key)
    except TypeError:
        key = None
    found = entry.get(key) if key is not None else None
    if isinstance(found, Unsupported):
        raise found
    if found is not None:
        return found
    try:
        model = CasadiModel(system, signals)
    except Unsupported as reason:
        if key is not None:
            entry[key] = reason
        raise
    if key is not None:
        entry[key] = model
    return model


def register(system: System, signals: Sequence[Any], model: CasadiModel) -> None:
    """Make `model` the cached translation of `system` with these signals (a sweep's worker
    process receives the translation with the System, and uses it instead of translating).

    Parameters
    ----------
    system : System
    signals : sequence of Signal
    model : CasadiModel

    Examples
    --------
    >>> import pickle
    >>> x = sympy.Symbol("x")
    >>> system = pickle.loads(pickle.dumps(System([x], [-x])))  # as a worker receives it
    >>> model = pickle.loads(pickle.dumps(casadi_model(System([x], [-x]), [])))
    >>> register(system, [], model)
    >>> casadi_model(system, []) is model
    True
    """
    try:
        key = tuple(signals)
        hash(key)
    except TypeError:
        return
    model._system = weakref.ref(system)
    _MODELS.setdefault(system, {})[key] = model
