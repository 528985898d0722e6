"""Symbols shared by every front end, and the resolution of user-given values to symbols."""

from __future__ import annotations

import functools
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import sympy

from .errors import ModelError

__all__ = ["t", "derivative_symbol", "resolve_values", "symbol_names", "free_parameters",
           "symbols_in", "symbols_checked"]

#: Time, a plain symbol so that ``sympy.Symbol("t")`` in user code is the same.
t = sympy.Symbol("t")


def derivative_symbol(state: sympy.Symbol) -> sympy.Symbol:
    """The symbol standing for d(state)/dt, printed as ``dq_k/dt``.

    Parameters
    ----------
    state : sympy.Symbol

    Returns
    -------
    sympy.Symbol
        A plain symbol named ``d<state>/dt``.

    Examples
    --------
    >>> derivative_symbol(sympy.Symbol("q_k"))
    dq_k/dt
    """
    return _rate(state.name)


@functools.lru_cache(maxsize=1 << 18)
def _rate(name: str) -> sympy.Symbol:
    # asked for every state by every stage of a derivation (180,000 times for 10,000 states)
    return sympy.Symbol(f"d{name}/dt")


def symbol_names(symbols: Iterable[sympy.Symbol]) -> list[str]:
    """Names of `symbols`, in order.

    Parameters
    ----------
    symbols : iterable of sympy.Symbol

    Returns
    -------
    list of str

    Examples
    --------
    >>> symbol_names(sympy.symbols("q_k p_m"))
    ['q_k', 'p_m']
    """
    return [s.name for s in symbols]


def resolve_values(
    values: Mapping[Any, Any] | Sequence[Any] | None,
    symbols: Sequence[sympy.Symbol],
    what: str,
) -> dict[sympy.Symbol, Any]:
    """Map user-given values onto `symbols`.

    Parameters
    ----------
    values : mapping, sequence or None
        Keys may be names (str) or the symbols themselves; a sequence gives the values in the
        order of `symbols`. None gives an empty mapping.
    symbols : sequence of sympy.Symbol
        The symbols that may be given values.
    what : str
        What the symbols are ("state", "input", "parameter"), for error messages.

    Returns
    -------
    dict
        Symbol -> value for the symbols that were given.

    Raises
    ------
    ModelError
        For an unknown key (the message lists the known names) or a sequence of the wrong
        length.
    TypeError
        For values that are neither a mapping nor a sequence.

    Examples
    --------
    >>> k, m = sympy.symbols("k m")
    >>> resolve_values({"k": 2, m: 1}, [k, m], "parameter")
    {k: 2, m: 1}
    """
    if values is None:
        return {}
    if isinstance(values, str | bytes) or not isinstance(values, Mapping | Sequence):
        if not hasattr(values, "__iter__") or isinstance(values, str | bytes):
            raise TypeError(f"{what} values must be a mapping of name -> value or a sequence, "
                            f"got {type(values).__name__}")
    by_name = {s.name: s for s in symbols}
    if isinstance(values, Mapping):
        resolved = {}
        for key, value in values.items():
            name = key.name if isinstance(key, sympy.Symbol) else key
            if not isinstance(name, str) or name not in by_name:
                known = ", ".join(by_name) or "none"
                raise ModelError(f"unknown {what} {key!r}; known {what}s: {known}")
            resolved[by_name[name]] = value
        return resolved
    values = list(values)
    if len(values) != len(symbols):
        raise ModelError(
            f"expected {len(symbols)} {what} values ({', '.join(by_name)}), got {len(values)}"
        )
    return dict(zip(symbols, values))


def free_parameters(exprs: Iterable[sympy.Basic], taken: Iterable[sympy.Symbol]
                    ) -> list[sympy.Symbol]:
    """The symbols of `exprs` that are not `taken`: the parameters nobody declared.

    This is the one "free symbols become parameters" step: `System`, the equation sets of the
    front ends and the structural engine all name undeclared symbols parameters this way.

    Parameters
    ----------
    exprs : iterable of sympy expressions
    taken : iterable of sympy.Symbol
        States, their derivatives, algebraic variables, inputs, time and the parameters
        already declared.

    Returns
    -------
    list of sympy.Symbol
        Sorted by name, so that parameter order does not depend on set order.

    Examples
    --------
    >>> x, k, m = sympy.symbols("x k m")
    >>> free_parameters([-k * x / m], [x])
    [k, m]
    """
    return sorted(symbols_in(exprs) - set(taken), key=lambda s: s.name)


