"""Euler-Lagrange equations from energies and generalized forces, as a `System`.

For ``L(q, q_dot, t)``, a Rayleigh dissipation function ``D(q, q_dot)`` and non-conservative
generalized forces ``Q(q, q_dot, u, t)``::

    d/dt (dL/dq_dot) - dL/dq + dD/dq_dot = Q    <=>    M(q) q'' = forcing(q, q_dot, u, t)

with ``forcing = Q - dD/dq_dot - coriolis - gravity``. The states are ``[q, q_dot]``.

How ``q''`` is obtained (``form="auto"``): solved symbolically (LU, then ``cancel``) when the
mass matrix is diagonal or there are at most `SYMBOLIC_LIMIT` coordinates, unless the solution
grows past `BLOWUP_OPS` operations; otherwise the mass-matrix form is kept: the accelerations
``<q>_ddot`` are algebraic variables with residuals ``M q'' - forcing = 0``, linear in them, so
the solver (IDA) solves ``M q'' = forcing`` numerically at every step and ``linearize``
eliminates them. No symbolic inverse of a large mass matrix is ever formed.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from functools import cached_property
from typing import Any

import sympy

from .. import config
from ..core.energy import Energy
from ..core.errors import ModelError
from ..core.expressions import as_expression
from ..core.symbols import t
from ..core.system import System
from .coordinates import Coordinates, velocity_symbol
from .elements import Element

__all__ = ["LagrangianModel", "lagrangian", "solve_mass_matrix", "SYMBOLIC_LIMIT", "BLOWUP_OPS"]

#: Deprecated aliases of ``bondsim.config.LAGRANGE_SYMBOLIC_LIMIT`` and
#: ``config.LAGRANGE_BLOWUP_OPS`` (their values at import; the code reads the config).
SYMBOLIC_LIMIT = config.LAGRANGE_SYMBOLIC_LIMIT
BLOWUP_OPS = config.LAGRANGE_BLOWUP_OPS
_CANCEL_OPS = 150  # entries larger than this are not put over a common denominator
_TRIGSIMP_OPS = 250  # mass-matrix entries larger than this are not trigsimp'ed

_WHERE = {"T": "T=", "V": "V=", "dissipation": "dissipation=", "forces": "forces="}
_WHAT = {"T": "bodies (PointMass, RigidBody2D)", "V": "springs and gravity",
         "dissipation": "dampers", "forces": "forces and torques"}


def _tidy_trig(expr: sympy.Expr) -> sympy.Expr:
    """Fold ``cos(a) cos(b) + sin(a) sin(b)`` and the like, while that stays cheap."""
    if sympy.count_ops(expr) > _TRIGSIMP_OPS or not expr.has(sympy.sin, sympy.cos):
        return expr
    return sympy.trigsimp(sympy.expand(expr))


def _tidy_fraction(expr: sympy.Expr) -> sympy.Expr:
    if sympy.count_ops(expr) > _CANCEL_OPS:
        return expr
    return sympy.factor_terms(sympy.cancel(expr))


def solve_mass_matrix(M: sympy.Matrix, rhs: sympy.Matrix) -> sympy.Matrix | None:
    """``M^-1 rhs`` symbolically, or None when that would blow up.

    Diagonal mass matrices are divided out for any size. Otherwise, up to `SYMBOLIC_LIMIT`
    unknowns, the solution is written over the one common denominator ``det M`` (Cramer's
    rule: ``adj(M) rhs / det M``; LU elimination would nest fractions whose cancellation
    explodes already at three coordinates), and an entry is cancelled to lowest terms only
    while it is small. A solution with more than `BLOWUP_OPS` operations is refused.

    Parameters
    ----------
    M : sympy.Matrix
        The square, symmetric mass matrix.
    rhs : sympy.Matrix
        A column with a row per coordinate (the forcing).

    Returns
    -------
    sympy.Matrix or None

    Examples
    --------
    >>> a, b, m = sympy.symbols("a b m")
    >>> solve_mass_matrix(sympy.Matrix([[m, 0], [0, 2 * m]]), sympy.Matrix([a, b]))
    Matrix([
    [    a/m],
    [b/(2*m)]])
    >>> c = sympy.Symbol("c")
    >>> solve_mass_matrix(sympy.Matrix([[2, c], [c, 1]]), sympy.Matrix([a, 0]))
    Matrix([
    [    -a/(c**2 - 2)],
    [a*c/(c**2 - 2)]])
    """
    n = M.rows
    if M.is_diagonal():
        solution = [_tidy_fraction(rhs[i] / M[i, i]) for i in range(n)]
    elif n > config.LAGRANGE_SYMBOLIC_LIMIT:
        return None
    else:
        det = sympy.factor_terms(_tidy_trig(M.det(method="berkowitz")))
        if det == 0:
            raise ModelError("the mass matrix is singular: some coordinate carries no inertia")
        numerators = M.adjugate(method="berkowitz") * rhs
        solution = [_tidy_fraction(sympy.factor_terms(sympy.expand(e)) / det)
                    for e in numerators]
    if sum(sympy.count_ops(e) for e in solution) > config.LAGRANGE_BLOWUP_OPS:
        return None
    return sympy.Matrix(solution)


class LagrangianModel:
    """A mechanical model from its energies: Euler-Lagrange equations and their parts.

    Parameters
    ----------
    coordinates : sequence
        Generalized coordinates: names, sympy symbols or functions of time ``theta(t)``.
        Velocities are written ``<coordinate>_dot`` (or as time derivatives of the functions).
    T : expression or sequence, optional
        Kinetic energy: an expression, or bodies (`PointMass`, `RigidBody2D`) and expressions
        to add up. Give either `T` (with `V`) or `L`.
    V : expression or sequence, optional
        Potential energy: an expression, or `Spring`, `gravity(...)` and expressions.
    L : expression, optional
        The Lagrangian, instead of `T` and `V`.
    dissipation : expression or sequence, optional
        Rayleigh dissipation function ``D(q, q_dot)``, or `Damper` elements; the generalized
        damping force is ``-dD/dq_dot``.
    forces : mapping or sequence, optional
        Non-conservative generalized forces: coordinate -> force, and/or `Force` and `Torque`
        elements. They may contain inputs and velocities.
    inputs : sequence of str or sympy.Symbol, optional
        Input names; each must appear in the forces.
    params : mapping, optional
        Parameter name or symbol -> default value (None for none). Every key must appear in
        the model.
    constraints : mapping, optional
        Holonomic constraints eliminated by the user's independent coordinates: a dependent
        coordinate -> its expression of the independent ones, e.g. ``{"x": l*sin(theta),
        "y": -l*cos(theta)}``; energies and forces may then be written in ``x``, ``y``,
        ``x_dot``, ``y_dot``. A list of expressions ``g(q)`` instead keeps the constraints
        ``g(q) = 0`` with Lagrange multipliers ``lambda_k``; the shared structural engine
        reduces the index (the System is then a DAE for IDA).
    name : str, optional

    Raises
    ------
    ModelError
        For missing or conflicting energies, an unknown input or parameter, a velocity of
        something that is not a coordinate, inputs inside energies, or bad coordinates.

    Examples
    --------
    Mughal Ex. 2.1, the simple pendulum:

    >>> theta, m, l, g = sympy.symbols("theta m l g")
    >>> model = LagrangianModel([theta], T=m * l**2 * sympy.Symbol("theta_dot")**2 / 2,
    ...                         V=-m * g * l * sympy.cos(theta))
    >>> model.mass_matrix
    Matrix([[l**2*m]])
    >>> model.gravity
    Matrix([[g*l*m*sin(theta)]])
    >>> print(model.system())
    System: 2 states [theta, theta_dot], 0 inputs [], 0 outputs []
      dtheta/dt = theta_dot
      dtheta_dot/dt = -g*sin(theta)/l
    """

    def __init__(
        self,
        coordinates: Sequence[Any],
        T: Any = None,
        V: Any = 0,
        L: Any = None,
        dissipation: Any = None,
        forces: Any = None,
        inputs: Sequence[Any] | None = None,
        params: Mapping[Any, Any] | None = None,
        constraints: Any = None,
        name: str | None = None,
    ):
        implicit: list = []
        if constraints is not None and not isinstance(constraints, Mapping):
            implicit = list(constraints) if isinstance(constraints, (list, tuple)) \
                else [constraints]
            constraints = None
        self._coords = Coordinates(coordinates, dependent=constraints)
        #: implicit holonomic constraints g(q) = 0, kept with Lagrange multipliers
        self.implicit_constraints = [self._coords.rewrite(g, "constraint") for g in implicit]
        self.name = name
        self.coordinates: list[sympy.Symbol] = list(self._coords.q)
        self.velocities: list[sympy.Symbol] = list(self._coords.q_dot)
        self.accelerations = [sympy.Symbol(f"{q.name}_ddot") for q in self.coordinates]
        self.constraints: dict[sympy.Symbol, sympy.Expr] = dict(self._coords.dependent)
        self.inputs = self._inputs(inputs)
        if L is None and T is None:
            raise ModelError(
                "give the kinetic energy T= (and the potential energy V=) or the Lagrangian L="
            )
        if L is not None and (T is not None or not _is_zero(V)):
            raise ModelError("give either L= or T= and V=, not both")
        if L is not None:
            self.kinetic_energy = self.potential_energy = None
            self.lagrangian = self._collect(L, None, "the Lagrangian L")
        else:
            self.kinetic_energy = self._collect(T, "T", "the kinetic energy T")
            self.potential_energy = self._collect(V, "V", "the potential energy V")
            self.lagrangian = self.kinetic_energy - self.potential_energy
        self.dissipation = self._collect(dissipation, "dissipation",
                                         "the dissipation function")
        self.generalized_forces = self._forces(forces)
        self._check_symbols()
        self.params = self._params(params or {})

    # -- construction -------------------------------------------------------------------------

    def _inputs(self, inputs: Sequence[Any] | None) -> list[sympy.Symbol]:
        if isinstance(inputs, (str, sympy.Basic)):
            inputs = [inputs]
        out = []
        taken = {s.name for s in self.coordinates + self.velocities + self.accelerations}
        for item in inputs or ():
            if isinstance(item, sympy.Symbol):
                item = item.name
            if not isinstance(item, str) or not item.isidentifier():
                raise ModelError(f"inputs are given by name or sympy Symbol, got {item!r}")
            if item in taken:
                raise ModelError(f"input {item!r} is also a coordinate or its velocity")
            if item in {s.name for s in out}:
                raise ModelError(f"input {item!r} is given twice")
            out.append(sympy.Symbol(item))
        return out

    def _collect(self, value: Any, kind: str | None, what: str) -> sympy.Expr:
        if value is None:
            return sympy.Integer(0)
        items = value if isinstance(value, (list, tuple)) else [value]
        total = sympy.Integer(0)
        for item in items:
            item_kind = item.term if isinstance(item, Element) else None
            if item_kind is None:
                total += self._coords.rewrite(item, what)
            elif kind is None or item_kind != kind:
                where = "T=, V=, dissipation= or forces=" if kind is None else _WHERE[kind]
                raise ModelError(
                    f"{type(item).__name__} cannot go in {where} ({what}); "
                    f"{_WHERE[item_kind]} takes {_WHAT[item_kind]}"
                )
            elif kind == "T":
                total += item.kinetic_energy(self._coords)
            elif kind == "V":
                total += item.potential_energy(self._coords)
            else:
                total += item.rayleigh(self._coords)
        return total

    def _forces(self, forces: Any) -> sympy.Matrix:
        Q = [sympy.Integer(0)] * len(self.coordinates)
        if forces is None:
            return sympy.Matrix(Q)
        items = [forces] if isinstance(forces, (Mapping, Element)) else forces
        if not isinstance(items, Iterable):
            raise ModelError(f"forces must be a mapping or a list of Force/Torque, got {forces!r}")
        for item in items:
            if isinstance(item, Mapping):
                for key, value in item.items():
                    self._add_force(Q, key, value)
            elif isinstance(item, Element) and item.term == "forces":
                Q = [a + b for a, b in zip(Q, item.generalized_forces(self._coords))]
            else:
                raise ModelError(
                    f"forces take a mapping coordinate -> force and Force/Torque elements, "
                    f"got {item!r}"
                )
        return sympy.Matrix(Q)

    def _add_force(self, Q: list, key: Any, value: Any) -> None:
        name = key if isinstance(key, str) else getattr(key, "name", None)
        if name is None and hasattr(key, "func"):
            name = getattr(key.func, "__name__", None)
        force = self._coords.rewrite(value, f"the force on {name}")
        by_name = {q.name: i for i, q in enumerate(self.coordinates)}
        dependent = {d.name: h for d, h in self.constraints.items()}
        if name in by_name:
            Q[by_name[name]] += force
        elif name in dependent:
            # a force on an eliminated coordinate acts through its Jacobian
            for i, q in enumerate(self.coordinates):
                Q[i] += force * dependent[name].diff(q)
        else:
            raise ModelError(
                f"forces has a key {key!r} that is not a coordinate; coordinates: "
                f"{', '.join(q.name for q in self.coordinates)}"
            )

    def _check_symbols(self) -> None:
        velocity_of = {v.name: q for q, v in zip(self.coordinates, self.velocities)}
        inputs = set(self.inputs)
        parts = {"the Lagrangian": self.lagrangian, "the dissipation function": self.dissipation}
        parts |= {f"the force on {q}": Q for q, Q in zip(self.coordinates, self.generalized_forces)}
        for what, expr in parts.items():
            for s in expr.free_symbols:
                if s.name.endswith("_dot") and s.name not in velocity_of and s not in inputs:
                    base = s.name[: -len("_dot")]
                    raise ModelError(
                        f"{what} uses {s.name}, the velocity of {base}, which is not a "
                        f"coordinate; coordinates: {', '.join(q.name for q in self.coordinates)}"
                    )
            if not what.startswith("the force") and expr.free_symbols & inputs:
                used = sorted(s.name for s in expr.free_symbols & inputs)
                raise ModelError(
                    f"{what} uses the input {used[0]}; inputs enter through forces=, energies "
                    "depend on coordinates, velocities, parameters and time only"
                )
        if self.potential_energy is not None:
            moving = self.potential_energy.free_symbols & set(self.velocities)
            if moving:
                raise ModelError(
                    f"the potential energy V uses the velocity {sorted(map(str, moving))[0]}; "
                    "velocity-dependent potentials go in L="
                )
        used = set().union(*(Q.free_symbols for Q in self.generalized_forces))
        for u in self.inputs:
            if u not in used:
                raise ModelError(
                    f"input {u.name!r} does not appear in any force; the forces use "
                    f"{', '.join(sorted(s.name for s in used)) or 'no symbols'}"
                )

    def _params(self, given: Mapping[Any, Any]) -> dict[sympy.Symbol, Any]:
        free = set(self.lagrangian.free_symbols) | self.dissipation.free_symbols
        free |= self.generalized_forces.free_symbols
        for h in [*self.constraints.values(), *self.implicit_constraints]:
            free |= h.free_symbols
        taken = set(self.coordinates) | set(self.velocities) | set(self.inputs) | {t}
        known = {s.name: s for s in free - taken}
        params: dict[sympy.Symbol, Any] = {}
        for key, value in given.items():
            name = key.name if isinstance(key, sympy.Symbol) else key
            if name not in known:
                if isinstance(name, str) and name in {s.name for s in taken}:
                    raise ModelError(f"{name!r} is a coordinate, velocity or input, not a "
                                     "parameter")
                raise ModelError(
                    f"unknown parameter {key!r}; the model's parameters: "
                    f"{', '.join(sorted(known)) or 'none'}"
                )
            params[known[name]] = value
        for s in sorted(known.values(), key=lambda s: s.name):
            params.setdefault(s, None)
        return params

    # -- the parts of the equations of motion -----------------------------------------------

    @cached_property
    def momenta(self) -> sympy.Matrix:
        """Canonical momenta ``p = dL/dq_dot``, one per coordinate."""
        if self._is_quadratic:
            return self.mass_matrix * sympy.Matrix(self.velocities) + self._linear_momentum
        return sympy.Matrix([self.lagrangian.diff(v) for v in self.velocities])

    @cached_property
    def _raw_mass_matrix(self) -> sympy.Matrix:
        p = [self.lagrangian.diff(v) for v in self.velocities]
        n = len(p)
        entries = {}
        for i in range(n):
            for j in range(i, n):
                entries[i, j] = entries[j, i] = _tidy_trig(p[i].diff(self.velocities[j]))
        return sympy.Matrix(n, n, lambda i, j: entries[i, j])

    @cached_property
    def _is_quadratic(self) -> bool:
        return not (self._raw_mass_matrix.free_symbols & set(self.velocities))

    @property
    def mass_matrix(self) -> sympy.Matrix:
        """Generalized inertia matrix ``M = d²L/dq_dot²`` (depends on q, or on q_dot too when
        L is not quadratic in the velocities)."""
        return self._raw_mass_matrix

    @cached_property
    def _rest(self) -> dict[sympy.Symbol, int]:
        return {v: 0 for v in self.velocities}

    @cached_property
    def _linear_momentum(self) -> sympy.Matrix:
        """``b(q, t) = dL/dq_dot`` at zero velocity (zero unless the frame moves or turns)."""
        return sympy.Matrix([self.lagrangian.diff(v).xreplace(self._rest)
                             for v in self.velocities])

    @cached_property
    def _static_lagrangian(self) -> sympy.Expr:
        return self.lagrangian.xreplace(self._rest)

    @cached_property
    def gravity(self) -> sympy.Matrix:
        """Potential (gravity and spring) forces ``dV/dq``, i.e. ``-dL/dq`` at zero velocity."""
        return sympy.Matrix([-self._static_lagrangian.diff(q) for q in self.coordinates])

    @cached_property
    def damping(self) -> sympy.Matrix:
        """Generalized damping forces ``dD/dq_dot`` (they act with a minus sign)."""
        return sympy.Matrix([self.dissipation.diff(v) for v in self.velocities])

    @cached_property
    def coriolis(self) -> sympy.Matrix:
        """Coriolis, centrifugal (and moving-frame) terms ``c(q, q_dot, t)``:
        ``M q'' + c + gravity = Q - damping``."""
        q, v = self.coordinates, self.velocities
        if not self._is_quadratic:
            p = [self.lagrangian.diff(w) for w in v]
            dLdq = [self.lagrangian.diff(x) for x in q]
            return sympy.Matrix([
                sum((p[i].diff(x) * w for x, w in zip(q, v)), p[i].diff(t))
                - dLdq[i] + self._static_lagrangian.diff(q[i])
                for i in range(len(q))
            ])
        M, b = self.mass_matrix, self._linear_momentum
        n = len(q)
        c = []
        for i in range(n):
            term = sympy.Integer(0)
            for j in range(n):
                for k in range(n):
                    christoffel = M[i, j].diff(q[k]) - M[j, k].diff(q[i]) / 2
                    if christoffel != 0:
                        term += christoffel * v[j] * v[k]
                gyroscopic = b[i].diff(q[j]) - b[j].diff(q[i])
                term += gyroscopic * v[j] + M[i, j].diff(t) * v[j]
            c.append(term + b[i].diff(t))
        return sympy.Matrix(c)

    @cached_property
    def coriolis_matrix(self) -> sympy.Matrix:
        """``C(q, q_dot)`` with ``coriolis = C q_dot`` from the Christoffel symbols, so that
        ``dM/dt - 2C`` is skew-symmetric.

        Raises
        ------
        ModelError
            When L is not quadratic in the velocities or depends explicitly on time.
        """
        if not self._is_quadratic or self.lagrangian.has(t):
            raise ModelError("the Coriolis matrix needs L quadratic in the velocities and "
                             "without explicit time dependence")
        M, b, q, v = self.mass_matrix, self._linear_momentum, self.coordinates, self.velocities
        n = len(q)

        def entry(i, j):
            gamma = sum(((M[i, j].diff(q[k]) + M[i, k].diff(q[j]) - M[j, k].diff(q[i])) / 2
                         * v[k] for k in range(n)), sympy.Integer(0))
            return gamma + b[i].diff(q[j]) - b[j].diff(q[i])

        return sympy.Matrix(n, n, entry)

    @cached_property
    def forcing(self) -> sympy.Matrix:
        """Right-hand side of ``M q'' = forcing``: ``Q - damping - coriolis - gravity``."""
        return self.generalized_forces - self.damping - self.coriolis - self.gravity

    @property
    def equations_of_motion(self) -> sympy.Matrix:
        """``M q'' - forcing`` in the acceleration symbols ``<q>_ddot`` (zero on motions)."""
        return self.mass_matrix * sympy.Matrix(self.accelerations) - self.forcing

    @cached_property
    def _explicit(self) -> sympy.Matrix | None:
        return solve_mass_matrix(self.mass_matrix, self.forcing)

    def explicit_accelerations(self) -> sympy.Matrix | None:
        """``q'' = M^-1 forcing`` solved symbolically, or None where that would blow up (see
        `solve_mass_matrix`).

        Returns
        -------
        sympy.Matrix or None

        Examples
        --------
        >>> x, m, k = sympy.symbols("x m k")
        >>> LagrangianModel([x], T=m * sympy.Symbol("x_dot")**2 / 2, V=k * x**2 / 2
        ...                 ).explicit_accelerations()
        Matrix([[-k*x/m]])
        """
        return self._explicit

    # -- energy and the System ---------------------------------------------------------------

    @cached_property
    def energy_function(self) -> sympy.Expr:
        """Jacobi's energy ``h = q_dot · dL/dq_dot - L`` (``T + V`` for ordinary mechanics)."""
        return (sympy.Matrix(self.velocities).T * self.momenta)[0] - self.lagrangian

    @cached_property
    def energy(self) -> Energy:
        """Energy terms for the energy audit: stored ``T`` and ``V`` (or ``h``), supplied power
        of the generalized forces, dissipated power ``q_dot · dD/dq_dot`` (2D for quadratic D),
        and the kinetic and potential energies themselves.
        """
        v = sympy.Matrix(self.velocities)
        T, V = self.kinetic_energy, self.potential_energy
        if T is not None and sympy.expand(self.energy_function - T - V) == 0:
            stored = {"T": T, "V": V}
        else:
            stored = {"energy": self.energy_function}
        supplied = {}
        power = (v.T * self.generalized_forces)[0]
        if power != 0:
            supplied["forces"] = power
        if self.lagrangian.has(t):
            supplied["explicit time dependence"] = -self.lagrangian.diff(t)
        dissipated = {}
        if self.dissipation != 0:
            dissipated["dissipation"] = (v.T * self.damping)[0]
        return Energy(stored=stored, supplied=supplied, dissipated=dissipated, kinetic=T,
                      potential=V)

    def system(self, outputs: Mapping[Any, Any] | None = None, form: str = "auto",
               name: str | None = None) -> System:
        """The equations of motion as a `System` with states ``[q..., q_dot...]``.

        Parameters
        ----------
        outputs : mapping, optional
            Output name -> expression of the coordinates, velocities and inputs.
        form : {"auto", "explicit", "mass_matrix"}
            ``explicit``: ``q''`` solved symbolically (may be slow for large models);
            ``mass_matrix``: ``q''`` kept as algebraic variables ``<q>_ddot`` with the
            residuals ``M q'' - forcing`` (simulate with IDA); ``auto`` chooses explicit when
            `solve_mass_matrix` succeeds.
        name : str, optional
            The System's name (default: the model's).

        Returns
        -------
        System

        Raises
        ------
        ModelError
            For an unknown `form`.

        Examples
        --------
        >>> x, m, k = sympy.symbols("x m k")
        >>> model = LagrangianModel([x], T=m * sympy.Symbol("x_dot")**2 / 2, V=k * x**2 / 2)
        >>> model.system(form="mass_matrix").residuals
        Matrix([[k*x + m*x_ddot]])
        """
        if form not in ("auto", "explicit", "mass_matrix"):
            raise ModelError(f"unknown form {form!r}; use 'auto', 'explicit' or 'mass_matrix'")
        if self.implicit_constraints:
            return self._constrained_system(outputs, name)
        q, v = self.coordinates, self.velocities
        if form == "explicit":
            accelerations = self._explicit
            if accelerations is None:
                accelerations = sympy.Matrix(
                    [_tidy_fraction(e) for e in self.mass_matrix.LUsolve(self.forcing)])
        else:
            accelerations = self._explicit if form == "auto" else None
        g, output_names = self._outputs(outputs)
        common = dict(
            inputs=self.inputs, outputs=output_names, g=g, params=self.params,
            dependent=self._dependent(), energy=self.energy, name=name or self.name,
        )
        if accelerations is not None:
            return System(states=q + v, f=list(v) + list(accelerations), **common)
        residuals = list(self.equations_of_motion)
        return System(states=q + v, f=list(v) + list(self.accelerations),
                      algebraic=self.accelerations, residuals=residuals, **common)

    def _constrained_system(self, outputs, name) -> System:
        """``M q'' = forcing + G^T lambda`` with ``g(q) = 0`` (index 3), reduced by the
        shared structural engine: constraints differentiated, one coordinate per constraint
        turned algebraic or eliminated."""
        from ..core.equations import Equation, EquationSet
        from ..core.structure import reduce
        from ..core.symbols import derivative_symbol as d

        q, v = self.coordinates, self.velocities
        count = len(self.implicit_constraints)
        multipliers = [sympy.Symbol(f"lambda_{k + 1}") for k in range(count)]
        G = sympy.Matrix(self.implicit_constraints).jacobian(q)
        balance = (self.mass_matrix * sympy.Matrix([d(x) for x in v]) - self.forcing
                   - G.T * sympy.Matrix(multipliers))
        equations = [Equation(d(x), x_dot, f"velocity of {x}", d(x)) for x, x_dot in zip(q, v)]
        equations += [Equation(row, 0, f"Lagrange equation of {x}") for x, row in zip(q, balance)]
        equations += [Equation(g, 0, f"constraint {k + 1}: {g} = 0")
                      for k, g in enumerate(self.implicit_constraints)]
        g, output_names = self._outputs(outputs)
        eqset = EquationSet(states=q + v, algebraic=multipliers, equations=equations,
                            inputs=self.inputs, params=dict(self.params),
                            outputs=dict(zip(output_names, g)), energy=self.energy.terms)
        eqset.declare_free_parameters()
        return reduce(eqset, name=name or self.name)

    def _dependent(self) -> dict[sympy.Symbol, sympy.Expr]:
        out = {}
        for x, h in self.constraints.items():
            out[x] = h
            out[velocity_symbol(x)] = self._coords.time_derivative(h)
        return out

    def _outputs(self, outputs: Mapping[Any, Any] | None):
        names, exprs = [], []
        for key, value in (outputs or {}).items():
            name = key.name if isinstance(key, sympy.Symbol) else key
            if not isinstance(name, str) or not name.isidentifier():
                raise ModelError(f"output names must be identifiers, got {key!r}")
            expr = self._coords.rewrite(value, f"output {name}")
            allowed = set(self.coordinates) | set(self.velocities) | set(self.inputs)
            allowed |= set(self.params) | {t}
            stray = expr.free_symbols - allowed
            if stray:
                raise ModelError(f"output {name} uses {sorted(map(str, stray))[0]}, which the "
                                 "model does not have")
            names.append(sympy.Symbol(name))
            exprs.append(expr)
        return exprs, names

    def to_hamiltonian(self):
        """The same model in canonical coordinates; see `HamiltonianModel`.

        Returns
        -------
        HamiltonianModel

        Examples
        --------
        >>> x, m = sympy.symbols("x m")
        >>> LagrangianModel([x], T=m * sympy.Symbol("x_dot")**2 / 2).to_hamiltonian().H
        p_x**2/(2*m)
        """
        from .hamilton import HamiltonianModel

        return HamiltonianModel(self)

    def __repr__(self) -> str:
        return (f"<LagrangianModel {self.name + ' ' if self.name else ''}coordinates "
                f"{self.coordinates}, inputs {self.inputs}>")


