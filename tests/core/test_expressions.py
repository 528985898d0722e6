"""Tests of the safe expression parser: what model files may say, and what they may not."""

from __future__ import annotations

import builtins
import contextlib
import os
import subprocess
import time

import pytest
import sympy

from bondsim.core import expressions
from bondsim.core.errors import ParseError
from bondsim.core.expressions import parse_expression

a, b, e, k, k3, l, m, q, x, y, z = sympy.symbols("a b e k k3 l m q x y z")
Cd, K, q_theta, t, tau = sympy.symbols("Cd K q_theta t tau")


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("1/k", 1 / k),
        ("k*q + k3*q**3", k * q + k3 * q**3),
        ("Cd*sign(e)*sqrt(abs(e))", Cd * sympy.sign(e) * sympy.sqrt(sympy.Abs(e))),
        ("l*cos(q_theta)", l * sympy.cos(q_theta)),
        ("2^x", 2**x),
        ("k*q + k3*q^3", k * q + k3 * q**3),
        ("x^2 + 1", x**2 + 1),  # '^' binds like '**', not like Python's xor
        ("2*x^2", 2 * x**2),
        ("-x^2", -(x**2)),
        ("x^y^z", x ** (y**z)),
        ("2^-1", sympy.Rational(1, 2)),
        ("1/2", sympy.Rational(1, 2)),
        ("+x", x),
        ("-(a + b)", -a - b),
        ("((a))*(b)", a * b),
        ("exp(-t/tau)", sympy.exp(-t / tau)),
        ("atan2(y, x)", sympy.atan2(y, x)),
        ("log(x)", sympy.log(x)),
        ("log(x, 2)", sympy.log(x, 2)),
        ("ln(x)", sympy.log(x)),
        ("min(a, b)", sympy.Min(a, b)),
        ("max(a, b, 0)", sympy.Max(a, b, 0)),
        ("max(1, 2.5)", sympy.Float(2.5)),
        ("ceil(x) + ceiling(y)", sympy.ceiling(x) + sympy.ceiling(y)),
        ("heaviside(t - 1)", sympy.Heaviside(t - 1)),
        ("2*pi*x", 2 * sympy.pi * x),
        ("sin(pi/6)", sympy.Rational(1, 2)),
        ("  k *\n  q  ", k * q),
        ("θ^2", sympy.Symbol("θ") ** 2),
    ],
)
def test_parses_like_hand_built_sympy(text, expected):
    result = parse_expression(text)
    assert isinstance(result, sympy.Expr)
    assert result == expected


@pytest.mark.parametrize(
    ("name", "function"),
    [
        *[(name, getattr(sympy, name)) for name in ("sin", "cos", "tan", "asin", "acos", "atan")],
        *[(name, getattr(sympy, name)) for name in ("sinh", "cosh", "tanh", "asinh", "acosh")],
        *[(name, getattr(sympy, name)) for name in ("atanh", "exp", "sqrt", "sign", "floor")],
        ("ln", sympy.log),
        ("abs", sympy.Abs),
        ("ceil", sympy.ceiling),
        ("ceiling", sympy.ceiling),
        ("heaviside", sympy.Heaviside),
    ],
)
def test_every_one_argument_function(name, function):
    assert parse_expression(f"{name}(x + 1)") == function(x + 1)


@pytest.mark.parametrize(
    "name",
    ["E", "I", "S", "N", "C", "Q", "O", "beta", "gamma", "zeta", "e", "f", "q", "p", "oo", "zoo",
     "nan", "EulerGamma", "Catalan", "GoldenRatio", "Heaviside", "Symbol", "__import__", "exec"],
)  # fmt: skip
def test_other_identifiers_are_plain_symbols(name):
    result = parse_expression(name)
    assert result == sympy.Symbol(name)
    assert type(result) is sympy.Symbol
    assert result.assumptions0 == sympy.Symbol(name).assumptions0  # no real/positive/...


def test_sympy_constants_are_not_smuggled_in():
    E, I = sympy.symbols("E I")
    assert parse_expression("I**2") == I**2
    assert parse_expression("E^x") == E**x
    assert not parse_expression("I*E + S/N + 2*E").has(sympy.I, sympy.E, sympy.S.Half)
    assert parse_expression("pi") is sympy.pi


