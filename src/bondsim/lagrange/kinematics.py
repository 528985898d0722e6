"""Kinematics of mechanisms: forward kinematics, Jacobians, singular configurations and the
mapping of task-space inertia and stiffness to the coordinates (``J^T M J``, ``J^T K J``)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import sympy

from ..core.errors import ModelError
from .coordinates import Coordinates, as_expression
from .elements import PointMass, RigidBody2D

__all__ = [
    "Singularities",
    "forward_kinematics",
    "jacobian",
    "joint_space_inertia",
    "joint_space_stiffness",
    "singular_configurations",
]


def forward_kinematics(lengths: Sequence[Any], angles: Sequence[Any], relative: bool = False,
                       base: tuple[Any, Any] = (0, 0)) -> tuple[tuple[sympy.Expr, sympy.Expr], ...]:
    """The joint positions of a planar serial chain, the last one being the end effector.

    Parameters
    ----------
    lengths : sequence
        Link lengths (numbers, names or expressions).
    angles : sequence
        Link angles from the x axis (``relative=False``) or each from the previous link
        (``relative=True``, the first from the x axis).
    relative : bool
    base : pair
        Position of the first joint.

    Returns
    -------
    tuple of (x, y)
        The end of every link.

    Examples
    --------
    >>> a, b = sympy.symbols("theta1 theta2")
    >>> forward_kinematics(["L1", "L2"], [a, b], relative=True)[-1]
    (L1*cos(theta1) + L2*cos(theta1 + theta2), L1*sin(theta1) + L2*sin(theta1 + theta2))
    """
    if len(lengths) != len(angles):
        raise ModelError(f"{len(lengths)} link lengths for {len(angles)} angles")
    x, y = (as_expression(c, "the base position") for c in base)
    total = sympy.Integer(0)
    points = []
    for length, angle in zip(lengths, angles):
        angle = as_expression(angle, "a link angle")
        total = total + angle if relative else angle
        length = as_expression(length, "a link length")
        x, y = x + length * sympy.cos(total), y + length * sympy.sin(total)
        points.append((x, y))
    return tuple(points)


def jacobian(point: Any, coordinates: Sequence[Any]) -> sympy.Matrix:
    """``J = d(point)/dq``: one row per component of the point, one column per coordinate.

    Parameters
    ----------
    point : expression, sequence of expressions, sympy.Matrix or a body
        Positions (or any functions) of the coordinates.
    coordinates : sequence
        Names, symbols or functions of time.

    Examples
    --------
    >>> a, b = sympy.symbols("theta1 theta2")
    >>> jacobian(forward_kinematics(["L1", "L2"], [a, b])[-1], [a, b])
    Matrix([
    [-L1*sin(theta1), -L2*sin(theta2)],
    [ L1*cos(theta1),  L2*cos(theta2)]])
    """
    coords = Coordinates(coordinates)
    if isinstance(point, (PointMass, RigidBody2D)):
        point = point.position
    if isinstance(point, sympy.MatrixBase):
        point = list(point)
    if not isinstance(point, (list, tuple)):
        point = [point]
    exprs = [coords.rewrite(as_expression(p, "a position"), "a position") for p in point]
    return sympy.Matrix(exprs).jacobian(coords.q)


@dataclass(frozen=True)
class Singularities:
    """Where a Jacobian loses rank.

    Attributes
    ----------
    determinant : sympy.Expr
        ``det J`` (square J) or ``det(J^T J)`` / ``det(J J^T)`` (the smaller one), simplified.
    configurations : tuple of dict
        Solutions of ``determinant = 0``, coordinate -> value (as ``sympy.solve`` gives them;
        periodic solutions are listed once per period).
    complete : bool
        False when sympy could not solve the equation; `determinant` is still exact.

    Examples
    --------
    >>> q = sympy.Symbol("q")
    >>> singular_configurations(sympy.Matrix([[sympy.cos(q)]]), [q]).configurations
    ({q: pi/2}, {q: 3*pi/2})
    """

    determinant: sympy.Expr
    configurations: tuple[dict, ...]
    complete: bool


def singular_configurations(J: sympy.MatrixBase, coordinates: Sequence[Any]) -> Singularities:
    """The configurations where the Jacobian `J` is singular, symbolically where possible.

    Parameters
    ----------
    J : sympy.Matrix
        A Jacobian of task-space positions with respect to the coordinates (`jacobian`).
    coordinates : sequence
        The coordinates to solve for.

    Returns
    -------
    Singularities

    Examples
    --------
    >>> a, b = sympy.symbols("theta1 theta2")
    >>> J = jacobian(forward_kinematics(["L1", "L2"], [a, b])[-1], [a, b])
    >>> s = singular_configurations(J, [a, b])
    >>> s.determinant  # L1 L2 sin(theta2 - theta1)
    -L1*L2*sin(theta1 - theta2)
    >>> s.configurations
    ({theta1: theta2}, {theta1: theta2 + pi})
    """
    J = sympy.Matrix(J)
    coords = Coordinates(coordinates)
    if J.rows == J.cols:
        square = J
    else:
        square = J.T * J if J.rows > J.cols else J * J.T
    determinant = sympy.factor(sympy.trigsimp(sympy.expand(square.det())))
    unknowns = [q for q in coords.q if determinant.has(q)]
    if not unknowns:
        return Singularities(determinant, (), True)
    try:
        solutions = sympy.solve(determinant, unknowns, dict=True)
        complete = True
    except NotImplementedError:
        solutions, complete = [], False
    return Singularities(determinant, tuple(solutions), complete)


def joint_space_inertia(J: sympy.MatrixBase, M: Any) -> sympy.Matrix:
    """``J^T M J``: a task-space inertia `M` (matrix or scalar) seen by the coordinates.

    Parameters
    ----------
    J : sympy.Matrix
        The Jacobian of the task-space point (`jacobian`).
    M : sympy.Matrix, number, name or expression
        The task-space inertia; a scalar is ``M * I``.

    Returns
    -------
    sympy.Matrix

    Raises
    ------
    ModelError
        When `M` does not match the rows of `J`.

    Examples
    --------
    >>> q, m, l = sympy.symbols("q m l")
    >>> J = jacobian((l * sympy.cos(q), l * sympy.sin(q)), [q])
    >>> joint_space_inertia(J, m)
    Matrix([[l**2*m]])
    """
    return _congruence(J, M, "inertia")


def joint_space_stiffness(J: sympy.MatrixBase, K: Any) -> sympy.Matrix:
    """``J^T K J``: a task-space stiffness `K` seen by the coordinates (the geometric
    stiffness of the preload is not included).

    Parameters
    ----------
    J : sympy.Matrix
        The Jacobian of the task-space point (`jacobian`).
    K : sympy.Matrix, number, name or expression
        The task-space stiffness; a scalar is ``K * I``.

    Returns
    -------
    sympy.Matrix

    Raises
    ------
    ModelError
        When `K` does not match the rows of `J`.

    Examples
    --------
    >>> q, k, l = sympy.symbols("q k l")
    >>> J = jacobian((l * sympy.cos(q), l * sympy.sin(q)), [q])
    >>> joint_space_stiffness(J, sympy.diag(k, 0))
    Matrix([[k*l**2*sin(q)**2]])
    """
    return _congruence(J, K, "stiffness")


def _congruence(J: sympy.MatrixBase, X: Any, what: str) -> sympy.Matrix:
    J = sympy.Matrix(J)
    if not isinstance(X, sympy.MatrixBase):
        X = as_expression(X, f"the {what}") * sympy.eye(J.rows)
    if X.shape != (J.rows, J.rows):
        raise ModelError(f"the {what} is {X.shape[0]}x{X.shape[1]}, J has {J.rows} rows")
    return (J.T * X * J).applyfunc(
        lambda e: sympy.trigsimp(sympy.expand(e)) if sympy.count_ops(e) < 200 else e)
