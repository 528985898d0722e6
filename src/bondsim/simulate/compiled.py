"""A System compiled to plain Python functions for the solvers.

Code is generated once per model: common subexpressions eliminated (``sympy.cse``), every
variable renamed to a safe local, scalar ``math`` calls. Parameters are run-time arguments, so
one compiled model serves every parameter set of a sweep, and it pickles (as its source text)
to be shipped to worker processes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import sympy
from sympy.printing.pycode import PythonCodePrinter

from ..core.derivatives import jacobian as _jacobian
from ..core.errors import ModelError, SimulationError
from ..core.expressions import as_expression
from ..core.symbols import resolve_values
from ..core.system import System

__all__ = ["CompiledSystem", "NewtonODE", "compile_system"]

_SPARSE_FROM = 100  # states from which the Jacobian is handed over sparse


class _Printer(PythonCodePrinter):
    def _print_Function(self, expr):  # pragma: no cover - names the unsupported function
        raise ModelError(f"cannot generate code for the function {expr.func.__name__}")


def _generate(name: str, args: Sequence[str], exprs: Sequence[sympy.Expr], rename: dict,
              array: bool = False) -> str:
    """Source of ``def name(*args)`` returning `exprs` (a list, or a numpy array), with CSE."""
    printer = _Printer({"fully_qualified_modules": True, "standard": "python3"})
    exprs = [sympy.sympify(e).xreplace(rename) for e in exprs]
    replacements, reduced = sympy.cse(exprs, symbols=sympy.numbered_symbols("_c"),
                                      optimizations=None)
    lines = [f"def {name}({', '.join(args)}):"]
    lines += [f"    {s} = {printer.doprint(e)}" for s, e in replacements]
    if array:
        lines.append(f"    _out = numpy.empty({len(reduced)})")
        lines += [f"    _out[{i}] = {printer.doprint(e)}" for i, e in enumerate(reduced)]
        lines.append("    return _out")
    else:
        lines.append(f"    return [{', '.join(printer.doprint(e) for e in reduced)}]")
    return "\n".join(lines)


class CompiledSystem:
    """Numeric functions of a System: ``rhs``, ``jac``, ``outputs`` and DAE ``residuals``.

    Parameters
    ----------
    system : System
    backend : {"python", "numba"}
        Plain Python functions (the default), or the same code compiled to machine code by
        numba (the ``[fast]`` extra), which pays off on large models and long runs.

    Attributes
    ----------
    n_states, n_algebraic, n_inputs : int
    jac_pattern : (rows, cols)
        Positions of the structurally nonzero Jacobian entries of ``[f; r]`` with respect to
        ``[x; z]``.

    Examples
    --------
    >>> x, k = sympy.symbols("x k")
    >>> compiled = CompiledSystem(System([x], [-k * x]))
    >>> p = compiled.parameters({"k": 2.0})
    >>> compiled.rhs(0.0, np.array([3.0]), np.zeros(0), p)
    array([-6.])
    """

    def __init__(self, system: System, backend: str = "python"):
        if backend not in ("python", "numba"):
            raise ModelError(f"unknown backend {backend!r}; use 'python' or 'numba'")
        self.system = system
        self.backend = backend
        self.states = list(system.states)
        self.algebraic = list(system.algebraic)
        self.inputs = list(system.inputs)
        self.outputs_ = list(system.outputs)
        self.params = list(system.params)
        self.n_states, self.n_algebraic = len(self.states), len(self.algebraic)
        self.n_inputs = len(self.inputs)
        unknowns = self.states + self.algebraic
        rename = {system.time: sympy.Symbol("_t")}
        rename |= {s: sympy.Symbol(f"_x{i}") for i, s in enumerate(unknowns)}
        rename |= {s: sympy.Symbol(f"_u{i}") for i, s in enumerate(self.inputs)}
        rename |= {s: sympy.Symbol(f"_p{i}") for i, s in enumerate(self.params)}

        def unpack(prefix, count, vector):
            if backend == "numba":
                return "".join(f"    _{prefix}{i} = {vector}[{i}]\n" for i in range(count))
            names = [f"_{prefix}{i}" for i in range(count)]
            return f"    {', '.join(names)}, = {vector}\n" if names else ""

        header = (unpack("x", len(unknowns), "x") + unpack("u", self.n_inputs, "u")
                  + unpack("p", len(self.params), "p"))

        self._rename, self._header = rename, header
        function = self._function_source

        equations = sympy.Matrix.vstack(system.f, system.residuals)
        jac = _jacobian(equations, unknowns)
        entries = sorted(jac.todok().items(), key=lambda kv: (kv[0][1], kv[0][0]))  # by column
        self.jac_pattern = (np.array([i for (i, _), _ in entries], dtype=int),
                            np.array([j for (_, j), _ in entries], dtype=int))
        n = self.n_states
        # the block dr/dz alone, for Newton on the residuals
        block = [((i - n, j - n), v) for (i, j), v in entries if i >= n and j >= n]
        self.newton_pattern = (np.array([i for (i, _), _ in block], dtype=int),
                               np.array([j for (_, j), _ in block], dtype=int))
        self.source = "\n\n".join([
            function("_rhs", list(system.f)),
            function("_residuals", list(system.residuals)),
            function("_jac", [v for _, v in entries]),
            function("_residuals_jac", [v for _, v in block]),
            function("_outputs", list(system.g)),
        ])
        self._load()

    def _function_source(self, name: str, exprs: Sequence[sympy.Expr]) -> str:
        source = _generate(name, ["_t", "x", "u", "p"], exprs, self._rename,
                           array=self.backend == "numba")
        first, rest = source.split("\n", 1)
        return f"{first}\n{self._header}{rest}"

    def _load(self) -> None:
        namespace = self._exec(self.source)
        self._rhs, self._residuals = namespace["_rhs"], namespace["_residuals"]
        self._jac, self._outputs = namespace["_jac"], namespace["_outputs"]
        self._residuals_jac = namespace["_residuals_jac"]

    def _exec(self, source: str) -> dict[str, Any]:
        namespace: dict[str, Any] = {"math": math, "numpy": np}
        exec(compile(source, "<bondsim generated>", "exec"), namespace)  # noqa: S102
        if self.backend == "numba":
            try:
                import numba
            except ImportError:
                raise ModelError("backend='numba' needs numba: pip install 'bondsim[fast]'") \
                    from None
            for key, value in list(namespace.items()):
                if key.startswith("_") and callable(value):
                    namespace[key] = numba.njit(cache=False)(value)
        return namespace

    def _args(self, x: np.ndarray, u: Sequence[float], p: Sequence[float]):
        """Arguments as each backend wants them: Python lists, or float arrays for numba."""
        if self.backend == "numba":
            return (np.asarray(x, dtype=float), np.asarray(u, dtype=float).reshape(-1),
                    np.asarray(p, dtype=float).reshape(-1))
        return list(x) if not isinstance(x, np.ndarray) else x.tolist(), list(u), list(p)

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        for key in ("_rhs", "_residuals", "_jac", "_residuals_jac", "_outputs"):
            del state[key]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._load()

    @property
    def sparse(self) -> bool:
        """Whether the Jacobian is best handed over as a sparse matrix."""
        return self.n_states + self.n_algebraic >= _SPARSE_FROM

    def parameters(self, values: Mapping[Any, Any] | None = None) -> list[float]:
        """The parameter vector: defaults, overridden by `values` (names or symbols).

        A default may be an expression of other parameters.

        Raises
        ------
        ModelError
            Naming each parameter left without a number, or an unknown name.
        """
        chosen = {s: v for s, v in self.system.params.items() if v is not None}
        chosen |= resolve_values(values, self.params, "parameter")
        missing = [s.name for s in self.params if s not in chosen]
        if missing:
            raise ModelError(f"no value for parameter(s) {', '.join(missing)}; pass params=")
        exact = {s: as_expression(v) for s, v in chosen.items()}
        numbers = {s: v for s, v in exact.items() if v.is_number}
        pending = {s: v for s, v in exact.items() if not v.is_number}
        while pending:  # defaults in other parameters, nested to any depth
            solved = {s: e for s, e in ((s, v.xreplace(numbers)) for s, v in pending.items())
                      if e.is_number}
            if not solved:
                symbol = next(s for s in self.params if s in pending)
                raise ModelError(f"parameter {symbol.name} = {chosen[symbol]} is not a number "
                                 "(a default that refers to itself, or to a name without a "
                                 "value?)")
            numbers |= solved
            pending = {s: v for s, v in pending.items() if s not in solved}
        return [float(numbers[symbol]) for symbol in self.params]

    def function(self, exprs: Sequence[Any], name: str = "_custom"):
        """Compile more expressions of this model's symbols into ``fn(t, x, u, p) -> list``.

        Examples
        --------
        >>> x = sympy.Symbol("x")
        >>> CompiledSystem(System([x], [-x])).function([x**2])(0.0, [3.0], [], [])
        [9.0]
        """
        source = self._function_source(name, [sympy.sympify(e) for e in exprs])
        function = self._exec(source)[name]
        return lambda t, x, u, p: list(function(t, *self._args(x, u, p)))

    def rhs(self, t: float, x: np.ndarray, u: Sequence[float], p: Sequence[float]) -> np.ndarray:
        """dx/dt (x holds the states, then the algebraic variables of a DAE)."""
        return np.array(self._rhs(t, *self._args(x, u, p)), dtype=float)

    def residuals(self, t: float, x: np.ndarray, u, p) -> np.ndarray:
        return np.array(self._residuals(t, *self._args(x, u, p)), dtype=float)

    def jac_values(self, t: float, x: np.ndarray, u, p) -> np.ndarray:
        """The Jacobian's nonzero entries, in the order of `jac_pattern` (column-major)."""
        return np.array(self._jac(t, *self._args(x, u, p)), dtype=float)

    def jac(self, t: float, x: np.ndarray, u, p, sparse: bool | None = None):
        """The Jacobian of ``[f; r]`` in ``[x; z]``, dense or scipy-sparse (CSC)."""
        n = self.n_states + self.n_algebraic
        values = self.jac_values(t, x, u, p)
        rows, cols = self.jac_pattern
        if self.sparse if sparse is None else sparse:
            from scipy.sparse import csc_matrix

            return csc_matrix((values, (rows, cols)), shape=(n, n))
        dense = np.zeros((n, n))
        dense[rows, cols] = values
        return dense

    def solve_algebraic(self, t: float, x: np.ndarray, u, p, tol: float = 1e-12,
                        max_iterations: int = 50) -> np.ndarray:
        """The algebraic variables that make the residuals vanish, by Newton's method.

        Parameters
        ----------
        x : ndarray
            The states followed by a first guess of the algebraic variables.

        Returns
        -------
        ndarray
            The algebraic variables.

        Raises
        ------
        SimulationError
            When Newton's method does not converge (a singular or badly started loop).

        Examples
        --------
        A loop torn at ``z`` with ``z**3 + z = x``:

        >>> x, z = sympy.symbols("x z")
        >>> system = System([x], [-z], algebraic=[z], residuals=[z**3 + z - x])
        >>> CompiledSystem(system).solve_algebraic(0.0, np.array([10.0, 0.0]), [], [])
        array([2.])
        """
        n, m = self.n_states, self.n_algebraic
        y = np.array(x, dtype=float)
        rows, cols = self.newton_pattern
        for _ in range(max_iterations):
            r = self.residuals(t, y, u, p)
            values = self._residuals_jac(t, *self._args(y, u, p))
            try:
                if m >= _SPARSE_FROM:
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
                raise SimulationError(
                    f"Newton on the algebraic variables {', '.join(map(str, self.algebraic))} "
                    f"met a singular Jacobian at t = {t:g}"
                ) from None
            y[n:] -= step
            if np.all(np.abs(step) <= tol * (1.0 + np.abs(y[n:]))):
                return y[n:]
        raise SimulationError(
            f"Newton on the algebraic variables {', '.join(map(str, self.algebraic))} did not "
            f"converge at t = {t:g} (residual {np.max(np.abs(r)):.3g}); give z0= a better guess"
        )

    def outputs(self, t: float, x: np.ndarray, u, p) -> np.ndarray:
        return np.array(self._outputs(t, *self._args(x, u, p)), dtype=float)


