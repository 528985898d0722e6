"""Hypothesis strategies for the fuzz layer, and the one check every fuzz test makes.

The strategies generate what users (and attackers) hand to bondsim: bond-list text mixing
valid and broken syntax, random small valid bond graphs, TOML model documents, signal texts,
and arguments to the public API. Injection payloads try to run code that would create the
file `MARKER`; `outcome` fails a test whenever that file appears.

`outcome(call, ...)` runs one call and returns its result, or None when it raised a bondsim
error or a `TypeError` (both correct answers to bad input). Any other exception propagates, so
hypothesis reports it with a minimal example: the tests never catch what they should fail on.
A call that runs longer than `HANG_SECONDS` is interrupted and fails the test too (the
profile's `deadline` catches the slow-but-finishing ones).
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import settings
from hypothesis import strategies as st

from bondsim.core.errors import BondsimError

PROFILES = {"ci": "bondsim-fuzz-ci", "long": "bondsim-fuzz-long"}  # registered in conftest.py
PROFILE = PROFILES["long" if os.environ.get("BONDSIM_FUZZ") == "long" else "ci"]
# BONDSIM_FUZZ_EXAMPLES=n overrides the profile's number of examples per test.
EXAMPLES = int(os.environ.get("BONDSIM_FUZZ_EXAMPLES", "0")) or None


def _profile(share: float):
    """A decorator applying the chosen profile with `share` of its examples."""

    def apply(test):
        chosen = settings(settings.get_profile(PROFILE))
        examples = EXAMPLES or max(1, round(chosen.max_examples * share))
        return settings(chosen, max_examples=examples)(test)

    return apply


#: Apply the chosen fuzz profile to a test.
FUZZ = _profile(1.0)
#: The same for a test whose every example derives and simulates a model: fewer examples.
FUZZ_SLOW = _profile(0.4)


# A file only code run from the input would create (one per test process).
MARKER = Path(tempfile.gettempdir()) / f"bondsim-fuzz-{os.getpid()}.marker"
HANG_SECONDS = 30


class Hang(BaseException):
    """A call did not return within `HANG_SECONDS` (a BaseException: no ``except Exception``
    in the code under test may swallow it)."""


@contextlib.contextmanager
def time_limit(seconds: float = HANG_SECONDS) -> Iterator[None]:
    """Interrupt the block with `Hang` after `seconds` (main thread, POSIX timers)."""

    def interrupt(signum, frame):
        raise Hang(f"no answer within {seconds} s")

    previous = signal.signal(signal.SIGALRM, interrupt)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def outcome(call: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """``call(*args, **kwargs)``, or None when it refused the input with a bondsim error or a
    `TypeError`; also checks that nothing was executed and that a result holds no NaN."""
    MARKER.unlink(missing_ok=True)
    try:
        with time_limit():
            result = call(*args, **kwargs)
    except (BondsimError, TypeError) as error:
        assert str(error), f"{type(error).__name__} without a message"
        result = None
    finally:
        executed = MARKER.exists()
        MARKER.unlink(missing_ok=True)  # so that one finding does not fail every later test
    assert not executed, "the input executed code (the marker file was created)"
    if result is not None:
        assert_no_nan(result)
    return result


def assert_no_nan(result: Any) -> None:
    """A successful time response holds no NaN in its times or trajectories."""
    if getattr(result, "success", True) is False:
        return
    for field in ("t", "x", "u", "y", "z"):
        data = getattr(result, field, None)
        if isinstance(data, np.ndarray) and data.dtype.kind in "fc":
            assert not np.isnan(data).any(), f"a successful result holds NaN in .{field}"


SIGNAL_TIMES = np.array([0.0, 0.5, 1.0, 2.0, 10.0])


def assert_finite_where_accepted(signal: Any, what: str) -> None:
    """A signal that `check_span` accepts for a run over [0, 10] has no NaN there (one it
    refuses is stopped before a run starts)."""
    from bondsim.simulate.signals import check_span

    end = float(SIGNAL_TIMES[-1])
    accepted = outcome(lambda: check_span(signal, 0.0, end, "u") or True)
    values = outcome(signal, SIGNAL_TIMES)
    if accepted and values is not None:
        assert np.shape(values) == SIGNAL_TIMES.shape
        assert not np.isnan(values).any(), f"{what} evaluates to NaN on a span it accepts"


# --- pieces of text ------------------------------------------------------------------------------

_M = str(MARKER)
PAYLOADS = [
    f"__import__('os').system('touch {_M}')",
    f"__import__('pathlib').Path('{_M}').touch()",
    f"open('{_M}', 'w').write('x')",
    f"exec(\"open('{_M}', 'w')\")",
    f"eval(\"__import__('os').system('touch {_M}')\")",
    f"(lambda: __import__('os').system('touch {_M}'))()",
    f"sympify(\"__import__('os').system('touch {_M}')\")",
    f"Symbol('x').__class__.__init__.__globals__['os'].system('touch {_M}')",
    "().__class__.__bases__[0].__subclasses__()",
    "[c for c in ().__class__.__base__.__subclasses__()]",
    "globals()['__builtins__']",
    f"import os; os.system('touch {_M}')",
    f"os.system('touch {_M}')",
    "x if x else y",
    "f'{x}'",
    "k @ k",
]
# Small texts that ask for a lot of work, or values a double cannot hold.
HEAVY = ["9**9**9**9", "2**1024", "1e308*1e308", "(k+1)**200", "10**400", "1" * 400,
         "exp(exp(exp(100)))", "(" * 200 + "1" + ")" * 200, "1e-400", "0**-1", "1/0",
         "sqrt(-1)", "log(0)", "k/(k-k)"]
NAMES = ["k", "m", "b", "R1", "C1", "x", "t", "pi", "E", "I", "e", "nan", "inf", "oo", "zoo",
         "None", "True", "lambda", "__class__", "_hidden", "q_k", "p_m", "s"]
FUNCTIONS = ["sin", "cos", "exp", "log", "sqrt", "abs", "sign", "atan2", "min", "max",
             "heaviside", "floor", "tanh", "eval", "exec", "print", "__import__", "open",
             "getattr", "Symbol", "sympify", "e", "f", "q", "p"]
NUMBERS = st.one_of(
    st.integers(-10**6, 10**6).map(str),
    st.floats(allow_nan=False, allow_infinity=False, width=64).map(repr),
    st.sampled_from(["0", "1", "-1", "0.5", "1e300", "1e-300", "2.5e-3", "1_000", "0x10",
                     "1j", "nan", "inf", "1e309"]),
)


def expressions(max_leaves: int = 12) -> st.SearchStrategy[str]:
    """Expression text: mostly whitelisted syntax, with forbidden nodes, payloads and noise."""
    leaves = st.one_of(NUMBERS, st.sampled_from(NAMES))

    def extend(inner: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
        binary = st.tuples(inner, st.sampled_from(
            ["+", "-", "*", "/", "**", "^", "//", "%", "==", " and ", "<", "&"]), inner
        ).map(lambda p: f"({p[0]}{p[1]}{p[2]})")
        unary = st.tuples(st.sampled_from(["-", "+", "not ", "~"]), inner).map("".join)
        call = st.tuples(st.sampled_from(FUNCTIONS), st.lists(inner, max_size=3)).map(
            lambda p: f"{p[0]}({', '.join(p[1])})")
        return st.one_of(binary, unary, call)

    return st.one_of(
        st.recursive(leaves, extend, max_leaves=max_leaves),
        st.sampled_from(PAYLOADS + HEAVY),
        st.text(max_size=20),
    )


# --- bond-list text --------------------------------------------------------------------------

KINDS = ["Se", "Sf", "MSe", "MSf", "R", "C", "I", "TF", "GY", "MTF", "MGY", "0", "1", "De",
         "Df", "Dq", "Dp"]
KEYS = ["effort", "flow", "resistance", "compliance", "stiffness", "inertance", "mass",
        "modulus", "causality", "prefer", "state", "__class__", "e", "x"]
ELEMENT_NAMES = ["a", "b", "v", "k", "m", "R1", "C1", "g", "w", "t", "x1", "1a", "_", "é",
                 "class"]


@st.composite
def ends(draw) -> str:
    """One end of a bond: ``KIND:NAME``, ``KIND:NAME.port``, a bare name, or something else."""
    kind = draw(st.sampled_from(KINDS + ["X", "se", "", "C1"]))
    name = draw(st.sampled_from(ELEMENT_NAMES))
    form = draw(st.sampled_from(["full", "full", "full", "port", "bare", "noise"]))
    if form == "port":
        return f"{kind}:{name}.{draw(st.sampled_from(['1', '2', '3', '']))}"
    if form == "bare":
        return name
    if form == "noise":
        return draw(st.text(alphabet="SeC01:._|>-", min_size=1, max_size=6))
    return f"{kind}:{name}"


def pairs() -> st.SearchStrategy[str]:
    """``key = expression`` pairs, comma separated, or nothing."""
    pair = st.tuples(st.sampled_from(KEYS), st.sampled_from(["=", "==", " = ", ":"]),
                     expressions()).map(lambda p: f"{p[0]}{p[1]}{p[2]}")
    return st.lists(pair, max_size=2).map(lambda items: ("  " + ", ".join(items)) if items
                                          else "")


@st.composite
def bond_list_lines(draw) -> str:
    """One line of bond-list text, valid or broken."""
    form = draw(st.sampled_from(["bond"] * 4 + ["element", "named", "comment", "noise"]))
    if form == "bond":
        arrow = draw(st.sampled_from(["->", "->", "->|", "|->", "=>", "<-", "-->", "|->|", ""]))
        return f"{draw(ends())} {arrow} {draw(ends())}{draw(pairs())}"
    if form == "element":
        return f"{draw(ends())}{draw(pairs())}"
    if form == "named":
        word = draw(st.sampled_from(["param", "input", "output", "params"]))
        name = draw(st.sampled_from(ELEMENT_NAMES + ["t", "der"]))
        value = draw(st.one_of(st.just(""), expressions().map(lambda e: f" = {e}")))
        return f"{word} {name}{value}"
    if form == "comment":
        return draw(st.sampled_from(["", "   ", "# a comment", "\t# x = __import__('os')"]))
    return draw(st.text(max_size=30))


VALID_LINES = [
    "Se:F -> 1:v", "1:v -> I:m", "1:v -> R:b", "1:v -> C:k      compliance = 1/k",
    "1:v -> 0:w", "0:w -> C:c2", "0:w -> R:r2", "Sf:Q -> 0:w", "1:v -> Df:speed",
]


def bond_list_texts() -> st.SearchStrategy[str]:
    """Several lines: valid ones of a mass-spring-damper interleaved with generated ones."""
    line = st.one_of(st.sampled_from(VALID_LINES), bond_list_lines())
    separator = st.sampled_from(["\n", "\n", "\r\n", "\u2028", "\x00", ";"])
    return st.tuples(st.lists(line, min_size=1, max_size=8), separator).map(
        lambda p: p[1].join(p[0]))


# --- random small valid bond graphs -----------------------------------------------------------


@st.composite
def valid_bond_graphs(draw) -> tuple[str, dict[str, float]]:
    """A valid bond graph as text, and a value for each of its parameters.

    A tree of 0- and 1-junctions (a bond joins junctions of different kinds), every junction
    with an R, so causality always closes; Se only on 1-junctions and Sf only on 0-junctions
    (a source never fixes a junction's common variable); at most one C on a 0-junction and one
    I on a 1-junction (the storage that sets the junction's common variable), so every store is
    in integral causality; storage bonds point from the junction to the element; sources
    have values; laws may be nonlinear but stay finite (a stiffening spring, a saturating
    inertia). Every such graph must derive and simulate.
    """
    n = draw(st.integers(1, 5))
    kinds = [draw(st.sampled_from("01"))]
    lines, params = [], {}
    for k in range(1, n):
        parent = draw(st.integers(0, k - 1))
        kinds.append("1" if kinds[parent] == "0" else "0")
        a, b = f"{kinds[parent]}:j{parent}", f"{kinds[k]}:j{k}"
        lines.append(f"{a} -> {b}" if draw(st.booleans()) else f"{b} -> {a}")
    positive = st.floats(0.1, 10.0)
    count = 0
    for k, kind in enumerate(kinds):
        junction = f"{kind}:j{k}"
        count += 1
        lines.append(f"{junction} -> R:r{count}")
        params[f"r{count}"] = draw(positive)
        setter = "C" if kind == "0" else "I"
        elements = draw(st.lists(st.sampled_from("CIS"), max_size=3))
        while elements.count(setter) > 1:
            elements.remove(setter)
        for element in elements:
            count += 1
            if element == "S":
                source, key = ("Se", "effort") if kind == "1" else ("Sf", "flow")
                value = draw(st.sampled_from(["1", "sin(t)", "0.5*heaviside(t - 1)"]))
                lines.append(f"{source}:s{count} -> {junction}  {key} = {value}")
                continue
            name = f"{element.lower()}{count}"
            if not draw(st.booleans()):
                lines.append(f"{junction} -> {element}:{name}")
                params[name] = draw(positive)
            elif element == "C":
                lines.append(f"{junction} -> C:{name}  effort = {name}_k*q*(1 + q**2)")
                params[f"{name}_k"] = draw(positive)
            else:
                lines.append(f"{junction} -> I:{name}  flow = tanh(p/{name}_m)")
                params[f"{name}_m"] = draw(positive)
    return "\n".join(lines), params


# --- TOML documents --------------------------------------------------------------------------


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and math.isnan(value):
        return "nan"
    if isinstance(value, float) and math.isinf(value):
        return "inf" if value > 0 else "-inf"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    raise AssertionError(value)


SCALARS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**20, 10**20),
    st.booleans(), expressions(max_leaves=4), st.sampled_from([0, 1, 10**9, -1, 1e-300]),
)
VALUES = st.one_of(
    SCALARS, st.lists(SCALARS, max_size=3),
    st.fixed_dictionaries({"value": SCALARS}, optional={"unit": st.sampled_from(
        ["kg", "N/m", "m**3/s", "furlong", "__import__('os')", "", "1/s"])}),
)
SIGNALS_OR_VALUES = st.one_of(VALUES, st.deferred(lambda: signal_texts()))
SIMULATION = st.fixed_dictionaries({}, optional={
    "t_start": st.one_of(st.floats(-1, 1), st.just(float("nan"))),
    "t_end": st.one_of(st.floats(0, 5), st.sampled_from([1e308, float("nan"), -1.0, 0.0])),
    "points": st.one_of(st.integers(-1, 300), st.sampled_from([0, 10**9, 10**12])),
    "method": st.sampled_from(["LSODA", "RK45", "BDF", "Radau", "CVODE", "IDA", "Euler", ""]),
    "rtol": st.one_of(st.floats(1e-10, 1e-2), st.sampled_from([0.0, -1.0, float("nan")])),
    "atol": st.sampled_from([1e-9, 0.0, -1.0]),
    "max_step": st.sampled_from([float("inf"), 0.1, 0.0, -1.0, 1e-300]),
    "unknown_key": st.just(1),
})


FORMATS = ["1", "1", "2", '"1"', "1.0"]


@st.composite
def toml_documents(draw) -> str:
    """A TOML model document: the format's tables with generated keys and values, or the
    serialized document cut and spliced."""
    graph = draw(st.one_of(st.just("\n".join(VALID_LINES[:4])), bond_list_texts()))
    keys = st.sampled_from(["m", "b", "k", "F", "q_k", "p_m", "zz", "t", "Fk"])
    lines = [f"format = {draw(st.sampled_from(FORMATS))}",
             f"name = {_toml_value(draw(st.text(max_size=10)))}",
             f'bondgraph = """\n{graph.replace(chr(92), "")}\n"""']
    tables = {
        "parameters": st.dictionaries(keys, VALUES, max_size=4),
        "initial": st.dictionaries(keys, VALUES, max_size=3),
        "inputs": st.dictionaries(keys, SIGNALS_OR_VALUES, max_size=2),
        "outputs": st.dictionaries(keys, expressions(max_leaves=4), max_size=2),
        "units": st.dictionaries(keys, st.sampled_from(["kg", "m", "N", "bad unit"]),
                                 max_size=2),
        "simulation": SIMULATION,
        "extra": st.dictionaries(keys, SCALARS, max_size=1),
    }
    for table, strategy in tables.items():
        if draw(st.booleans()):
            lines.append(f"[{table}]")
            lines += [f"{key} = {_toml_value(value)}" for key, value in draw(strategy).items()]
    text = "\n".join(lines) + "\n"
    mutation = draw(st.sampled_from(["none"] * 4 + ["cut", "splice", "nest"]))
    if mutation == "cut":
        start = draw(st.integers(0, len(text)))
        return text[:start] + text[start + draw(st.integers(0, 20)):]
    if mutation == "splice":
        at = draw(st.integers(0, len(text)))
        return text[:at] + draw(st.text(max_size=10)) + text[at:]
    if mutation == "nest":
        depth = draw(st.integers(1, 5000))
        return text + f"deep = {'[' * depth}1{']' * depth}\n"
    return text


# --- signal texts ----------------------------------------------------------------------------

SIGNAL_FACTORIES = {
    "constant": ["value"], "step": ["amplitude", "t0"], "impulse": ["area", "t0", "width"],
    "ramp": ["slope", "t0"], "sine": ["amplitude", "omega", "phase", "t0"],
    "damped_sine": ["amplitude", "omega", "decay", "phase", "t0"],
    "white_noise": ["power", "sample_time", "seed"],
}
SIGNAL_NUMBERS = st.one_of(
    st.floats(-100, 100).map(repr), st.integers(-5, 5).map(str),
    st.sampled_from(["0", "1e308", "-1e308", "1e-300", "2**1024", "1e309", "nan", "inf",
                     "1e5", "3.5"]),
)


EXTRAPOLATE = ['"hold"', '"zero"', "'hold'", "x"]


@st.composite
def signal_calls(draw) -> str:
    name = draw(st.sampled_from([*SIGNAL_FACTORIES, "table", "os", "eval", "Signal"]))
    if name == "table":
        times = draw(st.lists(st.floats(-1, 10), max_size=4))
        values = draw(st.lists(st.floats(-10, 10), max_size=4))
        args = f"{times}, {values}"
        if draw(st.booleans()):
            args += f", extrapolate={draw(st.sampled_from(EXTRAPOLATE))}"
        return f"table({args})"
    keywords = SIGNAL_FACTORIES.get(name, ["x"])
    positional = draw(st.lists(SIGNAL_NUMBERS, max_size=len(keywords) + 1))
    named = draw(st.lists(st.tuples(st.sampled_from(keywords + ["bogus"]), SIGNAL_NUMBERS),
                          max_size=2))
    return f"{name}({', '.join(positional + [f'{k}={v}' for k, v in named])})"


def signal_texts() -> st.SearchStrategy[str]:
    """Signal text: calls of the factories combined by ``+ - *``, payloads and noise."""
    def combine(inner):
        return st.one_of(
            st.tuples(inner, st.sampled_from([" + ", " - ", "*", "/", "**"]), inner).map(
                "".join),
            inner.map(lambda s: f"-({s})"), inner.map(lambda s: f"2.5*{s}"),
        )

    return st.one_of(
        st.recursive(st.one_of(signal_calls(), SIGNAL_NUMBERS), combine, max_leaves=4),
        st.sampled_from(PAYLOADS + ["step(1).__class__", "step(1)(0)", "sine(1, omega=1e308)",
                                    "white_noise(1, sample_time=1e-300)", ""]),
        st.text(max_size=15),
    )


# --- API arguments ---------------------------------------------------------------------------

ANYTHING = st.one_of(
    st.none(), st.booleans(), st.integers(-10**30, 10**30), st.floats(),
    st.complex_numbers(max_magnitude=1e3), st.text(max_size=8), st.sampled_from(PAYLOADS),
    st.lists(st.floats(-10, 10), max_size=4), st.just(object()),
    st.dictionaries(st.text(max_size=3), st.floats(), max_size=2),
)
NUMBERLIKE = st.one_of(
    st.floats(), st.integers(-10**6, 10**6), st.sampled_from([0, 1e308, -1e-300, 10**400]),
    st.sampled_from(PAYLOADS[:3] + ["k", "2*k", "", "1/0"]), st.complex_numbers(max_magnitude=10),
    st.none(),
)
