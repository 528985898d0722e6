"""Safe parsing of expression text from model files into sympy.

Model files are written by other people, so their expressions never reach ``eval`` or
``sympy.sympify``: the text is parsed with :func:`ast.parse` and the tree is walked with a
whitelist (numbers, names, ``+ - * / ** ^``, parentheses and a fixed set of functions).
Anything else, and anything big enough to stall sympy, raises
:class:`~bondsim.core.errors.ParseError` with the column at fault.
"""

from __future__ import annotations

import ast
import cmath
import keyword
import operator
import re
import time
import warnings
from collections.abc import Callable, Mapping

import sympy

from bondsim.core.errors import ParseError

__all__ = ["parse_expression", "as_expression"]

MAX_LENGTH = 10_000
MAX_DEPTH = 100
MAX_DIGITS = 100
MAX_EXPONENT = 1000
MAX_SECONDS = 2.0  # sympy's own evaluation of nested constants can be slow
# Constants stay within a double's range (exact ones: numerator and denominator below 2**1024).
_MAX_BITS = 1024
_MAX_MAGNITUDE = 1.8e308

_UNARY = "sin cos tan asin acos atan sinh cosh tanh asinh acosh atanh exp sqrt sign floor ceiling"
# name -> (sympy function, least and most number of arguments; None: no upper limit)
_FUNCTIONS: dict[str, tuple[Callable[..., sympy.Expr], int, int | None]] = {
    **{name: (getattr(sympy, name), 1, 1) for name in _UNARY.split()},
    "ln": (sympy.log, 1, 1), "abs": (sympy.Abs, 1, 1), "ceil": (sympy.ceiling, 1, 1),
    "heaviside": (sympy.Heaviside, 1, 1), "atan2": (sympy.atan2, 2, 2), "log": (sympy.log, 1, 2),
    "min": (sympy.Min, 2, None), "max": (sympy.Max, 2, None),
}  # fmt: skip
_ARITHMETIC = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
               ast.Div: operator.truediv, ast.Pow: operator.pow}  # fmt: skip
_CHAINS = (ast.Add, ast.Sub, ast.Mult, ast.Div)
_OPERATORS = {ast.FloorDiv: "//", ast.Mod: "%", ast.MatMult: "@", ast.LShift: "<<",
              ast.RShift: ">>", ast.BitOr: "|", ast.BitAnd: "&", ast.Not: "not",
              ast.Invert: "~"}  # fmt: skip
_FORBIDDEN = {
    ast.Compare: "comparisons are not allowed",
    ast.BoolOp: "'and' and 'or' are not allowed",
    ast.IfExp: "conditional expressions are not allowed (use heaviside, sign, min or max)",
    ast.Attribute: "attribute access is not allowed",
    ast.Subscript: "subscripts are not allowed",
    ast.Lambda: "lambda is not allowed",
    ast.NamedExpr: "assignment is not allowed",
    ast.JoinedStr: "f-strings are not allowed",
    **dict.fromkeys((ast.List, ast.Tuple, ast.Set, ast.Dict), "collections are not allowed"),
    **dict.fromkeys((ast.ListComp, ast.SetComp, ast.DictComp, ast.GeneratorExp),
                    "comprehensions are not allowed"),
}  # fmt: skip
_CONSTANTS = {bool: "booleans", complex: "imaginary numbers", str: "strings", bytes: "bytes"}
_UNDEFINED = (sympy.zoo, sympy.oo, -sympy.oo, sympy.nan)
_OUT_OF_RANGE = "constant out of range (beyond a double's 1e308, or over 300 digits)"


