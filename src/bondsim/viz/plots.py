"""Response, Bode and pole-zero plots. matplotlib is imported inside each function only
(extra ``[plot]``), never at ``import bondsim``.

The functions draw data that a back end has computed (a simulation result, a time response,
frequency-response or pole-zero data); they compute nothing themselves, so that data flows
one way: ``analysis`` and ``simulate`` delegate their ``.plot()`` here, and nothing here
imports them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..core.errors import optional_import

__all__ = ["simulation_plot", "response_plot", "bode_plot", "pole_zero_plot"]


def _pyplot(feature: str):
    return optional_import("matplotlib.pyplot", "plot", feature)


def _require(data: Any, attributes: tuple[str, ...], what: str, make: str) -> None:
    if not all(hasattr(data, a) for a in attributes) or callable(getattr(data, attributes[0])):
        raise TypeError(f"{what} draws data computed beforehand, got {type(data).__name__}; "
                        f"compute it with {make}")


def simulation_plot(results: Any, names: Any = None, units: dict[str, str] | None = None,
                    labels: Any = None, axes: Any = None, title: str | None = None):
    """Signals of one or several simulations against time, one panel per unit.

    Parameters
    ----------
    results : SimResult or list of SimResult
        Several runs are overlaid, each signal in each run its own line.
    names : list of str, optional
        Signals to show; default the outputs, else the states.
    units : dict, optional
        Signal name -> unit for the axis labels (``"t"`` for time; default ``s``). Signals
        with the same unit share a panel.
    labels : list of str, optional
        One legend label per run (e.g. the parameter value of a sweep).
    axes : sequence of matplotlib Axes, optional
        One per unit group; new figure otherwise.
    title : str, optional

    Returns
    -------
    list of matplotlib.axes.Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import bondsim as bs
    >>> rc = bs.BondGraph.from_text("Se:E -> 1:a\\n1:a -> R:R1\\n1:a -> C:C1").state_equations()
    >>> runs = [rc.simulate(3, inputs={"E": 1}, params={"R1": r, "C1": 1}) for r in (1, 2)]
    >>> axes = simulation_plot(runs, ["q_C1"], units={"q_C1": "C"}, labels=["R=1", "R=2"])
    >>> axes[0].get_ylabel(), len(axes[0].lines)
    ('q_C1 [C]', 2)
    """
    runs = list(results) if isinstance(results, (list, tuple)) else [results]
    if not runs:
        raise TypeError("simulation_plot needs a result or a non-empty list of results")
    for run in runs:
        _require(run, ("t", "states"), "simulation_plot",
                 "system.simulate(t, ...)")
    plt = _pyplot("simulation_plot")
    units = units or {}
    first = runs[0]
    names = list(names) if names else list(first.outputs) or list(first.states)
    groups: dict[str, list[str]] = {}
    for name in names:
        groups.setdefault(units.get(name, ""), []).append(name)
    if axes is None:
        fig, grid = plt.subplots(len(groups), 1, sharex=True, squeeze=False,
                                 figsize=(7, 2.2 + 1.8 * len(groups)))
        axes = list(grid[:, 0])
    for ax, (unit, members) in zip(axes, groups.items()):
        for k, result in enumerate(runs):
            suffix = f" ({labels[k]})" if labels else (f" (run {k + 1})" if len(runs) > 1 else "")
            for name in members:
                ax.plot(result.t, result[name], label=f"{name}{suffix}")
        text = ", ".join(members)
        ax.set_ylabel(f"{text} [{unit}]" if unit else text)
        ax.grid(True)
        ax.legend(loc="best")
    axes[-1].set_xlabel(f"t [{units.get('t', 's')}]")
    if title:
        axes[0].set_title(title)
    return axes


def response_plot(response: Any, ax: Any = None, **kwargs: Any):
    """Each output of a time response against time.

    Parameters
    ----------
    response : bondsim.analysis.Response
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure otherwise.
    **kwargs
        Passed to ``Axes.plot``.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from bondsim import LinearSystem
    >>> from bondsim.analysis import step_response
    >>> lin = LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    >>> ax = response_plot(step_response(lin, np.linspace(0, 5, 50)))
    >>> ax.get_xlabel()
    't [s]'
    """
    _require(response, ("t", "y", "outputs", "inputs"), "response_plot",
             "bondsim.analysis.step_response(lin, t)")
    plt = _pyplot("response_plot")
    if ax is None:
        _, ax = plt.subplots()
    y = np.asarray(response.y)
    rows = y.reshape(-1, response.t.size)
    names = list(response.outputs)
    if rows.shape[0] != len(names):  # several experiments: name output <- input
        names = [f"{o} <- {i}" for o in response.outputs for i in response.inputs]
    for row, name in zip(rows, names):
        ax.plot(response.t, row, label=name, **kwargs)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("output")
    ax.set_title(f"{response.kind} response")
    ax.grid(True)
    if len(names) > 1:
        ax.legend()
    return ax


def bode_plot(data: Any, axes: Any = None, deg: bool = True, **kwargs: Any):
    """Magnitude (dB) and phase against log frequency.

    Parameters
    ----------
    data : FrequencyResponse
        From `bondsim.analysis.bode` (or `bondsim.analysis.frequency_response`).
    axes : pair of matplotlib.axes.Axes, optional
    deg : bool, optional
        Phase in degrees (default) or radians.
    **kwargs
        Passed to ``Axes.semilogx``.

    Returns
    -------
    tuple of matplotlib.axes.Axes
        Magnitude axes, phase axes.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from bondsim import LinearSystem
    >>> from bondsim.analysis import bode
    >>> mag_ax, phase_ax = bode_plot(bode(LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])))
    >>> mag_ax.get_ylabel()
    'magnitude [dB]'
    """
    _require(data, ("omega", "response", "inputs", "outputs"), "bode_plot",
             "bondsim.analysis.bode(lin)")
    plt = _pyplot("bode_plot")
    if axes is None:
        _, axes = plt.subplots(2, 1, sharex=True)
    mag_ax, phase_ax = axes
    response = data.response
    for i in range(response.shape[0]):
        for j in range(response.shape[1]):
            label = f"{data.outputs[i]} <- {data.inputs[j]}" if data.outputs else None
            g = response[i, j]
            with np.errstate(divide="ignore"):
                mag_ax.semilogx(data.omega, 20 * np.log10(np.abs(g)), label=label, **kwargs)
            phase = np.unwrap(np.angle(g))
            phase_ax.semilogx(data.omega, np.degrees(phase) if deg else phase, **kwargs)
    mag_ax.set_ylabel("magnitude [dB]")
    phase_ax.set_ylabel("phase [deg]" if deg else "phase [rad]")
    phase_ax.set_xlabel("ω [rad/s]")
    for ax in axes:
        ax.grid(True, which="both")
    if response.shape[0] * response.shape[1] > 1:
        mag_ax.legend()
    return mag_ax, phase_ax


def pole_zero_plot(data: Any, ax: Any = None, **kwargs: Any):
    """Poles (x) and zeros (o) in the complex s-plane.

    Parameters
    ----------
    data : PoleZeroMap
        From `bondsim.analysis.pole_zero_map`.
    ax : matplotlib.axes.Axes, optional
    **kwargs
        Passed to ``Axes.scatter``.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from bondsim import LinearSystem
    >>> from bondsim.analysis import pole_zero_map
    >>> lin = LinearSystem([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[3.0, 2.0]], [[0.0]])
    >>> pole_zero_plot(pole_zero_map(lin)).get_xlabel()
    'Re s'
    """
    _require(data, ("poles", "zeros"), "pole_zero_plot", "bondsim.analysis.pole_zero_map(lin)")
    plt = _pyplot("pole_zero_plot")
    if ax is None:
        _, ax = plt.subplots()
    ax.scatter(data.poles.real, data.poles.imag, marker="x", label="poles", **kwargs)
    if data.zeros.size:
        ax.scatter(data.zeros.real, data.zeros.imag, marker="o", facecolors="none",
                   edgecolors="C1", label="zeros", **kwargs)
    ax.axhline(0, color="0.6", linewidth=0.8)
    ax.axvline(0, color="0.6", linewidth=0.8)
    ax.set_xlabel("Re s")
    ax.set_ylabel("Im s")
    ax.grid(True)
    ax.legend()
    return ax
