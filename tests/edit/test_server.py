"""The editor's server: token enforcement, the JSON API, bad requests, two tabs at once, and
every gallery model through the API (loaded, derived, simulated, compared with Model.simulate)."""

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("starlette")
pytest.importorskip("httpx")
from starlette.testclient import TestClient  # noqa: E402

from bondsim.edit import create_app  # noqa: E402
from bondsim.edit.grouping import submodel_ports  # noqa: E402
from bondsim.io import load, loads  # noqa: E402

GALLERY = Path(__file__).resolve().parents[2] / "examples" / "gallery"
TOKEN = "test-token-123"
MSD = (GALLERY / "mass_spring_damper.toml").read_text()


@pytest.fixture(scope="module")
def client():
    return TestClient(create_app(TOKEN, MSD, "mass_spring_damper.toml"))


def post(client, name, payload, token=TOKEN):
    return client.post(f"/{token}/api/{name}", json=payload)


def msd_document(client):
    return post(client, "load", {"text": MSD})["document"] if False else \
        post(client, "load", {"text": MSD}).json()["document"]


@pytest.mark.parametrize("url", ["/", "/wrong/", "/wrong/index.html", "/wrong",
                                 f"/{TOKEN}x/", f"/{TOKEN[:-1]}/app.js"])
def test_pages_without_the_token_are_refused(client, url):
    answer = client.get(url)
    assert answer.status_code == 403
    assert "token" in answer.json()["error"]


@pytest.mark.parametrize("name", ["load", "analyse", "simulate", "save", "nothing"])
def test_api_without_the_token_is_refused(client, name):
    answer = post(client, name, {"text": MSD}, token="bad")
    assert answer.status_code == 403


def test_the_page_and_its_assets_are_served_with_the_token(client):
    page = client.get(f"/{TOKEN}/")
    assert page.status_code == 200 and '<script src="editor.js">' in page.text
    for asset in ("editor.js", "style.css"):
        assert client.get(f"/{TOKEN}/{asset}").status_code == 200, asset
    assert client.get("/wrong/editor.js").status_code == 403
    assert client.get(f"/{TOKEN}/../../pyproject.toml").status_code in (403, 404)


def test_initial_document_is_the_model_given_at_start(client):
    answer = post(client, "initial", {}).json()
    assert answer["source"] == "mass_spring_damper.toml"
    from bondsim.bondgraph.elements import KINDS

    assert answer["kinds"] == list(KINDS)
    assert {"Gain", "Sum", "PID"} <= set(answer["blocks"]) and "R" not in answer["blocks"]
    names = [(e["kind"], e["name"]) for e in answer["document"]["elements"]]
    assert names == [("Se", "F"), ("1", "v"), ("I", "m"), ("R", "b"), ("C", "k")]
    assert all(isinstance(e["x"], float) for e in answer["document"]["elements"])


def test_analysis_gives_the_strokes_of_the_textbook(client):
    answer = post(client, "load", {"text": MSD}).json()
    analysis = answer["analysis"]
    assert analysis["ok"], analysis
    # Se imposes effort on the 1-junction; the junction's flow comes from I:m (integral
    # causality), so m receives effort (stroke at m), R and C receive flow (stroke at v).
    assert analysis["strokes"] == {"0": "head", "1": "head", "2": "tail", "3": "tail"}
    assert analysis["states"] == ["p_m", "q_k"] and analysis["derivative"] == []
    assert r"\dot{p}_{m}" in analysis["latex"]
    # the same equations as MathML, which the page shows (the browser lays it out)
    assert analysis["mathml"].startswith('<math xmlns="http://www.w3.org/1998/Math/MathML"')
    assert '<msub><mover accent="true"><mi>p</mi><mo>\u02d9</mo></mover><mi>m</mi></msub>' \
        in analysis["mathml"]


