"""End to end in a real browser: Debian's chromium, driven by Selenium through chromedriver.

Build the mass-spring-damper by clicking and dragging, see the causal strokes, introduce a
causal conflict and fix it, simulate and compare the plotted data with System.simulate,
save, reopen. A screenshot of each step goes to a temporary folder (printed at the end).
Without chromium or chromedriver the test fails: .ci/run installs them.
"""

import json
import os
import shutil
import socket
import threading
import time

import numpy as np
import pytest

pytest.importorskip("uvicorn")
webdriver = pytest.importorskip("selenium.webdriver")
from selenium.webdriver.common.action_chains import ActionChains  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.common.keys import Keys  # noqa: E402

from bondsim import BondGraph  # noqa: E402
from bondsim.edit import create_app, editor_url, new_token  # noqa: E402
from bondsim.io import loads  # noqa: E402

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")


@pytest.fixture(scope="module")
def server():
    import uvicorn

    token = new_token()
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    config = uvicorn.Config(create_app(token), host="127.0.0.1", port=port, log_level="error")
    srv = uvicorn.Server(config)
    thread = threading.Thread(target=srv.run, daemon=True)
    thread.start()
    for _ in range(200):
        if srv.started:
            break
        time.sleep(0.05)
    yield editor_url(port, token)
    srv.should_exit = True
    thread.join(10)


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    if not (CHROMIUM and DRIVER):
        pytest.fail("the editor's browser test needs Debian's chromium and chromium-driver: "
                    "apt-get install chromium chromium-driver (.ci/run installs them)")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--window-size=1400,900",
                 f"--user-data-dir={tmp_path_factory.mktemp('chromium')}"):
        options.add_argument(flag)
    driver = webdriver.Chrome(options=options,
                              service=webdriver.ChromeService(executable_path=DRIVER))
    driver.set_script_timeout(30)
    yield driver
    driver.quit()


def wait(driver, condition, what, timeout=20.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = driver.execute_script(f"return ({condition});")
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}: {condition}")


def analysed(driver):
    """Wait until the page shows the analysis of its latest edit."""
    return wait(driver, "window.bondsimEditor.analysed === window.bondsimEditor.version && "
                        "window.bondsimEditor.analysis", "the analysis of the last edit")


