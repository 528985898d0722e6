"""`System`, the hub every front end produces, and its linear model `LinearSystem`."""

from __future__ import annotations

import importlib
import math
import numbers
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy

from .. import config
from .collector import collector_paused
from .derivatives import jacobian as _jacobian
from .derivatives import jacobian_entries
from .derivatives import sparse_matrix as _matrix
from .energy import Energy, Entropy
from .errors import ModelError, optional_import
from .expressions import as_expression
from .sparse import frozen_sparse
from .symbols import derivative_symbol, resolve_values, symbols_checked, symbols_in, t

__all__ = ["System", "LinearSystem", "FrozenDict", "Symbols"]


class Symbols(tuple):
    """The names of a System's states, inputs, outputs or algebraic variables: an immutable
    sequence of symbols that also compares equal to a list of the same symbols.

    Examples
    --------
    >>> x, v = sympy.symbols("x v")
    >>> Symbols([x, v]) == [x, v], Symbols([x, v]) == (x, v)
    (True, True)
    """

    def __eq__(self, other: object) -> bool:
        if isinstance(other, list):
            other = tuple(other)
        return tuple.__eq__(self, other)

    def __ne__(self, other: object) -> bool:
        result = self.__eq__(other)
        return result if result is NotImplemented else not result

    __hash__ = tuple.__hash__

    def __repr__(self) -> str:
        return repr(list(self))

    def __add__(self, other: Any) -> Any:
        if isinstance(other, list):
            return list(self) + other
        return tuple.__add__(self, other)


def _symbols(items: Sequence[Any] | None, what: str) -> Symbols:
    if isinstance(items, str):
        raise TypeError(f"{what} must be a sequence of names or symbols, got the string {items!r}")
    out = []
    for item in items or ():
        if isinstance(item, str):
            item = sympy.Symbol(item)
        if not isinstance(item, sympy.Symbol):
            raise ModelError(f"{what} must be given as names or sympy symbols, got {item!r}")
        out.append(item)
    return Symbols(out)


def _column(exprs: Any, length: int, what: str) -> sympy.ImmutableMatrix:
    if exprs is None:
        exprs = []
    if isinstance(exprs, str):
        raise TypeError(f"{what} must be a sequence of expressions, got the string {exprs!r}")
    if isinstance(exprs, sympy.MatrixBase):
        entries = list(exprs)
    else:
        entries = [as_expression(e) for e in exprs]
    if len(entries) != length:
        raise ModelError(f"{what} has {len(entries)} entries, expected {length}")
    return sympy.ImmutableMatrix(len(entries), 1, entries) if entries else \
        sympy.ImmutableMatrix.zeros(0, 1)


class FrozenDict(dict):
    """A dict that refuses changes: the mappings a System holds (parameters, dependent states).

    Examples
    --------
    >>> d = FrozenDict({"k": 1})
    >>> d["k"] = 2
    Traceback (most recent call last):
    ...
    TypeError: this mapping belongs to an immutable System; use System.replace(...)
    """

    def _refuse(self, *args: Any, **kwargs: Any) -> None:
        raise TypeError("this mapping belongs to an immutable System; use System.replace(...)")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = _refuse
    __ior__ = _refuse

    def __reduce__(self):
        return (FrozenDict, (dict(self),))


_BACKENDS = ("analysis", "simulate", "io", "control", "viz", "export")


def _backend(module: str):
    """The back-end module ``bondsim.<module>``, imported on first use.

    This is the only way the hub reaches a back end: its few convenience methods
    (`System.simulate`, `System.equilibrium`, the analyses of `LinearSystem`) delegate here,
    so that ``import bondsim.core`` loads no back end and imports stay one-way.
    """
    found = sys.modules.get(f"bondsim.{module}")  # a repeated call: no import machinery
    if found is not None and module.partition(".")[0] in _BACKENDS:
        return found
    if module.partition(".")[0] not in _BACKENDS:
        raise ValueError(f"{module!r} is not a back end of bondsim")
    return importlib.import_module(f"bondsim.{module}")


def _numeric_at(system: System, point: dict) -> bool:
    """Whether the point makes a DAE numeric: every symbol of its equations other than the
    algebraic variables has a number."""
    known = set(point) | set(system.algebraic)
    free = set().union(*(M.free_symbols for M in (system.f, system.g, system.residuals)))
    return free <= known and all(as_expression(v).is_number for v in point.values())


def _check_default(symbol: sympy.Symbol, value: Any) -> Any:
    """A parameter default as given, refused when it is NaN, infinite or complex."""
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, bool):
        raise TypeError(f"parameter {symbol.name}: a default must be a number or expression, "
                        f"not {value!r}")
    if isinstance(value, numbers.Number) and not isinstance(value, sympy.Basic):
        if isinstance(value, numbers.Complex) and not isinstance(value, numbers.Real):
            raise ModelError(f"parameter {symbol.name} = {value!r}: complex values are not "
                             "allowed")
        if not math.isfinite(float(value)):
            raise ModelError(f"parameter {symbol.name} = {value!r}: give a finite number")
        return value
    expr = as_expression(value)
    if expr.has(sympy.nan, sympy.zoo, sympy.oo, -sympy.oo) or (
            expr.is_number and expr.is_real is False):
        raise ModelError(f"parameter {symbol.name} = {expr}: give a finite real value")
    return value


