"""`System`, the hub every front end produces, and its linear model `LinearSystem`."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import sympy

from .derivatives import jacobian as _jacobian
from .derivatives import sparse_matrix as _matrix
from .errors import ModelError
from .expressions import as_expression
from .symbols import derivative_symbol, resolve_values, t

__all__ = ["System", "LinearSystem"]



def _symbols(items: Sequence[Any] | None, what: str) -> list[sympy.Symbol]:
    out = []
    for item in items or ():
        if isinstance(item, str):
            item = sympy.Symbol(item)
        if not isinstance(item, sympy.Symbol):
            raise ModelError(f"{what} must be given as names or sympy symbols, got {item!r}")
        out.append(item)
    return out


def _column(exprs: Any, length: int, what: str) -> sympy.Matrix:
    if exprs is None:
        exprs = []
    column = sympy.Matrix(list(exprs)) if not isinstance(exprs, sympy.MatrixBase) else exprs
    column = column.reshape(len(column), 1) if len(column) else sympy.zeros(0, 1)
    if column.rows != length:
        raise ModelError(f"{what} has {column.rows} entries, expected {length}")
    return column


def _numeric_at(system: System, point: dict) -> bool:
    """Whether the point makes a DAE numeric: every symbol of its equations other than the
    algebraic variables has a number."""
    known = set(point) | set(system.algebraic)
    free = set().union(*(M.free_symbols for M in (system.f, system.g, system.residuals)))
    return free <= known and all(sympy.sympify(v).is_number for v in point.values())


class System:
    """A symbolic state-space model: ``dx/dt = f(x, u, p, t)``, ``y = g(x, u, p, t)``.

    When the model cannot be reduced to explicit ODEs it also has algebraic variables `z` and
    residuals ``0 = r(x, z, u, p, t)`` (a semi-explicit DAE); `f` and `g` may then contain `z`.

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
    algebraic : list of sympy.Symbol, optional
    residuals : sequence of sympy.Expr, optional
        One per algebraic variable.
    dependent : dict, optional
        States eliminated by constraints (derivative causality), symbol -> expression of the
        remaining states and inputs.
    energy : dict, optional
        For energy audits: ``{"stored": {name: energy}, "supplied": {name: power},
        "dissipated": {name: power}}`` as expressions of the model's variables.
    name : str, optional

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
    """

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
        energy: Mapping[str, Mapping[str, Any]] | None = None,
        name: str | None = None,
    ):
        self.states = _symbols(states, "states")
        self.inputs = _symbols(inputs, "inputs")
        self.outputs = _symbols(outputs, "outputs")
        self.algebraic = _symbols(algebraic, "algebraic variables")
        self.f = _column(f, len(self.states), "f")
        self.g = _column(g, len(self.outputs), "g")
        self.residuals = _column(residuals, len(self.algebraic), "residuals")
        self.dependent = dict(dependent or {})
        self.energy = (
            {kind: dict(terms) for kind, terms in energy.items()} if energy is not None else None
        )
        self.name = name
        self.time = t
        self._check_names()
        self.params = self._collect_params(params or {})

    def _check_names(self) -> None:
        seen: dict[str, str] = {}
        for role, symbols in (
            ("state", self.states),
            ("input", self.inputs),
            ("algebraic variable", self.algebraic),
            ("output", self.outputs),
        ):
            for s in symbols:
                if s.name in seen:
                    raise ModelError(f"name {s.name!r} is used twice: {seen[s.name]} and {role}")
                seen[s.name] = role

    def _collect_params(self, given: Mapping[Any, Any]) -> dict[sympy.Symbol, Any]:
        taken = set(self.states) | set(self.inputs) | set(self.algebraic) | {self.time}
        params: dict[sympy.Symbol, Any] = {}
        for key, value in given.items():
            symbol = sympy.Symbol(key) if isinstance(key, str) else key
            if symbol in taken:
                raise ModelError(f"{symbol} is a parameter and also a state, input or variable")
            params[symbol] = value
        free = set()
        for matrix in (self.f, self.g, self.residuals):
            free |= matrix.free_symbols
        for expr in self.dependent.values():
            free |= sympy.sympify(expr).free_symbols
        for symbol in sorted(free - taken - set(params), key=lambda s: s.name):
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

    def to_hamiltonian(self) -> System:
        """This Lagrangian model in canonical coordinates ``[q..., p_q...]``, ``p = dT/dq_dot``.

        Needs a System from `bondsim.lagrangian` (it carries its kinetic energy); see
        `bondsim.lagrange.to_hamiltonian`.

        Examples
        --------
        >>> import bondsim as bs
        >>> x, m, k = sympy.symbols("x m k")
        >>> sys = bs.lagrangian([x], T=m * sympy.Symbol("x_dot")**2 / 2, V=k * x**2 / 2)
        >>> sys.to_hamiltonian().f.T
        Matrix([[p_x/m, -k*x]])
        """
        from ..lagrange.hamilton import to_hamiltonian  # the canonical change of state

        return to_hamiltonian(self)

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
        point |= resolve_values(x0, self.states, "state")
        point |= resolve_values(u0, self.inputs, "input")
        if params is not None:
            chosen = {p: v for p, v in self.params.items() if v is not None}
            chosen |= resolve_values(params, list(self.params), "parameter")
            point |= {p: as_expression(v) for p, v in chosen.items()}
        A = _jacobian(self.f, self.states)
        B = _jacobian(self.f, self.inputs)
        C = _jacobian(self.g, self.states)
        D = _jacobian(self.g, self.inputs)
        if self.is_dae:
            A, B, C, D, point = self._eliminate_algebraic(A, B, C, D, point, z0)
        matrices = [self._at(M, point, name) for M, name in zip((A, B, C, D), "ABCD")]
        return LinearSystem(
            *matrices, states=self.states, inputs=self.inputs, outputs=self.outputs,
            params=self.params,
        )

    def simulate(self, t: Any, x0: Any = None, inputs: Any = None, params: Any = None,
                 method: str | None = None, rtol: float = 1e-6, atol: float = 1e-9,
                 max_step: float = float("inf"), events: Any = None, z0: Any = None,
                 backend: str = "python"):
        """Integrate the model over time.

        Parameters
        ----------
        t : float, (t0, t_end) or array
            End time, span (1001 evenly spaced outputs), or the output times.
        x0 : mapping or sequence, optional
            Initial states by name, symbol or position; missing ones are zero.
        inputs : mapping, optional
            Input name -> number, callable ``u(t)``, signal (`bondsim.signals`) or signal text
            such as ``"step(1, t0=1)"``; missing inputs are zero.
        params : mapping, optional
            Parameter values, overriding the defaults.
        method : str, optional
            ``RK45``, ``RK23``, ``DOP853``, ``Radau``, ``BDF``, ``LSODA`` (scipy; the default
            for ODEs), ``CVODE`` or ``IDA`` (SUNDIALS, the ``[dae]`` extra; IDA is the default
            for models with algebraic variables). With any method but IDA, the algebraic
            variables are solved from the residuals by Newton's method at every evaluation
            (the model must be index 1, as `reduce` leaves it).
        rtol, atol, max_step : float
        events : list of `bondsim.Event`, optional
            Zero crossings that stop the run or reset states.
        z0 : mapping or sequence, optional
            Initial guess of the algebraic variables (IDA makes them consistent; Newton
            starts from it).
        backend : {"python", "numba"}
            Generated Python code (default), or the same compiled by numba (``[fast]``).

        Returns
        -------
        SimResult

        Raises
        ------
        ModelError
            For unknown names, missing parameter values or a method the model cannot use.
        SimulationError
            When the solver fails.

        Examples
        --------
        >>> x, k = sympy.symbols("x k")
        >>> res = System([x], [-k * x]).simulate(1, x0={"x": 1}, params={"k": 2})
        >>> round(float(res["x"][-1]), 5)  # exp(-2)
        0.13534
        """
        from ..simulate.run import simulate

        return simulate(self, t, x0=x0, inputs=inputs, params=params, method=method,
                        rtol=rtol, atol=atol, max_step=max_step, events=events, z0=z0,
                        backend=backend)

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
        entries = {}
        for (i, j), value in M.todok().items():
            value = value.xreplace(point)
            if value.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
                raise ModelError(
                    f"{name}[{i}, {j}] is undefined at the operating point ({value}); "
                    "linearize at another point"
                )
            if value != 0:
                entries[i, j] = value
        return _matrix(M.rows, M.cols, entries)

    def equilibrium(self, u0: Any = None, guess: Any = None, params: Any = None) -> dict:
        """States where f(x, u0) = 0; see `bondsim.analysis.equilibrium`.

        Examples
        --------
        >>> x, F, k = sympy.symbols("x F k")
        >>> System([x], [F - k * x], inputs=[F]).equilibrium(u0={"F": 2})
        {x: 2/k}
        """
        from ..analysis.equilibrium import equilibrium

        return equilibrium(self, u0=u0, guess=guess, params=params)

    def _repr_latex_(self) -> str:
        from ..io.latex import to_latex  # lazily: Jupyter shows the equations as LaTeX

        return f"$${to_latex(self, environment='aligned')}$$"


class LinearSystem:
    """``dx/dt = A x + B u``, ``y = C x + D u``, symbolic (sympy) or numeric (numpy).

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
        self.A, self.B, self.C, self.D = matrices
        n, m, p = self.A.shape[0], self.B.shape[1], self.C.shape[0]
        expected = {"A": (n, n), "B": (n, m), "C": (p, n), "D": (p, m)}
        for (name, shape), M in zip(expected.items(), matrices):
            if tuple(M.shape) != shape:
                raise ModelError(f"{name} has shape {tuple(M.shape)}, expected {shape}")
        self.states = _symbols(states, "states") or [sympy.Symbol(f"x{i}") for i in range(n)]
        self.inputs = _symbols(inputs, "inputs") or [sympy.Symbol(f"u{i}") for i in range(m)]
        self.outputs = _symbols(outputs, "outputs") or [sympy.Symbol(f"y{i}") for i in range(p)]
        for names, size, what in (
            (self.states, n, "states"), (self.inputs, m, "inputs"), (self.outputs, p, "outputs")
        ):
            if len(names) != size:
                raise ModelError(f"{len(names)} names given for {size} {what}")
        self.params = {
            (sympy.Symbol(k) if isinstance(k, str) else k): v for k, v in (params or {}).items()
        }
        if symbolic:
            free = set().union(*(M.free_symbols for M in matrices))
            for s in sorted(free - set(self.params), key=lambda s: s.name):
                self.params[s] = None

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

        Examples
        --------
        >>> LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]]).to_control().poles()
        array([-1.+0.j])
        """
        try:
            import control
        except ImportError:  # pragma: no cover - depends on the environment
            raise ModelError(
                "to_control needs python-control: pip install 'bondsim[control]'"
            ) from None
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

        Examples
        --------
        >>> LinearSystem([[-2.0]], [[1.0]], [[1.0]], [[0.0]]).poles()
        array([-2.+0.j])
        """
        from ..analysis.poles import poles

        return poles(self, params)

    def zeros(self, params: Mapping[Any, Any] | None = None):
        """Invariant zeros; see `bondsim.analysis.zeros`.

        Examples
        --------
        >>> LinearSystem([[-2.0]], [[1.0]], [[1.0]], [[1.0]]).zeros()  # (s + 3)/(s + 2)
        array([-3.+0.j])
        """
        from ..analysis.poles import zeros

        return zeros(self, params)

    def dcgain(self, params: Mapping[Any, Any] | None = None):
        """Steady-state gain G(0); see `bondsim.analysis.dcgain`.

        Examples
        --------
        >>> LinearSystem([[-2.0]], [[1.0]], [[4.0]], [[0.0]]).dcgain()
        array([[2.]])
        """
        from ..analysis.poles import dcgain

        return dcgain(self, params)

    def transfer_function(self, params: Mapping[Any, Any] | None = None) -> sympy.Matrix:
        """C (sI - A)^-1 B + D in the symbol s; see `bondsim.analysis.transfer_function`.

        Examples
        --------
        >>> a = sympy.Symbol("a")
        >>> LinearSystem(*(sympy.Matrix([[e]]) for e in (-a, 1, 1, 0))).transfer_function()
        Matrix([[1/(a + s)]])
        """
        from ..analysis.transfer import transfer_function

        return transfer_function(self, params)

    def minimal(self, params: Mapping[Any, Any] | None = None, tol: float | None = None):
        """A minimal realization; see `bondsim.analysis.minimal`.

        Examples
        --------
        >>> LinearSystem(-np.eye(2), [[1.0], [0.0]], [[1.0, 1.0]], [[0.0]]).minimal().A
        array([[-1.]])
        """
        from ..analysis.realization import minimal

        return minimal(self, params, tol)

    def controllable(self, params: Mapping[Any, Any] | None = None,
                     tol: float | None = None) -> bool:
        """Full-rank controllability matrix; see `bondsim.analysis.controllable`.

        Examples
        --------
        >>> LinearSystem(-np.eye(2), [[1.0], [0.0]], [[1.0, 1.0]], [[0.0]]).controllable()
        False
        """
        from ..analysis.realization import controllable

        return controllable(self, params, tol)

    def observable(self, params: Mapping[Any, Any] | None = None,
                   tol: float | None = None) -> bool:
        """Full-rank observability matrix; see `bondsim.analysis.observable`.

        Examples
        --------
        >>> LinearSystem(-np.eye(2), [[1.0], [0.0]], [[1.0, 1.0]], [[0.0]]).observable()
        False
        """
        from ..analysis.realization import observable

        return observable(self, params, tol)

    def step_response(self, t: Any, t0: float = 0.0, amplitude: float = 1.0,
                      input: Any = None, params: Mapping[Any, Any] | None = None):
        """Exact step response; see `bondsim.analysis.step_response`.

        Examples
        --------
        >>> t, y = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]]).step_response([0, 1])
        >>> np.allclose(y, 1 - np.exp(-t))
        True
        """
        from ..analysis.responses import step_response

        return step_response(self, t, t0=t0, amplitude=amplitude, input=input, params=params)

    def impulse_response(self, t: Any, t0: float = 0.0, input: Any = None,
                         params: Mapping[Any, Any] | None = None):
        """Exact impulse response; see `bondsim.analysis.impulse_response`.

        Examples
        --------
        >>> t, y = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]]).impulse_response([0, 1])
        >>> np.allclose(y, np.exp(-t))
        True
        """
        from ..analysis.responses import impulse_response

        return impulse_response(self, t, t0=t0, input=input, params=params)

    def initial_response(self, t: Any, x0: Any, params: Mapping[Any, Any] | None = None):
        """Exact free response from x0; see `bondsim.analysis.initial_response`.

        Examples
        --------
        >>> lin = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
        >>> t, y = lin.initial_response([0, 1], [2.0])
        >>> np.allclose(y, 2 * np.exp(-t))
        True
        """
        from ..analysis.responses import initial_response

        return initial_response(self, t, x0, params=params)

    def forced_response(self, t: Any, u: Any = 0.0, x0: Any = None,
                        params: Mapping[Any, Any] | None = None):
        """Exact response to a piecewise-linear input; see
        `bondsim.analysis.forced_response`.

        Examples
        --------
        >>> lin = LinearSystem([[0.0]], [[1.0]], [[1.0]], [[0.0]])
        >>> t, y = lin.forced_response([0.0, 1.0, 2.0], [0.0, 1.0, 2.0])
        >>> np.allclose(y, np.array(t) ** 2 / 2)
        True
        """
        from ..analysis.responses import forced_response

        return forced_response(self, t, u, x0=x0, params=params)


def _has_symbols(M: Any) -> bool:
    if isinstance(M, sympy.Basic):
        return True
    if isinstance(M, np.ndarray):
        return M.dtype == object and any(isinstance(v, sympy.Basic) for v in M.flat)
    if isinstance(M, (list, tuple)):
        return any(_has_symbols(v) for v in M)
    return False
