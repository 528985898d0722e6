"""Model files: the TOML format, its errors with file/line/column, and lossless round trips."""

import pytest
import sympy

import bondsim as bs
from bondsim.io import Model, dumps, graph_text, load, loads, save, to_latex

MSD = '''\
name = "msd"
bondgraph = """
Se:F -> 1:v
1:v -> I:m
1:v -> R:b
1:v -> C:k      compliance = 1/k
"""

[parameters]
m = { value = 1.0, unit = "kg" }
b = 0.4
k = "2*m"

[initial]
q_k = 0.1

[inputs]
F = "step(1, t0=1)"

[outputs]
Fk = "e(k)"

[simulation]
t_end = 5.0
points = 51
'''

TABLES = '''\
name = "msd"
[[elements]]
kind = "Se"
name = "F"
[[elements]]
kind = "1"
name = "v"
[[elements]]
kind = "I"
name = "m"
[[elements]]
kind = "R"
name = "b"
[[elements]]
kind = "C"
name = "k"
compliance = "1/k"
[[bonds]]
from = "F"
to = "v"
[[bonds]]
from = "v"
to = "m"
[[bonds]]
from = "v"
to = "b"
prefer = "tail"
[[bonds]]
from = "v"
to = "k"
'''


def same_system(a: bs.System, b: bs.System) -> bool:
    return (a.f == b.f and a.g == b.g and a.params == b.params and a.states == b.states
            and a.inputs == b.inputs and a.outputs == b.outputs and a.dependent == b.dependent)


def test_text_form_gives_the_textbook_model():
    model = loads(MSD, source="msd.toml")
    system = model.system()
    assert system.states == list(sympy.symbols("p_m q_k"))
    assert system.f[0] == sympy.sympify("F - b*p_m/m - k*q_k")
    assert system.params[sympy.Symbol("b")] == 0.4
    assert model.units == {"m": "kg"}
    assert model.inputs == {"F": "step(1, t0=1)"}
    result = model.simulate()
    assert result.t.size == 51 and result.t[-1] == 5.0
    assert result["q_k"][0] == pytest.approx(0.1)


def test_tables_form_gives_the_same_system_as_the_text():
    text = loads(MSD.split("\n[parameters]")[0])
    tables = loads(TABLES)
    assert same_system(text.system(), tables.system())
    assert tables.graph.bonds[2].prefer == "tail"


@pytest.mark.parametrize("text, line, column, words", [
    ("name = \"x\"\nbondgraph = 'Se:F -> 1:v'\n[parameters\n", 3, 12, "not valid TOML"),
    ("bondgraph = 'Se:F -> 1:v'\ncolour = 3\n", 2, None, "unknown key 'colour'"),
    ("bondgraph = '''\nSe:F -> 1:v\n1:v -> Q:m\n'''\n", 3, 8, "unknown element kind 'Q'"),
    ("# a comment\nbondgraph = \"\"\"\nSe:F -> 1:v\n1:v -> I:m  flow = p/\n\"\"\"\n", 4, None,
     "invalid syntax"),
    (MSD.replace("b = 0.4", "bb = 0.4"), 11, 6, "no parameter 'bb'"),
    (MSD.replace("q_k = 0.1", "q_z = 0.1"), 15, 7, "no state 'q_z'"),
    (MSD.replace('F = "step(1, t0=1)"', 'F = "stop(1)"'), 18, 6, "[inputs] F"),
    (MSD.replace('F = "step', 'G = "step'), 18, 5, "no input 'G'"),
    (MSD.replace("points = 51", "points = 1.5"), 25, 10, "expected an integer"),
    (MSD.replace('Fk = "e(k)"', 'Fk = "e(zz)"'), 21, 6, "no element named 'zz'"),
    (MSD.replace("t_end = 5.0", 'method = "Euler"'), 24, 10, "one of RK45"),
    (MSD.replace("b = 0.4", "b = true"), 11, 5, "expected a number"),
])
def test_errors_name_file_line_and_what_was_expected(text, line, column, words):
    with pytest.raises(bs.ParseError) as caught:
        loads(text, source="model.toml")
    error = caught.value
    assert error.source == "model.toml"
    assert error.line == line, str(error)
    if column is not None:
        assert error.column == column, str(error)
    assert words in str(error)
    assert str(error).startswith(f"model.toml, line {line}")