@dataclass(frozen=True, eq=False, init=False)
class System:
    """A symbolic state-space model: ``dx/dt = f(x, u, p, t)``, ``y = g(x, u, p, t)``.

    When the model cannot be reduced to explicit ODEs it also has algebraic variables `z` and
    residuals ``0 = r(x, z, u, p, t)`` (a semi-explicit DAE); `f` and `g` may then contain `z`.

    A System is an immutable value: assigning an attribute raises `AttributeError`, and
    `replace` returns a changed copy. Back ends cache what they derive from it (compiled code,
    Jacobians) themselves, keyed weakly on the object; equal-looking Systems are distinct
    objects (identity hash).

    Parameters
    ----------
    states : list of sympy.Symbol or str
    f : sequence of sympy.Expr
        One expression per state.
    inputs, outputs : list of sympy.Symbol or str, optional
    g : sequence of sympy.Expr, optional
        One expression per output.
    params : dict, optional
        Parameter symbol (or name) -> default value or None. Free symbols of the equations that
        are not states, inputs, algebraic variables or time are parameters without default.
        Defaults that are NaN, infinite or complex are refused.
    algebraic : list of sympy.Symbol, optional
    residuals : sequence of sympy.Expr, optional
        One per algebraic variable.
    dependent : dict, optional
        States eliminated by constraints (derivative causality), symbol -> expression of the
        remaining states and inputs.
    energy : Energy or dict, optional
        Energy terms for audits (`bondsim.core.energy.Energy`), or their mapping form
        ``{"stored": {name: energy}, "supplied": {name: power}, "dissipated": {name: power}}``.
    name : str, optional
    entropy : Entropy or dict, optional
        Entropy terms for the second-law audit (`bondsim.core.energy.Entropy`), or their
        mapping form ``{"stored": {...}, "exchanged": {...}, "produced": {...}}``.
    pseudo : bool, optional
        True for a pseudo bond graph (efforts times flows are not powers: temperature and
        heat flow, pressure and mass flow), whose energy audit is refused.

    Attributes
    ----------
    states, inputs, outputs, algebraic : Symbols
        Immutable sequences of sympy symbols (equal to lists of the same symbols).
    f, g, residuals : sympy.ImmutableMatrix
        Column vectors.
    params, dependent : dict (read-only)
    energy : Energy or None
    entropy : Entropy or None
    pseudo : bool
    time : sympy.Symbol
        The time symbol ``t``.

    Raises
    ------
    ModelError
        For a name used twice, a parameter that is also a state or input, an equation that is
        undefined for every value of its variables (a division by zero), or a bad default.
    TypeError
        For arguments of the wrong type.

    Examples
    --------
    >>> x, v, F, m, k = sympy.symbols("x v F m k")
    >>> sys = System([x, v], [v, (F - k * x) / m], inputs=[F])
    >>> sys.params
    {k: None, m: None}
    >>> print(sys)
    System: 2 states [x, v], 1 input [F], 0 outputs []
      dx/dt = v
      dv/dt = (F - k*x)/m
    >>> sys.replace(params={"k": 4}).params
    {k: 4, m: None}
    >>> sys.name = "other"
    Traceback (most recent call last):
    ...
    dataclasses.FrozenInstanceError: cannot assign to field 'name'
    """

    states: tuple[sympy.Symbol, ...]
    f: sympy.ImmutableMatrix
    inputs: tuple[sympy.Symbol, ...]
    outputs: tuple[sympy.Symbol, ...]
    g: sympy.ImmutableMatrix
    params: FrozenDict
    algebraic: tuple[sympy.Symbol, ...]
    residuals: sympy.ImmutableMatrix
    dependent: FrozenDict
    energy: Energy | None
    name: str | None
    time: sympy.Symbol = field(repr=False)
    entropy: Entropy | None = None
    pseudo: bool = False

    def __init__(
        self,
        states: Sequence[Any],
        f: Sequence[Any],
        inputs: Sequence[Any] | None = None,
        outputs: Sequence[Any] | None = None,
        g: Sequence[Any] | None = None,
        params: Mapping[Any, Any] | None = None,
        algebraic: Sequence[Any] | None = None,
        residuals: Sequence[Any] | None = None,
        dependent: Mapping[sympy.Symbol, sympy.Expr] | None = None,
        energy: Energy | Mapping[str, Any] | None = None,
        name: str | None = None,
        entropy: Entropy | Mapping[str, Any] | None = None,
        pseudo: bool = False,
    ):
        if name is not None and not isinstance(name, str):
            raise TypeError(f"name must be a string, got {name!r}")
        if params is not None and not isinstance(params, Mapping):
            raise TypeError(f"params must be a mapping of name -> default, got {params!r}")
        if dependent is not None and not isinstance(dependent, Mapping):
            raise TypeError(f"dependent must be a mapping of state -> expression, got "
                            f"{dependent!r}")
        setattr_ = object.__setattr__
        setattr_(self, "states", _symbols(states, "states"))
        setattr_(self, "inputs", _symbols(inputs, "inputs"))
        setattr_(self, "outputs", _symbols(outputs, "outputs"))
        setattr_(self, "algebraic", _symbols(algebraic, "algebraic variables"))
        setattr_(self, "f", _column(f, len(self.states), "f"))
        setattr_(self, "g", _column(g, len(self.outputs), "g"))
        setattr_(self, "residuals", _column(residuals, len(self.algebraic), "residuals"))
        setattr_(self, "dependent", FrozenDict(
            {(sympy.Symbol(x) if isinstance(x, str) else x): as_expression(h)
             for x, h in (dependent or {}).items()}))
        setattr_(self, "energy", Energy.coerce(energy))
        setattr_(self, "name", name)
        setattr_(self, "time", t)
        if not isinstance(pseudo, bool):
            raise TypeError(f"pseudo must be True or False, got {pseudo!r}")
        setattr_(self, "entropy", Entropy.coerce(entropy))
        setattr_(self, "pseudo", pseudo)
        self._check_names()
        free = self._check_defined()
        setattr_(self, "params", FrozenDict(self._collect_params(params or {}, free)))

    def replace(self, **changes: Any) -> System:
        """A new, validated System with some fields changed.

        Parameters
        ----------
        **changes
            Any of the constructor's arguments (`states`, `f`, `inputs`, `outputs`, `g`,
            `params`, `algebraic`, `residuals`, `dependent`, `energy`, `name`, `entropy`,
            `pseudo`). `params` updates
            the defaults of the parameters it names (by name or symbol) and keeps the others;
            the other fields replace the old value.

        Returns
        -------
        System

        Raises
        ------
        TypeError
            For a keyword that is not a field.
        ModelError
            For a parameter that is not in the model (when the equations stay the same), or
            anything the constructor refuses.

        Examples
        --------
        >>> x, k = sympy.symbols("x k")
        >>> sys = System([x], [-k * x], params={"k": 1})
        >>> sys.replace(params={"k": 3}).params
        {k: 3}
        >>> sys.replace(f=[-k * x**3], name="cubic").f
        Matrix([[-k*x**3]])
        """
        fields_ = ("states", "f", "inputs", "outputs", "g", "params", "algebraic", "residuals",
                   "dependent", "energy", "name", "entropy", "pseudo")
        unknown = sorted(set(changes) - set(fields_))
        if unknown:
            raise TypeError(f"System.replace() got unknown field(s) {', '.join(unknown)}; "
                            f"fields: {', '.join(fields_)}")
        values = {name: getattr(self, name) for name in fields_}
        if "params" in changes:
            given = changes.pop("params") or {}
            if not isinstance(given, Mapping):
                raise TypeError(f"params must be a mapping of name -> default, got {given!r}")
            equations_change = {"f", "g", "residuals", "dependent"} & set(changes)
            if equations_change:
                keyed = {sympy.Symbol(k) if isinstance(k, str) else k: v
                         for k, v in given.items()}
            else:
                keyed = resolve_values(given, list(self.params), "parameter")
            values["params"] = dict(self.params) | keyed
        values |= changes
        return System(**values)

    def _check_names(self) -> None:
        seen: dict[str, str] = {}
        for role, symbols in (
            ("state", self.states),
            ("input", self.inputs),
            ("algebraic variable", self.algebraic),
            ("output", self.outputs),
        ):
            for s in symbols:
                if s == self.time:
                    raise ModelError(f"{role} {s.name!r}: 't' is time; rename the {role}")
                if s.name in seen:
                    raise ModelError(f"name {s.name!r} is used twice: {seen[s.name]} and {role}")
                seen[s.name] = role

    def _check_defined(self) -> set[sympy.Symbol]:
        """Refuse equations undefined for every value (a division by a zero constant); the
        free symbols of the equations (found in the same walk)."""
        rows = [self.f.flat(), self.g.flat(), self.residuals.flat()]
        free, index = symbols_checked((e for row in rows for e in row), _UNDEFINED)
        if index is None:
            return free
        names = [derivative_symbol(x).name for x in self.states]
        names += [f"output {y.name}" for y in self.outputs]
        names += [f"residual of {z.name}" for z in self.algebraic]
        expr = [e for row in rows for e in row][index]
        raise ModelError(
            f"{names[index]} = {sympy.sstr(expr)} is undefined for every value of its "
            "variables (a division by zero: a zero parameter, modulus, compliance or "
            "inertance?)"
        )

    def _collect_params(self, given: Mapping[Any, Any], free: set[sympy.Symbol]
                        ) -> dict[sympy.Symbol, Any]:
        """The parameters: those `given` (checked), then the other `free` symbols of the
        equations and of the dependent states, sorted by name."""
        taken = set(self.states) | set(self.inputs) | set(self.algebraic) | {self.time}
        params: dict[sympy.Symbol, Any] = {}
        for key, value in given.items():
            if isinstance(key, str):
                symbol = sympy.Symbol(key)
            elif isinstance(key, sympy.Symbol):
                symbol = key
            else:
                raise TypeError(f"parameter keys must be names or symbols, got {key!r}")
            if symbol in taken:
                raise ModelError(f"{symbol} is a parameter and also a state, input or variable")
            params[symbol] = _check_default(symbol, value)
        if self.dependent:
            free = free | symbols_in(self.dependent.values())
        for symbol in sorted(free - taken - params.keys(), key=lambda s: s.name):
            params[symbol] = None
        return params

    @property
    def is_dae(self) -> bool:
        """True when the model keeps algebraic variables with residuals."""
        return bool(self.algebraic)

    def __repr__(self) -> str:
        kind = "DAE" if self.is_dae else "ODE"
        return (
            f"<System {self.name or ''}{' ' if self.name else ''}{kind}: "
            f"states {self.states}, inputs {self.inputs}, outputs {self.outputs}>"
        )

    def __str__(self) -> str:
        def listing(symbols):
            return f"[{', '.join(s.name for s in symbols)}]"

        def count(n, word):
            return f"{n} {word}{'' if n == 1 else 's'}"

        lines = [
            f"System{' ' + self.name if self.name else ''}: "
            f"{count(len(self.states), 'state')} {listing(self.states)}, "
            f"{count(len(self.inputs), 'input')} {listing(self.inputs)}, "
            f"{count(len(self.outputs), 'output')} {listing(self.outputs)}"
        ]
        for x, fx in zip(self.states, self.f):
            lines.append(f"  {derivative_symbol(x).name} = {sympy.sstr(fx)}")
        for z, r in zip(self.algebraic, self.residuals):
            lines.append(f"  0 = {sympy.sstr(r)}    (algebraic {z.name})")
        for y, gy in zip(self.outputs, self.g):
            lines.append(f"  {y.name} = {sympy.sstr(gy)}")
        if self.dependent:
            lines.append("  dependent states (fixed by constraints, e.g. derivative causality):")
            for x, h in self.dependent.items():
                lines.append(f"    {x.name} = {sympy.sstr(h)}")
        return "\n".join(lines)

    @collector_paused
    def linearize(
        self,
        x0: Mapping[Any, Any] | Sequence[Any] | None = None,
        u0: Mapping[Any, Any] | Sequence[Any] | None = None,
        z0: Mapping[Any, Any] | Sequence[Any] | None = None,
        params: Mapping[Any, Any] | None = None,
    ) -> LinearSystem:
        """Linear model at an operating point (it need not be an equilibrium).

        Parameters
        ----------
        x0, u0 : mapping or sequence, optional
            State and input values by name, symbol or position; missing ones are zero. Values
            may be numbers or symbolic expressions.
        z0 : mapping or sequence, optional
            Values of the algebraic variables of a DAE; solved from the residuals if omitted.
        params : mapping, optional
            Parameter values put in at the point (names or symbols), the other parameters at
            their defaults (``params={}``: every default); without it the parameters stay
            symbols. When the point is then numeric, a DAE's algebraic variables are
            eliminated numerically: a chain of links with hundreds of them linearizes in a
            fraction of a second.

        Returns
        -------
        LinearSystem
            Symbolic A, B, C, D, differentiated entry by entry (sparse), with this system's
            names and parameters.

        Raises
        ------
        ModelError
            For unknown names, or a Jacobian that is undefined at the point.

        Examples
        --------
        >>> x, v, F, m, k = sympy.symbols("x v F m k")
        >>> sys = System([x, v], [v, (F - k * x**3) / m], inputs=[F])
        >>> sys.linearize(x0={"x": 1}).A
        Matrix([
        [       0, 1],
        [-3*k/m, 0]])
        >>> sys.linearize(x0={"x": 1}, params={"k": 2, "m": 1}).A
        Matrix([
        [ 0, 1],
        [-6, 0]])
        """
        point = {x: 0 for x in self.states} | {u: 0 for u in self.inputs}
        for given, symbols, what in ((x0, self.states, "state"), (u0, self.inputs, "input")):
            for symbol, value in resolve_values(given, symbols, what).items():
                try:  # text ("T0") is parsed safely; an object sympy cannot read is refused
                    point[symbol] = as_expression(value)
                except sympy.SympifyError:
                    raise ModelError(f"{what} {symbol} = {value!r}: expected a number or an "
                                     "expression") from None
        if params is not None:
            chosen = {p: v for p, v in self.params.items() if v is not None}
            chosen |= resolve_values(params, list(self.params), "parameter")
            point |= {p: as_expression(v) for p, v in chosen.items()}
        if self.is_dae:
            A = _jacobian(self.f, self.states)
            B = _jacobian(self.f, self.inputs)
            C = _jacobian(self.g, self.states)
            D = _jacobian(self.g, self.inputs)
            A, B, C, D, point = self._eliminate_algebraic(A, B, C, D, point, z0)
            matrices = [self._at(M, point, name) for M, name in zip((A, B, C, D), "ABCD")]
        else:  # from the entries to the matrices at the point, no sparse matrix in between
            f, g = self.f.flat(), self.g.flat()
            matrices = [
                self._entries_at(jacobian_entries(exprs, wrt), len(exprs), len(wrt), point,
                                 name)
                for exprs, wrt, name in ((f, self.states, "A"), (f, self.inputs, "B"),
                                         (g, self.states, "C"), (g, self.inputs, "D"))]
        return LinearSystem(
            *matrices, states=self.states, inputs=self.inputs, outputs=self.outputs,
            params=self.params,
        )

    def simulate(self, t: Any, **kwargs: Any):
        """Integrate the model over time; see `bondsim.simulate.run.simulate`.

        Parameters
        ----------
        t : float or array
            A number ``T``: the interval [0, T] on the default output grid; an array: those
            output times (a run with events adds each event's instant).
        **kwargs
            ``x0``, ``inputs``, ``params``, ``options`` (`SolverOptions`) or ``method``,
            ``rtol``, ``atol``, ``max_step``, ``events``, ``z0``, ``backend``: the keywords of
            `bondsim.simulate.run.simulate`.

        Returns
        -------
        SimResult

        Examples
        --------
        >>> x, k = sympy.symbols("x k")
        >>> res = System([x], [-k * x]).simulate(1, x0={"x": 1}, params={"k": 2})
        >>> round(float(res["x"][-1]), 4)  # exp(-2)
        0.1353
        """
        return _backend("simulate.run").simulate(self, t, **kwargs)

    def to_fmu(self, path: Any, fmi_version: str = "2.0", kind: str = "me", **kwargs: Any):
        """Write the model as an FMU (FMI 2.0 or 3.0, ME or CS); see
        `bondsim.export.to_fmu`.

        Parameters
        ----------
        path : str or path-like
            The ``.fmu`` file.
        fmi_version : {"2.0", "3.0"}
        kind : {"me", "cs"}
            Model Exchange or Co-Simulation.
        **kwargs
            ``params``, ``x0``, ``events``, ``units``, ``name``, ``description``,
            ``stop_time``, ``tolerance``, ``compile``, ``compiler``.

        Returns
        -------
        FMUExport

        Examples
        --------
        >>> import tempfile, pathlib
        >>> x = sympy.Symbol("x")
        >>> with tempfile.TemporaryDirectory() as d:
        ...     fmu = System([x], [-x]).to_fmu(pathlib.Path(d) / "m.fmu", compile=False)
        >>> fmu.fmi_version, fmu.kind
        ('2.0', 'me')
        """
        return _backend("export.fmu").to_fmu(self, path, fmi_version, kind, **kwargs)

    def to_c(self, directory: Any, **kwargs: Any):
        """Write the model as a C99 module (``model.h``, ``model.c``, ``main.c``); see
        `bondsim.export.to_c`.

        Parameters
        ----------
        directory : str or path-like
        **kwargs
            ``params``, ``x0``, ``events``, ``name``.

        Returns
        -------
        list of Path

        Examples
        --------
        >>> import tempfile
        >>> x = sympy.Symbol("x")
        >>> with tempfile.TemporaryDirectory() as d:
        ...     [p.name for p in System([x], [-x]).to_c(d)]
        ['model.h', 'model.c', 'main.c']
        """
        return _backend("export.c_code").to_c(self, directory, **kwargs)

    def _eliminate_algebraic(self, A, B, C, D, point, z0):
        z = self.algebraic
        given = resolve_values(z0, z, "algebraic variable")
        Rz = _jacobian(self.residuals, z)
        if _numeric_at(self, point):
            return self._eliminate_numerically(A, B, C, D, Rz, point, given)
        if len(given) < len(z):
            residuals = [r.xreplace(point | given) for r in self.residuals]
            missing = [s for s in z if s not in given]
            try:
                solutions = sympy.solve(residuals, missing, dict=True)
            except NotImplementedError:
                solutions = []
            if not solutions:
                raise ModelError(
                    f"cannot solve the residuals for {', '.join(s.name for s in missing)} at "
                    "the operating point; give their values with z0="
                )
            given |= solutions[0]
        point = point | given
        Fz, Gz = _jacobian(self.f, z), _jacobian(self.g, z)
        Rx, Ru = (_jacobian(self.residuals, v) for v in (self.states, self.inputs))
        Rz = sympy.Matrix(Rz).xreplace(point)
        n = len(self.states)
        # an inverse by elimination: far cheaper than a determinant check, and LU solves
        # swell the expressions
        rhs = sympy.Matrix.hstack(sympy.Matrix(Rx), sympy.Matrix(Ru)).xreplace(point)
        try:
            X = Rz.inv() * rhs
        except (ValueError, ZeroDivisionError, NotImplementedError):
            raise ModelError(
                "the residuals are singular in the algebraic variables at the operating point "
                "(index > 1)"
            ) from None
        Xx, Xu = X[:, :n], X[:, n:]
        Fz, Gz = sympy.Matrix(Fz).xreplace(point), sympy.Matrix(Gz).xreplace(point)
        A = sympy.Matrix(A) - Fz * Xx
        B = sympy.Matrix(B) - Fz * Xu
        C = sympy.Matrix(C) - Gz * Xx
        D = sympy.Matrix(D) - Gz * Xu
        return A, B, C, D, point

    def _eliminate_numerically(self, A, B, C, D, Rz, point, given):
        """`_eliminate_algebraic` at a numeric point: the algebraic variables by Newton on
        the residuals, then z = -Rz^-1 (Rx x + Ru u) by a numeric (sparse) solve."""
        from scipy.sparse import csc_matrix
        from scipy.sparse.linalg import spsolve

        z = self.algebraic
        values = np.array([float(given.get(s, 0.0)) for s in z])

        def numbers(M, at):
            rows, cols, data = [], [], []
            for (i, j), v in M.todok().items():
                rows.append(i)
                cols.append(j)
                data.append(float(v.xreplace(at)))
            return csc_matrix((data, (rows, cols)), shape=M.shape)

        def solve(M, rhs):
            out = spsolve(M, rhs)
            return out.reshape(rhs.shape) if np.ndim(rhs) > 1 else out

        for _ in range(50):
            at = point | dict(zip(z, values))
            r = np.array([float(e.xreplace(at)) for e in self.residuals])
            if not np.all(np.isfinite(r)):
                raise ModelError("the residuals are undefined at the operating point")
            if np.max(np.abs(r), initial=0.0) <= 1e-12 * (1 + np.max(np.abs(values))):
                break
            step = solve(numbers(Rz, at), r)
            if not np.all(np.isfinite(step)):
                raise ModelError("the residuals are singular in the algebraic variables at "
                                 "the operating point (index > 1)")
            values = values - step
        else:
            raise ModelError("cannot solve the residuals for the algebraic variables at the "
                             "operating point; give their values with z0=")
        point = point | dict(zip(z, values))
        jz = numbers(Rz, point)
        rhs = np.hstack([numbers(_jacobian(self.residuals, v), point).toarray()
                         for v in (self.states, self.inputs)])
        X = solve(jz, rhs) if rhs.size else rhs
        n = len(self.states)
        Fz, Gz = (numbers(_jacobian(M, z), point).toarray() for M in (self.f, self.g))
        out = []
        for M, E, cols in ((A, Fz, slice(0, n)), (B, Fz, slice(n, None)),
                           (C, Gz, slice(0, n)), (D, Gz, slice(n, None))):
            out.append(sympy.Matrix(numbers(M, point).toarray() - E @ X[:, cols]))
        return (*out, point)

    @staticmethod
    def _at(M: sympy.MatrixBase, point: dict, name: str) -> sympy.MatrixBase:
        return System._entries_at(M.todok(), M.rows, M.cols, point, name)

    @staticmethod
    def _entries_at(entries: dict, rows: int, cols: int, point: dict, name: str
                    ) -> sympy.MatrixBase:
        """The matrix of `entries` (nonzero, row by row) at `point`: dense when small, else
        the immutable sparse matrix `LinearSystem` keeps (built once, by `frozen_sparse`)."""
        dense = rows * cols <= config.DENSE_LIMIT
        at = {}
        # a dense matrix is checked in row-major order (the first undefined entry named)
        for (i, j), value in sorted(entries.items()) if dense else entries.items():
            # most entries of a large model are untouched: nothing to put in, nothing to check
            if not _untouched(value, point):
                value = value.xreplace(point)
                if value.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
                    raise ModelError(
                        f"{name}[{i}, {j}] is undefined at the operating point ({value}); "
                        "linearize at another point"
                    )
            if not (value.is_Number and not value):  # what a sparse matrix drops: 0 and 0.0
                at[i, j] = value
        if dense:
            return _matrix(rows, cols, at)
        return frozen_sparse(rows, cols, at)

    def equilibrium(self, u0: Any = None, guess: Any = None, params: Any = None, *,
                    fix: Any = None, free: Any = None) -> dict:
        """States where f(x, u0) = 0; see `bondsim.analysis.equilibrium`.

        Parameters
        ----------
        u0 : mapping, optional
            Input values by name or symbol; missing inputs are zero.
        guess : mapping, optional
            Starting point of the numeric search, by state name.
        params : mapping, optional
            Parameter values by name or symbol, put in before solving.
        fix, free : optional
            A trim: known states, inputs or outputs, and the inputs or parameters to solve
            for.

        Examples
        --------
        >>> x, F, k = sympy.symbols("x F k")
        >>> System([x], [F - k * x], inputs=[F]).equilibrium(u0={"F": 2})
        {x: 2/k}
        """
        equilibrium = _backend("analysis.equilibrium").equilibrium
        return equilibrium(self, u0=u0, guess=guess, params=params, fix=fix, free=free)

    def _repr_latex_(self) -> str:
        latex = _backend("io.latex").to_latex(self, environment="aligned")
        return f"$${latex}$$"


