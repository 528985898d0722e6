"""Bad input to the bond-graph front end is a bondsim error (or a TypeError for a wrong
argument type) naming the element or argument: regression tests, one minimal reproduction
each (issue 13)."""

from __future__ import annotations

import numpy as np
import pytest

import bondsim as bs

RC = "Se:E -> 1:a\n1:a -> R:r\n1:a -> C:k"


def derive(text):
    return bs.BondGraph.from_text(text).state_equations()


# --- laws written in the variable they give --------------------------------------------------


@pytest.mark.parametrize("text, label, own", [
    ("Se:E -> 1:a\n1:a -> C:k  effort = e\n1:a -> R:r", "C:k", "e"),
    ("Se:E -> 1:a\n1:a -> C:k  effort = q/c + e\n1:a -> R:r", "C:k", "e"),
    ("Se:E -> 1:a\n1:a -> I:m  flow = f\n1:a -> R:r", "I:m", "f"),
    ("Sf:Q -> R:r  effort = 2*e", "R:r", "e"),
    ("Se:E -> R:r  flow = f/2", "R:r", "f"),
])
def test_law_in_its_own_variable(text, label, own):
    """`C:k effort = e` raised AttributeError ('int' object has no attribute
    'as_independent'); now a ModelError naming the element and the variable."""
    with pytest.raises(bs.ModelError) as exc:
        derive(text)
    message = str(exc.value)
    assert label in message and f"{own} is the" in message and "cannot use it" in message


# --- divisions by zero ------------------------------------------------------------------------


@pytest.mark.parametrize("text, label, key", [
    ("Se:E -> 1:a\n1:a -> I:m  inertance = a1 - a1\n1:a -> R:r", "I:m", "inertance"),
    ("Se:E -> 1:a\n1:a -> I:m  mass = 0\n1:a -> R:r", "I:m", "mass"),
    ("Se:E -> 1:a\n1:a -> C:k  compliance = 0\n1:a -> R:r", "C:k", "compliance"),
    ("Se:E -> 1:a\n1:a -> C:k  compliance = 0*c\n1:a -> R:r", "C:k", "compliance"),
    ("Se:E -> 1:a\n1:a -> R:r  resistance = 0\n1:a -> C:c", "R:r", "resistance"),
    ("Se:E -> TF:g  modulus = 0\nTF:g -> 1:a\n1:a -> I:m", "TF:g", "modulus"),
    ("Se:E -> MTF:g  modulus = b - b\nMTF:g -> 1:a\n1:a -> I:m", "MTF:g", "modulus"),
    ("Se:E -> GY:g  modulus = 0\nGY:g -> 1:a\n1:a -> C:m", "GY:g", "modulus"),
])
def test_zero_divisor_is_a_model_error_at_derivation(text, label, key):
    """A divisor that is zero for all values gave equations full of zoo (and a run full of
    NaN reported as success); now a ModelError at derivation naming the element."""
    with pytest.raises(bs.ModelError) as exc:
        derive(text)
    message = str(exc.value)
    assert message.startswith(f"{label}: {key}") and "is zero" in message
    assert "divides by it" in message and "nonzero" in message


def test_zero_modulus_where_causality_does_not_divide_is_fine():
    """A TF of modulus 0 whose causality multiplies by it is a valid (degenerate) model:
    e1 = 0*e2 and f2 = 0*f1 give dq/dt = 0."""
    system = derive("Sf:Q -> TF:g  modulus = 0\nTF:g -> 1:a\n1:a -> C:k")
    assert list(system.f) == [0]


def test_zero_resistance_receiving_flow_is_fine():
    """R with resistance 0 in flow-in causality is e = 0: a short, no division."""
    system = derive("Sf:Q -> 1:a\n1:a -> R:r  resistance = 0\n1:a -> C:k")
    assert list(system.f) == [bs.BondGraph.from_text("Sf:Q -> C:k").state_equations().f[0]]


def test_modulated_transformer_through_zero_stops_with_a_simulation_error():
    """An MTF whose modulus t - 1 goes through zero where causality divides by it: the run
    stops with a SimulationError (not a ZeroDivisionError)."""
    system = derive("Se:E -> MTF:arm  modulus = t - 1\nMTF:arm -> 1:a\n1:a -> I:m")
    with pytest.raises(bs.SimulationError):
        system.simulate(np.linspace(0, 2, 5), x0={"p_m": 0}, inputs={"E": 1},
                        params={"m": 1})


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf"), 1 + 2j, 10**400])
def test_non_finite_or_complex_values_are_refused_when_given(value):
    """R(resistance=nan) gave a run full of NaN reported as success; 10**400 an
    OverflowError at derivation."""
    with pytest.raises(bs.ModelError, match="R:r: resistance .* finite real"):
        bs.R("r", resistance=value)
    with pytest.raises(bs.ModelError, match="C:k: compliance .* finite real"):
        bs.C("k").set("compliance", value)