def test_structural_errors_point_at_the_element_line():
    text = "name = 'x'\nbondgraph = '''\nSe:E -> 1:a\n1:a -> R:R1\nR:R1 -> 1:b\n'''\n"
    with pytest.raises(bs.ParseError, match=r"line 4: R:R1 has 2 bonds"):
        loads(text)


def test_causal_conflicts_point_at_a_line():
    """Two effort sources on one 0-junction: a causal conflict, named with its line."""
    text = "bondgraph = '''\nSe:E1 -> 0:n\nSe:E2 -> 0:n\n0:n -> R:R\n'''\n"
    with pytest.raises(bs.ParseError, match=r"line [23]: causal conflict") as caught:
        loads(text, source="conflict.toml")
    assert "conflict.toml" in str(caught.value)


def test_units_are_text_and_go_back_where_they_came_from(tmp_path):
    model = loads(MSD.replace('q_k = 0.1', 'q_k = { value = 0.1, unit = "m" }')
                  + '\n[units]\nt = "s"\n')
    assert model.units == {"m": "kg", "q_k": "m", "t": "s"}
    again = loads(dumps(model))
    assert again.units == model.units and again.initial == {"q_k": 0.1}


def test_round_trip_keeps_everything(tmp_path):
    model = loads(MSD + "\n# end\n", source="msd.toml")
    path = save(model, tmp_path / "msd.toml")
    again = load(path)
    assert same_system(model.system(), again.system())
    for field in ("name", "parameters", "units", "initial", "inputs", "outputs", "simulation",
                  "text"):
        assert getattr(again, field) == getattr(model, field), field
    assert "1:v -> C:k      compliance = 1/k" in path.read_text()  # the text as written


def test_round_trip_of_the_tables_form_keeps_preferred_strokes(tmp_path):
    model = loads(TABLES)
    path = save(model, tmp_path / "t.toml")
    assert "[[bonds]]" in path.read_text()  # a preference has no text form
    again = load(path)
    assert again.graph.bonds[2].prefer == "tail"
    assert same_system(model.system(), again.system())


def test_an_edited_graph_is_written_from_the_graph(tmp_path):
    model = loads(MSD)
    model.graph.elements["b"].set("resistance", "2*c")
    path = save(model, tmp_path / "edited.toml")
    assert "R:b  resistance = 2*c" in path.read_text()


def test_a_model_built_in_python_saves_and_loads(tmp_path):
    bg = bs.BondGraph.from_text("Se:E -> 1:a\n1:a ->| C:C\n1:a -> R:R\nparam R = 2\n"
                                "output i = f(R)")
    model = Model(bg, name="rc", description="line one\nline two", parameters={"C": 0.5},
                  inputs={"E": 1.5}, simulation={"t_end": 2.0, "max_step": float("inf")})
    again = load(save(model, tmp_path / "rc.toml"))
    assert same_system(model.system(), again.system())
    assert again.description == "line one\nline two" and again.inputs == {"E": 1.5}
    assert graph_text(again.graph) == graph_text(bg)


def test_bond_list_files_load_as_models(tmp_path):
    path = tmp_path / "rc.bg"
    path.write_text("Se:E -> 1:a\n1:a -> R:R\n1:a -> Q:C\n")
    with pytest.raises(bs.ParseError, match=r"rc.bg, line 3, column 8: unknown element kind"):
        load(path)


def test_latex_of_the_state_equations():
    latex = to_latex(loads(MSD).system())
    assert r"\dot{p}_{m} &= F - \frac{b p_{m}}{m} - k q_{k}" in latex
    assert latex.startswith(r"\begin{align*}")