def test_build_simulate_save_reopen(server, browser, tmp_path):
    shots = tmp_path / "screenshots"
    shots.mkdir()
    step = iter(range(1, 100))

    def shot(name):
        browser.save_screenshot(str(shots / f"{next(step):02d}-{name}.png"))

    browser.get(server)
    wait(browser, "document.body.dataset.ready === 'true'", "the page")
    canvas = browser.find_element(By.ID, "canvas")
    size = canvas.size
    actions = ActionChains(browser)

    def place(kind, x, y):  # x, y from the canvas's top-left corner
        browser.find_element(By.CSS_SELECTOR, f"#palette [data-kind='{kind}']").click()
        actions.move_to_element_with_offset(canvas, x - size["width"] // 2,
                                            y - size["height"] // 2).click().perform()

    def element(name):
        analysed(browser)  # the page redraws when an analysis arrives
        return browser.find_element(By.CSS_SELECTOR, f"[data-element='{name}']")

    def bond(a, b):
        ActionChains(browser).click_and_hold(element(a)).move_to_element(element(b)) \
            .release().perform()

    # 1. place Se, 1, I, R, C by clicking the palette and the canvas
    for kind, x, y in (("Se", 120, 250), ("1", 300, 250), ("I", 480, 150), ("R", 480, 250),
                       ("C", 480, 350)):
        place(kind, x, y)
    names = browser.execute_script("return window.bondsimEditor.doc.elements.map(e => e.name)")
    assert names == ["Se1", "j1_1", "I1", "R1", "C1"]
    # 2. bonds by dragging from element to element
    browser.find_element(By.ID, "tool-bond").click()
    for a, b in (("Se1", "j1_1"), ("j1_1", "I1"), ("j1_1", "R1"), ("j1_1", "C1")):
        bond(a, b)
    browser.find_element(By.ID, "tool-select").click()
    analysis = analysed(browser)
    assert analysis["ok"], analysis
    shot("built")
    # 3. the strokes: Se gives effort to the junction, I:m takes effort (integral
    # causality), R and C take flow, so their strokes sit at the junction's end
    strokes = {int(g.get_attribute("data-bond")):
               g.find_element(By.CSS_SELECTOR, "[data-stroke]").get_attribute("data-stroke")
               for g in browser.find_elements(By.CSS_SELECTOR, "#bonds [data-bond]")}
    assert strokes == {0: "head", 1: "head", 2: "tail", 3: "tail"}
    assert analysis["states"] == ["p_I1", "q_C1"]
    # the state equations as MathML, laid out by the browser: a row an equation
    equations = browser.find_element(By.ID, "equations")
    assert len(equations.find_elements(By.CSS_SELECTOR, "math mtr")) == 2
    assert equations.find_elements(By.CSS_SELECTOR, "math mfrac msub")
    assert "p_I1" not in equations.text  # typeset, not the LaTeX source
    # reversing a bond is one click on its middle; a second click restores it
    handle = browser.find_element(By.CSS_SELECTOR, "[data-reverse='2']")
    handle.click()
    analysed(browser)
    assert browser.execute_script("return window.bondsimEditor.doc.bonds[2]")["tail"] == "R1"
    browser.find_element(By.CSS_SELECTOR, "[data-reverse='2']").click()
    analysis = analysed(browser)
    assert browser.execute_script("return window.bondsimEditor.doc.bonds[2]")["tail"] == "j1_1"
    assert analysis["ok"] and analysis["strokes"]["2"] == "tail"
    # 4. a causal conflict: two flow sources on the 1-junction
    place("Sf", 120, 420)
    place("Sf", 120, 80)
    browser.find_element(By.ID, "tool-bond").click()
    bond("Sf1", "j1_1")
    bond("Sf2", "j1_1")
    browser.find_element(By.ID, "tool-select").click()
    analysis = analysed(browser)
    assert not analysis["ok"]
    box = browser.find_element(By.ID, "error-box")
    assert box.is_displayed() and "flow" in box.text, box.text
    faults = browser.find_elements(By.CSS_SELECTOR, ".node.fault")
    assert len(faults) == 1, analysis["error"]
    shot("conflict")

    def delete(name):
        element(name).click()
        wait(browser, f"window.bondsimEditor.selection?.name === '{name}'", "the selection")
        browser.find_element(By.TAG_NAME, "body").send_keys(Keys.DELETE)
        return analysed(browser)

    # one flow source left: the mass is in derivative causality, highlighted
    analysis = delete("Sf2")
    assert analysis["ok"] and analysis["derivative"] == ["I1"]
    assert element("I1").get_attribute("class").split() == ["node", "derivative"]
    shot("derivative")
    # fixed by deleting the second source as well
    analysis = delete("Sf1")
    assert analysis["ok"] and not box.is_displayed() and analysis["derivative"] == []
    assert len(browser.find_elements(By.CSS_SELECTOR, "[data-stroke]")) == 4
    # undo brings the conflict back, redo removes it again
    browser.find_element(By.ID, "undo").click()
    assert analysed(browser)["derivative"] == ["I1"]
    browser.find_element(By.ID, "redo").click()
    assert analysed(browser)["derivative"] == []
    # 5. parameters and the input in the side panel
    for name, value in (("I1", "1"), ("R1", "0.4"), ("C1", "0.25")):
        field = browser.find_element(By.CSS_SELECTOR, f"#params input[data-name='{name}']")
        field.clear()
        field.send_keys(value, Keys.TAB)
        analysed(browser)
    field = browser.find_element(By.CSS_SELECTOR, "#sim-inputs input[data-name='Se1']")
    field.send_keys("step(1, t0=1)", Keys.TAB)
    analysed(browser)
    t_end = browser.find_element(By.ID, "t-end")
    t_end.clear()
    t_end.send_keys("8", Keys.TAB)
    analysed(browser)
    # 6. simulate: the plotted data equals System.simulate on the same grid
    browser.find_element(By.ID, "simulate").click()
    result = wait(browser, "window.bondsimEditor.result", "the simulation")
    browser.execute_script("document.getElementById('plot').scrollIntoView()")
    shot("simulated")
    lines = browser.find_elements(By.CSS_SELECTOR, "#plot polyline")
    assert {line.get_attribute("data-series") for line in lines} == {"p_I1", "q_C1"}
    assert all(len(line.get_attribute("points").split()) == len(result["t"]) for line in lines)
    graph = BondGraph.from_text("Se:F -> 1:v\n1:v -> I:m\n1:v -> R:b\n1:v -> C:k")
    expected = graph.state_equations().simulate(
        np.array(result["t"]), inputs={"F": "step(1, t0=1)"},
        params={"m": 1.0, "b": 0.4, "k": 0.25})
    np.testing.assert_allclose(result["series"]["p_I1"], expected["p_m"], rtol=1e-5,
                               atol=1e-8)
    np.testing.assert_allclose(result["series"]["q_C1"], expected["q_k"], rtol=1e-5,
                               atol=1e-8)
    assert result["t"][-1] == 8.0 and result["energy_residual"] < 1e-3
    # the CSV the button downloads: a header and one row per time
    text = browser.execute_async_script(
        "const done = arguments[0]; const r = window.bondsimEditor.result;"
        "done(window.bondsimEditor.csv(r.t, r.series));")
    rows = text.strip().split("\n")
    assert rows[0] == "t,p_I1,q_C1,Se1" and len(rows) == len(result["t"]) + 1
    np.testing.assert_allclose([float(r.split(",")[2]) for r in rows[1:]],
                               result["series"]["q_C1"])
    assert browser.find_element(By.ID, "csv").is_enabled()
    # zoom with the wheel, pan by dragging the background
    scale = browser.execute_script("return window.bondsimEditor.view.scale")
    browser.execute_script(
        "document.getElementById('canvas').dispatchEvent(new WheelEvent('wheel', "
        "{deltaY: -300, clientX: 300, clientY: 300, bubbles: true, cancelable: true}));")
    assert browser.execute_script("return window.bondsimEditor.view.scale") > scale
    before = browser.execute_script("return {...window.bondsimEditor.view}")
    actions.move_to_element_with_offset(canvas, size["width"] // 2 - 30,
                                        size["height"] // 2 - 30).click_and_hold() \
        .move_by_offset(-50, -20).release().perform()
    after = browser.execute_script("return window.bondsimEditor.view")
    assert (after["x"] - before["x"], after["y"] - before["y"]) == pytest.approx((-50, -20))
    browser.find_element(By.ID, "fit").click()
    # linearized on request: A, B, C, D, poles
    browser.find_element(By.ID, "linearize").click()
    linear = wait(browser, "document.getElementById('linear').textContent", "the linear model")
    assert "poles:" in linear and "A =" in linear
    typeset = {m.get_attribute("data-math") for m in
               browser.find_elements(By.CSS_SELECTOR, "#linear .math")
               if m.find_elements(By.CSS_SELECTOR, "math")}
    assert {"A", "B", "C", "D", "poles"} <= typeset
    # 7. move an element, save, reopen the file: the drawing comes back as drawn
    ActionChains(browser).click_and_hold(element("C1")).move_by_offset(40, 30).release() \
        .perform()
    moved = browser.execute_script(
        "return window.bondsimEditor.doc.elements.find(e => e.name === 'C1')")
    browser.find_element(By.ID, "save").click()
    saved = wait(browser, "window.bondsimEditor.saved", "the saved model")
    model = loads(saved)
    assert [s.name for s in model.system().states] == ["p_I1", "q_C1"]
    assert model.inputs == {"Se1": "step(1, t0=1)"} and model.parameters["R1"] == 0.4
    path = tmp_path / "msd.toml"
    path.write_text(saved)
    browser.execute_script("window.bondsimEditor.doc = {elements: [], bonds: []};")
    browser.find_element(By.ID, "open-file").send_keys(str(path))
    wait(browser, "window.bondsimEditor.doc.elements.length === 5", "the reopened model")
    again = browser.execute_script(
        "return window.bondsimEditor.doc.elements.find(e => e.name === 'C1')")
    assert (again["x"], again["y"]) == (moved["x"], moved["y"])
    assert analysed(browser)["ok"]
    shot("reopened")
    # rename in the side panel: the bonds and the parameter follow
    element("I1").click()
    wait(browser, "window.bondsimEditor.selection?.name === 'I1'", "the selection")
    name = browser.find_element(By.ID, "el-name")
    name.clear()
    name.send_keys("m", Keys.TAB)
    analysis = analysed(browser)
    assert analysis["ok"] and analysis["states"] == ["p_m", "q_C1"]
    assert browser.execute_script("return window.bondsimEditor.doc.parameters")["m"] == 1.0
    errors = [entry for entry in browser.get_log("browser") if entry["level"] == "SEVERE"]
    assert not errors, json.dumps(errors)
    print(f"screenshots in {shots}")
    if os.environ.get("BONDSIM_SCREENSHOTS"):  # keep them: BONDSIM_SCREENSHOTS=folder
        shutil.copytree(shots, os.environ["BONDSIM_SCREENSHOTS"], dirs_exist_ok=True)


def ladder_text(n):
    """An RLC ladder of n sections as bond-list text: 5n + 1 elements."""
    lines, previous = ["Se:E"], "E"
    for i in range(1, n + 1):
        lines += [f"{previous} -> 1:s{i}", f"s{i} -> R:R{i}", f"s{i} -> I:L{i}",
                  f"s{i} -> 0:p{i}", f"p{i} -> C:C{i}"]
        previous = f"p{i}"
    return "\n".join(lines)


class Page:
    """Clicks and drags on the editor's canvas, positions from its top-left corner."""

    def __init__(self, browser, url):
        browser.get(url)
        wait(browser, "document.body.dataset.ready === 'true'", "the page")
        self.browser = browser
        self.canvas = browser.find_element(By.ID, "canvas")
        self.size = self.canvas.size

    def place(self, entry, x, y):
        self.browser.find_element(By.CSS_SELECTOR, f"#palette [data-kind='{entry}']").click()
        ActionChains(self.browser).move_to_element_with_offset(
            self.canvas, x - self.size["width"] // 2, y - self.size["height"] // 2) \
            .click().perform()
        return self.browser.execute_script("return window.bondsimEditor.selection.name")

    def element(self, name):
        analysed(self.browser)
        return self.browser.find_element(By.CSS_SELECTOR, f"[data-element='{name}']")

    def connect(self, *pairs):
        self.browser.find_element(By.ID, "tool-bond").click()
        for a, b in pairs:
            ActionChains(self.browser).click_and_hold(self.element(a)) \
                .move_to_element(self.element(b)).release().perform()
        self.browser.find_element(By.ID, "tool-select").click()
        return analysed(self.browser)

    def values(self, name, text):
        self.element(name).click()
        wait(self.browser, f"window.bondsimEditor.selection?.name === '{name}'", "selection")
        field = self.browser.find_element(By.ID, "el-values")
        field.clear()
        field.send_keys(text, Keys.TAB)
        return analysed(self.browser)

    def doc(self):
        return self.browser.execute_script("return window.bondsimEditor.doc")


def test_blocks_links_fields_vectors_and_the_time_to_strokes(server, browser, tmp_path):
    page = Page(browser, server)
    # 1. a speed loop: MSe drives a mass, Df reads its speed, a Gain feeds it back
    names = [page.place(kind, x, y) for kind, x, y in
             (("MSe", 100, 120), ("1", 260, 120), ("I", 420, 60), ("Df", 420, 200),
              ("Gain", 260, 280))]
    assert names == ["MSe1", "j1_1", "I1", "Df1", "Gain1"]
    analysis = page.connect(("MSe1", "j1_1"), ("j1_1", "I1"), ("j1_1", "Df1"),
                            ("Df1", "Gain1"), ("Gain1", "MSe1"))
    bonds = page.doc()["bonds"]
    assert [bool(b.get("link")) for b in bonds] == [False, False, False, True, True]
    links = browser.find_elements(By.CSS_SELECTOR, "#bonds [data-link] line.body")
    assert len(links) == 2 and all(line.get_attribute("marker-end") == "url(#sig)"
                                   for line in links)
    assert analysis["ok"], analysis
    assert len(browser.find_elements(By.CSS_SELECTOR, "[data-stroke]")) == 2
    page.values("Gain1", "gain = -2")
    field = browser.find_element(By.CSS_SELECTOR, "#params input[data-name='I1']")
    field.clear()
    field.send_keys("0.5", Keys.TAB)
    assert analysed(browser)["ok"]
    browser.find_element(By.ID, "linearize").click()
    linear = wait(browser, "window.bondsimEditor.linear", "the linear model")
    assert linear["A"] == [[-4.0]]  # dp/dt = -2 p/m, m = 0.5
    # a declared input drawn from the palette drives an integrator through a link
    page.place("input", 100, 380)
    page.place("Integrator", 260, 380)
    analysis = page.connect(("u1", "Integrator1"))
    assert page.doc()["bonds"][-1] == {"tail": "u1", "head": "Integrator1", "link": True}
    assert analysis["ok"] and "x_Integrator1" in analysis["states"], analysis
    assert "u1" in analysis["inputs"]
    # 2. a 2-port C field between two masses: the bonds take ports .1 and .2 as drawn
    page.place("C field", 600, 300)
    for kind, x, y in (("1", 560, 420), ("1", 700, 420), ("I", 560, 520), ("I", 700, 520)):
        page.place(kind, x, y)
    analysis = page.connect(("j1_2", "I2"), ("j1_3", "I3"), ("j1_2", "C1"), ("j1_3", "C1"))
    ports = [(b["head"], b["head_port"]) for b in page.doc()["bonds"][-2:]]
    assert ports == [("C1", 1), ("C1", 2)]
    assert {t.text for t in browser.find_elements(By.CSS_SELECTOR, "#bonds text.port")} \
        == {".1", ".2"}
    # its stiffness matrix typed into the side panel's 2 x 2 grid
    page.element("C1").click()
    wait(browser, "window.bondsimEditor.selection?.name === 'C1'", "selection")
    for (row, col), value in {(0, 0): "2", (0, 1): "1", (1, 0): "1", (1, 1): "3"}.items():
        cell = browser.find_element(By.CSS_SELECTOR,
                                    f"#el-matrix input[data-row='{row}'][data-col='{col}']")
        cell.send_keys(value, Keys.TAB)
    analysis = analysed(browser)
    values = browser.execute_script(
        "return window.bondsimEditor.doc.elements.find(e => e.name === 'C1').values")
    assert values == "stiffness = [[2, 1], [1, 3]]"
    assert analysis["ok"] and {"q_C1_1", "q_C1_2"} <= set(analysis["states"]), analysis
    # the port of a bond is changed in its panel: two bonds on port 1 are an error at C1
    index = next(i for i, b in enumerate(page.doc()["bonds"])
                 if (b["tail"], b["head"]) == ("j1_3", "C1"))
    hit = browser.find_element(By.CSS_SELECTOR, f"[data-bond-hit='{index}']")
    scale = browser.execute_script("return window.bondsimEditor.view.scale")
    x1, y1, x2, y2 = (float(hit.get_attribute(a)) for a in ("x1", "y1", "x2", "y2"))
    ActionChains(browser).move_to_element_with_offset(  # a quarter along, off the handle
        hit, int((x1 - x2) / 4 * scale), int((y1 - y2) / 4 * scale)).click().perform()
    wait(browser, "window.bondsimEditor.selection?.type === 'bond'", "the bond selected")
    port = browser.find_element(By.ID, "bond-head-port")
    port.send_keys(Keys.CONTROL, "a")  # one edit (clear() would be another)
    port.send_keys("1", Keys.TAB)
    analysis = analysed(browser)
    assert not analysis["ok"] and analysis["error"]["element"] == "C1"
    browser.find_element(By.ID, "undo").click()
    analysis = analysed(browser)
    assert analysis["ok"], (analysis, page.doc()["bonds"])
    for name in ("I2", "I3"):
        field = browser.find_element(By.CSS_SELECTOR, f"#params input[data-name='{name}']")
        field.send_keys("1", Keys.TAB)
        analysed(browser)
    browser.find_element(By.ID, "linearize").click()
    wait(browser, "window.bondsimEditor.linear?.A?.length === 6", "the linear model")
    browser.execute_script("document.getElementById('linear').scrollIntoView()")
    browser.save_screenshot(str(tmp_path / "blocks-and-field.png"))
    # 3. group a mass and its junction into a submodel: Ctrl-click both, Group, a name
    for name in ("j1_3", "I3"):
        ActionChains(browser).key_down(Keys.CONTROL).click(page.element(name)) \
            .key_up(Keys.CONTROL).perform()
    assert browser.execute_script("return window.bondsimEditor.selection.names") \
        == ["j1_3", "I3"]
    browser.find_element(By.ID, "group").click()
    prompt = browser.switch_to.alert
    prompt.send_keys("Mass")
    prompt.accept()
    wait(browser, "window.bondsimEditor.doc.submodels", "the submodel")
    analysis = analysed(browser)
    assert analysis["ok"] and "p_mass1_I3" in analysis["states"], analysis
    instance = page.element("mass1")
    assert "instance" in instance.get_attribute("class") and instance.text == "Mass:mass1"
    assert {t.text for t in browser.find_elements(By.CSS_SELECTOR, "#bonds text.port")} \
        >= {".port1"}
    browser.find_element(By.ID, "save").click()
    saved = wait(browser, "window.bondsimEditor.saved", "the saved model")
    assert "submodel Mass(port1)" in saved and "Mass:mass1" in saved
    # 4. a vector size in the side panel
    page.element("I1").click()
    size = browser.find_element(By.ID, "el-size")
    size.send_keys("2", Keys.TAB)
    analysed(browser)
    assert "I:I1[2]" in page.element("I1").text
    browser.find_element(By.ID, "undo").click()
    analysed(browser)
    # 5. a 51-element RLC ladder: the time from an edit to its strokes on the page
    browser.execute_script("window.bondsimEditor.open(arguments[0], 'bonds');", ladder_text(10))
    wait(browser, "window.bondsimEditor.doc.elements.length === 51", "the ladder")
    analysed(browser)
    before = browser.execute_script("return window.bondsimEditor.version")
    browser.find_element(By.CSS_SELECTOR, "[data-reverse='4']").click()
    wait(browser, f"window.bondsimEditor.stroked === {before + 1}", "the strokes")
    analysed(browser)
    timing = wait(browser, "window.bondsimEditor.timings.find(r => r.version === "
                  f"{before + 1} && r.equations)", "the timing")
    print(f"51 elements: strokes drawn {timing['strokes']:.0f} ms after the edit, "
          f"equations {timing['equations']:.0f} ms (benchmarks/edit_browser.py measures it)")
    errors = [entry for entry in browser.get_log("browser") if entry["level"] == "SEVERE"]
    assert not errors, json.dumps(errors)
    if os.environ.get("BONDSIM_SCREENSHOTS"):
        shutil.copy(tmp_path / "blocks-and-field.png", os.environ["BONDSIM_SCREENSHOTS"])


def test_a_model_that_is_not_a_bond_graph_opens_in_the_equations_view(server, browser, tmp_path):
    from pathlib import Path

    from bondsim.io import load

    path = Path(__file__).resolve().parents[2] / "examples" / "gallery" / "two_link_arm.toml"
    text = path.read_text()
    page = Page(browser, server)
    browser.find_element(By.ID, "open-file").send_keys(str(path))
    wait(browser, "window.bondsimEditor.doc.kind === 'equations'", "the equation model")
    analysis = analysed(browser)
    assert analysis["ok"] and analysis["states"] == ["q1", "q2", "q1_dot", "q2_dot"]
    # no drawing: the canvas is hidden, a note says why, the file text is in its box
    assert not page.canvas.is_displayed()
    note = browser.find_element(By.ID, "text-note")
    assert note.is_displayed() and "not a bond graph" in note.text
    assert browser.find_element(By.ID, "model-text").get_attribute("value") == text
    assert browser.find_elements(By.CSS_SELECTOR, "#equations math mtr")
    assert not browser.find_element(By.ID, "export-svg").is_enabled()
    # edit the text: a stiffer Cartesian spring, applied and linearized
    stiffer = text.replace("K = { value = 50.0", "K = { value = 200.0", 1)
    assert stiffer != text
    box = browser.find_element(By.ID, "model-text")
    browser.execute_script("arguments[0].value = arguments[1];", box, stiffer)
    browser.find_element(By.ID, "apply-text").click()
    wait(browser, f"window.bondsimEditor.doc.text.length === {len(stiffer)}", "the edit")
    assert analysed(browser)["ok"]
    browser.find_element(By.ID, "linearize").click()
    wait(browser, "window.bondsimEditor.linear?.A?.length === 4", "the linear model")
    # simulate: the page's data is Model.simulate's of the edited file
    t_end = browser.find_element(By.ID, "t-end")
    t_end.clear()
    t_end.send_keys("1", Keys.TAB)
    browser.find_element(By.ID, "simulate").click()
    wait(browser, "window.bondsimEditor.result", "the simulation")
    result = browser.execute_script("return window.bondsimEditor.result")
    model = loads(stiffer)
    expected = model.simulate(np.asarray(result["t"]))
    np.testing.assert_allclose(result["series"]["q2"], expected["q2"], rtol=1e-5, atol=1e-8)
    assert browser.find_element(By.ID, "csv").is_enabled()
    csv = browser.execute_script("const r = window.bondsimEditor.result; "
                                 "return window.bondsimEditor.csv(r.t, r.series);")
    assert csv.splitlines()[0].startswith("t,") and "q1" in csv.splitlines()[0]
    assert browser.find_elements(By.CSS_SELECTOR, "#plot path, #plot polyline")
    browser.save_screenshot(str(tmp_path / "equations-view.png"))
    # save writes the edited text, read by the same loader; a bond graph brings the canvas back
    browser.find_element(By.ID, "save").click()
    assert wait(browser, "window.bondsimEditor.saved", "the saved model") == stiffer
    assert load(path).kind == "equations"
    browser.execute_script("window.bondsimEditor.open(arguments[0], 'bonds');",
                           "Se:F -> 1:v\n1:v -> I:m")
    wait(browser, "window.bondsimEditor.doc.elements?.length === 3", "the bond graph")
    assert page.canvas.is_displayed()
    assert not browser.find_element(By.ID, "text-view").is_displayed()
    errors = [entry for entry in browser.get_log("browser") if entry["level"] == "SEVERE"]
    assert not errors, json.dumps(errors)
