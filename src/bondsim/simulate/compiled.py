"""A System compiled to plain Python functions for the solvers.

Code is generated once per model: every repeated sub-expression computed once
(`bondsim.simulate.codegen`), every variable renamed to a safe local, scalar ``math`` calls.
Before it runs, the generated source is checked node by node to hold nothing but arithmetic
on its own names (no user text ever reaches it), and it runs with only ``min``, ``max``,
``abs`` and ``float`` as builtins. Parameters are run-time arguments, so one compiled model
serves every parameter set of a sweep, and it pickles
(as its source text) to be shipped to worker processes.

Every function of the expression whitelist (`bondsim.core.expressions`) compiles, on both back
ends. The piecewise-constant ones (``heaviside``, ``sign``, ``floor``, ``ceiling``) are
evaluated exactly, with no smoothing: their derivative is zero wherever it is defined, so the
generated Jacobian holds them fixed, and a solver meets their jumps as a sudden change of the
right-hand side that its error control steps down to (``Heaviside(0)`` is 1/2, ``sign(0)`` is
0). ``min`` and ``max`` are differentiated along their active argument.
`CompiledSystem.switches` lists the expressions whose zeros are those jumps, for a run loop
that locates them as events.

Compiled code is cached by `compile_system` in this module, keyed weakly on the System: never
inside it, and never keeping a System alive.

A failure while the generated code runs (a division by zero, the logarithm of a negative
number, an overflow, a complex value) is a `SimulationError` that names the equation, the
sub-expression at fault and the time (see `CompiledSystem.diagnose`).
"""

from __future__ import annotations

import ast
import cmath
import functools
import math
import re
import weakref
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

import numpy as np
import sympy
from sympy.printing.pycode import PythonCodePrinter

from .. import config
from ..core.derivatives import jacobian
from ..core.errors import (
    BondsimError,
    ConvergenceError,
    ModelError,
    ParseError,
    SimulationError,
)
from ..core.expressions import as_expression
from ..core.symbols import resolve_values
from ..core.system import System
from .codegen import python_source

__all__ = ["CompiledSystem", "NewtonODE", "compile_system", "newton_algebraic"]

# What generated code raises on bad numbers: ZeroDivisionError and OverflowError are
# ArithmeticErrors, a math domain error is a ValueError, a complex value met by float() a
# TypeError.
_RUN_TIME_ERRORS = (ArithmeticError, ValueError, TypeError)

# Helpers of the generated code: they evaluate their argument once (sympy's own printing of
# sign repeats it) and let NaN through instead of turning it into a number.
_HELPERS = '''
def _heaviside(a, h0):
    if a > 0.0:
        return 1.0
    if a < 0.0:
        return 0.0
    if a == 0.0:
        return h0
    return a + 0.0


def _sign(a):
    if a > 0.0:
        return 1.0
    if a < 0.0:
        return -1.0
    if a == 0.0:
        return 0.0
    return a + 0.0
'''


class _Printer(PythonCodePrinter):
    def _print_Heaviside(self, expr):  # noqa: N802 - sympy's printer naming
        h0 = expr.args[1] if len(expr.args) > 1 else sympy.S.Half
        value = repr(float(h0)) if h0.is_number else self._print(h0)
        return f"_heaviside({self._print(expr.args[0])}, {value})"

    def _print_sign(self, expr):
        return f"_sign({self._print(expr.args[0])})"

    def _print_Function(self, expr):  # noqa: N802 - names the unsupported function
        raise ModelError(f"cannot generate code for the function {expr.func.__name__} in "
                         f"{_short(expr)}; use the functions of bondsim's expression whitelist")


# What generated code may use: its own names (``_x0``, ``_c12``, ``_heaviside``), its
# arguments, the math functions, numpy.empty and four builtins. `_checked_source` refuses
# anything else, so that whatever the printer produced, running it is arithmetic only.
_BUILTINS = {"min": min, "max": max, "abs": abs, "float": float}
_OWN_NAME = re.compile(r"_[a-z][a-z_]*[0-9]*\Z")
_ARGUMENTS = frozenset({"x", "u", "p", "a", "h0"})
_MATH = frozenset({
    "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "asinh",
    "acosh", "atanh", "exp", "expm1", "log", "log1p", "log2", "log10", "sqrt", "floor", "ceil",
    "copysign", "fabs", "pi", "e", "inf", "nan", "hypot", "pow", "fmod", "gamma", "lgamma",
    "erf", "erfc",
})
_NODES = (
    ast.Module, ast.FunctionDef, ast.arguments, ast.arg, ast.Assign, ast.Return, ast.If,
    ast.Name, ast.Load, ast.Store, ast.Constant, ast.BinOp, ast.UnaryOp, ast.Compare, ast.IfExp,
    ast.BoolOp, ast.Call, ast.Attribute, ast.Subscript, ast.List, ast.Tuple,
    ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow, ast.Mod, ast.USub, ast.UAdd, ast.Not,
    ast.Gt, ast.Lt, ast.GtE, ast.LtE, ast.Eq, ast.NotEq, ast.And, ast.Or,
)


def _checked_source(source: str) -> ast.Module:
    """The syntax tree of generated `source`, refused unless it is plain arithmetic."""
    tree = ast.parse(source, mode="exec")
    for node in ast.walk(tree):
        if not isinstance(node, _NODES):
            problem = f"{type(node).__name__} is not arithmetic"
        elif isinstance(node, ast.Name):
            ok = (_OWN_NAME.match(node.id) or node.id in _ARGUMENTS or node.id in _BUILTINS
                  or node.id in ("math", "numpy"))
            problem = None if ok else f"the name {node.id!r}"
        elif isinstance(node, ast.Attribute):
            owner = node.value.id if isinstance(node.value, ast.Name) else None
            ok = (owner == "math" and node.attr in _MATH) or \
                (owner == "numpy" and node.attr == "empty")
            problem = None if ok else f"the attribute {node.attr!r}"
        elif isinstance(node, ast.FunctionDef):
            ok = _OWN_NAME.match(node.name) and not node.decorator_list
            problem = None if ok else f"the function {node.name!r}"
        elif isinstance(node, ast.Constant):
            ok = type(node.value) in (int, float)
            problem = None if ok else f"the constant {node.value!r}"
        else:
            problem = None
        if problem:
            line = getattr(node, "lineno", "?")
            raise ModelError(f"generated code failed its safety check at line {line}: "
                             f"{problem}; this is a bug in bondsim, please report it")
    return tree