class NewtonODE:
    """A compiled index-1 DAE seen as an ODE in its states: at every evaluation the
    algebraic variables (the torn unknowns of nonlinear loops, dummy derivatives) are found
    by Newton's method on the residuals, started from their last values.

    It offers what the solvers use of `CompiledSystem` (``rhs``, ``jac``, ``sparse``,
    ``n_states``), so any ODE method integrates a DAE.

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
        """States followed by the algebraic variables that satisfy the residuals."""
        y = np.concatenate([np.asarray(x, dtype=float)[: self.n_states], self.guess])
        self.guess = self.compiled.solve_algebraic(t, y, u, p)
        y[self.n_states:] = self.guess
        return y

    def rhs(self, t: float, x: np.ndarray, u, p) -> np.ndarray:
        return self.compiled.rhs(t, self.full(t, x, u, p), u, p)

    def jac(self, t: float, x: np.ndarray, u, p, sparse: bool | None = None):
        """``f_x - f_z r_z^-1 r_x``: the Jacobian of the state equations along the residuals."""
        n = self.n_states
        whole = self.compiled.jac(t, self.full(t, x, u, p), u, p, sparse=False)
        jac = whole[:n, :n] - whole[:n, n:] @ np.linalg.solve(whole[n:, n:], whole[n:, :n])
        if self.sparse if sparse is None else sparse:
            from scipy.sparse import csc_matrix

            return csc_matrix(jac)
        return jac


def compile_system(system: System, backend: str = "python") -> CompiledSystem:
    """Compile `system` (cached on the System object, since its equations never change).

    Examples
    --------
    >>> x = sympy.Symbol("x")
    >>> compile_system(System([x], [-x])).n_states
    1
    """
    cache = system.__dict__.setdefault("_compiled", {})
    if backend not in cache:
        cache[backend] = CompiledSystem(system, backend)
    return cache[backend]
