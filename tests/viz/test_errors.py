"""viz errors by kind: a missing matplotlib is `MissingDependency` naming the extra, a wrong
argument type a `TypeError` naming what was expected."""

import sys

import numpy as np
import pytest

from bondsim import BondGraph, LinearSystem
from bondsim.analysis import bode, pole_zero_map, step_response
from bondsim.core.errors import BondsimError, MissingDependency
from bondsim.viz.drawing import draw, layout
from bondsim.viz.plots import bode_plot, pole_zero_plot, response_plot, simulation_plot

LAG = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
RC = "Se:E -> 1:a\n1:a -> R:R1\n1:a -> C:C1"


@pytest.fixture
def no_matplotlib(monkeypatch):
    for name in ("matplotlib", "matplotlib.pyplot", "matplotlib.figure", "matplotlib.patches"):
        monkeypatch.setitem(sys.modules, name, None)  # makes `import name` fail


@pytest.mark.parametrize("plot", [
    lambda: bode_plot(bode(LAG, np.logspace(-1, 1, 5))),
    lambda: pole_zero_plot(pole_zero_map(LAG)),
    lambda: response_plot(step_response(LAG, np.linspace(0, 1, 5))),
    lambda: simulation_plot(BondGraph.from_text(RC).state_equations().simulate(
        1, inputs={"E": 1}, params={"R1": 1, "C1": 1})),
], ids=["bode", "pole-zero", "response", "simulation"])
def test_plots_without_matplotlib_name_the_extra(no_matplotlib, plot):
    with pytest.raises(MissingDependency, match=r"pip install 'bondsim\[plot\]'") as caught:
        plot()
    assert isinstance(caught.value, ImportError) and isinstance(caught.value, BondsimError)


def test_png_drawing_without_matplotlib_names_the_extra(no_matplotlib, tmp_path):
    graph = BondGraph.from_text(RC)
    with pytest.raises(MissingDependency, match="a PNG drawing needs the 'matplotlib' package"):
        draw(graph, tmp_path / "rc.png", engine="layered")
    draw(graph, tmp_path / "rc.svg", engine="layered")  # SVG is written without matplotlib
    assert (tmp_path / "rc.svg").read_text().startswith("<svg")


@pytest.mark.parametrize("call, expected", [
    (lambda: draw("Se:E -> 1:a"), "draw needs a BondGraph, got str"),
    (lambda: layout(None), "layout needs a BondGraph, got NoneType"),
    (lambda: draw(BondGraph.from_text(RC), path=3), "path must be a file name"),
    (lambda: simulation_plot([]), "non-empty list"),
    (lambda: simulation_plot(LAG), "got LinearSystem; compute it with system.simulate"),
])
def test_wrong_argument_types(call, expected):
    with pytest.raises(TypeError, match=expected):
        call()
