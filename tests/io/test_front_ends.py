"""Model files for every front end: equation models and component models load, simulate and
round-trip with the same [parameters], [initial], [inputs], [outputs] and [simulation] tables
as bond graphs."""

import math

import numpy as np
import pytest
import sympy

import bondsim as bs
from bondsim.io import Model, dumps, load, loads, save

EQUATIONS = '''\
name = "msd"
[equations]
lines = [
    "m*der(v) = F - f_k - b*v",   # Newton's second law
    "der(x) = v",
    "f_k = k*x",
]
variables = ["f_k"]
inputs = ["F"]

[parameters]
m = { value = 1.0, unit = "kg" }
b = 3.0
k = 2.0

[initial]
x = 0.0

[inputs]
F = 4.0

[outputs]
spring = "f_k"

[simulation]
t_end = 20.0
points = 201
method = "Radau"
rtol = 1e-9
atol = 1e-12
'''

COMPONENTS = '''\
name = "rc"
connections = [
    ["C1.p", "R1.p"],
    ["C1.n", "R1.n"],
    ["R1.n", "gnd.p"],
]

[[components]]
type = "Capacitor"
name = "C1"
C = 1e-3

[[components]]
type = "Resistor"
name = "R1"
R = 1000.0

[[components]]
type = "Ground"
name = "gnd"

[initial]
C1_v = 1.0

[simulation]
t_end = 2.0
points = 21
rtol = 1e-9
atol = 1e-12
'''


def same_system(a: bs.System, b: bs.System) -> bool:
    return (a.f == b.f and a.g == b.g and a.params == b.params and a.states == b.states
            and a.inputs == b.inputs and a.outputs == b.outputs)


def test_an_equation_model_file_simulates_to_the_closed_form():
    """m x'' + b x' + k x = F with m=1, b=3, k=2: x(t) = 2 - 4 e^-t + 2 e^-2t (roots -1, -2)."""
    model = loads(EQUATIONS, source="msd.toml")
    assert model.kind == "equations" and isinstance(model.equations, bs.EquationModel)
    system = model.system()
    assert system.states == list(sympy.symbols("v x"))
    assert system.params == {sympy.Symbol("m"): 1.0, sympy.Symbol("b"): 3.0,
                             sympy.Symbol("k"): 2.0}
    result = model.simulate()
    t = result.t
    assert t[-1] == 20.0 and t.size == 201
    np.testing.assert_allclose(result["x"], 2 - 4 * np.exp(-t) + 2 * np.exp(-2 * t), atol=1e-7)
    np.testing.assert_allclose(result["spring"], 2 * result["x"], atol=1e-9)
    assert model.units == {"m": "kg"}


def test_a_component_model_file_discharges_at_rc():
    """C1 = 1 mF through R1 = 1 kOhm: v(t) = exp(-t/RC), RC = 1 s."""
    model = loads(COMPONENTS, source="rc.toml")
    assert model.kind == "components"
    result = model.simulate()
    np.testing.assert_allclose(result["C1_v"], np.exp(-result.t), atol=1e-7)


def test_component_parameters_take_the_parameters_table():
    model = loads(COMPONENTS + "\n[parameters]\nR1_R = 2000.0\n")
    result = model.simulate()
    np.testing.assert_allclose(result["C1_v"][-1], math.exp(-1.0), atol=1e-7)  # RC = 2 s


@pytest.mark.parametrize("text", [EQUATIONS, COMPONENTS])
def test_each_kind_round_trips(text, tmp_path):
    model = loads(text)
    again = load(save(model, tmp_path / "model.toml"))
    assert again.kind == model.kind
    assert same_system(model.system(), again.system())
    for field in ("parameters", "units", "initial", "inputs", "simulation"):
        assert getattr(again, field) == getattr(model, field), field
    assert dumps(again) == dumps(model)


def test_an_equation_model_built_in_python_saves_with_its_values(tmp_path):
    equations = bs.EquationModel("""
        m*der(v) = F - k*x     # a text keeps its comments
        der(x) = v
    """, inputs=["F"], params={"m": 2.0}, outputs={"momentum": "m*v"},
        state_select={"x": "prefer"}, name="oscillator")
    model = Model(equations, parameters={"k": 8.0}, initial={"x": 1.0}, inputs={"F": 0},
                  simulation={"t_end": math.pi, "points": 11})
    path = save(model, tmp_path / "oscillator.toml")
    assert "# a text keeps its comments" in path.read_text()
    again = load(path)
    assert same_system(model.system(), again.system())
    assert again.system().params == {sympy.Symbol("m"): 2.0, sympy.Symbol("k"): 8.0}
    # omega = sqrt(k/m) = 2: after t = pi the oscillator is back at x = 1
    assert again.simulate()["x"][-1] == pytest.approx(1.0, abs=1e-4)


