"""Generalized coordinates, their velocity symbols, and user expressions written in them.

A coordinate is a plain ``sympy.Symbol`` (``theta``); its velocity is the symbol
``theta_dot``. Users may also write coordinates as functions of time (``theta(t)``, as
``sympy.physics.mechanics.dynamicsymbols`` makes them): those are rewritten to the symbols,
``Derivative(theta(t), t)`` to ``theta_dot``. Symbols carrying assumptions
(``Symbol("m", positive=True)``) become plain symbols of the same name, so that every name
means one symbol throughout the model.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from numbers import Number
from typing import Any

import sympy
from sympy.core.function import AppliedUndef

from ..core import expressions
from ..core.errors import ModelError
from ..core.symbols import t

__all__ = [
    "Coordinates",
    "as_expression",
    "plain",
    "time_derivative",
    "velocity_symbol",
]


def velocity_symbol(coordinate: sympy.Symbol) -> sympy.Symbol:
    """The symbol of a coordinate's velocity, ``<name>_dot``.

    Parameters
    ----------
    coordinate : sympy.Symbol

    Returns
    -------
    sympy.Symbol

    Examples
    --------
    >>> velocity_symbol(sympy.Symbol("theta"))
    theta_dot
    """
    return sympy.Symbol(f"{coordinate.name}_dot")


def plain(expr: Any) -> Any:
    """`expr` with every symbol that carries assumptions replaced by a plain one of its name.

    Parameters
    ----------
    expr : sympy expression or number
        Symbols with assumptions (``positive=True``) print like plain ones but are different
        symbols; the model works with plain ones throughout.

    Returns
    -------
    sympy.Basic

    Examples
    --------
    >>> m = sympy.Symbol("m", positive=True)
    >>> plain(m * 2) == 2 * sympy.Symbol("m")
    True
    """
    expr = expressions.as_expression(expr)
    swap = {s: sympy.Symbol(s.name) for s in expr.free_symbols
            if isinstance(s, sympy.Symbol) and not isinstance(s, sympy.Dummy)
            and s != sympy.Symbol(s.name)}
    return expr.xreplace(swap) if swap else expr


def as_expression(value: Any, what: str) -> sympy.Expr:
    """A parameter or expression from a name (a plain symbol), a number or a sympy expression.

    Parameters
    ----------
    value : str, number or sympy.Expr
        A name becomes a plain symbol; only identifiers are accepted as text.
    what : str
        What the value is, for the error message.

    Returns
    -------
    sympy.Expr

    Raises
    ------
    ModelError
        For text that is not a name, or anything else that is not a number or an expression.

    Examples
    --------
    >>> as_expression("m", "mass")
    m
    >>> as_expression(2.5, "mass")
    2.50000000000000
    """
    if isinstance(value, str):
        if not value.isidentifier():
            raise ModelError(f"{what} {value!r} is not a name; pass a sympy expression")
        return sympy.Symbol(value)
    if isinstance(value, (Number, sympy.Basic)) and not isinstance(value, bool):
        expr = expressions.as_expression(value)
        if isinstance(expr, sympy.Expr):
            return plain(expr)
    raise TypeError(f"{what} must be a number, a name or a sympy expression, got {value!r}")


class Coordinates:
    """The generalized coordinates of a model and the rewriting of expressions into them.

    Parameters
    ----------
    coordinates : sequence
        Names (str), sympy symbols, or functions of time such as ``theta(t)``.
    dependent : mapping, optional
        Coordinates eliminated by holonomic constraints -> their expressions of the
        independent coordinates (and time); expressions written in them, and in their
        velocities, are rewritten into the independent coordinates.

    Attributes
    ----------
    q : list of sympy.Symbol
        The coordinates, as plain symbols.
    q_dot : list of sympy.Symbol
        Their velocities, ``<name>_dot``.

    Raises
    ------
    ModelError
        For an empty list, a repeated name or anything that is not a coordinate.

    Examples
    --------
    >>> theta = sympy.Function("theta")(t)
    >>> c = Coordinates([theta, "x"])
    >>> c.q, c.q_dot
    ([theta, x], [theta_dot, x_dot])
    >>> c.rewrite(theta.diff(t) ** 2 + sympy.cos(theta), "T")
    theta_dot**2 + cos(theta)
    """

    def __init__(self, coordinates: Sequence[Any],
                 dependent: Mapping[Any, Any] | None = None):
        if isinstance(coordinates, (str, sympy.Basic)) or not isinstance(coordinates, Iterable):
            coordinates = [coordinates]
        self.q: list[sympy.Symbol] = []
        self._replace: dict[sympy.Basic, sympy.Symbol] = {}
        for item in coordinates:
            self.q.append(self._coordinate(item))
        if not self.q:
            raise ModelError("a Lagrangian model needs at least one coordinate")
        names = [q.name for q in self.q]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise ModelError(f"coordinate {repeated[0]!r} is given twice")
        self.q_dot = [velocity_symbol(q) for q in self.q]
        clash = set(names) & {v.name for v in self.q_dot}
        if clash:
            raise ModelError(f"coordinate {sorted(clash)[0]!r} is also the velocity of another")
        self.dependent: dict[sympy.Symbol, sympy.Expr] = {}
        self._eliminate: dict[sympy.Symbol, sympy.Expr] = {}
        for key, value in (dependent or {}).items():
            symbol = self._coordinate(key)
            if symbol in self.q or symbol in self.dependent:
                raise ModelError(
                    f"{symbol} is eliminated by a constraint, so it cannot also be an "
                    "independent coordinate or be eliminated twice"
                )
            self.dependent[symbol] = value
        for symbol, value in list(self.dependent.items()):
            what = f"the constraint eliminating {symbol}"
            h = self.rewrite(value, what)
            moving = h.free_symbols & (set(self.q_dot) | set(self.dependent))
            if moving:
                raise ModelError(
                    f"{what} uses {sorted(map(str, moving))[0]}; write it in the independent "
                    "coordinates (and time) only"
                )
            self.dependent[symbol] = h
        for symbol, h in self.dependent.items():
            self._eliminate[symbol] = h
            self._eliminate[velocity_symbol(symbol)] = self.time_derivative(h)

    def _coordinate(self, item: Any) -> sympy.Symbol:
        if isinstance(item, str) and item.isidentifier():
            return sympy.Symbol(item)
        if isinstance(item, sympy.Symbol) and not isinstance(item, sympy.Dummy):
            return sympy.Symbol(item.name)
        if isinstance(item, AppliedUndef) and len(item.args) == 1 and (
            isinstance(item.args[0], sympy.Symbol) and item.args[0].name == t.name
        ):
            symbol = sympy.Symbol(item.func.__name__)
            self._replace[sympy.Derivative(item, item.args[0])] = velocity_symbol(symbol)
            self._replace[item] = symbol
            return symbol
        raise ModelError(
            f"coordinate {item!r} must be a name, a sympy Symbol or a function of time "
            "such as theta(t)"
        )

    def rewrite(self, expr: Any, what: str) -> sympy.Expr:
        """`expr` in plain symbols: functions of time and their derivatives replaced.

        Parameters
        ----------
        expr : sympy.Expr or number
            Written in the coordinates as symbols or as functions of time (``theta(t)``,
            ``theta(t).diff(t)``), and in dependent coordinates, which are eliminated.
        what : str
            What the expression is (``"T"``, ``"the force on x"``), for error messages.

        Returns
        -------
        sympy.Expr

        Raises
        ------
        ModelError
            For text, a non-scalar, or a function of time that is not a coordinate or its
            first derivative.

        Examples
        --------
        >>> x = sympy.Function("x")(t)
        >>> Coordinates([x]).rewrite(x.diff(t) ** 2 / 2, "T")
        x_dot**2/2
        """
        if isinstance(expr, str):
            raise TypeError(f"{what} must be a sympy expression or a number, got {expr!r}")
        try:
            expr = expressions.as_expression(expr)
        except sympy.SympifyError:
            raise TypeError(f"{what} must be a sympy expression, got {expr!r}") from None
        if not isinstance(expr, sympy.Expr) or expr.is_Matrix:
            raise TypeError(f"{what} must be a scalar expression, got {expr!r}")
        if self._replace:
            derivatives = {k: v for k, v in self._replace.items()
                           if isinstance(k, sympy.Derivative)}
            expr = expr.xreplace(derivatives).xreplace(self._replace)
        leftover = expr.atoms(sympy.Derivative, AppliedUndef)
        if leftover:
            raise ModelError(
                f"{what} contains {sorted(map(str, leftover))[0]}, which is not a coordinate or "
                "its first time derivative"
            )
        expr = plain(expr)
        return expr.xreplace(self._eliminate) if self._eliminate else expr

    def time_derivative(self, expr: sympy.Expr) -> sympy.Expr:
        """d(expr)/dt for an expression of these coordinates and time (`time_derivative`).

        Parameters
        ----------
        expr : sympy.Expr

        Returns
        -------
        sympy.Expr

        Examples
        --------
        >>> Coordinates(["x"]).time_derivative(sympy.Symbol("x") ** 2)
        2*x*x_dot
        """
        return time_derivative(expr, self.q)


def time_derivative(expr: sympy.Expr, coordinates: Sequence[sympy.Symbol]) -> sympy.Expr:
    """d(expr)/dt for an expression of the coordinates and time.

    Parameters
    ----------
    expr : sympy.Expr
    coordinates : sequence of sympy.Symbol
        Each contributes ``d(expr)/dq * q_dot``.

    Returns
    -------
    sympy.Expr

    Examples
    --------
    >>> theta, l = sympy.symbols("theta l")
    >>> time_derivative(l * sympy.sin(theta), [theta])
    l*theta_dot*cos(theta)
    """
    expr = expressions.as_expression(expr)
    rate = expr.diff(t)
    for q in coordinates:
        rate += expr.diff(q) * velocity_symbol(q)
    return rate