def test_numbers_keep_their_kind():
    assert parse_expression("3") == 3 and isinstance(parse_expression("3"), sympy.Integer)
    for text in ("2.5", "1e-3", "0.1"):
        result = parse_expression(text)
        assert isinstance(result, sympy.Float)
        assert result == sympy.Float(float(text))
    coefficient, _ = parse_expression("0.1*x").as_coeff_Mul()
    assert isinstance(coefficient, sympy.Float)
    assert parse_expression("1/2") == sympy.Rational(1, 2)  # exact, not 0.5


def test_names_from_a_mapping():
    names = {"k": sympy.Float(2.0), "q": sympy.Symbol("q_k"), "n": 3}
    assert parse_expression("k*q^n", names) == 2.0 * sympy.Symbol("q_k") ** 3
    assert parse_expression("2*pi", {}) == 2 * sympy.pi
    with pytest.raises(ParseError, match="unknown name 'z'") as info:
        parse_expression("k + z", names)
    assert info.value.column == 5


@pytest.mark.parametrize("value", ["__import__('os')", True, None, sympy.true, [1]])
def test_a_value_that_is_not_an_expression_is_refused(value, monkeypatch):
    with nothing_may_run(monkeypatch), pytest.raises(ParseError, match="not stand for"):
        parse_expression("2*k", {"k": value})
    with pytest.raises(ParseError, match="not stand for"):
        parse_expression("2*k", lambda name: value)


def test_names_from_a_callable():
    asked = []

    def lookup(name):
        asked.append(name)
        return sympy.Symbol(f"p_{name}")

    p_m, p_x = sympy.symbols("p_m p_x")
    assert parse_expression("m*x + sin(x)", lookup) == p_m * p_x + sympy.sin(p_x)
    assert sorted(set(asked)) == ["m", "x"]


@pytest.mark.parametrize(
    ("error", "message"),
    [
        (KeyError("zz"), "unknown name 'zz'"),
        (KeyError("p_zz"), "unknown name 'zz'"),
        (KeyError("no parameter 'zz' in element R1"), "no parameter 'zz' in element R1"),
        (ParseError("no parameter 'zz' in element R1"), "no parameter 'zz' in element R1"),
    ],
)
def test_callable_failures_become_parse_errors_with_a_column(error, message):
    def lookup(name):
        if name == "zz":
            raise error
        return sympy.Symbol(name)

    with pytest.raises(ParseError) as info:
        parse_expression("x + zz", lookup)
    assert info.value.message == message
    assert info.value.column == 5


def test_references_name_elements():
    asked = []

    def effort(element):
        asked.append(element)
        return sympy.Symbol(f"e_{element}")

    refs = {"e": effort, "f": lambda element: sympy.Symbol(f"f_{element}")}
    result = parse_expression("-K*e(motor) + f(k)*e", references=refs)
    assert result == -K * sympy.Symbol("e_motor") + sympy.Symbol("f_k") * e  # bare e: a name
    assert asked == ["motor"]
    assert parse_expression("exp(k)", references={"exp": effort}) == sympy.Symbol("e_k")


@pytest.mark.parametrize("text", ["e(k+1)", "e()", "e(k, m)", "e(1)", "e(k=1)", "e(*k)"])
def test_a_reference_takes_exactly_one_element_name(text):
    with pytest.raises(ParseError, match=r"e\(\)"):
        parse_expression(text, references={"e": sympy.Symbol})


def test_unknown_element_in_a_reference():
    def effort(element):
        raise KeyError(element)

    with pytest.raises(ParseError, match=r"unknown element 'pump' in 'e\(pump\)'") as info:
        parse_expression("2*e(pump)", references={"e": effort})
    assert info.value.column == 3


def test_without_references_e_of_k_is_an_unknown_function():
    with pytest.raises(ParseError, match="unknown function 'e'; allowed: abs, acos"):
        parse_expression("e(k)")


@pytest.mark.parametrize(
    ("text", "fname"),
    [("sin(x, y)", "sin"), ("atan2(x)", "atan2"), ("log(x, 2, 3)", "log"), ("min(x)", "min"),
     ("sqrt()", "sqrt"), ("heaviside(x, 0)", "heaviside")],
)  # fmt: skip
def test_wrong_number_of_arguments_names_the_function(text, fname):
    with pytest.raises(ParseError, match=rf"{fname}\(\) takes .* arguments"):
        parse_expression(text)


def test_function_names_are_not_plain_names():
    with pytest.raises(ParseError, match="'sin' is a function"):
        parse_expression("sin*2")


