"""Symbolic derivatives: the one differentiation helper of bondsim.

`derivative` differentiates by the sum, product, power and chain rules over the expression tree
and calls sympy's ``diff`` only for other nodes; `jacobian` builds a sparse Jacobian from the
terms of each expression. The structural engine, linearization and code generation all use
these two.
"""

from __future__ import annotations

from collections.abc import Sequence

import sympy

from .. import config

__all__ = ["derivative", "jacobian", "jacobian_entries", "sparse_matrix",
           "linear_coefficient"]


def jacobian(exprs: sympy.Matrix, wrt: Sequence[sympy.Symbol]) -> sympy.MatrixBase:
    """Sparse Jacobian from the terms of each expression.

    A term that is a coefficient times one variable gives its coefficient directly; only the
    other terms are differentiated, the variables made real so that ``abs`` and ``sign`` have
    their real derivatives (``d|x|/dx = sign(x)``).

    Parameters
    ----------
    exprs : sympy.Matrix or sequence of sympy.Expr
        The functions, one per row.
    wrt : sequence of sympy.Symbol
        The variables, one per column.

    Returns
    -------
    sympy.Matrix or sympy.SparseMatrix
        Dense up to `bondsim.config.DENSE_LIMIT` entries, sparse beyond.

    Examples
    --------
    >>> x, y, k = sympy.symbols("x y k")
    >>> jacobian(sympy.Matrix([k * x + y**2, abs(x)]), [x, y])
    Matrix([
    [      k, 2*y],
    [sign(x),   0]])
    """
    return sparse_matrix(len(exprs), len(wrt), jacobian_entries(exprs, wrt))


def jacobian_entries(exprs: sympy.Matrix, wrt: Sequence[sympy.Symbol]) -> dict:
    """The nonzero entries of `jacobian`, ``(i, j) -> value``, row by row.

    Parameters
    ----------
    exprs : sympy.Matrix or sequence of sympy.Expr
    wrt : sequence of sympy.Symbol

    Returns
    -------
    dict
        The entries `jacobian` puts in its matrix (no zero number), in increasing row
        order: what ``jacobian(exprs, wrt).todok()`` gives, without building the matrix.

    Examples
    --------
    >>> x, y, k = sympy.symbols("x y k")
    >>> sorted(jacobian_entries([k * x + y**2, x - x], [x, y]).items())
    [((0, 0), k), ((0, 1), 2*y)]
    """
    columns = {x: j for j, x in enumerate(wrt)}
    entries: dict[tuple[int, int], list] = {}
    if isinstance(exprs, sympy.MatrixBase):
        exprs = exprs.flat()  # a column's entries at once, not one __getitem__ each
    add_terms = sympy.Add.make_args
    for i, expr in enumerate(exprs):
        for term in add_terms(expr):
            linear = _linear_term(term, columns)
            if linear is _FREE:
                continue
            if linear is not None:  # most terms of a model: read the coefficient
                x, d = linear
                key = (i, columns[x])
                if key in entries:
                    entries[key].append(d)
                else:
                    entries[key] = [d]
                continue
            for x in term.free_symbols & columns.keys():
                coeff, rest = term.as_independent(x, as_Add=False)
                d = coeff if rest == x else _real_diff(term, x)
                if d != 0:
                    entries.setdefault((i, columns[x]), []).append(d)
    out = {}
    for key, terms in entries.items():
        value = terms[0] if len(terms) == 1 else sympy.Add(*terms)
        if not (value.is_Number and not value):  # what a sparse matrix drops: 0 and 0.0
            out[key] = value
    return out


def linear_coefficient(expr: sympy.Expr, x: sympy.Symbol) -> sympy.Expr | None:
    """`c` when `expr` is the product ``c*x`` with `c` free of `x`, else None.

    Read from the factors of the product, without `as_independent` (a tenth of its cost).

    Parameters
    ----------
    expr : sympy.Expr
    x : sympy.Symbol

    Returns
    -------
    sympy.Expr or None

    Examples
    --------
    >>> q, C = sympy.symbols("q C")
    >>> linear_coefficient(-q / C, q), linear_coefficient(q**2, q), linear_coefficient(q, q)
    (-1/C, None, 1)
    """
    linear = _linear_term(expr, {x: 0})
    return None if linear is None or linear is _FREE else linear[1]


_FREE = ("free",)  # what `_linear_term` answers for a term that holds no variable


