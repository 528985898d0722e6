"""LaTeX of a `System`'s equations, for documents and for Jupyter (`System._repr_latex_`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import sympy

if TYPE_CHECKING:
    from ..core.system import System

__all__ = ["to_latex"]


def _dot(symbol: sympy.Symbol) -> str:
    text = sympy.latex(symbol)
    base, sep, rest = text.partition("_")
    return rf"\dot{{{base}}}{sep}{rest}"


def to_latex(system: System, environment: str = "align*") -> str:
    r"""The state, algebraic, output and dependent-storage equations as LaTeX.

    Parameters
    ----------
    system : System
    environment : str, optional
        ``"align*"`` (for a document, the default) or ``"aligned"`` (inside ``$$ ... $$``).

    Returns
    -------
    str

    Examples
    --------
    >>> from bondsim import BondGraph
    >>> bg = BondGraph.from_text("Se:F -> 1:v\n1:v -> I:m\n1:v -> R:b")
    >>> print(to_latex(bg.state_equations(outputs={"v": "f(m)"})))
    \begin{align*}
    \dot{p}_{m} &= F - \frac{b p_{m}}{m} \\
    v &= \frac{p_{m}}{m}
    \end{align*}
    """
    rows = [rf"{_dot(x)} &= {sympy.latex(fx)}" for x, fx in zip(system.states, system.f)]
    rows += [rf"0 &= {sympy.latex(r)} \quad (\text{{{sympy.latex(z)}}})"
             for z, r in zip(system.algebraic, system.residuals)]
    rows += [rf"{sympy.latex(y)} &= {sympy.latex(gy)}" for y, gy in zip(system.outputs, system.g)]
    rows += [rf"{sympy.latex(x)} &= {sympy.latex(h)}" for x, h in system.dependent.items()]
    body = " \\\\\n".join(rows)
    return f"\\begin{{{environment}}}\n{body}\n\\end{{{environment}}}"