def test_a_composite_component_round_trips(tmp_path):
    text = '''\
name = "drive"
connections = [
    ["u_a.p", "motor.p"],
    ["u_a.n", "motor.n"],
    ["u_a.n", "gnd.p"],
    ["motor.flange", "load.flange"],
]
[[components]]
type = "DCMotor"
name = "motor"
R_a = 1.0
[[components]]
type = "VoltageSource"
name = "u_a"
[[components]]
type = "Ground"
name = "gnd"
[[components]]
type = "rotational.Torque"
name = "load"
tau = 0.0
'''
    model = loads(text)
    assert [x.name for x in model.system().states] == ["motor_La_i", "motor_rotor_phi",
                                                      "motor_rotor_w"]
    again = load(save(model, tmp_path / "drive.toml"))
    assert same_system(model.system(), again.system())
    assert 'type = "rotational.Torque"' in dumps(model)


def test_model_outputs_add_to_the_definition():
    model = Model(bs.EquationModel("der(x) = -x/tau"), outputs={"twice": "2*x"},
                  parameters={"tau": 1.0})
    assert model.system().g == sympy.Matrix([2 * sympy.Symbol("x")])


@pytest.mark.parametrize("text, line, words", [
    (EQUATIONS.replace('"der(x) = v"', '"der(x) = v +"'), 5, "invalid syntax"),
    (EQUATIONS.replace('"der(x) = v"', '"der(x) = der(t)"'), 5, "der(t)"),
    (EQUATIONS.replace('"der(x) = v"', '"der(x) = v", "0 = 0"'), 5, "says nothing"),
    (EQUATIONS.replace('inputs = ["F"]', 'inputs = ["F", "t"]'), 9, "'t' is time"),
    (EQUATIONS.replace('variables = ["f_k"]', 'colour = 1'), 8, "unknown key 'colour'"),
    (EQUATIONS.replace("x = 0.0", "y = 0.0"), 17, "no state 'y'"),
    (EQUATIONS.replace('name = "msd"', "name = 'msd'\nbondgraph = 'Se:F -> 1:v'"), 3,
     "found bondgraph and equations"),
    (COMPONENTS.replace('"Resistor"', '"Resistr"'), 14, "unknown component type 'Resistr'"),
    (COMPONENTS.replace('"Resistor"', '"Spring"'), 14, "rotational.Spring, translational"),
    (COMPONENTS.replace('["C1.n", "R1.n"]', '["C1.n", "R1.x"]'), 4, "unknown port 'R1.x'"),
    (COMPONENTS.replace("C = 1e-3", "Q = 1e-3"), 8, "unknown parameter(s) Q"),
    (COMPONENTS.replace("C1_v = 1.0", "C1_q = 1.0"), 23, "no state 'C1_q'"),
])
def test_errors_in_equation_and_component_files_name_the_line(text, line, words):
    with pytest.raises(bs.ParseError) as caught:
        loads(text, source="model.toml")
    assert caught.value.line == line, str(caught.value)
    assert words in str(caught.value)
    assert str(caught.value).startswith(f"model.toml, line {line}")


def test_equations_as_one_text_count_lines_from_the_string():
    text = "[equations]\nlines = '''\nder(x) = -x\n# comment\u2028still the comment\ny = x +\n'''\n"
    with pytest.raises(bs.ParseError) as caught:
        loads(text)
    assert caught.value.line == 5  # U+2028 does not end a line, as for tomllib


def test_a_model_holds_exactly_one_definition():
    with pytest.raises(bs.ModelError, match="exactly one model"):
        Model()
    with pytest.raises(TypeError, match="BondGraph, an EquationModel or a ComponentModel"):
        Model("Se:E -> 1:a")


def test_the_simulation_table_is_one_solver_options():
    model = loads(EQUATIONS)
    options = model.solver_options()
    assert (options.method, options.rtol, options.atol) == ("Radau", 1e-9, 1e-12)
    assert options.max_steps == bs.config.MAX_STEPS
    assert Model(bs.BondGraph()).setting("t_end") == bs.config.MODEL_T_END
    assert Model(bs.BondGraph()).setting("points") == bs.config.GRID_POINTS


def test_the_examples_of_the_format_page_load():
    """docs/model-format.md: its equation- and component-model examples are valid files."""
    import re
    from pathlib import Path

    page = (Path(__file__).parents[2] / "docs" / "model-format.md").read_text()
    blocks = [b for b in re.findall(r"```toml\n(.*?)```", page, re.S)
              if "[equations]" in b or "[[components]]" in b]
    assert len(blocks) == 2
    for block in blocks:
        model = loads(block)
        assert model.system().states


def test_the_file_settings_reach_the_solver_and_a_call_overrides_them():
    model = loads(EQUATIONS)
    result = model.simulate()
    assert result.stats is not None and result.success
    short = model.simulate(max_steps=3, partial=True)
    assert not short.success and short.t[-1] < 20.0  # the run stopped at its step budget
    with pytest.raises(bs.SimulationError, match="t = "):
        model.simulate(max_steps=3)