def _linear_term(term: sympy.Expr, columns) -> tuple[sympy.Symbol, sympy.Expr] | None:
    """``(x, c)`` when `term` is ``c*x`` for one of `columns` and `c` holds none of them;
    `_FREE` when the term holds none of them (its derivatives are zero); else None.

    Reads the factors of a product instead of `as_independent`: removing one factor from a
    canonical product leaves the canonical product of the others, so `c` is the expression
    sympy would build. A factor that is a number, a symbol or a power of a symbol is read
    without a free-symbol scan, so a term free of the variables (most terms of a model, for
    the Jacobian in the inputs) costs no walk either.
    """
    if term in columns:
        return term, sympy.S.One
    if not term.is_Mul:
        if term.is_Symbol or term.is_Number:
            return _FREE
        if term.is_Pow and term.base.is_Symbol and term.exp.is_Number:
            return None if term.base in columns else _FREE
        return None
    factors = term.args
    found = None
    for k, factor in enumerate(factors):
        if factor in columns:
            if found is not None:
                return None
            found = k
        elif factor.is_Number or factor.is_Symbol:
            continue
        elif factor.is_Pow and factor.base.is_Symbol and factor.exp.is_Number:
            if factor.base in columns:  # x**2, 1/x: no free-symbol scan for a power of one
                return None
        elif any(s in columns for s in factor.free_symbols):
            return None
    if found is None:
        return _FREE
    rest = factors[:found] + factors[found + 1:]
    coeff = rest[0] if len(rest) == 1 else sympy.Mul._from_args(rest, term.is_commutative)
    return factors[found], coeff


_PIECEWISE_CONSTANT = (sympy.sign, sympy.Heaviside, sympy.floor, sympy.ceiling)


def derivative(expr: sympy.Expr, x: sympy.Symbol) -> sympy.Expr:
    """d(expr)/dx by the sum, product, power and chain rules over the expression tree.

    sympy's ``diff`` is called only for other nodes: the same derivative without its per-node
    dispatch, which dominated compiling large mechanisms (16 ms a Jacobian entry).

    Parameters
    ----------
    expr : sympy.Expr
    x : sympy.Symbol

    Returns
    -------
    sympy.Expr

    Examples
    --------
    >>> x, a = sympy.symbols("x a")
    >>> derivative(a * sympy.sin(x**2), x)
    2*a*x*cos(x**2)
    """
    if x not in expr.free_symbols:
        return sympy.S.Zero
    if expr == x:
        return sympy.S.One
    if expr.is_Add:
        return sympy.Add(*(derivative(a, x) for a in expr.args))
    if expr.is_Mul:
        factors = expr.args
        holding = [k for k, f in enumerate(factors) if x in f.free_symbols]
        if len(holding) == 1:
            k = holding[0]
            if factors[k] == x:  # a coefficient times x (most terms of a model): read it
                return sympy.Mul(*factors[:k], *factors[k + 1:])
            return sympy.Mul(*factors[:k], derivative(factors[k], x), *factors[k + 1:])
        return sympy.Add(*(
            sympy.Mul(*factors[:k], derivative(factors[k], x), *factors[k + 1:])
            for k in holding))
    if expr.is_Pow and x not in expr.exp.free_symbols:
        base, exponent = expr.args
        return exponent * base ** (exponent - 1) * derivative(base, x)
    if isinstance(expr, sympy.Function) and len(expr.args) == 1:
        try:
            outer = expr.fdiff(1)
        except (sympy.ArgumentIndexError, NotImplementedError):
            return expr.diff(x)
        return outer * derivative(expr.args[0], x)
    if isinstance(expr, sympy.Piecewise):
        # piece by piece, as sympy does, but through these rules (sympy's diff of long pieces
        # took seconds a valve)
        return sympy.Piecewise(*((derivative(e, x), c) for e, c in expr.args), evaluate=False)
    return expr.diff(x)


def _real_diff(expr: sympy.Expr, x: sympy.Symbol) -> sympy.Expr:
    if not expr.has(sympy.Abs, *_PIECEWISE_CONSTANT, sympy.re, sympy.im):
        return derivative(expr, x)
    # sign, Heaviside, floor, ceiling are locally constant: their derivative is zero wherever
    # it is defined, so they are held fixed while differentiating
    held = {a: sympy.Dummy() for a in expr.atoms(*_PIECEWISE_CONSTANT)}
    real = {s: sympy.Dummy(s.name, real=True) for s in expr.free_symbols}
    back = {r: s for s, r in real.items()} | {d: a for a, d in held.items()}
    return expr.xreplace(held).xreplace(real).diff(real[x]).xreplace(back)


def sparse_matrix(rows: int, cols: int, entries: dict) -> sympy.MatrixBase:
    """A symbolic matrix from its nonzero entries, dense when small.

    Parameters
    ----------
    rows, cols : int
    entries : dict
        ``(i, j) -> value`` of the nonzero entries.

    Returns
    -------
    sympy.Matrix or sympy.SparseMatrix
        Dense up to `bondsim.config.DENSE_LIMIT` entries, sparse beyond.

    Examples
    --------
    >>> sparse_matrix(2, 2, {(0, 1): 3})
    Matrix([
    [0, 3],
    [0, 0]])
    """
    sparse = sympy.SparseMatrix(rows, cols, entries)
    return sympy.Matrix(sparse) if rows * cols <= config.DENSE_LIMIT else sparse
