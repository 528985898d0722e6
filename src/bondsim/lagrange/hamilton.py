"""Hamilton's equations and the port-Hamiltonian structure of a Lagrangian model.

Canonical momenta ``p = dL/dq_dot`` (states ``p_<q>``), ``H(q, p) = q_dot · p - L`` and::

    dq/dt = dH/dp = q_dot(q, p),     dp/dt = -dH/dq + Q - dD/dq_dot = dL/dq + Q - dD/dq_dot

(the right-hand ``dL/dq`` at the velocities of the momenta, which avoids differentiating an
inverse mass matrix). When ``M q_dot = p - b`` cannot be solved symbolically (see
`solve_mass_matrix`), the velocities stay algebraic variables ``<q>_dot`` with the residuals
``dL/dq_dot - p = 0``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import sympy

from ..core.errors import ModelError
from ..core.symbols import t
from ..core.system import System
from .model import LagrangianModel, solve_mass_matrix

__all__ = ["HamiltonianModel", "PortHamiltonian", "hamiltonian", "to_hamiltonian"]


@dataclass(frozen=True)
class PortHamiltonian:
    """``dx/dt = (J - R) dH/dx + g u``, ``y = g^T dH/dx`` with ``x = [q, p]``.

    Attributes
    ----------
    states, inputs : tuple of sympy.Symbol
    H : sympy.Expr
        The Hamiltonian (stored energy).
    J : sympy.Matrix
        Skew-symmetric interconnection matrix.
    R : sympy.Matrix
        Symmetric dissipation matrix (positive semidefinite for passive dampers).
    g : sympy.Matrix
        Input matrix.
    gradient : sympy.Matrix
        ``dH/dx``.

    Examples
    --------
    >>> x, m, k, F = sympy.symbols("x m k F")
    >>> ph = LagrangianModel([x], T=m * sympy.Symbol("x_dot")**2 / 2, V=k * x**2 / 2,
    ...                      forces={x: F}, inputs=["F"]).to_hamiltonian().port_hamiltonian()
    >>> ph.states, ph.J
    ((x, p_x), Matrix([
    [ 0, 1],
    [-1, 0]]))
    """

    states: tuple[sympy.Symbol, ...]
    inputs: tuple[sympy.Symbol, ...]
    H: sympy.Expr
    J: sympy.Matrix
    R: sympy.Matrix
    g: sympy.Matrix
    gradient: sympy.Matrix

    @property
    def output(self) -> sympy.Matrix:
        """The collocated (power-conjugate) outputs ``g^T dH/dx``: ``u · y`` is the power in."""
        return self.g.T * self.gradient

    def system(self, name: str | None = None) -> System:
        """The model as a `System`, with outputs ``y_<input>`` = `output`.

        Parameters
        ----------
        name : str, optional
            The System's name.

        Returns
        -------
        System
            Its energy terms: the stored ``H``, the power supplied through the inputs and the
            power ``dH/dx^T R dH/dx`` dissipated.

        Examples
        --------
        >>> x, m, k, b = sympy.symbols("x m k b")
        >>> v = sympy.Symbol("x_dot")
        >>> ph = LagrangianModel([x], T=m * v**2 / 2, V=k * x**2 / 2, dissipation=b * v**2 / 2,
        ...                      forces={x: sympy.Symbol("F")}, inputs=["F"]
        ...                      ).to_hamiltonian().port_hamiltonian()
        >>> ph.system().f.T
        Matrix([[p_x/m, F - b*p_x/m - k*x]])
        """
        u = sympy.Matrix(len(self.inputs), 1, list(self.inputs))  # a column even when empty
        f = (self.J - self.R) * self.gradient + self.g * u
        y = [sympy.Symbol(f"y_{name}") for name in self.inputs]
        supplied = (u.T * self.output)[0] if self.inputs else sympy.S.Zero
        energy = {"stored": {"H": self.H}, "supplied": {"inputs": supplied},
                  "dissipated": {"R": (self.gradient.T * self.R * self.gradient)[0]}}
        return System(states=list(self.states), f=[sympy.expand(e) for e in f],
                      inputs=list(self.inputs), outputs=y, g=list(self.output),
                      energy=energy, name=name)


class HamiltonianModel:
    """A `LagrangianModel` in canonical coordinates ``(q, p)``.

    Parameters
    ----------
    model : LagrangianModel

    Attributes
    ----------
    coordinates : list of sympy.Symbol
    momenta : list of sympy.Symbol
        ``p_<coordinate>``.

    Examples
    --------
    >>> theta, m, l, g = sympy.symbols("theta m l g")
    >>> lm = LagrangianModel([theta], T=m * l**2 * sympy.Symbol("theta_dot")**2 / 2,
    ...                      V=-m * g * l * sympy.cos(theta))
    >>> hm = lm.to_hamiltonian()
    >>> hm.H
    -g*l*m*cos(theta) + p_theta**2/(2*l**2*m)
    >>> hm.system().f.T
    Matrix([[p_theta/(l**2*m), -g*l*m*sin(theta)]])
    """

    def __init__(self, model: LagrangianModel):
        if not isinstance(model, LagrangianModel):
            raise ModelError(f"to_hamiltonian needs a LagrangianModel, got {model!r}")
        self.lagrangian_model = model
        self.coordinates = list(model.coordinates)
        self.momenta = [sympy.Symbol(f"p_{q.name}") for q in model.coordinates]
        taken = {s.name for s in model.coordinates + model.inputs + list(model.params)}
        clash = taken & {p.name for p in self.momenta}
        if clash:
            raise ModelError(f"the momentum name {sorted(clash)[0]!r} is already used in the "
                             "model; rename that symbol")

    @cached_property
    def velocities(self) -> sympy.Matrix | None:
        """``q_dot(q, p)`` solved from ``p = M q_dot + b``, or None when too large."""
        model = self.lagrangian_model
        if not model._is_quadratic:
            return None
        p = sympy.Matrix(self.momenta)
        return solve_mass_matrix(model.mass_matrix, p - model._linear_momentum)

    @cached_property
    def H(self) -> sympy.Expr:
        """The Hamiltonian ``H(q, p)``.

        Raises
        ------
        ModelError
            When the velocities cannot be solved symbolically from the momenta.
        """
        model, v = self.lagrangian_model, self._explicit_velocities()
        # for L = q_dot'M q_dot/2 + b'q_dot + L0: H = (p - b)'q_dot/2 - L0
        p = sympy.Matrix(self.momenta)
        H = ((p - model._linear_momentum).T * v)[0] / 2 - model._static_lagrangian
        return H

    def _explicit_velocities(self) -> sympy.Matrix:
        v = self.velocities
        if v is None:
            raise ModelError(
                "the velocities cannot be solved symbolically from the momenta (a large or "
                "non-quadratic kinetic energy); use system(form='mass_matrix')"
            )
        return v

    def _momentum_rates(self, velocity: Mapping[sympy.Symbol, Any]) -> list[sympy.Expr]:
        model = self.lagrangian_model
        L = model.lagrangian
        Q = model.generalized_forces - model.damping
        return [(L.diff(q) + Q[i]).xreplace(velocity) for i, q in enumerate(self.coordinates)]

    def system(self, form: str = "auto", name: str | None = None) -> System:
        """Hamilton's equations as a `System` with states ``[q..., p_q...]``.

        Parameters
        ----------
        form : {"auto", "explicit", "mass_matrix"}
            ``mass_matrix`` keeps the velocities ``<q>_dot`` as algebraic variables (simulate
            with IDA); ``auto`` solves them symbolically when that stays small.
        name : str, optional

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
        >>> model.to_hamiltonian().system().f.T
        Matrix([[p_x/m, -k*x]])
        """
        if form not in ("auto", "explicit", "mass_matrix"):
            raise ModelError(f"unknown form {form!r}; use 'auto', 'explicit' or 'mass_matrix'")
        model = self.lagrangian_model
        v_symbols = model.velocities
        velocities = None if form == "mass_matrix" else self.velocities
        if form == "explicit":
            velocities = self._explicit_velocities()
        common = dict(inputs=model.inputs, params=model.params, name=name or model.name)
        if velocities is not None:
            at = dict(zip(v_symbols, velocities))
            f = list(velocities) + self._momentum_rates(at)
            energy = self._energy(at, self.H)
            return System(states=self.coordinates + self.momenta, f=f, energy=energy, **common)
        at = {}
        residuals = [pi - p for pi, p in zip(model.momenta, self.momenta)]
        h = model.energy_function
        return System(states=self.coordinates + self.momenta,
                      f=list(v_symbols) + self._momentum_rates(at), algebraic=v_symbols,
                      residuals=residuals, energy=self._energy(at, h), **common)

    def _energy(self, at: Mapping, stored: sympy.Expr) -> dict:
        energy = self.lagrangian_model.energy
        return {
            "stored": {"H": stored},
            "supplied": {k: e.xreplace(at) for k, e in energy.supplied.items()},
            "dissipated": {k: e.xreplace(at) for k, e in energy.dissipated.items()},
        }

    def port_hamiltonian(self) -> PortHamiltonian:
        """The port-Hamiltonian structure ``(J, R, g)`` of an input-affine model.

        The non-conservative forces must have the form ``Q - dD/dq_dot = -K(q) q_dot +
        G(q) u``: the symmetric part of K becomes R, its skew part (gyroscopic forces) joins J.

        Returns
        -------
        PortHamiltonian

        Raises
        ------
        ModelError
            For forces that are not of that form, explicit time dependence, or velocities that
            cannot be solved symbolically from the momenta.

        Examples
        --------
        >>> x, m, b, F = sympy.symbols("x m b F")
        >>> v = sympy.Symbol("x_dot")
        >>> ph = LagrangianModel([x], T=m * v**2 / 2, dissipation=b * v**2 / 2,
        ...                      forces={x: F}, inputs=["F"]).to_hamiltonian().port_hamiltonian()
        >>> ph.R
        Matrix([
        [0, 0],
        [0, b]])
        """
        model = self.lagrangian_model
        if model.lagrangian.has(t) or model.generalized_forces.has(t):
            raise ModelError("a port-Hamiltonian form needs a time-invariant model")
        v, u = model.velocities, model.inputs
        F = model.generalized_forces - model.damping
        n = len(v)
        K = -F.jacobian(v) if n else sympy.zeros(0, 0)
        G = F.jacobian(u) if u else sympy.zeros(n, 0)
        inputs = sympy.Matrix(len(u), 1, list(u))  # a column even without inputs
        rest = (F + K * sympy.Matrix(v) - G * inputs).applyfunc(sympy.expand)
        moving = set(v) | set(u)
        if any(e != 0 for e in rest) or (K.free_symbols | G.free_symbols) & moving:
            raise ModelError(
                "the non-conservative forces are not of the port-Hamiltonian form "
                "-K(q) q_dot + G(q) u (linear in the velocities and the inputs, without "
                "position-only terms)"
            )
        velocities = self._explicit_velocities()
        at = dict(zip(v, velocities))
        K, G = K.xreplace(at), G.xreplace(at)
        Rpp = (K + K.T) / 2
        Jpp = -(K - K.T) / 2
        eye, zero = sympy.eye(n), sympy.zeros(n, n)
        J = sympy.BlockMatrix([[zero, eye], [-eye, Jpp]]).as_explicit()
        R = sympy.BlockMatrix([[zero, zero], [zero, Rpp]]).as_explicit()
        g = sympy.Matrix.vstack(sympy.zeros(n, len(u)), G) if u else sympy.zeros(2 * n, 0)
        H = self.H
        states = self.coordinates + self.momenta
        gradient = sympy.Matrix.vstack(sympy.Matrix([H.diff(x) for x in self.coordinates]),
                                       velocities)
        return PortHamiltonian(tuple(states), tuple(u), H, J, R, g, gradient)

    def __repr__(self) -> str:
        return f"<HamiltonianModel coordinates {self.coordinates}, momenta {self.momenta}>"


def to_hamiltonian(model: LagrangianModel) -> HamiltonianModel:
    """The canonical (Hamiltonian) form of a `LagrangianModel`.

    Given a `System` from `lagrangian` (states ``[q..., q_dot...]`` and its kinetic energy),
    returns that System in canonical coordinates ``[q..., p_q...]`` instead.

    Parameters
    ----------
    model : LagrangianModel or System
        The Lagrangian model, or a System made by `lagrangian`.

    Returns
    -------
    HamiltonianModel or System
        A `HamiltonianModel` for a `LagrangianModel`; a System for a System.

    Examples
    --------
    >>> x, m = sympy.symbols("x m")
    >>> to_hamiltonian(LagrangianModel([x], T=m * sympy.Symbol("x_dot")**2 / 2)).H
    p_x**2/(2*m)
    """
    if isinstance(model, System):
        return _canonical_system(model)
    return HamiltonianModel(model)


def _canonical_system(system: System) -> System:
    """A Lagrangian System (states ``[q..., q_dot...]``, kinetic energy ``T`` in its energy
    terms) in canonical coordinates ``[q..., p_q...]``, by the change of state
    ``p = dT/dq_dot``: ``dp/dt`` follows from the System's own equations by the chain rule, so
    forces, damping and inputs carry over exactly."""
    kinetic = system.energy.kinetic if system.energy is not None else None
    n = len(system.states) // 2
    q, v = system.states[:n], system.states[n:]
    if kinetic is None or len(system.states) != 2 * n or any(
            system.f[i] != v[i] for i in range(n)):
        raise ModelError(
            "to_hamiltonian needs a Lagrangian System: states [q..., q_dot...] with "
            "dq/dt = q_dot and its kinetic energy T (as bondsim.lagrangian makes)"
        )
    if system.is_dae:
        raise ModelError("to_hamiltonian needs the explicit form; use form='explicit'")
    momenta = [sympy.Symbol(f"p_{x.name}") for x in q]
    P = sympy.Matrix([kinetic.diff(x) for x in v])  # linear in q_dot
    M = P.jacobian(v)
    velocities = M.LUsolve(sympy.Matrix(momenta) - P.xreplace({x: 0 for x in v}))
    back = {x: sympy.cancel(e) for x, e in zip(v, velocities)}
    f_q = sympy.Matrix(system.f[n:])
    rates = P.jacobian(q) * sympy.Matrix(v) + M * f_q
    f = [back[x] for x in v] + [sympy.cancel(e.xreplace(back)) for e in rates]
    energy = system.energy.map(lambda e: e.xreplace(back))
    return System(states=[*q, *momenta], f=f, inputs=system.inputs, outputs=system.outputs,
                  g=[e.xreplace(back) for e in system.g], params=system.params,
                  dependent={x: h.xreplace(back) for x, h in system.dependent.items()},
                  energy=energy, name=system.name)


def hamiltonian(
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
    """Hamilton's equations of a mechanical model as a `System`, states ``[q..., p_q...]``.

    The arguments are those of `lagrangian`; the energy audit terms are filled with ``H``.

    Parameters
    ----------
    coordinates : sequence
        The generalized coordinates (names, symbols or functions of time).
    T, V, L : expression or builders, optional
        Kinetic and potential energy, or the Lagrangian ``L = T - V`` itself.
    dissipation : expression or builders, optional
        Rayleigh dissipation function.
    forces : mapping or builders, optional
        Generalized forces.
    inputs : sequence of str, optional
        Input names used in the forces.
    params : mapping, optional
        Parameter defaults.
    constraints : mapping, optional
        Dependent coordinates eliminated by holonomic constraints.

    Returns
    -------
    System
        States ``[q..., p_q...]``.

    Examples
    --------
    >>> x, m, k = sympy.symbols("x m k")
    >>> sys = hamiltonian([x], T=m * sympy.Symbol("x_dot")**2 / 2, V=k * x**2 / 2)
    >>> sys.states, sys.f.T
    ([x, p_x], Matrix([[p_x/m, -k*x]]))
    """
    model = LagrangianModel(coordinates, T=T, V=V, L=L, dissipation=dissipation,
                            forces=forces, inputs=inputs, params=params,
                            constraints=constraints)
    return HamiltonianModel(model).system()
