"""Validation of bond graphs: every bad model raises a clear error naming what is at fault.

The checks may fire while building (from_text, add, connect) or while deriving
(assign_causality, state_equations); each test runs the whole pipeline inside `pytest.raises`.
"""

from __future__ import annotations

import os
import warnings

import pytest
import sympy as sp

import bondsim as bs


def derive_text(text: str):
    """Parse, assign causality and derive the state equations of a bond-list text."""
    bg = bs.BondGraph.from_text(text)
    bg.assign_causality()
    return bg.state_equations()


def derive(bg):
    bg.assign_causality()
    return bg.state_equations()


VALID_MSD = """
Se:F -> 1:v
1:v -> I:m
1:v -> R:b
1:v -> C:k      compliance = 1/k
"""


def test_error_hierarchy():
    """bs.BondsimError > bs.ModelError > bs.CausalityError, bs.ParseError."""
    assert issubclass(bs.ModelError, bs.BondsimError)
    assert issubclass(bs.CausalityError, bs.ModelError)
    assert issubclass(bs.ParseError, bs.ModelError)


def test_valid_model_raises_nothing():
    """The reference model used below is valid: no error, no warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sys = derive_text(VALID_MSD)
    assert [str(s) for s in sys.states] == ["p_m", "q_k"]


# --- unknown element kind ----------------------------------------------------------------


@pytest.mark.parametrize("kind", ["Xx", "Cap", "Q", "2"])
def test_unknown_element_kind(kind):
    """An unknown KIND in `KIND:NAME` is an error naming the kind."""
    with pytest.raises(bs.ModelError) as exc:
        derive_text(f"Se:F -> 1:v\n1:v -> {kind}:thing\n")
    assert kind in str(exc.value)


def test_unknown_element_kind_reports_line():
    """The error for an unknown kind in text names the line."""
    with pytest.raises(bs.ModelError) as exc:
        derive_text("Se:F -> 1:v\n1:v -> I:m\n1:v -> Xx:thing\n")
    assert getattr(exc.value, "line", None) == 3 or "line 3" in str(exc.value)
    assert "Xx" in str(exc.value)


# --- one-ports with other than one bond --------------------------------------------------


@pytest.mark.parametrize("cls", ["R", "C", "I", "Se", "Sf"])
def test_one_port_without_bond(cls):
    """A one-port added but never connected (0 bonds) is an error naming it."""
    bg = bs.BondGraph.from_text(VALID_MSD)
    bg.add(getattr(bs, cls)("lonely"))
    with pytest.raises(bs.ModelError) as exc:
        derive(bg)
    assert "lonely" in str(exc.value)


@pytest.mark.parametrize("kind", ["R", "C", "I"])
def test_one_port_with_two_bonds(kind):
    """A one-port with two bonds is an error naming it."""
    text = VALID_MSD + f"1:v -> {kind}:twice\n{kind}:twice -> 0:n\n0:n -> R:rn\n"
    with pytest.raises(bs.ModelError) as exc:
        derive_text(text)
    assert "twice" in str(exc.value)


def test_one_port_with_two_bonds_python_api():
    """Same through the Python API."""
    bg = bs.BondGraph.from_text(VALID_MSD)
    bg.add(bs.Zero("n"))
    bg.add(bs.R("twice"))
    with pytest.raises(bs.ModelError) as exc:
        bg.connect("v", "twice")
        bg.connect("twice", "n")
        derive(bg)
    assert "twice" in str(exc.value)


# --- two-ports without exactly two bonds -------------------------------------------------


@pytest.mark.parametrize("kind", ["TF", "GY"])
def test_two_port_with_one_bond(kind):
    """TF/GY with a single bond is an error naming the two-port."""
    with pytest.raises(bs.ModelError) as exc:
        derive_text(VALID_MSD + f"1:v -> {kind}:half\n")
    assert "half" in str(exc.value)


@pytest.mark.parametrize("kind", ["TF", "GY"])
def test_two_port_with_three_bonds(kind):
    """TF/GY with three bonds is an error naming the two-port."""
    text = (
        VALID_MSD
        + f"1:v -> {kind}:tri\n{kind}:tri -> 1:x\n1:x -> I:mx\n{kind}:tri -> 1:y\n1:y -> I:my\n"
    )
    with pytest.raises(bs.ModelError) as exc:
        derive_text(text)
    assert "tri" in str(exc.value)


@pytest.mark.parametrize("cls", ["TF", "GY"])
def test_two_port_without_bonds_python_api(cls):
    """A TF/GY added with no bonds at all is an error naming it."""
    bg = bs.BondGraph.from_text(VALID_MSD)
    bg.add(getattr(bs, cls)("idle"))
    with pytest.raises(bs.ModelError) as exc:
        derive(bg)
    assert "idle" in str(exc.value)


# --- duplicate names ---------------------------------------------------------------------


@pytest.mark.parametrize(
    "first, second",
    [("R", "C"), ("I", "R"), ("Se", "Sf"), ("One", "Zero"), ("R", "R")],
)
def test_duplicate_names_python_api(first, second):
    """Adding a second element under an existing name is an error naming it."""
    bg = bs.BondGraph()
    bg.add(getattr(bs, first)("dupname"))
    with pytest.raises(bs.ModelError) as exc:
        bg.add(getattr(bs, second)("dupname"))
        derive(bg)
    assert "dupname" in str(exc.value)


@pytest.mark.parametrize(
    "lines",
    [
        "1:v -> C:dup\n1:v -> R:dup\n",  # same name, two kinds
        "1:v -> 0:dup\n0:dup -> R:dup\n",  # junction and element share a name
    ],
    ids=["two-kinds", "junction-and-element"],
)
def test_duplicate_names_text(lines):
    """In text, one name used for two different elements is an error naming it."""
    with pytest.raises(bs.ModelError) as exc:
        derive_text(VALID_MSD + lines)
    assert "dup" in str(exc.value)


# --- bond to a missing element -----------------------------------------------------------


def test_bond_to_missing_element_python_api():
    """connect() to a name that was never added is an error naming it."""
    bg = bs.BondGraph.from_text(VALID_MSD)
    with pytest.raises(bs.ModelError) as exc:
        bg.connect("v", "ghost")
        derive(bg)
    assert "ghost" in str(exc.value)


def test_bond_from_missing_element_text():
    """A bare NAME in text that was never declared with KIND:NAME is an error naming it."""
    with pytest.raises(bs.ModelError) as exc:
        derive_text(VALID_MSD + "ghost -> 1:v\n")
    assert "ghost" in str(exc.value)


def test_bond_to_missing_port_python_api():
    """A port other than 1 or 2 of a two-port is an error naming the element."""
    bg = bs.BondGraph.from_text(VALID_MSD)
    bg.add(bs.TF("g"))
    with pytest.raises(bs.ModelError) as exc:
        bg.connect("v", ("g", 3))
        derive(bg)
    assert "g" in str(exc.value)


# --- unknown symbols and functions in expressions ----------------------------------------


def test_unknown_state_symbol_in_modulus():
    """`q_theta` with no C element theta is an error naming q_theta."""
    text = VALID_MSD + "1:v -> MTF:arm     modulus = l*cos(q_theta)\nMTF:arm -> C:s\n"
    with pytest.raises(bs.ModelError) as exc:
        derive_text(text)
    assert "q_theta" in str(exc.value)


def test_unknown_state_symbol_python_api():
    """Same through the Python API with a string modulus."""
    bg = bs.BondGraph.from_text(VALID_MSD)
    bg.add(bs.MTF("arm", modulus="l*cos(q_theta)"))
    bg.add(bs.C("s"))
    with pytest.raises(bs.ModelError) as exc:
        bg.connect("v", ("arm", 1))
        bg.connect(("arm", 2), "s")
        derive(bg)
    assert "q_theta" in str(exc.value)


def test_state_symbol_of_a_resistor_is_unknown():
    """`q_b` where b is an R (no C/I) is an error naming q_b."""
    text = VALID_MSD + "1:v -> MTF:arm     modulus = 1 + q_b\nMTF:arm -> C:s\n"
    with pytest.raises(bs.ModelError) as exc:
        derive_text(text)
    assert "q_b" in str(exc.value)


def test_q_name_declared_as_param_is_allowed():
    """A q_X name declared with `param` is a parameter, not an error."""
    text = (
        VALID_MSD
        + "1:v -> MTF:arm     modulus = l*cos(q_theta)\nMTF:arm -> C:s\nparam q_theta = 0.1\n"
    )
    sys = derive_text(text)
    assert sp.Symbol("q_theta") in sys.params
    assert sp.Symbol("q_theta") not in sys.states


@pytest.mark.parametrize("expr", ["foo(f)", "b*frobnicate(f)", "cd*f*myabs(f)"])
def test_unknown_function_in_expression(expr):
    """A call of a function not on the whitelist is an error naming the function."""
    with pytest.raises(bs.ModelError) as exc:
        derive_text(f"Se:F -> 1:v\n1:v -> I:m\n1:v -> R:drag   effort = {expr}\n")
    fname = expr.split("(")[0].split("*")[-1]
    assert fname in str(exc.value)


# --- disconnected graph: a warning, not an error ----------------------------------------


def test_disconnected_valid_pieces_warn_but_derive():
    """Two valid mass-spring-dampers in one graph: a warning, and a 4-state System."""
    second = (
        "Se:F2 -> 1:v2\n1:v2 -> I:m2\n1:v2 -> R:b2\n1:v2 -> C:k2      compliance = 1/k2\n"
    )
    with pytest.warns(Warning) as record:
        sys = derive_text(VALID_MSD + second)
    assert len(record) >= 1
    assert len(sys.states) == 4
    assert {str(s) for s in sys.states} == {"p_m", "q_k", "p_m2", "q_k2"}


def test_disconnected_with_an_invalid_piece_is_still_an_error():
    """A disconnected piece that is itself invalid (two Se on one 0-junction) still errors."""
    text = VALID_MSD + "Se:E1 -> 0:n\nSe:E2 -> 0:n\n0:n -> R:rn\n"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(bs.CausalityError):
            derive_text(text)


# --- causal conflicts --------------------------------------------------------------------


@pytest.mark.parametrize(
    "junction, source",
    [("0", "Se"), ("1", "Sf")],
    ids=["two-Se-on-0", "two-Sf-on-1"],
)
def test_two_sources_imposing_the_same_junction_variable(junction, source):
    """Two effort sources on one 0-junction (or flow sources on a 1-junction) conflict.

    The CausalityError names both sources.
    """
    text = (
        f"{source}:srcA -> {junction}:n\n"
        f"{source}:srcB -> {junction}:n\n"
        f"{junction}:n -> R:load\n"
    )
    with pytest.raises(bs.CausalityError) as exc:
        derive_text(text)
    msg = str(exc.value)
    assert "srcA" in msg and "srcB" in msg


def test_two_effort_sources_python_api():
    """Same conflict built with the Python API."""
    bg = bs.BondGraph()
    for el in [bs.Se("E1"), bs.Se("E2"), bs.Zero("n"), bs.R("r")]:
        bg.add(el)
    bg.connect("E1", "n")
    bg.connect("E2", "n")
    bg.connect("n", "r")
    with pytest.raises(bs.CausalityError) as exc:
        bg.assign_causality()
    assert "E1" in str(exc.value) and "E2" in str(exc.value)


# --- parse errors ------------------------------------------------------------------------


@pytest.mark.parametrize("bad", ["3 $ b", "(b", "b**", "b +* 2", "b = 2"])
def test_parse_error_names_line_and_element(bad):
    """A bad parameter expression: ParseError with the text line and the element's name."""
    text = f"Se:F -> 1:v\n1:v -> I:m\n1:v -> R:damper   resistance = {bad}\n1:v -> C:k\n"
    with pytest.raises(bs.ParseError) as exc:
        derive_text(text)
    err = exc.value
    assert err.line == 3
    assert "line 3" in str(err)
    assert "damper" in str(err)