def parse_expression(
    text: str,
    names: Mapping[str, sympy.Basic] | Callable[[str], sympy.Basic] | None = None,
    *,
    references: Mapping[str, Callable[[str], sympy.Basic]] | None = None,
) -> sympy.Expr:
    """Turn expression text into a sympy expression without executing it.

    Parameters
    ----------
    text : str
        The expression, e.g. ``"k*q + k3*q^3"``. ``^`` is a power, as in 20-sim. Line breaks
        count as spaces, so columns count characters from the start of `text`.
    names : mapping or callable, optional
        How identifiers become values. ``None``: a plain ``sympy.Symbol`` (no assumptions); a
        mapping: looked up, a missing name is an error; a callable: called with the identifier,
        and a ``KeyError`` or ``ParseError`` it raises is reported with the column. Only ``pi``
        is a built-in constant: ``E``, ``I``, ``e`` and the like are names like any other.
        Values may be sympy expressions, ints or floats.
    references : mapping of str to callable, optional
        Functions whose single argument names a model element rather than an expression, e.g.
        ``{"e": effort_of}`` for ``e(motor)``, which calls ``effort_of("motor")``.

    Returns
    -------
    sympy.Expr
        Built with sympy's usual evaluation, except that ``min``/``max`` of non-numbers stay
        as written (sympy would compare every pair of their arguments, which is slow).

    Raises
    ------
    ParseError
        If the text is empty, too long, too deeply nested or not valid syntax; uses anything
        outside the whitelist; calls a function with a wrong number of arguments; holds a
        constant that is infinite, undefined or beyond the range of a double; or takes more
        than `MAX_SECONDS` to build.

    Examples
    --------
    >>> parse_expression("k*q + k3*q^3")
    k*q + k3*q**3
    >>> parse_expression("Cd*sign(e)*sqrt(abs(e))")
    Cd*sqrt(Abs(e))*sign(e)
    >>> parse_expression("1/k", {"k": sympy.Float(2.5)})
    0.400000000000000
    >>> parse_expression("-K*e(motor)", references={"e": lambda name: sympy.Symbol("e_" + name)})
    -K*e_motor
    >>> parse_expression("x.__class__")
    Traceback (most recent call last):
    ...
    bondsim.core.errors.ParseError: column 1: attribute access is not allowed: 'x.__class__'
    """
    if len(text) > MAX_LENGTH:
        raise ParseError(f"expression is longer than {MAX_LENGTH} characters")
    return _Parser(text, names, references or {}).parse()


