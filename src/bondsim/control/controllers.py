"""Controllers as `System`s with named inputs and outputs: PID (with derivative filter), PI,
PD, lead/lag, transfer functions, state-space controllers, gains, summing junctions and
saturation.

Gains may be numbers, sympy expressions or names (str); names become parameters of the
controller, so that `optimize_response` can tune them and `interconnect` shares them.
"""

from __future__ import annotations

import keyword
import math
from collections.abc import Sequence
from numbers import Real
from typing import Any

import numpy as np
import sympy

from ..core.errors import ModelError, ParseError
from ..core.expressions import parse_expression
from ..core.system import LinearSystem, System

__all__ = ["PID", "PI", "PD", "lead_lag", "transfer_function_system", "state_space", "gain",
           "summing_junction", "saturation"]


def _value(v: Any, what: str) -> sympy.Expr:
    """A gain, limit or coefficient: a finite real number, a sympy expression, or text read by
    the safe expression parser (its names become parameters)."""
    if isinstance(v, str):
        try:
            return parse_expression(v)
        except ParseError as error:
            raise ParseError(error.message, column=error.column, source=f"{what} {v!r}"
                             ) from None
    if isinstance(v, sympy.Expr):
        return v
    if isinstance(v, bool) or not isinstance(v, Real | np.integer | np.floating):
        raise TypeError(f"{what} must be a real number, a name or expression (str) or a sympy "
                        f"expression, got {type(v).__name__} {v!r}")
    if isinstance(v, int | np.integer):
        return sympy.Integer(int(v))
    number = float(v)
    if not math.isfinite(number):
        raise ModelError(f"{what} must be finite, got {number}")
    return sympy.Float(number)


def _name(v: Any, what: str, optional: bool = False) -> str | None:
    """A signal or system name: an identifier (it becomes a symbol or a prefix of symbols)."""
    if v is None and optional:
        return None
    if not isinstance(v, str):
        raise TypeError(f"{what} must be a name (str){' or None' if optional else ''}, "
                        f"got {type(v).__name__} {v!r}")
    if not v.isidentifier() or keyword.iskeyword(v):
        raise ModelError(f"{what} {v!r} is not a valid name: use letters, digits and '_', "
                         "not starting with a digit")
    return v


def PID(kp: Any, ki: Any = 0, kd: Any = 0, derivative_filter: Any = None, input: str = "e",
        output: str = "u", name: str | None = "pid") -> System:
    """``u = kp e + ki ∫e dt + kd s/(T_f s + 1) e``.

    Parameters
    ----------
    kp, ki, kd : float, str or sympy.Expr
        Proportional, integral and derivative gains (a name makes a tunable parameter).
    derivative_filter : float, str or sympy.Expr, optional
        Time constant ``T_f`` of the first-order filter on the derivative. Required when
        `kd` is not zero: a pure derivative has no state-space form.
    input, output : str
        Signal names (default ``e`` and ``u``).
    name : str, optional
        Prefix of the states (``pid_integral``, ``pid_filter``) inside `interconnect`.

    Returns
    -------
    System
        States ``integral`` (when ``ki != 0``) and ``filter`` (when ``kd != 0``).

    Raises
    ------
    ModelError
        For a derivative gain without `derivative_filter`.

    Examples
    --------
    >>> pid = PID(2.0, 1.0, 0.5, derivative_filter=0.01)
    >>> print(pid)
    System pid: 2 states [integral, filter], 1 input [e], 1 output [u]
      dintegral/dt = e
      dfilter/dt = 100.0*e - 100.0*filter
      u = 52.0*e - 50.0*filter + 1.0*integral
    """
    kp, ki, kd = (_value(v, k) for v, k in ((kp, "kp"), (ki, "ki"), (kd, "kd")))
    e, u = sympy.Symbol(_name(input, "input")), sympy.Symbol(_name(output, "output"))
    name = _name(name, "name", optional=True)
    states, f, law = [], [], kp * e
    if ki.is_zero is not True:  # Float(0.0) != 0 in sympy, so ask is_zero
        xi = sympy.Symbol("integral")
        states.append(xi)
        f.append(e)
        law += ki * xi
    if kd.is_zero is not True:
        if derivative_filter is None:
            raise ModelError("PID: a pure derivative kd*s has no state-space form; give "
                             "derivative_filter=T_f (a time constant well below the loop's, "
                             "e.g. kd/kp/10)")
        tf = _value(derivative_filter, "derivative_filter")
        xd = sympy.Symbol("filter")
        states.append(xd)
        f.append((e - xd) / tf)
        law += kd * (e - xd) / tf
    return System(states, f, inputs=[e], outputs=[u], g=[sympy.expand(law)], name=name)


def PI(kp: Any, ki: Any, input: str = "e", output: str = "u", name: str | None = "pi"
       ) -> System:
    """``u = kp e + ki ∫e dt``; see `PID`.

    Parameters
    ----------
    kp, ki : float, str or sympy.Expr
        Proportional and integral gains (text is parsed safely; its names become parameters).
    input, output : str
        Signal names (identifiers).
    name : str, optional
        Prefix of the states inside `interconnect`.

    Returns
    -------
    System
        One state ``integral``.

    Examples
    --------
    >>> PI(1.0, 2.0).g
    Matrix([[1.0*e + 2.0*integral]])
    """
    return PID(kp, ki, 0, input=input, output=output, name=name)