def test_complex_output_constant_is_refused():
    bg = bs.BondGraph.from_text(RC)
    with pytest.raises(bs.ModelError, match="x"):
        bg.state_equations(outputs={"x": 3j})


# --- wrong argument types -----------------------------------------------------------------


@pytest.mark.parametrize("outputs", [["e(k)"], "e(k)", ("e(k)",)])
def test_outputs_must_be_a_mapping(outputs):
    """`state_equations(outputs=[...])` raised AttributeError ('list' has no 'items')."""
    bg = bs.BondGraph.from_text(RC)
    with pytest.raises(TypeError, match="outputs.*mapping"):
        bg.state_equations(outputs=outputs)


@pytest.mark.parametrize("text", [None, 5, b"Se:E -> R:r"])
def test_from_text_takes_a_str(text):
    """`from_text(None)` raised AttributeError ('NoneType' has no 'splitlines')."""
    with pytest.raises(TypeError, match="from_text.*str"):
        bs.BondGraph.from_text(text)


@pytest.mark.parametrize("name", [None, 5, ("a",)])
def test_element_name_must_be_a_str(name):
    with pytest.raises(TypeError, match="name must be a str"):
        bs.R(name)


@pytest.mark.parametrize("name", ["", "two words", "for", "1x"])
def test_element_name_must_be_an_identifier(name):
    with pytest.raises(bs.ModelError, match="not a valid identifier"):
        bs.C(name)


@pytest.mark.parametrize("thing", [None, 5, "R1"])
def test_add_takes_an_element(thing):
    with pytest.raises(TypeError, match="BondGraph.add takes a bond-graph element"):
        bs.BondGraph().add(thing)


def _graph():
    bg = bs.BondGraph()
    for element in (bs.R("r"), bs.TF("g"), bs.One("a")):
        bg.add(element)
    return bg


@pytest.mark.parametrize("end", [None, 5, 2.0])
def test_bond_end_of_a_wrong_type(end):
    with pytest.raises(TypeError, match="bond end"):
        _graph().connect(end, "a")


@pytest.mark.parametrize("port", ["1", 1.0, True])
def test_port_of_a_wrong_type(port):
    with pytest.raises(TypeError, match="port"):
        _graph().connect(("g", port), "a")


@pytest.mark.parametrize("end, message", [
    (("g", 3), "TF:g has no port 3; its ports are 1, 2"),
    (("g", 0), "TF:g has no port 0"),
    (("r", 1), "R:r has no port 1"),
    (("g", 1, 2), "a bond end is an element or"),
    ("ghost", "missing element 'ghost'"),
])
def test_bad_bond_end(end, message):
    with pytest.raises(bs.ModelError, match=message):
        _graph().connect(end, "a")


def test_bond_from_an_element_to_itself():
    with pytest.raises(bs.ModelError, match="a to itself"):
        _graph().connect("a", "a")


def test_sensor_at_of_a_wrong_type():
    with pytest.raises(TypeError, match="De:x: at="):
        bs.De("x", at=5)


# --- files ------------------------------------------------------------------------------------


def test_from_file_not_utf8(tmp_path):
    path = tmp_path / "latin.bg"
    path.write_bytes("Se:E -> R:r  # r\xe9sistance\n".encode("latin-1"))
    with pytest.raises(bs.ParseError, match="not UTF-8"):
        bs.BondGraph.from_file(path)


def test_from_file_directory(tmp_path):
    with pytest.raises(bs.ModelError, match="not a readable file"):
        bs.BondGraph.from_file(tmp_path)


def test_from_file_too_large(tmp_path, monkeypatch):
    import bondsim.config as config

    path = tmp_path / "big.bg"
    path.write_text("Se:E -> R:r\n" + "\n" * 100)
    monkeypatch.setattr(config, "MAX_FILE_BYTES", 50)
    with pytest.raises(bs.ModelError, match="MAX_FILE_BYTES"):
        bs.BondGraph.from_file(path)


def test_bond_graph_constructor_argument_types():
    with pytest.raises(TypeError, match="name must be a str"):
        bs.BondGraph(name=5)
    with pytest.raises(TypeError, match="params must be a mapping"):
        bs.BondGraph(params=[("k", 1)])
