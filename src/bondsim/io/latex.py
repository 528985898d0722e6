"""LaTeX of a `System`'s equations, for documents and for Jupyter (`System._repr_latex_`), and
the same equations as presentation MathML, which browsers typeset themselves (the editor)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import sympy

if TYPE_CHECKING:
    from ..core.system import System

__all__ = ["to_latex", "to_mathml", "expression_mathml"]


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


_MATH = '<math xmlns="http://www.w3.org/1998/Math/MathML" display="block">{}</math>'


def expression_mathml(expr: sympy.Basic) -> str:
    """One expression as presentation MathML (a ``<math>`` element, displayed as a block).

    Parameters
    ----------
    expr : sympy expression

    Returns
    -------
    str

    Examples
    --------
    >>> text = expression_mathml(sympy.Symbol("p_m") / 2)
    >>> text.startswith("<math"), "<mfrac><msub><mi>p</mi><mi>m</mi></msub><mn>2</mn>" in text
    (True, True)
    """
    return _MATH.format(_presentation(expr))


def _presentation(expr: sympy.Basic) -> str:
    from sympy.printing.mathml import mathml

    return mathml(expr, printer="presentation")


def to_mathml(system: System) -> str:
    r"""The equations of `to_latex` as presentation MathML: one table, a row an equation.

    Parameters
    ----------
    system : System

    Returns
    -------
    str
        A ``<math>`` element (the MathML namespace, ``display="block"``).

    Examples
    --------
    >>> from bondsim import BondGraph
    >>> bg = BondGraph.from_text("Se:F -> 1:v\n1:v -> I:m\n1:v -> R:b")
    >>> text = to_mathml(bg.state_equations())
    >>> text.count("<mtr>"), '<mover accent="true"><mi>p</mi><mo>˙</mo></mover>' in text
    (1, True)
    """
    def row(left: str, right: sympy.Basic, note: str = "") -> str:
        tail = f"<mspace width=\"1em\"/><mtext>({note})</mtext>" if note else ""
        return (f"<mtr><mtd>{left}</mtd><mtd><mo>=</mo></mtd>"
                f'<mtd><mstyle displaystyle="true">{_presentation(right)}{tail}</mstyle>'
                "</mtd></mtr>")

    def dotted(x: sympy.Symbol) -> str:
        base, sep, rest = x.name.partition("_")
        dot = f'<mover accent="true"><mi>{base}</mi><mo>\u02d9</mo></mover>'
        return f"<msub>{dot}<mi>{rest}</mi></msub>" if sep else dot

    rows = [row(dotted(x), fx) for x, fx in zip(system.states, system.f)]
    rows += [row("<mn>0</mn>", r, z.name) for z, r in zip(system.algebraic, system.residuals)]
    rows += [row(_presentation(y), gy) for y, gy in zip(system.outputs, system.g)]
    rows += [row(_presentation(x), h) for x, h in system.dependent.items()]
    return _MATH.format(f'<mtable columnalign="right center left">{"".join(rows)}</mtable>')