def PD(kp: Any, kd: Any, derivative_filter: Any, input: str = "e", output: str = "u",
       name: str | None = "pd") -> System:
    """``u = kp e + kd s/(T_f s + 1) e``; see `PID`.

    Parameters
    ----------
    kp, kd : float, str or sympy.Expr
        Proportional and derivative gains.
    derivative_filter : float, str or sympy.Expr
        Time constant ``T_f`` of the derivative's filter.
    input, output : str
        Signal names (identifiers).
    name : str, optional
        Prefix of the states inside `interconnect`.

    Returns
    -------
    System
        One state ``filter``.

    Examples
    --------
    >>> PD(1.0, 0.1, 0.01).states
    [filter]
    """
    return PID(kp, 0, kd, derivative_filter, input=input, output=output, name=name)


def lead_lag(K_c: Any, zero: Any, pole: Any, input: str = "e", output: str = "u",
             name: str | None = "lead_lag") -> System:
    """``K_c (s + z)/(s + p)``: a lead compensator when ``z < p``, a lag one when ``z > p``.

    Parameters
    ----------
    K_c : float, str or sympy.Expr
        Gain.
    zero, pole : float, str or sympy.Expr
        z and p (the zero is at ``-z``, the pole at ``-p``).
    input, output : str
    name : str, optional

    Returns
    -------
    System
        One state ``x``: ``dx/dt = -p x + e``, ``u = K_c (z - p) x + K_c e``.

    Examples
    --------
    >>> lead_lag(10, 1, 5).linearize().transfer_function()
    Matrix([[(10*s + 10)/(s + 5)]])
    """
    K, z, p = (_value(v, k) for v, k in ((K_c, "K_c"), (zero, "zero"), (pole, "pole")))
    e, x = sympy.Symbol(_name(input, "input")), sympy.Symbol("x")
    return System([x], [-p * x + e], inputs=[e], outputs=[_name(output, "output")],
                  g=[K * (z - p) * x + K * e], name=_name(name, "name", optional=True))


def transfer_function_system(num: Any, den: Any = None, input: str = "e", output: str = "u",
                             name: str | None = "tf") -> System:
    """A proper transfer function as a System, in controllable canonical form.

    Parameters
    ----------
    num : sequence or sympy.Expr
        Numerator coefficients, highest power first; or the whole transfer function as an
        expression in the symbol ``s`` (then leave `den` out).
    den : sequence, optional
        Denominator coefficients, highest power first.
    input, output : str
    name : str, optional

    Returns
    -------
    System
        States ``x1 ... xn``.

    Raises
    ------
    ModelError
        For an improper transfer function or a zero denominator.

    Examples
    --------
    >>> sys = transfer_function_system([1, 3], [1, 2, 5])
    >>> sys.linearize().transfer_function()
    Matrix([[(s + 3)/(s**2 + 2*s + 5)]])
    """
    s = sympy.Symbol("s")
    input, output = _name(input, "input"), _name(output, "output")
    name = _name(name, "name", optional=True)
    if den is None:
        if not isinstance(num, str | sympy.Expr):
            raise TypeError("transfer_function_system: give num and den as coefficient "
                            "sequences, or num alone as an expression in s (str or sympy), got "
                            f"{type(num).__name__}")
        expr = _value(num, "transfer function")
        n_expr, d_expr = sympy.fraction(sympy.together(expr))
        try:
            num_c = sympy.Poly(n_expr, s).all_coeffs()
            den_c = sympy.Poly(d_expr, s).all_coeffs()
        except sympy.PolynomialError:
            raise ModelError(f"transfer_function_system: {expr} is not a ratio of polynomials "
                             "in s") from None
    else:
        num_c = [_value(c, "coefficient") for c in _coefficients(num, "num")]
        den_c = [_value(c, "coefficient") for c in _coefficients(den, "den")]
    while den_c and den_c[0] == 0:
        den_c = den_c[1:]
    if not den_c:
        raise ModelError("transfer_function_system: the denominator is zero")
    n = len(den_c) - 1
    if len(num_c) - 1 > n:
        raise ModelError(f"transfer_function_system: improper (numerator degree "
                         f"{len(num_c) - 1} > denominator degree {n}); no state-space form")
    lead = den_c[0]
    a = [c / lead for c in den_c[1:]]
    b = [sympy.Integer(0)] * (n + 1 - len(num_c)) + [c / lead for c in num_c]
    e = sympy.Symbol(input)
    xs = [sympy.Symbol(f"x{i + 1}") for i in range(n)]
    f = [xs[i + 1] for i in range(n - 1)]
    if n:
        f.append(e - sum(a[n - 1 - i] * xs[i] for i in range(n)))
    y = b[0] * e + sum((b[n - i] - a[n - 1 - i] * b[0]) * xs[i] for i in range(n))
    return System(xs, f, inputs=[e], outputs=[output], g=[y], name=name)