class _Parser:
    """One parse: the text, the column bookkeeping and the name resolvers."""

    def __init__(self, text: str, names, references: Mapping[str, Callable]):
        self.lead = len(text) - len(text.lstrip())
        self.text = re.sub(r"[\r\n]", " ", text.strip())
        # ast reads `source`, where '^' is '**'; origin[i] is the index in `text` of source[i].
        self.source = self.text.replace("^", "**")
        self.origin = [i for i, ch in enumerate(self.text) for _ in range(1 + (ch == "^"))]
        self.origin.append(len(self.text))
        self.names = names
        self.references = references
        self.deadline = time.monotonic() + MAX_SECONDS

    def parse(self) -> sympy.Expr:
        if not self.text:
            raise ParseError("empty expression", column=self.lead + 1)
        if "#" in self.text:
            raise self.error(self.text.index("#"), "'#' is not allowed in an expression")
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                tree = ast.parse(self.source, mode="eval")
        except SyntaxError as exc:
            raise self.syntax_error(exc) from None
        except (MemoryError, RecursionError):
            raise ParseError(f"expression is nested too deeply: '{self.text[:40]}'") from None
        return self.visit(tree.body, 1)

    def index(self, node: ast.AST, end: bool = False) -> int:
        """Index in `text` where `node` starts, or ends; ast counts UTF-8 bytes of `source`."""
        offset = node.end_col_offset if end else node.col_offset
        i = len(self.source.encode()[:offset].decode(errors="ignore"))
        return self.origin[i - 1] + 1 if end and i else self.origin[i]

    def fragment(self, node: ast.AST) -> str:
        return self.text[self.index(node) : self.index(node, end=True)]

    def error(self, where: int | ast.AST, message: str) -> ParseError:
        i = where if isinstance(where, int) else self.index(where)
        return ParseError(message, column=self.lead + i + 1)

    def syntax_error(self, exc: SyntaxError) -> ParseError:
        for word in re.finditer(r"[^\W\d]\w*", self.text):
            if keyword.iskeyword(word[0]):
                message = f"'{word[0]}' is a Python keyword; rename it, e.g. '{word[0]}_'"
                return self.error(word.start(), message)
        i = self.origin[min(exc.offset - 1, len(self.source))] if exc.offset else len(self.text)
        at = f"at '{self.text[i : i + 20]}'" if i < len(self.text) else f"in '{self.text[:40]}'"
        return self.error(i, f"{exc.msg} {at}")

    def visit(self, node: ast.AST, depth: int) -> sympy.Expr:
        if depth > MAX_DEPTH:
            raise self.error(node, f"expression is nested more than {MAX_DEPTH} levels deep")
        if time.monotonic() > self.deadline:
            raise self.error(node, f"expression takes more than {MAX_SECONDS} s to build")
        if isinstance(node, ast.Name):
            value = self.name(node)
        elif isinstance(node, ast.Constant):
            value = self.constant(node)
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.UAdd | ast.USub):
            operand = self.visit(node.operand, depth + 1)
            value = -operand if isinstance(node.op, ast.USub) else operand
        elif isinstance(node, ast.BinOp) and isinstance(node.op, _CHAINS):
            value = self.chain(node, depth)
        elif isinstance(node, ast.BinOp) and type(node.op) in _ARITHMETIC:
            left, right = self.visit(node.left, depth + 1), self.visit(node.right, depth + 1)
            if isinstance(node.op, ast.Pow):
                self.check_power(left, right, node)
            value = self.apply(_ARITHMETIC[type(node.op)], (left, right), node)
        elif isinstance(node, ast.Call):
            value = self.call(node, depth)
        elif isinstance(node, ast.UnaryOp | ast.BinOp) and type(node.op) in _OPERATORS:
            symbol = _OPERATORS[type(node.op)]
            raise self.error(node, f"operator '{symbol}' is not allowed: '{self.fragment(node)}'")
        else:
            hint = _FORBIDDEN.get(type(node), f"{type(node).__name__} is not allowed")
            raise self.error(node, f"{hint}: '{self.fragment(node)}'")
        return self.checked(value, node)

    def chain(self, node: ast.BinOp, depth: int) -> sympy.Expr:
        """``a + b - c + ...`` or ``a * b / c ...`` walked iteratively along its left spine,
        so a long sum or product counts as one level of nesting, not one per term."""
        group = (ast.Add, ast.Sub) if isinstance(node.op, (ast.Add, ast.Sub)) else \
            (ast.Mult, ast.Div)
        spine = []
        while isinstance(node, ast.BinOp) and isinstance(node.op, group):
            spine.append(node)
            node = node.left
        value = self.visit(node, depth + 1)
        for link in reversed(spine):
            right = self.visit(link.right, depth + 1)
            value = self.checked(self.apply(_ARITHMETIC[type(link.op)], (value, right), link),
                                 link)
        return value

    def constant(self, node: ast.Constant) -> sympy.Expr:
        value = node.value
        if type(value) is int:
            if abs(value) >= 10**MAX_DIGITS:
                text = self.fragment(node)
                raise self.error(
                    node, f"integer has more than {MAX_DIGITS} digits: '{text[:20]}...'"
                )
            return sympy.Integer(value)
        if type(value) is float:
            return sympy.Float(value)
        kind = _CONSTANTS.get(type(value), f"'{value!r}'")
        raise self.error(node, f"{kind} cannot be used in an expression: '{self.fragment(node)}'")

    def name(self, node: ast.Name) -> sympy.Expr:
        ident = node.id
        if ident == "pi":
            return sympy.pi
        if ident in _FUNCTIONS:
            raise self.error(node, f"'{ident}' is a function; call it as {ident}(...)")
        if self.names is None:
            return sympy.Symbol(ident)
        if not isinstance(self.names, Mapping):
            return self.resolve(self.names, ident, node, f"unknown name '{ident}'")
        if ident not in self.names:
            raise self.error(node, f"unknown name '{ident}'")
        return self.expression(self.names[ident], node)

    def call(self, node: ast.Call, depth: int) -> sympy.Expr:
        text = self.fragment(node)
        if not isinstance(node.func, ast.Name):
            raise self.error(node, f"only functions can be called, by name: '{text}'")
        fname = node.func.id
        if fname not in self.references and fname not in _FUNCTIONS:
            allowed = ", ".join(sorted({*_FUNCTIONS, *self.references}))
            raise self.error(node, f"unknown function '{fname}'; allowed: {allowed}")
        if node.keywords or any(isinstance(arg, ast.Starred) for arg in node.args):
            raise self.error(node, f"{fname}() takes plain positional arguments only: '{text}'")
        if fname in self.references:
            if len(node.args) != 1 or not isinstance(node.args[0], ast.Name):
                raise self.error(
                    node, f"{fname}() takes one element name, e.g. {fname}(k): '{text}'"
                )
            target = node.args[0].id
            unknown = f"unknown element '{target}' in '{text}'"
            return self.resolve(self.references[fname], target, node, unknown)
        function, least, most = _FUNCTIONS[fname]
        if not least <= len(node.args) <= (most or len(node.args)):
            count = f"{least}" if least == most else f"{least} to {most}" if most else f"{least}+"
            got = len(node.args)
            raise self.error(node, f"{fname}() takes {count} arguments, not {got}: '{text}'")
        args = [self.visit(arg, depth + 1) for arg in node.args]
        # floor/ceiling of a constant evaluate it to every digit, which is slow for large ones.
        rounds = function in (sympy.floor, sympy.ceiling) and args[0].is_number
        if rounds and not args[0].is_Number and abs(complex(args[0])) > 2**53:
            raise self.error(node, f"{fname}() of a constant beyond 2**53: '{text}'")
        # sympy's min/max compare every pair of arguments, which is slow: keep them as written.
        slow = function in (sympy.Min, sympy.Max) and not all(arg.is_Number for arg in args)
        return self.apply(function, args, node, evaluate=not slow)

    def check_power(self, base: sympy.Expr, exponent: sympy.Expr, node: ast.BinOp) -> None:
        """Refuse, before computing it, a power that would stall sympy."""
        if exponent.is_Number and abs(exponent) > MAX_EXPONENT:
            text = self.fragment(node)
            raise self.error(node, f"exponent larger than {MAX_EXPONENT} in '{text}'")
        # bit_length - 1 bounds the result's size from below; checked() does the exact check.
        bits = max(abs(base.p), base.q).bit_length() - 1 if base.is_Rational else 0
        if exponent.is_Rational and bits * abs(exponent) > _MAX_BITS:
            raise self.error(node, f"{_OUT_OF_RANGE}: '{self.fragment(node)}'")

    def apply(self, function: Callable, args, node: ast.AST, evaluate: bool = True) -> sympy.Expr:
        try:
            return function(*args) if evaluate else function(*args, evaluate=False)
        except (ArithmeticError, ValueError, TypeError, NotImplementedError) as exc:
            raise self.error(node, f"cannot evaluate '{self.fragment(node)}': {exc}") from None

    def resolve(self, resolver: Callable, ident: str, node: ast.AST, unknown: str) -> sympy.Expr:
        """Call a name or reference resolver, reporting its failures at `node`."""
        try:
            value = resolver(ident)
        except ParseError as exc:
            column = self.lead + self.index(node) + 1
            raise ParseError(exc.message, exc.line, column, exc.source) from exc
        except KeyError as exc:
            # A KeyError that says something (not just the missing key) keeps its message.
            given = exc.args[0] if exc.args else None
            message = given if isinstance(given, str) and " " in given else unknown
            raise self.error(node, message) from exc
        return self.expression(value, node)

    def expression(self, value: object, node: ast.AST) -> sympy.Expr:
        if isinstance(value, int | float) and not isinstance(value, bool):
            value = sympy.Integer(value) if isinstance(value, int) else sympy.Float(value)
        if not isinstance(value, sympy.Expr):
            raise self.error(node, f"'{self.fragment(node)}' does not stand for an expression")
        return value

    def checked(self, value: sympy.Expr, node: ast.AST) -> sympy.Expr:
        """Refuse infinite or undefined values, and constants outside a double's range.

        Bounding every constant sub-expression is what keeps sympy's automatic evaluation fast:
        sin(exp(exp(100))) would take 10**43 digits to evaluate.
        """
        if value.has(*_UNDEFINED):
            raise self.error(node, f"'{self.fragment(node)}' is infinite or undefined")
        if value.is_Rational:
            too_large = max(abs(value.p), value.q).bit_length() > _MAX_BITS
        elif value.is_number:
            try:
                number = complex(value)
                too_large = not cmath.isfinite(number) or abs(number) > _MAX_MAGNITUDE
            except (TypeError, ValueError, OverflowError):
                too_large = True
        else:
            too_large = False
        if too_large:
            raise self.error(node, f"{_OUT_OF_RANGE}: '{self.fragment(node)}'")
        return value


def as_expression(value: object) -> sympy.Expr:
    """A value given by a user as a sympy expression: text is parsed safely, never sympified.

    Examples
    --------
    >>> as_expression("2*m"), as_expression(3)
    (2*m, 3)
    """
    if isinstance(value, str):
        return parse_expression(value)
    return sympy.sympify(value, strict=True)