def _is_zero(value: Any) -> bool:
    return isinstance(value, (int, float, sympy.Basic)) and not isinstance(value, bool) and (
        as_expression(value) == 0)


def lagrangian(
    coordinates: Sequence[Any],
    T: Any = None,
    V: Any = 0,
    L: Any = None,
    dissipation: Any = None,
    forces: Any = None,
    inputs: Sequence[Any] | None = None,
    params: Mapping[Any, Any] | None = None,
    constraints: Any = None,
) -> System:
    """The Euler-Lagrange equations of a mechanical model as a `System`.

    States are ``[q1, ..., qn, q1_dot, ..., qn_dot]``. The arguments are those of
    `LagrangianModel`, which also gives the mass matrix, Coriolis and gravity terms apart.

    Parameters
    ----------
    coordinates : sequence
        The generalized coordinates (names, symbols or functions of time such as
        ``theta(t)``).
    T, V : expression or builders, optional
        Kinetic and potential energy (expressions, or `PointMass`, `Spring`, `gravity`, ...).
    L : expression, optional
        The Lagrangian itself, instead of `T` and `V`.
    dissipation : expression or builders, optional
        Rayleigh dissipation function (or `Damper` builders).
    forces : mapping or builders, optional
        Generalized forces, coordinate -> force (or `Force`, `Torque` builders).
    inputs : sequence of str, optional
        Input names used in the forces.
    params : mapping, optional
        Parameter defaults.
    constraints : mapping, optional
        Dependent coordinates eliminated by holonomic constraints.

    Returns
    -------
    System
        With ``energy`` filled for energy audits (stored T and V, supplied power of the
        forces, dissipated power of the dampers).

    Raises
    ------
    ModelError
        See `LagrangianModel`.

    Examples
    --------
    A mass-spring-damper driven by a force F:

    >>> x, m, k, b = sympy.symbols("x m k b")
    >>> x_dot = sympy.Symbol("x_dot")
    >>> sys = lagrangian([x], T=m * x_dot**2 / 2, V=k * x**2 / 2,
    ...                  dissipation=b * x_dot**2 / 2, forces={x: sympy.Symbol("F")},
    ...                  inputs=["F"])
    >>> sys.linearize().A
    Matrix([
    [   0,    1],
    [-k/m, -b/m]])
    """
    return LagrangianModel(coordinates, T=T, V=V, L=L, dissipation=dissipation, forces=forces,
                           inputs=inputs, params=params, constraints=constraints).system()