def test_derivative_causality_and_loops_are_reported(client):
    document = post(client, "load", {"text": "Se:E -> 1:a\n1:a -> R:R1\n1:a -> 0:b\n"
                                             "0:b -> C:C1\n0:b -> C:C2", "form": "bonds"}
                    ).json()["document"]
    analysis = post(client, "analyse", {"document": document}).json()
    assert analysis["ok"] and analysis["derivative"] == ["C2"]


@pytest.mark.parametrize("change, element", [
    (lambda d: d["bonds"].append({"tail": "v", "head": "m"}), "m"),  # two bonds on I:m
    (lambda d: d["elements"][4].update(values="compliance = 1/(k"), "k"),  # bad expression
    (lambda d: d["bonds"].pop(1), "m"),  # dangling port
    (lambda d: d["elements"].__setitem__(0, {"name": "F", "kind": "Sf"})
     or d["elements"].append({"name": "F2", "kind": "Sf"})
     or d["bonds"].append({"tail": "F2", "head": "v"}), None),  # two flow sources on one 1
])
def test_model_errors_come_back_with_the_element_at_fault(client, change, element):
    document = msd_document(client)
    change(document)
    answer = post(client, "analyse", {"document": document})
    assert answer.status_code == 200
    analysis = answer.json()
    assert not analysis["ok"]
    assert analysis["error"]["message"]
    if element is not None:
        assert analysis["error"]["element"] == element, analysis["error"]


@pytest.mark.parametrize("name, payload", [
    ("analyse", {}),
    ("analyse", {"document": []}),
    ("analyse", {"document": {"elements": "x"}}),
    ("analyse", {"document": {"elements": [{"name": "1bad", "kind": "R"}]}}),
    ("analyse", {"document": {"elements": [{"name": "a", "kind": "R", "values": "x\n[y]"}]}}),
    ("analyse", {"document": {"elements": [{"name": "a", "kind": "R"}],
                              "bonds": [{"tail": "a", "head": "zz"}]}}),
    ("analyse", {"document": {"elements": [{"name": "a", "kind": "R:'''"}]}}),
    ("analyse", {"document": {"elements": [], "parameters": {"k": [1]}}}),
    ("load", {"text": 3}),
    ("load", {"text": "bondgraph = 'Se:E -> 1:a'", "form": "xml"}),
    ("load", {"text": "not = [toml"}),
    ("load", {"text": "equations = ['der(x) = -x']"}),
    ("export", {"document": {"elements": []}, "form": "pdf"}),
    ("simulate", {"document": {"elements": []}, "request": {"t_end": "long"}}),
    ("simulate", {"document": {"elements": []}, "request": {"colour": 1}}),
    ("simulate", {"document": {"elements": []}, "request": []}),
    ("nothing", {}),
])
def test_malformed_requests_get_a_4xx_json_message(client, name, payload):
    answer = post(client, name, payload)
    assert 400 <= answer.status_code < 500, answer.text
    assert answer.json()["error"]


def test_a_body_that_is_not_json_is_refused(client):
    answer = client.post(f"/{TOKEN}/api/analyse", content=b"{not json")
    assert answer.status_code == 400 and "JSON" in answer.json()["error"]


def test_expressions_go_through_the_safe_parser(client):
    document = msd_document(client)
    document["elements"][3]["values"] = "resistance = __import__('os').getcwd()"
    analysis = post(client, "analyse", {"document": document}).json()
    assert not analysis["ok"] and analysis["error"]["element"] == "b"
    document["elements"][3]["values"] = "resistance = 0.4"
    answer = post(client, "simulate", {"document": document,
                                       "request": {"inputs": {"F": "exec('1')"}}})
    assert answer.status_code == 422