_RUNNERS = [(os, "system"), (os, "popen"), (subprocess, "Popen"), (builtins, "eval"),
            (builtins, "exec"), (builtins, "open"), (sympy, "sympify"),
            (sympy.parsing.sympy_parser, "parse_expr")]  # fmt: skip


@contextlib.contextmanager
def nothing_may_run(monkeypatch):
    """Fail the test if the parser reaches a way of running code or of parsing strings."""

    def forbidden(*args, **kwargs):
        pytest.fail(f"executed: {args!r}")

    with monkeypatch.context() as patch:
        for module, name in _RUNNERS:
            patch.setattr(module, name, forbidden)
        yield


MALICIOUS = [
    "__import__('os').system('touch PWNED')",
    "().__class__.__bases__[0].__subclasses__()",
    "open('PWNED', 'w')",
    "eval('1')",
    "exec('import os')",
    "globals()",
    "locals()",
    "getattr(x, '__class__')",
    "breakpoint()",
    "print(1)",
    "x.__class__",
    "sin.__call__(1)",
    "a[0]",
    "a[0:1]",
    "'s'",
    "b's'",
    '"""s"""',
    "f'{x}'",
    "[1, 2]",
    "(1, 2)",
    "{1: 2}",
    "{1}",
    "[x for x in y]",
    "(x for x in y)",
    "{x: 1 for x in y}",
    "lambda: 1",
    "(lambda: 1)()",
    "lambda*x",
    "(x:=1)",
    "sin(*a)",
    "sin(**a)",
    "sin(x=1)",
    "f(*a)",
    "f(k=1)",
    "1 if x else 2",
    "x and y",
    "x or y",
    "not x",
    "x < y",
    "x == y",
    "x is y",
    "x in y",
    "a @ b",
    "a & b",
    "a | b",
    "~a",
    "a << 1",
    "a >> 1",
    "a // b",
    "a % b",
    "x = 1",
    "x; y",
    "import os",
    "yield x",
    "await x",
    "True",
    "None",
    "...",
    "1j",
    "x # comment",
    "x\x00",
    "",
    "   ",
    "1 +",
]


@pytest.mark.parametrize("text", MALICIOUS)
def test_malicious_text_is_refused_without_running(text, tmp_path, monkeypatch):
    target = tmp_path / "PWNED"
    with nothing_may_run(monkeypatch), pytest.raises(ParseError):
        parse_expression(text.replace("PWNED", str(target)))
    assert not target.exists()


def test_the_guard_would_notice(monkeypatch):
    with nothing_may_run(monkeypatch), pytest.raises(pytest.fail.Exception):
        os.system("true")


@pytest.mark.parametrize(
    ("text", "column", "fragment"),
    [
        ("x + foo(1)", 5, "'foo'"),
        ("  x + y.z", 7, "'y.z'"),
        ("a^b^c + d[0]", 9, "'d[0]'"),  # each '^' became '**' for ast: columns still match
        ("θ + é.x", 5, "'é.x'"),
        ("x + 'a'", 5, "''a''"),
        ("2*sin(x, y)", 3, "'sin(x, y)'"),
        ("x = 1", 3, "'= 1'"),
        ("k*q + lambda", 7, "'lambda'"),
        ("1 + 2 < x", 1, "'1 + 2 < x'"),
        ("x + 1/0", 5, "'1/0'"),
        ("x # y", 3, "'#'"),
    ],
)
def test_errors_give_the_column_and_quote_the_fragment(text, column, fragment):
    with pytest.raises(ParseError) as info:
        parse_expression(text)
    assert info.value.column == column
    assert fragment in str(info.value)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("x < y", "comparisons are not allowed"),
        ("lambda*x", "'lambda' is a Python keyword"),
        ("1 if x else 2", "use heaviside, sign, min or max"),
        ("", "empty expression"),
        ("foo(x)", "unknown function 'foo'"),
    ],
)
def test_messages_say_what_is_wrong(text, message):
    with pytest.raises(ParseError, match=message):
        parse_expression(text)


@pytest.mark.parametrize(
    "text", ["1/0", "x/0", "x/(y - y)", "0^-1", "log(0)", "1e400", "tan(pi/2)", "atanh(1)"]
)
def test_infinite_or_undefined_values_are_refused(text):
    with pytest.raises(ParseError, match="infinite or undefined"):
        parse_expression(text)


