"""Builders of energies and generalized forces: masses, bodies, springs, dampers, loads.

Positions are expressions of the generalized coordinates: a scalar (a 1-D position or an
angle) or a pair ``(x, y)`` in the plane. Each builder gives one kind of term and goes in the
matching argument of `lagrangian`: bodies in ``T=``, springs and `gravity` in ``V=``, dampers in
``dissipation=``, forces and torques in ``forces=``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import sympy

from ..core.errors import ModelError
from .coordinates import as_expression

if TYPE_CHECKING:
    from .coordinates import Coordinates

__all__ = ["Element", "PointMass", "RigidBody2D", "Spring", "Damper", "Force", "Torque", "Gravity",
           "gravity"]


def _position(value: Any, what: str) -> tuple[Any, ...]:
    """A scalar position as a 1-tuple, a planar one as a pair; bodies give their centre."""
    if isinstance(value, (PointMass, RigidBody2D)):
        return value.position
    if isinstance(value, (tuple, list)):
        if len(value) != 2:
            raise ModelError(f"{what} must be a scalar or a pair (x, y), got {value!r}")
        return tuple(value)
    return (value,)


def _components(value: Any, coords: Coordinates, what: str) -> list[sympy.Expr]:
    return [coords.rewrite(as_expression(c, what), what) for c in _position(value, what)]


def _difference(a: Any, b: Any, coords: Coordinates, what: str) -> list[sympy.Expr]:
    pa, pb = _components(a, coords, what), _components(b, coords, what)
    if len(pb) == 1 and pb[0] == 0:
        pb = [sympy.Integer(0)] * len(pa)
    if len(pa) != len(pb):
        raise ModelError(f"{what} connects a scalar position to a planar point")
    return [x - y for x, y in zip(pa, pb)]


def _speed_squared(components: Sequence[sympy.Expr], coords: Coordinates) -> sympy.Expr:
    return sympy.Add(*(coords.time_derivative(c) ** 2 for c in components))


class Element:
    """Base of the builders; `term` says which argument of `lagrangian` takes it.

    A subclass gives one kind of term: ``"T"`` (`kinetic_energy`), ``"V"``
    (`potential_energy`), ``"dissipation"`` (`rayleigh`) or ``"forces"``
    (`generalized_forces`), each a method of the model's `Coordinates`.

    Examples
    --------
    >>> PointMass("m").term, Spring("k", "x").term, Damper("b", "x").term
    ('T', 'V', 'dissipation')
    """

    term: ClassVar[str]


@dataclass(frozen=True)
class PointMass(Element):
    """A point mass at ``(x, y)``; its kinetic energy ``m (x_dot² + y_dot²) / 2``.

    Parameters
    ----------
    m : number, name or sympy expression
    x, y : expressions of the coordinates (and time)
        Leave `y` at 0 for motion on a line.

    Examples
    --------
    >>> from bondsim.lagrange import lagrangian
    >>> theta, l = sympy.symbols("theta l")
    >>> bob = PointMass("m", x=l * sympy.sin(theta), y=-l * sympy.cos(theta))
    >>> lagrangian([theta], T=[bob], V=[gravity(bob)]).f[1]
    -g*sin(theta)/l
    """

    m: Any
    x: Any = 0
    y: Any = 0
    term: ClassVar[str] = "T"

    @property
    def position(self) -> tuple[Any, Any]:
        """The point ``(x, y)``, as given."""
        return (self.x, self.y)

    def kinetic_energy(self, coords: Coordinates) -> sympy.Expr:
        """``m (x_dot² + y_dot²) / 2`` in the coordinates and their velocities.

        Parameters
        ----------
        coords : Coordinates
            The model's coordinates, into which the positions are rewritten.

        Returns
        -------
        sympy.Expr

        Examples
        --------
        >>> from bondsim.lagrange.coordinates import Coordinates
        >>> PointMass("m", x="x").kinetic_energy(Coordinates(["x"]))
        m*x_dot**2/2
        """
        m = as_expression(self.m, "the mass of a PointMass")
        v2 = _speed_squared(_components(self, coords, "a PointMass position"), coords)
        return m * v2 / 2


@dataclass(frozen=True)
class RigidBody2D(Element):
    """A body in the plane: mass `m` at ``(x, y)`` (its centre of mass), moment of inertia `J`
    about that centre, orientation `angle`; ``T = m (x_dot² + y_dot²)/2 + J angle_dot²/2``.

    Parameters
    ----------
    m, J : number, name or sympy expression
        Mass and moment of inertia about the centre of mass.
    x, y : expressions of the coordinates (and time)
        The centre of mass (default: the origin).
    angle : expression of the coordinates (and time)
        The orientation of the body (default: 0, a body that does not turn).

    Examples
    --------
    >>> from bondsim.lagrange import lagrangian
    >>> phi = sympy.Symbol("phi")
    >>> wheel = RigidBody2D("m", "J", angle=phi)
    >>> lagrangian([phi], T=[wheel], forces=[Torque("tau", phi)], inputs=["tau"]).f[1]
    tau/J
    """

    m: Any
    J: Any
    x: Any = 0
    y: Any = 0
    angle: Any = 0
    term: ClassVar[str] = "T"

    @property
    def position(self) -> tuple[Any, Any]:
        """The centre of mass ``(x, y)``, as given."""
        return (self.x, self.y)

    def kinetic_energy(self, coords: Coordinates) -> sympy.Expr:
        """Translational plus rotational kinetic energy, in the coordinates and velocities.

        Parameters
        ----------
        coords : Coordinates
            The model's coordinates, into which the positions are rewritten.

        Returns
        -------
        sympy.Expr

        Examples
        --------
        >>> from bondsim.lagrange.coordinates import Coordinates
        >>> RigidBody2D("m", "J", angle="phi").kinetic_energy(Coordinates(["phi"]))
        J*phi_dot**2/2
        """
        m = as_expression(self.m, "the mass of a RigidBody2D")
        J = as_expression(self.J, "the inertia of a RigidBody2D")
        v2 = _speed_squared(_components(self, coords, "a RigidBody2D position"), coords)
        angle = coords.rewrite(as_expression(self.angle, "a RigidBody2D angle"), "an angle")
        return m * v2 / 2 + J * coords.time_derivative(angle) ** 2 / 2


@dataclass(frozen=True)
class Spring(Element):
    """A linear spring of stiffness `k` between positions `a` and `b` (default: the origin).

    ``V = k (d - length)² / 2`` with d the signed stretch ``a - b`` for scalar positions (a
    translational or torsional spring) and the distance ``|a - b|`` for planar points.

    Parameters
    ----------
    k : number, name or sympy expression
        Stiffness.
    a, b : position, pair (x, y), PointMass or RigidBody2D
        The ends (`b` defaults to the origin).
    length : number, name or sympy expression
        The unstretched length (default 0).

    Examples
    --------
    >>> from bondsim.lagrange import lagrangian
    >>> x = sympy.Symbol("x")
    >>> lagrangian([x], T=[PointMass("m", x=x)], V=[Spring("k", x)]).f[1]
    -k*x/m
    """

    k: Any
    a: Any
    b: Any = 0
    length: Any = 0
    term: ClassVar[str] = "V"

    def potential_energy(self, coords: Coordinates) -> sympy.Expr:
        """``V = k (d - length)² / 2`` in the coordinates.

        Parameters
        ----------
        coords : Coordinates
            The model's coordinates, into which the positions are rewritten.

        Returns
        -------
        sympy.Expr

        Raises
        ------
        ModelError
            When one end is a scalar position and the other a planar point.

        Examples
        --------
        >>> from bondsim.lagrange.coordinates import Coordinates
        >>> Spring("k", "x", length="L").potential_energy(Coordinates(["x"]))
        k*(-L + x)**2/2
        """
        k = as_expression(self.k, "a spring stiffness")
        length = as_expression(self.length, "a spring length")
        d = _difference(self.a, self.b, coords, "a Spring")
        if len(d) == 1:
            return k * (d[0] - length) ** 2 / 2
        squared = sympy.Add(*(c**2 for c in d))
        if length == 0:
            return k * squared / 2
        return k * (sympy.sqrt(squared) - length) ** 2 / 2


@dataclass(frozen=True)
class Damper(Element):
    """A linear viscous damper `c` on the relative velocity of `a` and `b` (default: ground).

    Its Rayleigh dissipation function is ``c |v_a - v_b|² / 2`` (dissipated power twice that).
    For planar points it resists the whole relative velocity, not only its component along the
    line between them.

    Parameters
    ----------
    c : number, name or sympy expression
        Damping coefficient.
    a, b : position, pair (x, y), PointMass or RigidBody2D
        The ends (`b` defaults to ground, at rest).

    Examples
    --------
    >>> from bondsim.lagrange import lagrangian
    >>> x = sympy.Symbol("x")
    >>> lagrangian([x], T=[PointMass("m", x=x)], dissipation=[Damper("b", x)]).f[1]
    -b*x_dot/m
    """

    c: Any
    a: Any
    b: Any = 0
    term: ClassVar[str] = "dissipation"

    def rayleigh(self, coords: Coordinates) -> sympy.Expr:
        """The Rayleigh dissipation function ``c |v_a - v_b|² / 2``.

        Parameters
        ----------
        coords : Coordinates
            The model's coordinates, into which the positions are rewritten.

        Returns
        -------
        sympy.Expr

        Examples
        --------
        >>> from bondsim.lagrange.coordinates import Coordinates
        >>> Damper("b", "x").rayleigh(Coordinates(["x"]))
        b*x_dot**2/2
        """
        c = as_expression(self.c, "a damping coefficient")
        d = _difference(self.a, self.b, coords, "a Damper")
        return c * _speed_squared(d, coords) / 2


@dataclass(frozen=True)
class Force(Element):
    """A force applied at a point: a scalar along a scalar position, or ``(Fx, Fy)`` at ``(x, y)``.

    Its generalized forces are ``Q_j = F · dp/dq_j`` (the Jacobian transpose). The force may
    contain inputs and any of the model's variables.

    Parameters
    ----------
    value : expression, or pair of expressions
        The force: a scalar along a scalar position, or ``(Fx, Fy)`` in the plane.
    at : position, pair (x, y), PointMass or RigidBody2D
        Where it acts.

    Examples
    --------
    >>> x = sympy.Symbol("x")
    >>> from bondsim.lagrange import lagrangian
    >>> lagrangian([x], T=[PointMass("m", x=x)], forces=[Force("F", x)], inputs=["F"]).f[1]
    F/m
    """

    value: Any
    at: Any
    term: ClassVar[str] = "forces"

    def generalized_forces(self, coords: Coordinates) -> list[sympy.Expr]:
        """The generalized forces ``Q_j = F · dp/dq_j``, one per coordinate.

        Parameters
        ----------
        coords : Coordinates
            The model's coordinates, into which the positions are rewritten.

        Returns
        -------
        list of sympy.Expr

        Raises
        ------
        ModelError
            When the force and its point have different numbers of components.

        Examples
        --------
        >>> from bondsim.lagrange.coordinates import Coordinates
        >>> theta = sympy.Symbol("theta")
        >>> Force(("F", 0), (sympy.cos(theta), sympy.sin(theta))).generalized_forces(
        ...     Coordinates([theta]))
        [-F*sin(theta)]
        """
        point = _components(self.at, coords, "the point of a Force")
        values = self.value if isinstance(self.value, (tuple, list)) else (self.value,)
        if len(values) != len(point):
            raise ModelError(
                f"Force {self.value!r} has {len(values)} component(s) but its point has "
                f"{len(point)}"
            )
        force = [coords.rewrite(as_expression(v, "a force"), "a force") for v in values]
        return [sympy.Add(*(F * p.diff(q) for F, p in zip(force, point))) for q in coords.q]


@dataclass(frozen=True)
class Torque(Element):
    """A torque on an angle (an expression of the coordinates, or a `RigidBody2D`'s angle).

    Parameters
    ----------
    value : number, name or sympy expression
        The torque; may contain inputs.
    angle : expression of the coordinates, or RigidBody2D
        The angle it acts on.

    Examples
    --------
    >>> from bondsim.lagrange import lagrangian
    >>> a, b = sympy.symbols("a b")
    >>> Q = lagrangian([a, b], T=[RigidBody2D(1, 1, angle=a), RigidBody2D(1, 1, angle=a + b)],
    ...                forces=[Torque("tau", a + b)], inputs=["tau"])
    >>> Q.f[2:, :].T
    Matrix([[0, tau]])
    """

    value: Any
    angle: Any
    term: ClassVar[str] = "forces"

    def generalized_forces(self, coords: Coordinates) -> list[sympy.Expr]:
        """The generalized forces ``Q_j = tau * d(angle)/dq_j``, one per coordinate.

        Parameters
        ----------
        coords : Coordinates
            The model's coordinates, into which the positions are rewritten.

        Returns
        -------
        list of sympy.Expr

        Examples
        --------
        >>> from bondsim.lagrange.coordinates import Coordinates
        >>> a, b = sympy.symbols("a b")
        >>> Torque("tau", a + b).generalized_forces(Coordinates([a, b]))
        [tau, tau]
        """
        angle = self.angle.angle if isinstance(self.angle, RigidBody2D) else self.angle
        angle = coords.rewrite(as_expression(angle, "a torque's angle"), "a torque's angle")
        tau = coords.rewrite(as_expression(self.value, "a torque"), "a torque")
        return [tau * angle.diff(q) for q in coords.q]


@dataclass(frozen=True)
class Gravity(Element):
    """Uniform gravity `g` on bodies: ``V = -Σ m g (direction · position)``; see `gravity`.

    Parameters
    ----------
    bodies : tuple of PointMass or RigidBody2D
    g : number, name or sympy expression
        The gravitational acceleration (default: the parameter ``g``).
    direction : pair
        Unit vector of gravity (default: down, -y).

    Examples
    --------
    >>> Gravity((PointMass("m", y="h"),)).g
    'g'
    """

    bodies: tuple[Any, ...]
    g: Any = "g"
    direction: tuple[Any, Any] = (0, -1)
    term: ClassVar[str] = "V"

    def potential_energy(self, coords: Coordinates) -> sympy.Expr:
        """``V = -Σ m g (direction · position)`` over the bodies.

        Parameters
        ----------
        coords : Coordinates
            The model's coordinates, into which the positions are rewritten.

        Returns
        -------
        sympy.Expr

        Raises
        ------
        ModelError
            For a body that is not a PointMass or a RigidBody2D.

        Examples
        --------
        >>> from bondsim.lagrange.coordinates import Coordinates
        >>> Gravity((PointMass("m", y="h"),)).potential_energy(Coordinates(["h"]))
        g*h*m
        """
        g = as_expression(self.g, "the gravitational acceleration")
        total = sympy.Integer(0)
        for body in self.bodies:
            if not isinstance(body, (PointMass, RigidBody2D)):
                raise ModelError(f"gravity acts on PointMass and RigidBody2D, got {body!r}")
            m = as_expression(body.m, "a mass")
            x, y = _components(body, coords, "a body position")
            ex, ey = (as_expression(c, "a gravity direction") for c in self.direction)
            total += -m * g * (ex * x + ey * y)
        return total


def gravity(*bodies: PointMass | RigidBody2D, g: Any = "g",
            direction: tuple[Any, Any] = (0, -1)) -> Gravity:
    """Uniform gravity on `bodies`, pointing along `direction` (default: down, -y).

    Parameters
    ----------
    *bodies : PointMass or RigidBody2D
    g : number, name or sympy expression
        The gravitational acceleration (default: the parameter ``g``).
    direction : pair
        Unit vector of gravity.

    Returns
    -------
    Gravity
        Goes in ``V=`` of `lagrangian`.

    Examples
    --------
    >>> h = sympy.Symbol("h")
    >>> from bondsim.lagrange.coordinates import Coordinates
    >>> gravity(PointMass("m", y=h), g=9.81).potential_energy(Coordinates([h]))
    9.81*h*m
    """
    return Gravity(tuple(bodies), g, tuple(direction))