def _generate(name: str, args: Sequence[str], exprs: Sequence[sympy.Expr], rename: dict,
              header: str = "") -> str:
    """Source of ``def name(*args)`` returning the list of `exprs`, each repeated
    sub-expression computed once (`bondsim.simulate.codegen`)."""
    printer = _Printer({"fully_qualified_modules": True, "standard": "python3"})
    names = {symbol: new.name for symbol, new in rename.items()}
    return python_source(name, args, [as_expression(e) for e in exprs], names, printer,
                         header)


class CompiledSystem:
    """Numeric functions of a System: ``rhs``, ``jac``, ``outputs`` and DAE ``residuals``.

    Parameters
    ----------
    system : System
        The model; the compiled code keeps only a weak reference to it.
    backend : {"python"}
        Plain Python functions, the one code back end (the numba back end was removed: it
        was slower than this code on every model measured, see ``benchmarks/README.md``).

    Attributes
    ----------
    n_states, n_algebraic, n_inputs : int
    jac_pattern : (rows, cols)
        Positions of the structurally nonzero Jacobian entries of ``[f; r]`` with respect to
        ``[x; z]``.

    Raises
    ------
    ModelError
        For an unknown backend, or a function code cannot be generated for.

    Examples
    --------
    >>> x, k = sympy.symbols("x k")
    >>> compiled = CompiledSystem(System([x], [-k * x]))
    >>> p = compiled.parameters({"k": 2.0})
    >>> compiled.rhs(0.0, np.array([3.0]), np.zeros(0), p)
    array([-6.])
    """

    def __init__(self, system: System, backend: str = "python"):
        _check_backend(backend)
        self._system = weakref.ref(system)
        self.backend = backend
        self.states = list(system.states)
        self.algebraic = list(system.algebraic)
        self.inputs = list(system.inputs)
        self.outputs_ = list(system.outputs)
        self.params = list(system.params)
        self.defaults = dict(system.params)
        self.time = system.time
        self.n_states, self.n_algebraic = len(self.states), len(self.algebraic)
        self.n_inputs = len(self.inputs)
        unknowns = self.states + self.algebraic
        rename = {system.time: sympy.Symbol("_t")}
        rename |= {s: sympy.Symbol(f"_x{i}") for i, s in enumerate(unknowns)}
        rename |= {s: sympy.Symbol(f"_u{i}") for i, s in enumerate(self.inputs)}
        rename |= {s: sympy.Symbol(f"_p{i}") for i, s in enumerate(self.params)}

        def unpack(prefix, count, vector):
            names = [f"_{prefix}{i}" for i in range(count)]
            return f"    {', '.join(names)}, = {vector}\n" if names else ""

        header = (unpack("x", len(unknowns), "x") + unpack("u", self.n_inputs, "u")
                  + unpack("p", len(self.params), "p"))

        self._rename, self._header = rename, header
        function = self._function_source

        self._f, self._r, self._g = list(system.f), list(system.residuals), list(system.g)
        self._switches: tuple[sympy.Expr, ...] | None = None
        self._switching: Callable | None = None
        equations = sympy.Matrix.vstack(system.f, system.residuals)
        jac = jacobian(equations, unknowns)
        entries = sorted(jac.todok().items(), key=lambda kv: (kv[0][1], kv[0][0]))  # by column
        self._jac_entries = entries
        self.jac_pattern = (np.array([i for (i, _), _ in entries], dtype=int),
                            np.array([j for (_, j), _ in entries], dtype=int))
        n = self.n_states
        # the block dr/dz alone, for Newton on the residuals
        block = [((i - n, j - n), v) for (i, j), v in entries if i >= n and j >= n]
        self.newton_pattern = (np.array([i for (i, _), _ in block], dtype=int),
                               np.array([j for (_, j), _ in block], dtype=int))
        self.source = "\n\n".join([
            _HELPERS.strip(),
            function("_rhs", self._f),
            function("_residuals", self._r),
            function("_jac", [v for _, v in entries]),
            function("_residuals_jac", [v for _, v in block]),
            function("_outputs", self._g),
        ])
        self._load()

    @property
    def system(self) -> System | None:
        """The System this code was compiled from, or None once nothing else holds it.

        Examples
        --------
        >>> x = sympy.Symbol("x")
        >>> system = System([x], [-x])
        >>> CompiledSystem(system).system is system
        True
        """
        return self._system()

    def _function_source(self, name: str, exprs: Sequence[sympy.Expr]) -> str:
        return _generate(name, ["_t", "x", "u", "p"], exprs, self._rename, self._header)

    def _load(self) -> None:
        namespace = self._exec(self.source)
        self._rhs, self._residuals = namespace["_rhs"], namespace["_residuals"]
        self._jac, self._outputs = namespace["_jac"], namespace["_outputs"]
        self._residuals_jac = namespace["_residuals_jac"]

    def _exec(self, source: str) -> dict[str, Any]:
        """Run generated source, after checking that it holds arithmetic and nothing else."""
        tree = _checked_source(source)
        namespace: dict[str, Any] = {"__builtins__": _BUILTINS, "math": math, "numpy": np}
        # The only code bondsim runs from text: printed here from the renamed symbols of a
        # System (never a user's names or text), and checked node by node just above.
        exec(compile(tree, "<bondsim generated>", "exec"), namespace)  # noqa: S102
        return namespace

    def _args(self, x: np.ndarray, u: Sequence[float], p: Sequence[float]):
        """Arguments as the generated code wants them: Python lists."""
        return list(x) if not isinstance(x, np.ndarray) else x.tolist(), list(u), list(p)

    _LOADED = ("_rhs", "_residuals", "_jac", "_residuals_jac", "_outputs", "_switching")

    def __getstate__(self) -> dict:
        state = {k: v for k, v in self.__dict__.items() if k not in self._LOADED}
        # A pickle carries the System along (strongly: the weak reference does not pickle),
        # so that the unpickled code serves the unpickled System without compiling again.
        state["_system"] = self._system()
        return state

    def __setstate__(self, state: dict) -> None:
        system = state.pop("_system")
        self.__dict__.update(state)
        self._switching = None
        self._system = (lambda: None) if system is None else weakref.ref(system)
        self._load()
        if system is not None:
            _CACHE.setdefault(system, {}).setdefault(self.backend, self)

    @property
    def sparse(self) -> bool:
        """Whether the Jacobian is best handed over as a sparse matrix: from
        `bondsim.config.SPARSE_FROM` unknowns on.

        Examples
        --------
        >>> x = sympy.Symbol("x")
        >>> CompiledSystem(System([x], [-x])).sparse
        False
        """
        return self.n_states + self.n_algebraic >= config.SPARSE_FROM

    def parameters(self, values: Mapping[Any, Any] | None = None) -> list[float]:
        """The parameter vector: defaults, overridden by `values` (names or symbols).

        A default may be an expression of other parameters.

        Parameters
        ----------
        values : mapping, optional
            Parameter name or symbol -> a number (Python, numpy or sympy), an expression of
            other parameters, or its text.

        Returns
        -------
        list of float
            In the order of the System's parameters.

        Raises
        ------
        ModelError
            Naming each parameter left without a number, an unknown name, or a value that is
            NaN, infinite, complex or beyond the range of a double.
        TypeError
            For a value that is not a number or an expression (None, a bool, a list).

        Examples
        --------
        >>> x, k, m = sympy.symbols("x k m")
        >>> compiled = CompiledSystem(System([x], [-k * x / m], params={m: 2 * k}))
        >>> compiled.params, compiled.parameters({"k": 3})
        ([m, k], [6.0, 3.0])
        >>> compiled.parameters({"k": float("nan")})
        Traceback (most recent call last):
        ...
        bondsim.core.errors.ModelError: parameter k = nan is not finite; give a finite real number
        """
        plain = _plain_parameters(self, values)
        if plain is not None:
            return plain
        given = resolve_values(values, self.params, "parameter")
        chosen = {s: v for s, v in self.defaults.items() if v is not None}
        chosen |= given
        missing = [s.name for s in self.params if s not in chosen]
        if missing:
            raise ModelError(f"no value for parameter(s) {', '.join(missing)}; pass params=")
        exact = {s: _parameter_expression(s, v) for s, v in chosen.items()}
        # Numbers given directly are checked first, so that a NaN is named where it was given.
        floats = {s: _finite_real(s, exact[s], chosen[s]) for s in self.params
                  if exact[s].is_number}
        numbers = {s: v for s, v in exact.items() if v.is_number}
        pending = {s: v for s, v in exact.items() if not v.is_number}
        while pending:  # defaults in other parameters, nested to any depth
            solved = {s: e for s, e in ((s, v.xreplace(numbers)) for s, v in pending.items())
                      if e.is_number}
            if not solved:
                # name the one that uses an unknown name, else one of a cycle
                order = [s for s in self.params if s in pending]
                strays = [s for s in order if pending[s].free_symbols - set(self.params)]
                symbol = (strays or order)[0]
                unknown = ", ".join(sorted(map(str, pending[symbol].free_symbols
                                               - set(self.params))))
                why = (f"{unknown} is not a parameter of the model" if unknown else
                       "its value refers back to itself")
                raise ModelError(f"parameter {symbol.name} = {_short(chosen[symbol])} is not "
                                 f"a number: {why}")
            floats |= {s: _finite_real(s, e, f"{chosen[s]} = {e}") for s, e in solved.items()}
            numbers |= solved
            pending = {s: v for s, v in pending.items() if s not in solved}
        return [floats[symbol] for symbol in self.params]

    def function(self, exprs: Sequence[Any], name: str = "_custom"):
        """Compile more expressions of this model's symbols into ``fn(t, x, u, p) -> list``.

        Parameters
        ----------
        exprs : sequence of sympy.Expr
            Expressions of the time, the states and algebraic variables, the inputs and the
            parameters.
        name : str, optional
            The name of the generated function.

        Returns
        -------
        callable
            ``fn(t, x, u, p)`` returning a list of floats; a failure of the arithmetic is a
            `SimulationError` naming the expression at fault and the time.

        Examples
        --------
        >>> x = sympy.Symbol("x")
        >>> CompiledSystem(System([x], [-x])).function([x**2])(0.0, [3.0], [], [])
        [9.0]
        """
        exprs = [as_expression(e) for e in exprs]
        strays = sorted({str(s) for e in exprs for s in e.free_symbols} -
                        {str(s) for s in self._rename})
        if strays:
            raise ModelError(f"expression(s) use {', '.join(strays)}, which the model does not "
                             "have")
        if not _OWN_NAME.match(name):
            raise ModelError(f"a generated function's name must look like '_custom', not "
                             f"{name!r}")
        source = _HELPERS + "\n\n" + self._function_source(name, exprs)
        function = self._exec(source)[name]
        labels = [(f"expression {i + 1}", e) for i, e in enumerate(exprs)]

        def evaluate(t, x, u, p):
            try:
                return [float(v) for v in function(t, *self._args(x, u, p))]
            except BondsimError:
                raise
            except _RUN_TIME_ERRORS as error:
                raise self._failure("the expressions", t, x, u, p, error, labels) from None

        return evaluate

    # --- the run-time functions: exceptions become SimulationErrors, nothing else is checked

    def rhs(self, t: float, x: np.ndarray, u: Sequence[float], p: Sequence[float]) -> np.ndarray:
        """dx/dt (x holds the states, then the algebraic variables of a DAE).

        Parameters
        ----------
        t : float
        x : ndarray
            The states, then the algebraic variables.
        u, p : sequence of float
            The inputs and the parameter vector (`parameters`).

        Returns
        -------
        ndarray

        Raises
        ------
        SimulationError
            When the arithmetic fails (a division by zero, a domain error, an overflow, a
            complex value), naming the equation and sub-expression at fault and the time.

        Examples
        --------
        >>> x = sympy.Symbol("x")
        >>> CompiledSystem(System([x], [1 / x])).rhs(0.5, np.array([0.0]), [], [])
        Traceback (most recent call last):
        ...
        bondsim.core.errors.SimulationError: dx/dt = 1/x: the divisor x is zero at t = 0.5
        """
        try:
            return np.array(self._rhs(t, *self._args(x, u, p)), dtype=float)
        except BondsimError:
            raise
        except _RUN_TIME_ERRORS as error:
            raise self._failure("the state equations", t, x, u, p, error) from None

    def residuals(self, t: float, x: np.ndarray, u, p) -> np.ndarray:
        """The residuals ``r(x, z, u, p, t)`` of a DAE (zero when it is satisfied).

        Parameters
        ----------
        t, x, u, p
            As for `rhs`.

        Returns
        -------
        ndarray

        Raises
        ------
        SimulationError
            As for `rhs`.

        Examples
        --------
        >>> x, z = sympy.symbols("x z")
        >>> dae = CompiledSystem(System([x], [-z], algebraic=[z], residuals=[z - 2 * x]))
        >>> dae.residuals(0.0, np.array([1.0, 0.5]), [], [])
        array([-1.5])
        """
        try:
            return np.array(self._residuals(t, *self._args(x, u, p)), dtype=float)
        except BondsimError:
            raise
        except _RUN_TIME_ERRORS as error:
            raise self._failure("the residuals", t, x, u, p, error) from None

    def jac_values(self, t: float, x: np.ndarray, u, p) -> np.ndarray:
        """The Jacobian's nonzero entries, in the order of `jac_pattern` (column-major).

        Parameters
        ----------
        t, x, u, p
            As for `rhs`.

        Returns
        -------
        ndarray

        Raises
        ------
        SimulationError
            As for `rhs`.

        Examples
        --------
        >>> x = sympy.Symbol("x")
        >>> CompiledSystem(System([x], [-x**2])).jac_values(0.0, np.array([3.0]), [], [])
        array([-6.])
        """
        try:
            return np.array(self._jac(t, *self._args(x, u, p)), dtype=float)
        except BondsimError:
            raise
        except _RUN_TIME_ERRORS as error:
            raise self._failure("the Jacobian", t, x, u, p, error,
                                self._labelled("jacobian")) from None

    def jac(self, t: float, x: np.ndarray, u, p, sparse: bool | None = None):
        """The Jacobian of ``[f; r]`` in ``[x; z]``, dense or scipy-sparse (CSC).

        Parameters
        ----------
        t, x, u, p
            As for `rhs`.
        sparse : bool, optional
            Default: `sparse`, true from `bondsim.config.SPARSE_FROM` unknowns.

        Returns
        -------
        ndarray or scipy.sparse.csc_matrix

        Raises
        ------
        SimulationError
            As for `rhs`.

        Examples
        --------
        >>> x, v = sympy.symbols("x v")
        >>> CompiledSystem(System([x, v], [v, -x])).jac(0.0, np.zeros(2), [], [])
        array([[ 0.,  1.],
               [-1.,  0.]])
        """
        n = self.n_states + self.n_algebraic
        values = self.jac_values(t, x, u, p)
        rows, cols = self.jac_pattern
        if self.sparse if sparse is None else sparse:
            from scipy.sparse import csc_matrix

            return csc_matrix((values, (rows, cols)), shape=(n, n))
        dense = np.zeros((n, n))
        dense[rows, cols] = values
        return dense

    def outputs(self, t: float, x: np.ndarray, u, p) -> np.ndarray:
        """The outputs ``g(x, u, p, t)``.

        Parameters
        ----------
        t, x, u, p
            As for `rhs`.

        Returns
        -------
        ndarray

        Raises
        ------
        SimulationError
            As for `rhs`.

        Examples
        --------
        >>> x, y = sympy.symbols("x y")
        >>> CompiledSystem(System([x], [-x], outputs=[y], g=[2 * x])).outputs(
        ...     0.0, np.array([3.0]), [], [])
        array([6.])
        """
        try:
            return np.array(self._outputs(t, *self._args(x, u, p)), dtype=float)
        except BondsimError:
            raise
        except _RUN_TIME_ERRORS as error:
            raise self._failure("the outputs", t, x, u, p, error,
                                self._labelled("outputs")) from None

    def _residuals_jacobian(self, t: float, y: np.ndarray, u, p) -> np.ndarray:
        try:
            return np.array(self._residuals_jac(t, *self._args(y, u, p)), dtype=float)
        except BondsimError:
            raise
        except _RUN_TIME_ERRORS as error:
            raise self._failure("the Jacobian", t, y, u, p, error,
                                self._labelled("jacobian")) from None

    def solve_algebraic(self, t: float, x: np.ndarray, u, p, tol: float = 1e-12,
                        max_iterations: int = 50) -> np.ndarray:
        """The algebraic variables that make the residuals vanish, by Newton's method.

        Parameters
        ----------
        t : float
        x : ndarray
            The states followed by a first guess of the algebraic variables.
        u, p : sequence of float
            The inputs and the parameter vector.
        tol : float, optional
            Relative size of the last Newton step at convergence.
        max_iterations : int, optional

        Returns
        -------
        ndarray
            The algebraic variables.

        Raises
        ------
        ConvergenceError
            When Newton's method does not converge (a singular or badly started loop).
        SimulationError
            When the residuals cannot be evaluated or are not finite, naming the expression at
            fault (as for `rhs`).

        Examples
        --------
        A loop torn at ``z`` with ``z**3 + z = x``:

        >>> x, z = sympy.symbols("x z")
        >>> system = System([x], [-z], algebraic=[z], residuals=[z**3 + z - x])
        >>> CompiledSystem(system).solve_algebraic(0.0, np.array([10.0, 0.0]), [], [])
        array([2.])
        """
        def evaluate(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            r = self.residuals(t, y, u, p)
            values = self._residuals_jacobian(t, y, u, p)
            if not (np.all(np.isfinite(r)) and np.all(np.isfinite(values))):
                raise SimulationError(self.diagnose(t, y, u, p) or (
                    f"the residuals of {self._algebraic_names} are not finite at t = {t:g}"))
            return r, values

        return newton_algebraic(evaluate, x, self.n_states, self.newton_pattern, t,
                                self._algebraic_names, tol, max_iterations)

    @functools.cached_property
    def _algebraic_names(self) -> str:
        return ", ".join(map(str, self.algebraic))

    # --- where the right-hand side jumps ------------------------------------------------------

    @property
    def switches(self) -> tuple[sympy.Expr, ...]:
        """Expressions whose sign changes mark the jumps and kinks of the state equations and
        residuals: the arguments of ``heaviside``, ``sign`` and ``abs``, the differences of
        the arguments of ``min`` and ``max``, and ``sin(pi*a)`` for ``floor(a)`` and
        ``ceiling(a)``. A run loop that locates their zeros as events, and restarts there, meets
        every jump exactly instead of leaving it to the step-size control.

        Examples
        --------
        >>> x, y = sympy.symbols("x y")
        >>> system = System([x, y], [-2 + 3.5 * sympy.Heaviside(x - 1), sympy.Max(x, 2 * y)])
        >>> CompiledSystem(system).switches
        (x - 1, x - 2*y)
        """
        if self._switches is None:
            self._switches = tuple(_switching_expressions(self._f + self._r))
        return self._switches

    def switching(self, t: float, y: Sequence[float], u: Sequence[float],
                  p: Sequence[float]) -> np.ndarray:
        """The values of `switches` at a point, for event location.

        Parameters
        ----------
        t, y, u, p
            As for `rhs`.

        Returns
        -------
        ndarray
            One value per switch; empty for a smooth model.

        Examples
        --------
        >>> x = sympy.Symbol("x")
        >>> CompiledSystem(System([x], [sympy.sign(x - 3)])).switching(0.0, [1.0], [], [])
        array([-2.])
        """
        if self._switching is None:
            self._switching = self.function(list(self.switches), "_switching")
        if not self.switches:
            return np.zeros(0)
        return np.array(self._switching(t, y, u, p), dtype=float)

    # --- finding the expression at fault --------------------------------------------------

    def diagnose(self, t: float, y: Sequence[float], u: Sequence[float],
                 p: Sequence[float]) -> str | None:
        """Say which equation, and which part of it, fails to give a finite number at a point.

        Every right-hand side, residual, output and Jacobian entry is evaluated from its
        leaves up, in the arithmetic of the generated Python code, and the first
        sub-expression whose arguments are finite but whose value is not (or raises) is named:
        a divisor that is zero, the logarithm or square root of a negative number, an
        argument outside the domain of ``asin``, ``acos``, ``acosh``, ``atanh``, an overflow,
        or a state, input or parameter that is itself NaN or infinite.

        Parameters
        ----------
        t : float
            The time.
        y : sequence of float
            The states, then the algebraic variables.
        u : sequence of float
            The inputs.
        p : sequence of float
            The parameter vector.

        Returns
        -------
        str or None
            ``"<equation> = <expression>: <what fails> at t = <t>"``, or None when everything
            evaluates to finite numbers.

        Examples
        --------
        >>> x, m, theta = sympy.symbols("x m theta")
        >>> compiled = CompiledSystem(System([x, theta], [1 / (m * sympy.cos(theta)), 1]))
        >>> print(compiled.diagnose(1.2, [0.0, np.pi / 2], [], [2.0]))
        None
        >>> compiled.diagnose(1.2, [0.0, 0.0], [], [0.0])
        'dx/dt = 1/(m*cos(theta)): the divisor m*cos(theta) is zero at t = 1.2'
        """
        return self._diagnose(t, y, u, p, self._labelled())

    def _labelled(self, first: str = "") -> Iterable[tuple[str, sympy.Expr]]:
        """Every generated expression with the name of what it is, in the order checked: the
        group `first` ("equations", "outputs" or "jacobian") before the others."""
        unknowns = self.states + self.algebraic
        rows = [f"d{x}/dt" for x in self.states] + [f"residual of {z}" for z in self.algebraic]
        groups = {
            "equations": [(rows[i] if i < self.n_states else f"0 ({rows[i]})", e)
                          for i, e in enumerate(self._f + self._r)],
            "outputs": [(str(y), e) for y, e in zip(self.outputs_, self._g)],
            "jacobian": [(f"d({rows[i]})/d{unknowns[j]}", e)
                         for (i, j), e in self._jac_entries],
        }
        for name in sorted(groups, key=lambda name: name != first):
            yield from groups[name]

    def _diagnose(self, t, y, u, p, labelled) -> str | None:
        values = _leaf_values(self.time, t, self.states + self.algebraic, y, self.inputs, u,
                              self.params, p)
        memo: dict[sympy.Basic, Any] = {}
        for label, expr in labelled:
            value = _evaluate(as_expression(expr), values, memo)
            if isinstance(value, _Fault):
                return f"{label} = {_short(expr)}: {value.reason} at t = {t:g}"
        return None

    def _failure(self, what: str, t, x, u, p, error: Exception,
                 labelled: Iterable[tuple[str, sympy.Expr]] | None = None) -> SimulationError:
        try:
            message = self._diagnose(t, x, u, p, labelled or self._labelled())
        except Exception:  # noqa: BLE001 - the diagnosis must never hide the error itself
            message = None
        if message is None:
            message = (f"evaluating {what} at t = {t:g} failed: {type(error).__name__}: "
                       f"{error}")
        return SimulationError(message)


def newton_algebraic(evaluate: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
                     y: np.ndarray, n: int, pattern: tuple[np.ndarray, np.ndarray], t: float,
                     names: str, tol: float = 1e-12, max_iterations: int = 50) -> np.ndarray:
    """Newton's method on the residuals in the algebraic variables, whatever evaluates them
    (the compiled Python code, or the CasADi route's functions).

    Parameters
    ----------
    evaluate : callable
        ``evaluate(y) -> (r, values)``: the residuals at ``y`` (states, then algebraic
        variables) and the entries of their Jacobian in the algebraic variables at `pattern`.
    y : ndarray
        The states followed by a first guess of the algebraic variables.
    n : int
        The number of states.
    pattern : tuple of ndarray
        Rows and columns of the Jacobian's entries (in the algebraic block).
    t : float
        The time, for the messages.
    names : str
        The algebraic variables' names, for the messages.
    tol : float, optional
        Relative size of the last Newton step at convergence.
    max_iterations : int, optional

    Returns
    -------
    ndarray
        The algebraic variables.

    Raises
    ------
    ConvergenceError
        When Newton's method does not converge or meets a singular Jacobian.

    Examples
    --------
    ``z**3 + z = 10``:

    >>> def evaluate(y):
    ...     return np.array([y[1]**3 + y[1] - 10.0]), np.array([3 * y[1]**2 + 1.0])
    >>> pattern = (np.array([0]), np.array([0]))
    >>> newton_algebraic(evaluate, np.array([0.0, 0.0]), 1, pattern, 0.0, "z")
    array([2.])
    """
    y = np.array(y, dtype=float)
    m = y.size - n
    rows, cols = pattern
    r = np.zeros(m)
    for _ in range(max_iterations):
        r, values = evaluate(y)
        try:
            if m >= config.SPARSE_FROM:
                from scipy.sparse import csc_matrix
                from scipy.sparse.linalg import spsolve

                step = spsolve(csc_matrix((values, (rows, cols)), shape=(m, m)), r)
                if not np.all(np.isfinite(step)):
                    raise np.linalg.LinAlgError
            else:
                jac = np.zeros((m, m))
                jac[rows, cols] = values
                step = np.linalg.solve(jac, r)
        except np.linalg.LinAlgError:
            raise ConvergenceError(
                f"Newton on the algebraic variables {names} met a singular Jacobian at "
                f"t = {t:g}; the loop has no unique solution there"
            ) from None
        y[n:] -= step
        if np.all(np.abs(step) <= tol * (1.0 + np.abs(y[n:]))):
            return y[n:]
    raise ConvergenceError(
        f"Newton on the algebraic variables {names} did not converge at t = {t:g} "
        f"(residual {np.max(np.abs(r)):.3g} after {max_iterations} iterations); give z0= "
        "a better guess"
    )


class NewtonODE:
    """A compiled index-1 DAE seen as an ODE in its states: at every evaluation the
    algebraic variables (the torn unknowns of nonlinear loops, dummy derivatives) are found
    by Newton's method on the residuals, started from their last values.

    It offers what the solvers use of `CompiledSystem` (``rhs``, ``jac``, ``sparse``,
    ``n_states``, ``diagnose``), so any ODE method integrates a DAE.

    Parameters
    ----------
    compiled : CompiledSystem
    z0 : array_like
        The first guess of the algebraic variables.

    Examples
    --------
    >>> x, z = sympy.symbols("x z")
    >>> ode = NewtonODE(CompiledSystem(System([x], [-z], algebraic=[z],
    ...                                        residuals=[z**3 + z - x])), [0.0])
    >>> ode.rhs(0.0, np.array([10.0]), [], [])
    array([-2.])
    """

    n_algebraic = 0

    def __init__(self, compiled: CompiledSystem, z0: Sequence[float]):
        self.compiled = compiled
        self.n_states = compiled.n_states
        self.sparse = compiled.sparse
        self.guess = np.array(z0, dtype=float)

    def full(self, t: float, x: np.ndarray, u, p) -> np.ndarray:
        """States followed by the algebraic variables that satisfy the residuals.

        Parameters
        ----------
        t, x, u, p
            As for `CompiledSystem.rhs`, `x` holding the states only.

        Returns
        -------
        ndarray

        Raises
        ------
        ConvergenceError
            When Newton's method does not converge.

        Examples
        --------
        >>> x, z = sympy.symbols("x z")
        >>> ode = NewtonODE(CompiledSystem(System([x], [-z], algebraic=[z],
        ...                                        residuals=[z - 2 * x])), [0.0])
        >>> ode.full(0.0, np.array([1.5]), [], [])
        array([1.5, 3. ])
        """
        y = np.concatenate([np.asarray(x, dtype=float)[: self.n_states], self.guess])
        self.guess = self.compiled.solve_algebraic(t, y, u, p)
        y[self.n_states:] = self.guess
        return y

    def rhs(self, t: float, x: np.ndarray, u, p) -> np.ndarray:
        """dx/dt along the residuals; see `CompiledSystem.rhs`.

        Parameters
        ----------
        t, x, u, p
            As for `full`.

        Returns
        -------
        ndarray

        Examples
        --------
        >>> x, z = sympy.symbols("x z")
        >>> ode = NewtonODE(CompiledSystem(System([x], [-z], algebraic=[z],
        ...                                        residuals=[z - 2 * x])), [0.0])
        >>> ode.rhs(0.0, np.array([1.5]), [], [])
        array([-3.])
        """
        return self.compiled.rhs(t, self.full(t, x, u, p), u, p)

    def jac(self, t: float, x: np.ndarray, u, p, sparse: bool | None = None):
        """``f_x - f_z r_z^-1 r_x``: the Jacobian of the state equations along the residuals.

        Parameters
        ----------
        t, x, u, p
            As for `full`.
        sparse : bool, optional
            Return a scipy CSC matrix; default `sparse`.

        Returns
        -------
        ndarray or scipy.sparse.csc_matrix

        Examples
        --------
        >>> x, z = sympy.symbols("x z")
        >>> ode = NewtonODE(CompiledSystem(System([x], [-z], algebraic=[z],
        ...                                        residuals=[z - 2 * x])), [0.0])
        >>> ode.jac(0.0, np.array([1.5]), [], [])
        array([[-2.]])
        """
        n = self.n_states
        whole = self.compiled.jac(t, self.full(t, x, u, p), u, p, sparse=False)
        try:
            solved = np.linalg.solve(whole[n:, n:], whole[n:, :n])
        except np.linalg.LinAlgError:
            raise ConvergenceError(f"the residuals' Jacobian in the algebraic variables is "
                                   f"singular at t = {t:g}") from None
        jac = whole[:n, :n] - whole[:n, n:] @ solved
        if self.sparse if sparse is None else sparse:
            from scipy.sparse import csc_matrix

            return csc_matrix(jac)
        return jac

    def diagnose(self, t: float, x: Sequence[float], u, p) -> str | None:
        """`CompiledSystem.diagnose` at the states `x` and the last algebraic values.

        Parameters
        ----------
        t, x, u, p
            As for `full`.

        Returns
        -------
        str or None

        Examples
        --------
        >>> x, z = sympy.symbols("x z")
        >>> ode = NewtonODE(CompiledSystem(System([x], [-1 / z], algebraic=[z],
        ...                                        residuals=[z - 2 * x])), [0.0])
        >>> ode.diagnose(0.0, [1.0], [], [])
        'dx/dt = -1/z: the divisor z is zero at t = 0'
        """
        y = np.concatenate([np.asarray(x, dtype=float)[: self.n_states], self.guess])
        return self.compiled.diagnose(t, y, u, p)


# Compiled code by System, then by backend. Weak keys: the System's lifetime decides, and the
# values hold no strong reference back to it.
_CACHE: weakref.WeakKeyDictionary[System, dict[str, CompiledSystem]] = \
    weakref.WeakKeyDictionary()


def compile_system(system: System, backend: str = "python") -> CompiledSystem:
    """Compile `system` once per backend, cached as long as the System lives.

    The cache belongs to this module and is keyed weakly on the System object (by identity):
    a System made by ``system.replace(...)`` is compiled afresh, and compiled code never keeps
    a System alive.

    Parameters
    ----------
    system : System
    backend : {"python"}, optional

    Returns
    -------
    CompiledSystem

    Raises
    ------
    ModelError
        As `CompiledSystem` does.

    Examples
    --------
    >>> x = sympy.Symbol("x")
    >>> system = System([x], [-x])
    >>> compile_system(system) is compile_system(system)
    True
    >>> compile_system(system).n_states
    1
    """
    entry = _CACHE.get(system)
    if entry is None:
        entry = _CACHE.setdefault(system, {})
    if backend not in entry:
        entry[backend] = CompiledSystem(system, backend)
    return entry[backend]


def _switching_expressions(exprs: Sequence[sympy.Expr]) -> list[sympy.Expr]:
    found: dict[sympy.Expr, None] = {}
    for expr in exprs:
        for node in sympy.preorder_traversal(expr):
            if isinstance(node, sympy.Heaviside | sympy.sign | sympy.Abs):
                found.setdefault(node.args[0])
            elif isinstance(node, sympy.Min | sympy.Max):
                args = node.args
                for i, a in enumerate(args):
                    for b in args[i + 1:]:
                        found.setdefault(a - b)
            elif isinstance(node, sympy.floor | sympy.ceiling):
                found.setdefault(sympy.sin(sympy.pi * node.args[0]))
    return [e for e in found if not e.is_number]


def _check_backend(backend: str) -> None:
    """Refuse a code back end other than the generated Python code, saying why for numba."""
    if backend == "numba":
        raise ModelError("the numba back end was removed: it was slower than the generated "
                         "Python code on every model measured and took 5 to 130 s to "
                         "compile (benchmarks/README.md); leave backend= out, the default "
                         "method runs the model on CasADi's compiled route")
    if backend != "python":
        raise ModelError(f"unknown backend {backend!r}; use 'python'")


# --- parameter values ------------------------------------------------------------------------


def _plain_parameters(owner: Any, values: Mapping[Any, Any] | None) -> list[float] | None:
    """The parameter vector at once when every value given and every default used is a plain
    finite number (a sweep's case), else None for the full resolution and its messages."""
    numbers = owner.__dict__.get("_number_defaults")
    if numbers is None:
        numbers = {}
        for symbol, value in owner.defaults.items():
            if isinstance(value, int | float | sympy.Integer | sympy.Float | sympy.Rational) \
                    and not isinstance(value, bool):
                try:
                    number = float(value)
                except OverflowError:
                    continue
                if math.isfinite(number):
                    numbers[symbol] = number
        owner._number_defaults = numbers
    try:
        given = resolve_values(values, owner.params, "parameter")
    except (BondsimError, TypeError):
        return None
    vector = []
    for symbol in owner.params:
        if symbol in given:
            value = given[symbol]
            if type(value) is not float and (isinstance(value, bool) or not isinstance(
                    value, int | float | np.floating | np.integer)):
                return None
            try:
                number = float(value)
            except OverflowError:
                return None
            if not math.isfinite(number):
                return None
            vector.append(number)
        elif symbol in numbers:
            vector.append(numbers[symbol])
        else:
            return None
    return vector


def _parameter_expression(symbol: sympy.Symbol, value: Any) -> sympy.Expr:
    """A parameter's value as a sympy expression; complex numbers and non-numbers refused."""
    if isinstance(value, complex | np.complexfloating):
        raise ModelError(f"parameter {symbol} = {value!r} is complex; give a real number")
    if isinstance(value, bool | np.bool_) or value is None:
        raise TypeError(f"parameter {symbol}: expected a number or an expression, got "
                        f"{value!r}")
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    try:
        expr = as_expression(value.item() if isinstance(value, np.generic) else value)
    except ParseError as exc:
        raise ParseError(f"parameter {symbol}: {exc.message}", exc.line, exc.column,
                         exc.source) from None
    except (sympy.SympifyError, TypeError, ValueError):
        raise TypeError(f"parameter {symbol}: expected a number or an expression, got "
                        f"{type(value).__name__} {value!r}") from None
    if not isinstance(expr, sympy.Expr):
        raise TypeError(f"parameter {symbol}: expected a number or an expression, got "
                        f"{value!r}")
    return expr


def _finite_real(symbol: sympy.Symbol, expr: sympy.Expr, given: Any) -> float:
    """`expr`, a number, as a float; NaN, infinite, complex and out-of-range refused."""
    shown = _short(given if isinstance(given, str) else expr)
    if expr.has(sympy.nan, sympy.zoo):
        raise ModelError(f"parameter {symbol} = {shown} is not finite; give a finite real "
                         "number")
    try:
        number = complex(expr)
        if expr.is_finite and not cmath.isfinite(number):
            raise OverflowError
    except OverflowError:
        raise ModelError(f"parameter {symbol} = {shown} is beyond the range of a double "
                         "(1.8e308)") from None
    except (TypeError, ValueError):
        raise ModelError(f"parameter {symbol} = {shown} is not a number") from None
    if number.imag != 0 or expr.has(sympy.I):
        raise ModelError(f"parameter {symbol} = {shown} is complex; give a real number")
    if not math.isfinite(number.real):
        given_text = "nan" if math.isnan(number.real) else shown
        raise ModelError(f"parameter {symbol} = {given_text} is not finite; give a finite real "
                         "number")
    return number.real


# --- evaluation for diagnosis ----------------------------------------------------------------


class _Fault:
    """Why the first failing sub-expression fails; every expression above it has it too."""

    __slots__ = ("reason",)

    def __init__(self, reason: str):
        self.reason = reason


def _leaf_values(time, t, unknowns, y, inputs, u, params, p) -> dict:
    values: dict[sympy.Basic, Any] = {time: float(t)}
    for symbols, numbers in ((unknowns, y), (inputs, u), (params, p)):
        numbers = [float(v) for v in np.asarray(numbers, dtype=float).reshape(-1)]
        values.update(zip(symbols, numbers))
    return values


def _short(expr: Any, limit: int = 70) -> str:
    text = str(expr)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _evaluate(root: sympy.Basic, values: dict, memo: dict) -> Any:
    """The value of `root` in float arithmetic, or the `_Fault` of its first failing part.

    Iterative, so that deeply nested expressions do not reach the recursion limit.
    """
    stack = [(root, False)]
    while stack:
        node, ready = stack.pop()
        if node in memo:
            continue
        children = _children(node)
        if not ready and children:
            stack.append((node, True))
            stack.extend((child, False) for child in children if child not in memo)
            continue
        memo[node] = _apply(node, children, values, memo)
    return memo[root]


def _children(node: sympy.Basic) -> tuple:
    """The operands of `node`; the divisors of a product gathered into one, so that a zero
    one is named whole (``m*cos(theta)``, not ``m``)."""
    if node.is_Number or node.is_NumberSymbol or node.is_Symbol:
        return ()
    if node.is_Mul:
        below = [f for f in node.args if f.is_Pow and f.exp.is_negative]
        if len(below) > 1:
            divisor = sympy.Mul(*(f.base ** -f.exp for f in below), evaluate=False)
            above = [f for f in node.args if f not in below]
            return (*above, sympy.Pow(divisor, -1, evaluate=False))
    return node.args


def _apply(node: sympy.Basic, children: tuple, values: dict, memo: dict) -> Any:
    if node.is_Symbol:
        if node not in values:
            return _Fault(f"{node} has no value")
        value = values[node]
        return value if math.isfinite(value) else _Fault(f"{node} is {value}")
    if node.is_Number or node.is_NumberSymbol or node is sympy.I:
        return complex(node) if node is sympy.I else float(node)
    args = [memo[arg] for arg in children]
    for arg in args:
        if isinstance(arg, _Fault):  # the first failing part, carried up to the equation
            return arg
    try:
        value = _operation(node, args)
    except _Domain as fault:
        return _Fault(fault.reason)
    except ZeroDivisionError:
        return _Fault(f"a divisor in {_short(node)} is zero")
    except OverflowError:
        return _Fault(f"{_short(node)} overflows (beyond 1.8e308)")
    except (ValueError, TypeError) as error:
        return _Fault(f"{_short(node)} cannot be evaluated ({error})")
    if isinstance(value, complex):
        if value.imag != 0:
            return _Fault(f"{_short(node)} is complex ({value:.3g})")
        value = value.real
    if math.isnan(value):
        return _Fault(f"{_short(node)} is NaN")
    if math.isinf(value):
        return _Fault(f"{_short(node)} overflows (beyond 1.8e308)")
    return value


class _Domain(Exception):
    def __init__(self, reason: str):
        self.reason = reason


def _operation(node: sympy.Basic, args: list) -> float | complex:
    """One node of the generated code, with each domain fault named."""
    if node.is_Add:
        return math.fsum(a.real for a in args) if not any(isinstance(a, complex) for a in args) \
            else sum(args)
    if node.is_Mul:
        return math.prod(args)
    if node.is_Pow:
        base, exponent = args
        if base == 0 and exponent.real < 0:
            divisor = node.base if node.exp == -1 else node.base ** (-node.exp)
            raise _Domain(f"the divisor {_short(divisor)} is zero")
        if isinstance(base, float) and base < 0 and not float(exponent).is_integer():
            if node.exp == sympy.S.Half:
                raise _Domain(f"the square root of a negative number: {_short(node.base)} = "
                              f"{base:.6g}")
            raise _Domain(f"a negative number to the fractional power {float(exponent):g}: "
                          f"{_short(node.base)} = {base:.6g}")
        return base**exponent
    function = node.func
    if function in _DOMAINS:
        domain, description = _DOMAINS[function]
        (a,) = args
        if not domain(a):
            inner = _short(node.args[0])
            raise _Domain(f"{description}: {inner} = {a:.6g}" if inner != f"{a}"
                          else f"{description}: {a:.6g}")
    if function in _FLOAT_FUNCTIONS:
        return _FLOAT_FUNCTIONS[function](*args)
    # Anything else (not produced by the whitelist): sympy's own numeric evaluation.
    return complex(node.func(*(sympy.Float(a) if isinstance(a, float) else a for a in args)))


def _heaviside(a: float, h0: float = 0.5) -> float:
    return 1.0 if a > 0 else 0.0 if a < 0 else h0


def _exp(a: float) -> float:
    try:
        return math.exp(a)
    except OverflowError:
        raise _Domain(f"exp({a:.6g}) overflows (beyond 1.8e308)") from None


_DOMAINS: dict[Any, tuple[Callable[[float], bool], str]] = {
    sympy.log: (lambda a: a > 0, "the logarithm of a number that is not positive"),
    sympy.asin: (lambda a: -1 <= a <= 1, "asin of a number outside [-1, 1]"),
    sympy.acos: (lambda a: -1 <= a <= 1, "acos of a number outside [-1, 1]"),
    sympy.acosh: (lambda a: a >= 1, "acosh of a number below 1"),
    sympy.atanh: (lambda a: -1 < a < 1, "atanh of a number outside (-1, 1)"),
}
_FLOAT_FUNCTIONS: dict[Any, Callable[..., float]] = {
    sympy.sin: math.sin, sympy.cos: math.cos, sympy.tan: math.tan, sympy.asin: math.asin,
    sympy.acos: math.acos, sympy.atan: math.atan, sympy.sinh: math.sinh, sympy.cosh: math.cosh,
    sympy.tanh: math.tanh, sympy.asinh: math.asinh, sympy.acosh: math.acosh,
    sympy.atanh: math.atanh, sympy.exp: _exp, sympy.log: math.log, sympy.Abs: abs,
    sympy.sign: lambda a: math.copysign(1.0, a) if a != 0 else 0.0,
    sympy.floor: lambda a: float(math.floor(a)), sympy.ceiling: lambda a: float(math.ceil(a)),
    sympy.Heaviside: _heaviside, sympy.atan2: math.atan2, sympy.Min: min, sympy.Max: max,
    sympy.sqrt: cmath.sqrt,
}