def test_parse_error_line_counts_comments_and_blank_lines():
    """Line numbers count every physical line of the text, comments and blank ones included."""
    text = "# a model\n\nSe:F -> 1:v\n   # comment\n1:v -> R:damper   resistance = (b\n"
    with pytest.raises(bs.ParseError) as exc:
        derive_text(text)
    assert exc.value.line == 5
    assert "damper" in str(exc.value)


@pytest.mark.parametrize(
    "line",
    ["Se:F 1:v", "Se:F -> ", "-> 1:v", "Se:F => 1:v", "Se:F -> 1:v  resistance 3"],
)
def test_malformed_bond_line(line):
    """A malformed bond line is a ParseError naming its line number."""
    text = "Se:G -> 1:w\n1:w -> R:r\n" + line + "\n"
    with pytest.raises(bs.ParseError) as exc:
        derive_text(text)
    assert exc.value.line == 3


def test_parse_error_from_file_names_line(tmp_path):
    """from_file reports the file line of a parse error."""
    path = tmp_path / "bad.bg"
    path.write_text("Se:F -> 1:v\n1:v -> R:damper   resistance = 3 $ b\n")
    with pytest.raises(bs.ParseError) as exc:
        bs.BondGraph.from_file(path).state_equations()
    assert exc.value.line == 2
    assert "damper" in str(exc.value)