@dataclass(frozen=True, eq=False, init=False)
class LinearSystem:
    """``dx/dt = A x + B u``, ``y = C x + D u``, symbolic (sympy) or numeric (numpy).

    An immutable value like `System`: its matrices are `sympy.ImmutableMatrix` or read-only
    numpy arrays, and assigning an attribute raises `AttributeError`.

    Parameters
    ----------
    A, B, C, D : array_like or sympy.Matrix
        Lists, numpy arrays or sympy matrices. Entries with symbols keep all four symbolic.
    states, inputs, outputs : list of str or sympy.Symbol, optional
        Names; default ``x0, x1, ...``, ``u0, ...``, ``y0, ...``.
    params : dict, optional
        Parameter symbol -> default value or None, used by `numeric`.

    Examples
    --------
    >>> m, k = sympy.symbols("m k")
    >>> lin = LinearSystem([[0, 1], [-k / m, 0]], [[0], [1 / m]], [[1, 0]], [[0]])
    >>> A, B, C, D = lin.numeric({"m": 2, "k": 8})
    >>> A
    array([[ 0.,  1.],
           [-4.,  0.]])
    """

    A: Any
    B: Any
    C: Any
    D: Any
    states: tuple[sympy.Symbol, ...]
    inputs: tuple[sympy.Symbol, ...]
    outputs: tuple[sympy.Symbol, ...]
    params: FrozenDict

    def __init__(
        self,
        A: Any,
        B: Any,
        C: Any,
        D: Any,
        states: Sequence[Any] | None = None,
        inputs: Sequence[Any] | None = None,
        outputs: Sequence[Any] | None = None,
        params: Mapping[Any, Any] | None = None,
    ):
        given = (A, B, C, D)
        matrices = [self._as_matrix(M) for M in given]
        symbolic = any(isinstance(M, sympy.MatrixBase) for M in matrices)
        if symbolic:  # from what was given, so that integers stay exact
            matrices = [
                M if isinstance(M, sympy.MatrixBase)
                else sympy.Matrix(np.asarray(raw, dtype=object).reshape(M.shape).tolist())
                if np.size(raw) else sympy.zeros(*M.shape)
                for M, raw in zip(matrices, given)
            ]
        matrices = [_frozen_matrix(M) for M in matrices]
        setattr_ = object.__setattr__
        for name, M in zip("ABCD", matrices):
            setattr_(self, name, M)
        n, m, p = self.A.shape[0], self.B.shape[1], self.C.shape[0]
        expected = {"A": (n, n), "B": (n, m), "C": (p, n), "D": (p, m)}
        for (name, shape), M in zip(expected.items(), matrices):
            if tuple(M.shape) != shape:
                raise ModelError(f"{name} has shape {tuple(M.shape)}, expected {shape}")
        for attr, given_names, size, prefix in (("states", states, n, "x"),
                                                ("inputs", inputs, m, "u"),
                                                ("outputs", outputs, p, "y")):
            names = _symbols(given_names, attr) or Symbols(
                sympy.Symbol(f"{prefix}{i}") for i in range(size))
            if len(names) != size:
                raise ModelError(f"{len(names)} names given for {size} {attr}")
            setattr_(self, attr, names)
        if params is not None and not isinstance(params, Mapping):
            raise TypeError(f"params must be a mapping of name -> default, got {params!r}")
        values = {
            (sympy.Symbol(k) if isinstance(k, str) else k): v for k, v in (params or {}).items()
        }
        if symbolic:
            free = symbols_in(matrices)
            for s in sorted(free - set(values), key=lambda s: s.name):
                values[s] = None
        setattr_(self, "params", FrozenDict(values))

    @staticmethod
    def _as_matrix(M: Any):
        if isinstance(M, sympy.MatrixBase):
            return M
        array = np.asarray(M, dtype=object if _has_symbols(M) else float)
        if array.ndim == 1:
            array = array.reshape(-1, 1) if array.size else array.reshape(0, 0)
        if array.dtype == object:
            return sympy.Matrix(array.tolist()) if array.size else sympy.zeros(*array.shape)
        return np.atleast_2d(array) if array.size else array.reshape(array.shape or (0, 0))

    @property
    def is_symbolic(self) -> bool:
        """Whether A, B, C, D are sympy matrices (else numpy arrays)."""
        return isinstance(self.A, sympy.MatrixBase)

    def __iter__(self):
        return iter((self.A, self.B, self.C, self.D))

    def __repr__(self) -> str:
        kind = "symbolic" if self.is_symbolic else "numeric"
        return (
            f"<LinearSystem {kind}: {len(self.states)} states, {len(self.inputs)} inputs, "
            f"{len(self.outputs)} outputs>"
        )

    def __str__(self) -> str:
        parts = []
        for name, M in zip("ABCD", self):
            text = sympy.pretty(M) if self.is_symbolic else np.array2string(np.asarray(M))
            parts.append(f"{name} =\n{text}")
        return "\n".join(parts)

    def numeric(self, params: Mapping[Any, Any] | None = None) -> LinearSystem:
        """The same model with numbers: parameter defaults, overridden by `params`.

        Parameters
        ----------
        params : mapping, optional
            Parameter values by name or symbol.

        Returns
        -------
        LinearSystem
            With numpy float arrays; unpacks as ``A, B, C, D``.

        Raises
        ------
        ModelError
            Naming every parameter left without a value, or an unknown parameter.

        Examples
        --------
        >>> b = sympy.Symbol("b")
        >>> LinearSystem([[-b]], [[1]], [[1]], [[0]]).numeric({"b": 3}).A
        array([[-3.]])
        """
        if not self.is_symbolic:
            resolve_values(params, list(self.params), "parameter")
            return self
        values = {s: v for s, v in self.params.items() if v is not None}
        values |= resolve_values(params, list(self.params), "parameter")
        missing = [s.name for s in self.params if s not in values]
        if missing:
            raise ModelError(f"no value for parameter(s) {', '.join(missing)}; pass params=")
        values = {s: as_expression(v) for s, v in values.items()}
        values = {s: v.xreplace(values) for s, v in values.items()}  # defaults like k = 2*m
        arrays = []
        for name, M in zip("ABCD", self):
            array = np.zeros(M.shape)
            for (i, j), entry in M.todok().items():
                value = entry.xreplace(values)
                try:
                    array[i, j] = float(value)
                except TypeError:
                    raise ModelError(
                        f"{name}[{i}, {j}] = {value} is not a number; the operating point "
                        "or the parameters leave symbols in it"
                    ) from None
            arrays.append(array)
        return LinearSystem(*arrays, states=self.states, inputs=self.inputs,
                            outputs=self.outputs, params=values)

    def to_control(self, params: Mapping[Any, Any] | None = None):
        """A `control.StateSpace` with this system's names (needs the ``[control]`` extra).

        Parameters
        ----------
        params : mapping, optional
            Parameter values by name or symbol, overriding the defaults.

        Examples
        --------
        >>> LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]]).to_control().poles()
        array([-1.+0.j])
        """
        control = optional_import("control", "control", "to_control")
        num = self.numeric(params)
        return control.ss(
            num.A, num.B, num.C, num.D,
            states=[s.name for s in self.states],
            inputs=[s.name for s in self.inputs],
            outputs=[s.name for s in self.outputs],
        )

    # Analysis, delegated to bondsim.analysis (imported lazily: core never imports it at load).

    def poles(self, params: Mapping[Any, Any] | None = None):
        """Eigenvalues of A; see `bondsim.analysis.poles`.

        Parameters
        ----------
        params : mapping, optional
            Parameter values by name or symbol, overriding the defaults.

        Examples
        --------
        >>> LinearSystem([[-2.0]], [[1.0]], [[1.0]], [[0.0]]).poles()
        array([-2.+0.j])
        """
        return _backend("analysis.poles").poles(self, params)

    def zeros(self, params: Mapping[Any, Any] | None = None):
        """Invariant zeros; see `bondsim.analysis.zeros`.

        Parameters
        ----------
        params : mapping, optional
            Parameter values by name or symbol, overriding the defaults.

        Examples
        --------
        >>> LinearSystem([[-2.0]], [[1.0]], [[1.0]], [[1.0]]).zeros()  # (s + 3)/(s + 2)
        array([-3.+0.j])
        """
        return _backend("analysis.poles").zeros(self, params)

    def dcgain(self, params: Mapping[Any, Any] | None = None):
        """Steady-state gain G(0); see `bondsim.analysis.dcgain`.

        Parameters
        ----------
        params : mapping, optional
            Parameter values by name or symbol, overriding the defaults.

        Examples
        --------
        >>> LinearSystem([[-2.0]], [[1.0]], [[4.0]], [[0.0]]).dcgain()
        array([[2.]])
        """
        return _backend("analysis.poles").dcgain(self, params)

    def transfer_function(self, params: Mapping[Any, Any] | None = None) -> sympy.Matrix:
        """C (sI - A)^-1 B + D in the symbol s; see `bondsim.analysis.transfer_function`.

        Parameters
        ----------
        params : mapping, optional
            Parameter values by name or symbol, overriding the defaults.

        Examples
        --------
        >>> a = sympy.Symbol("a")
        >>> LinearSystem(*(sympy.Matrix([[e]]) for e in (-a, 1, 1, 0))).transfer_function()
        Matrix([[1/(a + s)]])
        """
        return _backend("analysis.transfer").transfer_function(self, params)

    def minimal(self, params: Mapping[Any, Any] | None = None, tol: float | None = None):
        """A minimal realization; see `bondsim.analysis.minimal`.

        Parameters
        ----------
        params : mapping, optional
            Parameter values by name or symbol, overriding the defaults.
        tol : float, optional
            Rank tolerance; None: python-control's default for numeric models.

        Examples
        --------
        >>> LinearSystem(-np.eye(2), [[1.0], [0.0]], [[1.0, 1.0]], [[0.0]]).minimal().A
        array([[-1.]])
        """
        return _backend("analysis.realization").minimal(self, params, tol)

    def controllable(self, params: Mapping[Any, Any] | None = None,
                     tol: float | None = None) -> bool:
        """Full-rank controllability matrix; see `bondsim.analysis.controllable`.

        Parameters
        ----------
        params : mapping, optional
            Parameter values by name or symbol, overriding the defaults.
        tol : float, optional
            Rank tolerance; None: python-control's default for numeric models.

        Examples
        --------
        >>> LinearSystem(-np.eye(2), [[1.0], [0.0]], [[1.0, 1.0]], [[0.0]]).controllable()
        False
        """
        return _backend("analysis.realization").controllable(self, params, tol)

    def observable(self, params: Mapping[Any, Any] | None = None,
                   tol: float | None = None) -> bool:
        """Full-rank observability matrix; see `bondsim.analysis.observable`.

        Parameters
        ----------
        params : mapping, optional
            Parameter values by name or symbol, overriding the defaults.
        tol : float, optional
            Rank tolerance; None: python-control's default for numeric models.

        Examples
        --------
        >>> LinearSystem(-np.eye(2), [[1.0], [0.0]], [[1.0, 1.0]], [[0.0]]).observable()
        False
        """
        return _backend("analysis.realization").observable(self, params, tol)

    def step_response(self, t: Any, t0: float = 0.0, amplitude: float = 1.0,
                      input: Any = None, params: Mapping[Any, Any] | None = None):
        """Exact step response; see `bondsim.analysis.step_response`.

        Parameters
        ----------
        t : float or array
            A number T: [0, T] on the default grid; an array: exactly those times.
        t0 : float
            Time of the step.
        amplitude : float
            Height of the step.
        input : str or int, optional
            The input stepped (all, one at a time, when omitted).
        params : mapping, optional
            Parameter values by name or symbol, overriding the defaults.

        Examples
        --------
        >>> t, y = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]]).step_response([0, 1])
        >>> np.allclose(y, 1 - np.exp(-t))
        True
        """
        response = _backend("analysis.responses").step_response
        return response(self, t, t0=t0, amplitude=amplitude, input=input, params=params)

    def impulse_response(self, t: Any, t0: float = 0.0, input: Any = None,
                         params: Mapping[Any, Any] | None = None):
        """Exact impulse response; see `bondsim.analysis.impulse_response`.

        Parameters
        ----------
        t : float or array
            A number T: [0, T] on the default grid; an array: exactly those times.
        t0 : float
            Time of the impulse.
        input : str or int, optional
            The input given the impulse (all, one at a time, when omitted).
        params : mapping, optional
            Parameter values by name or symbol, overriding the defaults.

        Examples
        --------
        >>> t, y = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]]).impulse_response([0, 1])
        >>> np.allclose(y, np.exp(-t))
        True
        """
        response = _backend("analysis.responses").impulse_response
        return response(self, t, t0=t0, input=input, params=params)

    def initial_response(self, t: Any, x0: Any, params: Mapping[Any, Any] | None = None):
        """Exact free response from x0; see `bondsim.analysis.initial_response`.

        Parameters
        ----------
        t : float or array
            A number T: [0, T] on the default grid; an array: exactly those times.
        x0 : mapping or sequence
            Initial states by name or position.
        params : mapping, optional
            Parameter values by name or symbol, overriding the defaults.

        Examples
        --------
        >>> lin = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
        >>> t, y = lin.initial_response([0, 1], [2.0])
        >>> np.allclose(y, 2 * np.exp(-t))
        True
        """
        return _backend("analysis.responses").initial_response(self, t, x0, params=params)

    def forced_response(self, t: Any, u: Any = 0.0, x0: Any = None,
                        params: Mapping[Any, Any] | None = None):
        """Exact response to a piecewise-linear input; see
        `bondsim.analysis.forced_response`.

        Parameters
        ----------
        t : float or array
            A number T: [0, T] on the default grid; an array: exactly those times.
        u : float, array or mapping
            Input values at the times `t` (linear in between).
        x0 : mapping or sequence, optional
            Initial states; zero when omitted.
        params : mapping, optional
            Parameter values by name or symbol, overriding the defaults.

        Examples
        --------
        >>> lin = LinearSystem([[0.0]], [[1.0]], [[1.0]], [[0.0]])
        >>> t, y = lin.forced_response([0.0, 1.0, 2.0], [0.0, 1.0, 2.0])
        >>> np.allclose(y, np.array(t) ** 2 / 2)
        True
        """
        response = _backend("analysis.responses").forced_response
        return response(self, t, u, x0=x0, params=params)


