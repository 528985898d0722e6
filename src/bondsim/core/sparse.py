"""Immutable sparse symbolic matrices built in linear time.

`sympy.ImmutableSparseMatrix` keeps its entries as a sympy ``Dict`` whose items it puts in
sympy's canonical order with `sympy.ordered`, computing the full sort key of every entry:
about 70 us an entry, a second for the A matrix of a 10,000-state ladder, more than the
linearization itself. That order is known without the keys: ``ordered`` groups the items
``((i, j), value)`` by their node count and breaks ties by the sort key, which the distinct
positions ``(i, j)`` already decide (integers sort by value). `frozen_sparse` builds the same
object, with the same arguments in the same order, from that order directly.
"""

from __future__ import annotations

import sympy

from .expressions import as_expression

__all__ = ["frozen_sparse"]


def _node_count(expr: sympy.Basic, memo: dict) -> float:
    """`sympy.core.sorting._node_count`, each shared subexpression counted once."""
    if expr.is_Float:
        return 0.5
    args = expr.args
    if not args:
        return 1
    count = memo.get(id(expr))  # the objects are alive: held by the matrix's entries
    if count is None:
        count = 1
        for arg in args:  # leaves counted here: most arguments of a model's entries
            if arg.is_Float:
                count += 0.5
            elif arg.args:
                count += _node_count(arg, memo)
            else:
                count += 1
        memo[id(expr)] = count
    return count


def frozen_sparse(rows: int, cols: int, entries: dict) -> sympy.ImmutableSparseMatrix:
    """``sympy.ImmutableSparseMatrix(rows, cols, entries)``, without the cost of sorting.

    Parameters
    ----------
    rows, cols : int
    entries : dict
        ``(i, j) -> value`` (sympy expressions or numbers); zeros (0 and 0.0) are dropped,
        as sympy drops them.

    Returns
    -------
    sympy.ImmutableSparseMatrix
        Equal to the one sympy builds, with the same arguments in the same order (so the
        same hash).

    Examples
    --------
    >>> a = sympy.Symbol("a")
    >>> M = frozen_sparse(2, 3, {(0, 1): a, (1, 0): 2})
    >>> M == sympy.ImmutableSparseMatrix(2, 3, {(0, 1): a, (1, 0): 2}), M.args[2]
    (True, {(0, 1): a, (1, 0): 2})
    """
    cls = sympy.ImmutableSparseMatrix
    integer, basic_new, pair = sympy.Integer, sympy.Basic.__new__, sympy.Tuple
    smat: dict = {}
    dod: dict = {}  # what cls._smat_to_DomainMatrix builds from smat, without its second scan
    types = set()
    for (i, j), value in entries.items():
        if not isinstance(value, sympy.Basic):
            value = as_expression(value)
        if value.is_Number and not value:  # what sympy drops: 0 and 0.0
            continue
        i, j = int(i), int(j)
        smat[i, j] = value
        types.add(value.__class__)
        row = dod.get(i)
        if row is None:
            dod[i] = {j: value}
        else:
            row[j] = value
    rep = cls._dod_to_DomainMatrix(rows, cols, dod, types)
    indices: dict[int, sympy.Integer] = {}
    keys, items = [], []
    for (i, j), value in smat.items():
        for k in (i, j):
            if k not in indices:
                indices[k] = integer(k)
        key = basic_new(pair, indices[i], indices[j])
        keys.append(key)
        items.append(basic_new(pair, key, value))
    # the node count of the item Tuple(Tuple(i, j), value) is 4 + the value's, so the items
    # go in the order of (count, position): by position first (a sort that runs in linear
    # time on entries given row by row), then grouped by count, keeping that order
    positions = list(smat)
    by_position = sorted(range(len(positions)), key=positions.__getitem__)
    memo: dict[int, float] = {}
    values = list(smat.values())
    groups: dict[float, list] = {}
    for k in by_position:
        count = _node_count(values[k], memo)
        group = groups.get(count)
        if group is None:
            groups[count] = [items[k]]
        else:
            group.append(items[k])
    table = basic_new(sympy.Dict, *(item for count in sorted(groups) for item in groups[count]))
    table.elements = frozenset(items)
    table._dict = dict(zip(keys, values))
    matrix = basic_new(cls, integer(rows), integer(cols), table)
    matrix._rows, matrix._cols, matrix._rep = rows, cols, rep
    return matrix
