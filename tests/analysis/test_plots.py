"""Bode, pole-zero and response plots draw what the data say (Agg backend)."""

import sys

import numpy as np
import pytest

from bondsim import LinearSystem
from bondsim.analysis import bode, pole_zero_map, step_response
from bondsim.viz.plots import bode_plot, pole_zero_plot, response_plot

pytest.importorskip("matplotlib")

LAG = LinearSystem([[-10.0]], [[10.0]], [[1.0]], [[0.0]])


def test_bode_plot_lines_are_the_data():
    data = bode(LAG, np.logspace(-1, 3, 50))
    mag_ax, phase_ax = data.plot()
    line = mag_ax.get_lines()[0]
    np.testing.assert_allclose(line.get_ydata(), data.magnitude_db)
    np.testing.assert_allclose(phase_ax.get_lines()[0].get_ydata(), data.phase_deg)
    assert data.magnitude_db[0] == pytest.approx(0, abs=1e-3)
    assert data.phase_deg[-1] == pytest.approx(-90, abs=1)
    bode_plot(data)


@pytest.mark.parametrize("plot, make", [
    (bode_plot, "bondsim.analysis.bode"), (pole_zero_plot, "bondsim.analysis.pole_zero_map"),
    (response_plot, "bondsim.analysis.step_response"),
])
def test_plots_draw_data_not_systems(plot, make):
    """viz computes nothing (it imports no back end): a system is a TypeError naming the fix."""
    with pytest.raises(TypeError, match=f"got LinearSystem; compute it with {make}"):
        plot(LAG)


def test_pole_zero_plot():
    lin = LinearSystem([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[3.0, 2.0]], [[0.0]])
    ax = pole_zero_map(lin).plot()
    poles, zeros = ax.collections[:2]
    np.testing.assert_allclose(np.sort(poles.get_offsets()[:, 0]), [-2, -1])
    np.testing.assert_allclose(zeros.get_offsets()[:, 0], [-1.5])
    pole_zero_plot(pole_zero_map(lin))


def test_mimo_response_plot_labels_each_channel():
    lin = LinearSystem(-np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2)))
    ax = response_plot(step_response(lin, np.linspace(0, 3, 30)))
    assert len(ax.get_lines()) == 4
    assert ax.get_lines()[1].get_label() == "y0 <- u1"


def test_matplotlib_is_not_imported_by_bondsim_analysis():
    import subprocess

    code = ("import sys, bondsim, bondsim.analysis, bondsim.viz.plots; "
            "print('matplotlib' in sys.modules, 'control' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.split() == ["False", "False"]