_PLAIN = (sympy.Add, sympy.Mul, sympy.Pow)  # nodes whose free symbols are those of their args


def symbols_in(exprs: Iterable[Any]) -> set[sympy.Symbol]:
    """The free symbols of many expressions (or matrices) at once.

    Each distinct sum, product and power is walked once, however many expressions share it;
    other nodes (functions, and the integrals or derivatives that bind a variable) give their
    own ``free_symbols``. A large model's matrices hold many copies of a few subexpressions
    (``1/L1``), which sympy's ``free_symbols`` walks every time.

    Parameters
    ----------
    exprs : iterable of sympy expressions or matrices

    Returns
    -------
    set of sympy.Symbol
        The union of their ``free_symbols``.

    Examples
    --------
    >>> x, k, m = sympy.symbols("x k m")
    >>> sorted(symbols_in([-k * x / m, sympy.Matrix([sympy.sin(k) / m])]), key=str)
    [k, m, x]
    """
    free: set[sympy.Symbol] = set()
    seen: set[int] = set()
    stack = list(exprs)
    while stack:
        expr = stack.pop()
        if isinstance(expr, sympy.MatrixBase):
            stack.extend(expr.values())
        elif expr.__class__ in _PLAIN:
            if id(expr) not in seen:  # the objects are alive: held by `exprs`
                seen.add(id(expr))
                for arg in expr.args:  # leaves read here, not pushed: most arguments
                    if arg.is_Symbol:
                        free.add(arg)
                    elif arg.args:
                        stack.append(arg)
        elif expr.is_Symbol:
            free.add(expr)
        elif expr.args:
            free |= expr.free_symbols
    return free


def symbols_checked(exprs: Iterable[sympy.Basic], atoms: Iterable[sympy.Basic]
                    ) -> tuple[set[sympy.Symbol], int | None]:
    """The free symbols of many expressions, and the first of them that holds one of `atoms`.

    One walk for what ``symbols_in(exprs)`` and ``[e.has(*atoms) for e in exprs]`` give, each
    distinct sum, product and power walked once (as in `symbols_in`); other nodes answer with
    their own ``has`` and ``free_symbols``. The walk stops at the first expression that holds
    an atom.

    Parameters
    ----------
    exprs : iterable of sympy expressions
    atoms : iterable of sympy atoms
        Such as ``zoo``, ``nan``, ``oo``, ``-oo``.

    Returns
    -------
    free : set of sympy.Symbol
        The free symbols of the expressions walked (all of them when none holds an atom).
    index : int or None
        The position of the first expression holding one of `atoms`, or None.

    Examples
    --------
    >>> x, k = sympy.symbols("x k")
    >>> free, index = symbols_checked([-k * x, x / 0], [sympy.zoo, sympy.nan])
    >>> sorted(free, key=str), index
    ([k, x], 1)
    """
    atoms = tuple(atoms)
    refused = set(atoms)
    free: set[sympy.Symbol] = set()
    seen: set[int] = set()
    for index, expr in enumerate(exprs):
        stack = [expr]
        while stack:
            node = stack.pop()
            if node.__class__ in _PLAIN:
                if id(node) not in seen:  # the objects are alive: held by `exprs`
                    seen.add(id(node))
                    for arg in node.args:  # leaves read here, not pushed
                        if arg.is_Symbol:
                            free.add(arg)
                        elif arg.args or arg in refused:
                            stack.append(arg)
            elif node.is_Symbol:
                free.add(node)
            elif node.args:
                if node.has(*atoms):
                    return free, index
                free |= node.free_symbols
            elif node in refused:
                return free, index
    return free, None