def test_simulation_equals_model_simulate(client):
    document = msd_document(client)
    answer = post(client, "simulate", {"document": document, "request": {"t_end": 5.0,
                                                                         "points": 101}})
    assert answer.status_code == 200, answer.text
    data = answer.json()
    expected = load(GALLERY / "mass_spring_damper.toml").simulate(np.linspace(0, 5, 101))
    np.testing.assert_allclose(data["t"], expected.t)
    np.testing.assert_allclose(data["series"]["q_k"], expected["q_k"], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(data["series"]["x"], expected["x"], rtol=1e-6, atol=1e-9)
    assert data["energy_residual"] < 1e-3


def test_linearize_gives_the_poles_of_the_oscillator(client):
    data = post(client, "linearize", {"document": msd_document(client)}).json()
    m, b, k = 1.0, 0.4, 4.0
    np.testing.assert_allclose(data["A"], [[-b / m, -k], [1 / m, 0]])
    poles = sorted((complex(*p) for p in data["poles"]), key=lambda z: z.imag)
    expected = sorted(np.roots([1, b / m, k / m]), key=lambda z: z.imag)
    np.testing.assert_allclose(poles, expected)
    # x = q_k over F: 1/(m s^2 + b s + k)
    import sympy

    s = sympy.Symbol("s")
    G = sympy.sympify(data["transfer"]["x/F"]["text"], locals={"s": s})  # test-side only
    assert sympy.simplify(G - 1 / (m * s**2 + b * s + k)) == 0


def test_save_reopens_as_drawn(client):
    document = msd_document(client)
    document["elements"][2].update(x=321.5, y=-12.0)
    text = post(client, "save", {"document": document}).json()["text"]
    again = post(client, "load", {"text": text}).json()["document"]
    assert again["elements"][2]["x"] == 321.5 and again["elements"][2]["y"] == -12.0
    assert again["parameters"] == document["parameters"]
    assert again["bonds"] == document["bonds"]
    assert load.__module__  # the file is a model file bondsim reads
    from bondsim.io import loads

    assert loads(text).system().states == load(GALLERY / "mass_spring_damper.toml"
                                                ).system().states


def test_export_bond_list_and_svg(client):
    document = msd_document(client)
    bonds = post(client, "export", {"document": document, "form": "bonds"}).json()["text"]
    assert "v -> m" in bonds
    svg = post(client, "export", {"document": document, "form": "svg"}).json()["text"]
    assert svg.startswith("<svg") and "I:m" in svg


def test_two_tabs_edit_two_models_at_once(client):
    """The server keeps no state: two documents edited concurrently never mix."""
    first = msd_document(client)
    second = post(client, "load", {"text": "Se:E -> 1:a\n1:a -> R:R1\n1:a -> C:C1",
                                   "form": "bonds"}).json()["document"]

    def edit(document, extra_name):
        document = {**document, "elements": [*document["elements"],
                                             {"name": extra_name, "kind": "R"}],
                    "bonds": [*document["bonds"], {"tail": document["elements"][1]["name"],
                                                   "head": extra_name}]}
        return post(client, "analyse", {"document": document}).json()

    with ThreadPoolExecutor(4) as pool:
        answers = list(pool.map(edit, [first, second] * 3, ["Rx", "Ry"] * 3))
    for i, answer in enumerate(answers):
        assert answer["ok"], answer
        assert answer["states"] == (["p_m", "q_k"] if i % 2 == 0 else ["q_C1"])
        assert ("Rx" in answer["params"]) == (i % 2 == 0)
        assert ("Ry" in answer["params"]) == (i % 2 == 1)


GRAPHS = [p for p in sorted(GALLERY.glob("*.toml")) if load(p, validate=False).kind == "graph"]
TEXTS = [p for p in sorted(GALLERY.glob("*.toml")) if p not in GRAPHS]
OSCILLATOR = """format = 1
name = "oscillator"

[equations]
lines = '''
m*der(der(x)) + c*der(x) + k*x = F   # a mass on a spring and a damper
'''
inputs = ["F"]
states = ["x", "x_dot"]

[parameters]
m = 2.0
c = 0.0
k = 8.0

[initial]
x = 1.0

[simulation]
t_end = 3.0
"""
RC = """name = "rc"
connections = [["C1.p", "R1.p"], ["C1.n", "R1.n"], ["R1.n", "gnd.p"]]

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
"""


@pytest.mark.parametrize("path", GRAPHS + TEXTS, ids=lambda p: p.stem)
def test_every_gallery_model_opens_derives_and_runs(client, path):
    answer = post(client, "load", {"text": path.read_text()})
    assert answer.status_code == 200, answer.text
    data = answer.json()
    assert data["analysis"]["ok"], data["analysis"]
    model = load(path)
    assert data["analysis"]["states"] == [s.name for s in model.system().states]
    t_end = min(model.setting("t_end"), 2.0)
    run = post(client, "simulate", {"document": data["document"],
                                    "request": {"t_end": t_end, "points": 21}})
    assert run.status_code == 200, run.text
    expected = model.simulate(np.linspace(model.setting("t_start"), t_end, 21))
    for state in model.system().states:
        np.testing.assert_allclose(run.json()["series"][state.name], expected[state.name],
                                   rtol=1e-5, atol=1e-8)


def test_the_gallery_holds_a_model_that_is_not_a_bond_graph():
    assert [p.stem for p in TEXTS] == ["two_link_arm"]  # what the editor must open as text


def test_a_model_that_is_not_a_bond_graph_opens_as_its_text(client):
    text = (GALLERY / "two_link_arm.toml").read_text()
    data = post(client, "load", {"text": text}).json()
    document = data["document"]
    assert document["kind"] == "equations" and document["text"] == text
    assert "not a bond graph" in document["note"] and "elements" not in document
    analysis = data["analysis"]
    assert analysis["strokes"] == {} and "q_{1}" in analysis["latex"]
    saved = post(client, "save", {"document": document}).json()["text"]
    assert saved == text  # written back unchanged
    for form in ("bonds", "svg"):
        answer = post(client, "export", {"document": document, "form": form})
        assert answer.status_code == 422 and "bond graph" in answer.json()["error"]
    answer = post(client, "group", {"document": document, "elements": ["x"], "model": "M",
                                    "instance": "m"})
    assert answer.status_code == 422 and "bond graph" in answer.json()["error"]


def test_an_equation_model_linearizes_and_simulates_as_the_textbook_oscillator(client):
    document = post(client, "load", {"text": OSCILLATOR}).json()["document"]
    linear = post(client, "linearize", {"document": document}).json()
    # m x'' + k x = F: poles +-i sqrt(k/m) = +-2i
    assert sorted(p[1] for p in linear["poles"]) == pytest.approx([-2.0, 2.0])
    assert all(abs(p[0]) < 1e-12 for p in linear["poles"])
    run = post(client, "simulate", {"document": document,
                                    "request": {"t_end": 3.0, "points": 31,
                                                "x0": {"x": 0.5}}}).json()
    t = np.asarray(run["t"])
    np.testing.assert_allclose(run["series"]["x"], 0.5 * np.cos(2 * t), atol=1e-4)
    driven = post(client, "simulate", {"document": document,
                                       "request": {"t_end": 3.0, "points": 31,
                                                   "x0": {"x": 0.0},
                                                   "inputs": {"F": 8.0}}}).json()
    np.testing.assert_allclose(driven["series"]["x"], 1 - np.cos(2 * t), atol=1e-4)


def test_edited_text_is_what_is_analysed_and_saved(client):
    document = post(client, "load", {"text": OSCILLATOR}).json()["document"]
    document["text"] = OSCILLATOR.replace("k = 8.0", "k = 18.0")
    linear = post(client, "linearize", {"document": document}).json()
    assert sorted(p[1] for p in linear["poles"]) == pytest.approx([-3.0, 3.0])
    assert post(client, "save", {"document": document}).json()["text"] == document["text"]
    document["text"] = OSCILLATOR.replace("k*x = F", "k*x = F +")
    analysis = post(client, "analyse", {"document": document}).json()
    assert not analysis["ok"] and analysis["error"]["kind"] == "ParseError"
    answer = post(client, "save", {"document": document})
    assert answer.status_code == 422  # the same safe reader refuses it: nothing is written
    document["text"] = OSCILLATOR.replace("k = 8.0", "k = \"__import__('os')\"")
    assert post(client, "simulate", {"document": document}).status_code == 422


def test_a_component_model_opens_as_text_and_decays_as_rc(client):
    data = post(client, "load", {"text": RC}).json()
    assert data["document"]["kind"] == "components" and data["analysis"]["ok"]
    run = post(client, "simulate", {"document": data["document"],
                                    "request": {"t_end": 2.0, "points": 11}}).json()
    t = np.asarray(run["t"])
    np.testing.assert_allclose(run["series"]["C1_v"], np.exp(-t), rtol=1e-3, atol=1e-5)


@pytest.mark.parametrize("document", [
    {"kind": "equations"}, {"kind": "equations", "text": 3},
    {"kind": "components", "text": ["a"]}])
def test_a_text_document_without_its_text_is_a_bad_request(client, document):
    for name in ("analyse", "simulate", "save", "linearize"):
        answer = post(client, name, {"document": document})
        assert 400 <= answer.status_code < 500 and "text" in answer.json()["error"]


def test_bad_simulation_fields_of_a_text_document_are_refused(client):
    document = post(client, "load", {"text": OSCILLATOR}).json()["document"]
    for request in ({"t_end": "x"}, {"points": 1}, {"x0": {"x": "nan"}}, {"inputs": [1]},
                    {"x0": {"bad name": 1}}, {"colour": 1}):
        answer = post(client, "simulate", {"document": document, "request": request})
        assert 400 <= answer.status_code < 500, (request, answer.text)


def test_a_fixed_stroke_is_kept_and_forces_derivative_causality(client):
    document = msd_document(client)
    document["bonds"][1]["causality"] = "tail"  # v |-> m: the mass would give the effort
    analysis = post(client, "analyse", {"document": document}).json()
    assert analysis["ok"] and analysis["strokes"]["1"] == "tail"
    assert analysis["derivative"] == ["m"]
    assert "v |-> m" in post(client, "export", {"document": document, "form": "bonds"}
                             ).json()["text"]


def test_sensors_are_signal_bonds_and_keep_the_stroke_indices(client):
    text = "Se:F -> 1:v\n1:v -> Df:speed\n1:v -> I:m\n1:v -> C:k"
    data = post(client, "load", {"text": text, "form": "bonds"}).json()
    bonds = data["document"]["bonds"]
    assert [(b["tail"], b["head"], b.get("signal", False)) for b in bonds] == [
        ("F", "v", False), ("v", "m", False), ("v", "k", False), ("v", "speed", True)]
    # drawn in the page's order, the signal first: strokes still land on the power bonds
    document = data["document"] | {"bonds": [bonds[3], *bonds[:3]]}
    analysis = post(client, "analyse", {"document": document}).json()
    assert analysis["strokes"] == {"1": "head", "2": "head", "3": "tail"}
    assert analysis["outputs"] == ["speed"]


def test_causality_alone_gives_the_strokes_before_the_equations(client):
    document = msd_document(client)
    fast = post(client, "causality", {"document": document}).json()
    full = post(client, "analyse", {"document": document}).json()
    assert fast["ok"] and fast["strokes"] == full["strokes"]
    assert "latex" not in fast and "latex" in full
    # two flow sources on the 1-junction: a causal conflict
    document["elements"] += [{"name": "S1", "kind": "Sf"}, {"name": "S2", "kind": "Sf"}]
    document["bonds"] += [{"tail": "S1", "head": "v"}, {"tail": "S2", "head": "v"}]
    fast = post(client, "causality", {"document": document}).json()
    assert not fast["ok"] and fast["error"]["kind"] == "CausalityError"


MOTOR_PID = GALLERY / "motor_pid.toml"


def test_signal_links_are_drawn_links_and_save_as_links(client):
    document = post(client, "load", {"text": MOTOR_PID.read_text()}).json()["document"]
    links = [(b["tail"], b["head"]) for b in document["bonds"] if b.get("link")]
    # the PID's output drives the source: a link from the block, not a value text
    assert links == [("r", "e"), ("speed", "e"), ("e", "c"), ("c", "V")]
    assert next(e for e in document["elements"] if e["name"] == "V")["values"] == ""
    # the declared input the Sum reads is drawn as an element the link starts at
    assert document["elements"][-1] | {"x": 0, "y": 0} == {"name": "r", "kind": "input",
                                                           "values": "", "x": 0, "y": 0}
    assert "input r" not in document["extra"]
    analysis = post(client, "analyse", {"document": document}).json()
    assert analysis["ok"] and "c" in analysis["outputs"]
    # the strokes skip the links: seven power bonds, numbered as the document's bonds
    assert sorted(map(int, analysis["strokes"])) == list(range(7))
    text = post(client, "save", {"document": document}).json()["text"]
    assert "c ~> V" in text and "speed ~> e" in text
    expected = load(MOTOR_PID).simulate()
    ours = post(client, "simulate", {"document": document}).json()
    np.testing.assert_allclose(ours["series"]["p_J"], expected["p_J"], rtol=1e-6, atol=1e-9)


def test_a_link_drawn_from_a_block_to_a_modulated_source(client):
    document = {"elements": [{"name": "u", "kind": "MSe"}, {"name": "v", "kind": "1"},
                             {"name": "m", "kind": "I"}, {"name": "s", "kind": "Df"},
                             {"name": "K", "kind": "Gain", "values": "gain = -2"}],
                "bonds": [{"tail": "u", "head": "v"}, {"tail": "v", "head": "m"},
                          {"tail": "v", "head": "s"}, {"tail": "s", "head": "K", "link": True},
                          {"tail": "K", "head": "u", "link": True}],
                "parameters": {"m": 1.0}}
    out = post(client, "linearize", {"document": document}).json()
    assert out["A"] == [[-2.0]]  # dp/dt = -2 * p/m
    bad = dict(document, bonds=document["bonds"] + [{"tail": "K", "head": "nobody",
                                                     "link": True}])
    answer = post(client, "analyse", {"document": bad})
    assert answer.status_code == 422 and "nobody" in answer.json()["error"]


def test_bonds_to_a_field_name_their_ports(client):
    elements = [{"name": "v1", "kind": "1"}, {"name": "v2", "kind": "1"},
                {"name": "m1", "kind": "I"}, {"name": "m2", "kind": "I"},
                {"name": "F", "kind": "C", "values": "stiffness = [[2, 1], [1, 3]]"}]
    bonds = [{"tail": "v1", "head": "m1"}, {"tail": "v2", "head": "m2"},
             {"tail": "v1", "head": "F", "head_port": 1},
             {"tail": "v2", "head": "F", "head_port": 2}]
    document = {"elements": elements, "bonds": bonds, "parameters": {"m1": 1, "m2": 1}}
    out = post(client, "linearize", {"document": document}).json()
    assert out["states"] == ["p_m1", "p_m2", "q_F_1", "q_F_2"]
    # dp/dt = -K q: the stiffness matrix, from the field's ports
    np.testing.assert_allclose(np.array(out["A"])[:2, 2:], [[-2, -1], [-1, -3]])
    bonds[3]["head_port"] = 1  # the same port twice
    answer = post(client, "analyse", {"document": document}).json()
    assert not answer["ok"] and answer["error"]["element"] == "F"


def test_a_vector_element_takes_its_size(client):
    document = {"elements": [{"name": "F", "kind": "Se", "size": 2},
                             {"name": "v", "kind": "1", "size": 2},
                             {"name": "m", "kind": "I", "size": 2,
                              "values": "mass = [[1, 0], [0, 4]]"}],
                "bonds": [{"tail": "F", "head": "v"}, {"tail": "v", "head": "m"}]}
    analysis = post(client, "analyse", {"document": document}).json()
    assert analysis["ok"] and analysis["states"] == ["p_m_1", "p_m_2"]
    document["elements"][2]["values"] = "mass = 3"  # a scalar where a matrix is needed
    analysis = post(client, "analyse", {"document": document}).json()
    assert not analysis["ok"] and analysis["error"]["element"] == "m"


def test_a_selection_grouped_into_a_submodel_simulates_as_before(client):
    document = msd_document(client)
    answer = post(client, "group", {"document": document, "elements": ["v", "m", "b", "k"],
                                    "model": "MSD", "instance": "sys"})
    assert answer.status_code == 200, answer.json()
    grouped = answer.json()["document"]
    assert grouped["submodels"].startswith("submodel MSD(port1)")
    assert [(e["kind"], e["name"]) for e in grouped["elements"]] == [("Se", "F"),
                                                                    ("MSD", "sys")]
    assert grouped["bonds"] == [{"tail": "F", "head": "sys", "tail_port": None,
                                 "head_port": "port1", "causality": None}]
    analysis = answer.json()["analysis"]
    assert analysis["ok"] and analysis["strokes"] == {"0": "head"}
    assert analysis["states"] == ["p_sys_m", "q_sys_k"]
    # the same responses as the flat model (Mughal's mass-spring-damper), states renamed
    flat = post(client, "simulate", {"document": document}).json()["series"]
    ours = post(client, "simulate", {"document": grouped}).json()["series"]
    np.testing.assert_allclose(ours["q_sys_k"], flat["q_k"], rtol=1e-9)
    np.testing.assert_allclose(ours["Fk"], flat["Fk"], rtol=1e-9)
    text = post(client, "save", {"document": grouped}).json()["text"]
    assert "submodel MSD(port1)" in text and "end" in text.split()
    assert "F -> MSD:sys.port1" in text
    reopened = loads(text)
    assert [s.name for s in reopened.system().states] == ["p_sys_m", "q_sys_k"]


@pytest.mark.parametrize("payload, words", [
    ({"elements": []}, "choose the elements"),
    ({"elements": ["nobody"]}, "no element"),
    ({"elements": ["m"], "model": "C"}, "already a kind"),
    ({"elements": ["m"], "instance": "F"}, "already named"),
    ({"elements": ["m"], "model": "1x"}, "not a name"),
])
def test_grouping_refuses_bad_requests_with_a_message(client, payload, words):
    request = {"document": msd_document(client), "model": "Sub", "instance": "s1"} | payload
    answer = post(client, "group", request)
    assert answer.status_code == 422 and words in answer.json()["error"]


@pytest.mark.parametrize("name, instances", [
    ("twin_motor_drive", [("Motor", "m1"), ("Motor", "m2")]),
    ("water_storage", [("ACMotor", "motor"), ("Shaft", "shaft"), ("Pump", "pump"),
                       ("Tank", "tank")]),
])
def test_models_with_submodels_open_as_their_instances(client, name, instances):
    text = (GALLERY / f"{name}.toml").read_text()
    document = post(client, "load", {"text": text}).json()["document"]
    models = submodel_ports(document["submodels"])
    assert [(e["kind"], e["name"]) for e in document["elements"]
            if e["kind"] in models] == instances
    ports = [b["tail_port"] or b["head_port"] for b in document["bonds"]]
    assert all(isinstance(p, str) for p in ports if p is not None)
    # saved and reopened, the same drawing and the same responses as the file
    saved = post(client, "save", {"document": document}).json()["text"]
    again = post(client, "load", {"text": saved}).json()["document"]
    assert again["elements"] == document["elements"] and again["bonds"] == document["bonds"]
    ours = post(client, "simulate", {"document": again}).json()["series"]
    expected = load(GALLERY / f"{name}.toml").simulate()
    for series in ours:
        np.testing.assert_allclose(ours[series], expected[series], rtol=1e-6, atol=1e-9)