def _coefficients(values: Any, what: str) -> list:
    if isinstance(values, str):
        return [values]
    try:
        return list(np.atleast_1d(np.asarray(values, dtype=object)).ravel())
    except (TypeError, ValueError):
        raise TypeError(f"transfer_function_system: {what} must be a sequence of coefficients, "
                        f"got {type(values).__name__}") from None


def state_space(lin: LinearSystem, name: str | None = None) -> System:
    """A `LinearSystem` as a `System` (same names), e.g. a compensator or an observer.

    Parameters
    ----------
    lin : LinearSystem
    name : str, optional

    Returns
    -------
    System
        ``f = A x + B u``, ``g = C x + D u``; zero entries dropped.

    Examples
    --------
    >>> lin = LinearSystem([[-1.0]], [[2.0]], [[3.0]], [[0.0]], states=["v"], inputs=["F"],
    ...                    outputs=["y"])
    >>> print(state_space(lin))
    System: 1 state [v], 1 input [F], 1 output [y]
      dv/dt = 2.0*F - 1.0*v
      y = 3.0*v
    """
    def rows(M, cols):
        M = sympy.Matrix(np.asarray(M, dtype=float).tolist()) if not lin.is_symbolic else M
        return [sum((M[i, j] * c for j, c in enumerate(cols) if M[i, j] != 0), sympy.Integer(0))
                for i in range(M.shape[0])]

    x, u = list(lin.states), list(lin.inputs)
    f = [a + b for a, b in zip(rows(lin.A, x), rows(lin.B, u))] if x else []
    g = [c + d for c, d in zip(rows(lin.C, x), rows(lin.D, u))] if lin.outputs else []
    return System(x, f, inputs=u, outputs=lin.outputs, g=g, params=lin.params, name=name)


def gain(k: Any, input: str = "e", output: str = "u", name: str | None = None) -> System:
    """``output = k * input`` (no states).

    Parameters
    ----------
    k : float, str or sympy.Expr
        The gain.
    input, output : str
        Signal names (identifiers).
    name : str, optional
        Name of the system.

    Returns
    -------
    System

    Examples
    --------
    >>> gain(3, "y", "y_m").g
    Matrix([[3*y]])
    """
    input, output = _name(input, "input"), _name(output, "output")
    return System([], [], inputs=[input], outputs=[output],
                  g=[_value(k, "k") * sympy.Symbol(input)], name=_name(name, "name", True))


def summing_junction(inputs: Sequence[str], output: str = "e", name: str | None = None
                     ) -> System:
    """``output = ± input1 ± input2 ...``; a leading ``-`` on a name subtracts it.

    Parameters
    ----------
    inputs : sequence of str
        Input names, each optionally led by ``+`` or ``-``.
    output : str
        Name of the sum.
    name : str, optional
        Name of the system.

    Returns
    -------
    System

    Raises
    ------
    TypeError
        When `inputs` is not a list of names.

    Examples
    --------
    >>> summing_junction(["r", "-y"]).g
    Matrix([[r - y]])
    """
    if isinstance(inputs, str) or not isinstance(inputs, Sequence):
        raise TypeError("summing_junction: inputs must be a list of names such as "
                        f"['r', '-y'], got {type(inputs).__name__} {inputs!r}")
    symbols, total = [], sympy.Integer(0)
    for spec in inputs:
        if not isinstance(spec, str):
            raise TypeError(f"summing_junction: each input is a name (str), got {spec!r}")
        sign = -1 if spec.startswith("-") else 1
        bare = spec[1:] if spec[:1] in ("+", "-") else spec
        symbol = sympy.Symbol(_name(bare, "summing_junction input"))
        symbols.append(symbol)
        total += sign * symbol
    return System([], [], inputs=symbols, outputs=[_name(output, "output")], g=[total],
                  name=_name(name, "name", optional=True))


def saturation(lower: Any, upper: Any, input: str = "u_c", output: str = "u",
               name: str | None = None) -> System:
    """``output = min(max(input, lower), upper)`` (no states; slope 1 inside the limits, so
    it linearizes to a unit gain between them).

    Parameters
    ----------
    lower, upper : float, str or sympy.Expr
        The limits.
    input, output : str
        Signal names (identifiers).
    name : str, optional
        Name of the system.

    Returns
    -------
    System

    Raises
    ------
    ModelError
        When numeric limits have ``lower >= upper``.

    Examples
    --------
    >>> sat = saturation(-1, 1)
    >>> sat.g[0].subs("u_c", 3), sat.g[0].subs("u_c", -2)
    (1, -1)
    """
    lo, hi = _value(lower, "lower"), _value(upper, "upper")
    if lo.is_number and hi.is_number and not lo < hi:
        raise ModelError(f"saturation: lower limit {lo} must be below the upper {hi}")
    v = sympy.Symbol(_name(input, "input"))
    law = sympy.Piecewise((lo, v < lo), (hi, v > hi), (v, True))
    return System([], [], inputs=[v], outputs=[_name(output, "output")], g=[law],
                  name=_name(name, "name", optional=True))