DENIAL_OF_SERVICE = [
    "9**9**9**9",
    "9^9^9^9",
    "(9**999)**999",
    "2**10000",
    "x**100000",
    "10**400",
    "1e300*1e300",
    "exp(1e300)",
    "sin(exp(exp(100)))",
    "floor(exp(700))",
    "1" * 101,
    "1" * 5000,
    "x+" * 6000 + "x",
    "-" * 200 + "x",
    "-" * 9000 + "x",
    "sin(" * 120 + "x" + ")" * 120,
    "(" * 300 + "x" + ")" * 300,
]


@pytest.mark.parametrize("text", DENIAL_OF_SERVICE, ids=lambda text: text[:20])
def test_denial_of_service_limits_answer_quickly(text):
    start = time.perf_counter()
    with pytest.raises(ParseError):
        parse_expression(text)
    assert time.perf_counter() - start < 1.0


def test_large_but_legal_input_is_fine():
    start = time.perf_counter()
    result = parse_expression("max(" + ", ".join(f"x{i}" for i in range(1000)) + ")")
    assert len(result.args) == 1000
    assert parse_expression("(" * 150 + "x" + ")" * 150) == x
    assert parse_expression("2**1000") == 2**1000
    # long sums and products are chains, not nesting: legal however many terms
    assert parse_expression("+".join(["x"] * 200)) == 200 * x
    assert parse_expression("*".join(["x"] * 150)) == x**150
    assert time.perf_counter() - start < 2.0


def test_slow_sympy_evaluation_is_cut_off(monkeypatch):
    monkeypatch.setattr(expressions, "MAX_SECONDS", -1.0)
    with pytest.raises(ParseError, match="takes more than"):
        parse_expression("x + y")


# --- one whitelist parser: the expression and signal dialects share the walker ----------------

INJECTIONS = [
    "__import__('os').system('ls')",
    "().__class__.__bases__[0].__subclasses__()",
    "open('/etc/passwd').read()",
    "eval('1')",
    "exec('import os')",
    "getattr(step, '__globals__')",
    "globals()",
    "(lambda: 1)()",
    "[c for c in ().__class__.__mro__]",
    "step.__dict__",
    "f'{step}'",
    "(x := 1)",
    "breakpoint()",
    "import os",
    "step(1); __import__('os')",
    "step(1) if __import__('os') else 0",
]


@pytest.mark.parametrize("text", INJECTIONS)
def test_both_dialects_refuse_the_same_injections(text):
    from bondsim.simulate.signals import parse_signal

    for parse in (parse_expression, parse_signal):
        with pytest.raises(ParseError) as info:
            parse(text)
        assert isinstance(info.value.column, int) and 1 <= info.value.column <= len(text)


def test_limits_come_from_config(monkeypatch):
    from bondsim import config
    from bondsim.simulate.signals import parse_signal

    monkeypatch.setattr(config, "MAX_EXPRESSION_DEPTH", 3)
    assert parse_expression("-(-x)") == x
    with pytest.raises(ParseError, match="nested more than 3 levels"):
        parse_expression("-(-(-x))")
    with pytest.raises(ParseError, match="signal text is nested more than 3 levels"):
        parse_signal("-(-(-1))")
    monkeypatch.setattr(config, "MAX_EXPRESSION_DIGITS", 3)
    with pytest.raises(ParseError, match="more than 3 digits"):
        parse_expression("1000*x")
    monkeypatch.setattr(config, "MAX_EXPRESSION_EXPONENT", 2)
    with pytest.raises(ParseError, match="exponent larger than 2"):
        parse_expression("x^3")
    monkeypatch.setattr(config, "MAX_EXPRESSION_LENGTH", 5)
    with pytest.raises(ParseError, match="expression is longer than 5 characters"):
        parse_expression("x + y*z")
    monkeypatch.setattr(config, "MAX_SIGNAL_LENGTH", 6)
    assert parse_signal("step()")(1.0) == 1.0
    with pytest.raises(ParseError, match="signal text is longer than 6 characters"):
        parse_signal("step(1)")


def test_columns_count_characters_after_a_caret_and_non_ascii_text():
    # '^' becomes '**' and 'é' is two bytes for ast: both shift the offsets ast reports.
    with pytest.raises(ParseError) as info:
        parse_expression("é^2 + x^2 + y % 2")
    assert info.value.column == 13 and "'y % 2'" in str(info.value)