# --- safe parsing: no code is ever run ---------------------------------------------------


@pytest.mark.parametrize(
    "payload, error",
    [
        ("__import__('os').system('touch {sentinel}')", "ParseError"),
        ("__import__(\"os\").system(\"touch {sentinel}\")", "ParseError"),
        ("b*__import__('os').system('touch {sentinel}')", "ParseError"),
        ("open('{sentinel}', 'w').write('x')", "ModelError"),
        ("().__class__.__bases__[0].__subclasses__()", "ModelError"),
        ("eval('1+1')", "ModelError"),
        ("exec('import os')", "ModelError"),
        ("(lambda: 1)()", "ModelError"),
        ("b.__class__", "ModelError"),
        ("[b for b in ()]", "ModelError"),
        ("globals()", "ModelError"),
    ],
)
def test_malicious_expression_is_rejected_without_running(payload, error, tmp_path, monkeypatch):
    """A model text with an injected Python expression is rejected and runs nothing.

    The issue's own case, `__import__('os').system(...)`, must be a ParseError on its line;
    the other injections must at least be a ModelError (an unknown function is one too).
    """
    sentinel = tmp_path / "pwned"
    calls = []
    monkeypatch.setattr(os, "system", lambda *a, **kw: calls.append(a) or 0)
    expr = payload.format(sentinel=sentinel)
    text = f"Se:F -> 1:v\n1:v -> I:m\n1:v -> R:b   resistance = {expr}\n"
    with pytest.raises(getattr(bs, error)) as exc:
        derive_text(text)
    if error == "ParseError":
        assert exc.value.line == 3
    assert calls == []
    assert not sentinel.exists()