_UNDEFINED = (sympy.zoo, sympy.nan, sympy.oo, -sympy.oo)


def _plain_factor(factor: sympy.Expr, point: dict) -> bool:
    if factor.is_Symbol:
        return factor not in point
    if factor.is_Rational or factor.is_Float:  # finite numbers (not nan, oo or zoo)
        return True
    return factor.is_Pow and factor.base.is_Symbol and factor.base not in point \
        and factor.exp.is_Rational


def _untouched(value: sympy.Expr, point: dict) -> bool:
    """Whether `value` is a finite number, a symbol the point leaves alone, or a product of
    such factors and their rational powers: then ``value.xreplace(point)`` is `value` and it
    is defined, which `System._at` need not check by walking it twice."""
    if value.is_Mul:
        return all(_plain_factor(f, point) for f in value.args)
    return _plain_factor(value, point)


def _frozen_matrix(M: Any) -> Any:
    if isinstance(M, sympy.SparseMatrix) and not isinstance(M, sympy.ImmutableSparseMatrix):
        return frozen_sparse(M.rows, M.cols, M.todok())  # as_immutable sorts: 70 us an entry
    if isinstance(M, sympy.MatrixBase):
        return M if isinstance(M, sympy.ImmutableDenseMatrix | sympy.ImmutableSparseMatrix) \
            else M.as_immutable()
    array = np.array(M, dtype=float)
    array.flags.writeable = False
    return array


def _has_symbols(M: Any) -> bool:
    if isinstance(M, sympy.Basic):
        return True
    if isinstance(M, np.ndarray):
        return M.dtype == object and any(isinstance(v, sympy.Basic) for v in M.flat)
    if isinstance(M, (list, tuple)):
        return any(_has_symbols(v) for v in M)
    return False