def test_malicious_expression_in_file_is_rejected(tmp_path, monkeypatch):
    """Same for a model file from someone else."""
    sentinel = tmp_path / "pwned"
    calls = []
    monkeypatch.setattr(os, "system", lambda *a, **kw: calls.append(a) or 0)
    path = tmp_path / "evil.bg"
    path.write_text(
        f"Se:F -> 1:v\n1:v -> C:k   compliance = __import__('os').system('touch {sentinel}')\n"
    )
    with pytest.raises(bs.ParseError):
        bs.BondGraph.from_file(path).state_equations()
    assert calls == []
    assert not sentinel.exists()


def test_malicious_expression_python_api_string(tmp_path, monkeypatch):
    """A string parameter in the Python API is parsed as safely as text."""
    sentinel = tmp_path / "pwned"
    calls = []
    monkeypatch.setattr(os, "system", lambda *a, **kw: calls.append(a) or 0)
    bg = bs.BondGraph.from_text("Se:F -> 1:v\n1:v -> I:m\n")
    with pytest.raises(bs.ParseError):
        bg.add(bs.R("b", resistance=f"__import__('os').system('touch {sentinel}')"))
        bg.connect("v", "b")
        derive(bg)
    assert calls == []
    assert not sentinel.exists()


# --- unknown keys where values are given -------------------------------------------------


def test_linearize_rejects_unknown_state_and_input_names():
    """x0= and u0= keys must be states and inputs; unknown keys are an error naming them."""
    sys = derive_text(VALID_MSD)
    with pytest.raises((bs.BondsimError, KeyError, ValueError)) as exc:
        sys.linearize(x0={"p_zz": 0.0})
    assert "p_zz" in str(exc.value)
    with pytest.raises((bs.BondsimError, KeyError, ValueError)) as exc:
        sys.linearize(u0={"Fzz": 0.0})
    assert "Fzz" in str(exc.value)


def test_to_control_rejects_unknown_parameter():
    """to_control(params) rejects a parameter the model does not have."""
    pytest.importorskip("control")
    lin = derive_text(VALID_MSD).linearize()
    with pytest.raises((bs.BondsimError, KeyError, ValueError)) as exc:
        lin.to_control({"m": 2, "b": 0.5, "k": 100, "kzz": 1})
    assert "kzz" in str(exc.value)


def test_unknown_key_on_a_line_is_a_parse_error():
    """A key the element does not take (`capacity` on an R) names the key and the line."""
    with pytest.raises(bs.ModelError) as exc:
        derive_text("Se:F -> 1:v\n1:v -> I:m\n1:v -> R:b   capacity = 3\n")
    assert "capacity" in str(exc.value)
    assert getattr(exc.value, "line", None) == 3 or "line 3" in str(exc.value)
