"""`Model`: a bond graph with the values, signals and settings a model file gives it."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..bondgraph.graph import BondGraph
from ..core.errors import ModelError

if TYPE_CHECKING:
    from ..core.system import System
    from ..simulate.result import SimResult

__all__ = ["Model", "SIMULATION_KEYS"]

#: the keys of a model's ``simulation`` settings, with their defaults
SIMULATION_KEYS: dict[str, Any] = {
    "t_start": 0.0,
    "t_end": 10.0,
    "points": 1001,
    "method": None,
    "rtol": 1e-6,
    "atol": 1e-9,
    "max_step": float("inf"),
}


@dataclass(eq=False)
class Model:
    """A bond graph with parameter values, units, initial states, input signals, outputs and
    simulation settings: what a model file holds (see `bondsim.io.load`).

    Attributes
    ----------
    graph : BondGraph
    name : str, optional
    description : str
    parameters : dict
        Parameter name -> value (a number or an expression text); they become the defaults of
        the `System`'s parameters, over those the bond-list text gives with ``param``.
    units : dict
        Name of a parameter, state, input, output (or ``t``) -> unit text, e.g. ``"N/m"``.
    initial : dict
        State name -> initial value.
    inputs : dict
        Input name -> signal text (``"step(1, t0=1)"``) or number.
    outputs : dict
        Output name -> expression (``"e(k)"``), added to the outputs the graph declares.
    simulation : dict
        Settings among ``t_start, t_end, points, method, rtol, atol, max_step``; missing ones
        take the defaults of `SIMULATION_KEYS`.
    text : str, optional
        The bond-list text the graph was read from, kept so that saving writes it as it was
        (comments included) while the graph is unchanged.
    source : str, optional
        The file the model was read from.

    Examples
    --------
    >>> bg = BondGraph.from_text("Se:E -> 1:a\\n1:a -> R:R\\n1:a -> C:C")
    >>> model = Model(bg, parameters={"R": 1.0, "C": 2.0}, initial={"q_C": 1.0},
    ...               simulation={"t_end": 4.0})
    >>> model.system().params
    {R: 1.0, C: 2.0}
    >>> round(float(model.simulate()["q_C"][-1]), 4)  # exp(-4 / (R*C))
    0.1353
    """

    graph: BondGraph
    name: str | None = None
    description: str = ""
    parameters: dict[str, Any] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)
    initial: dict[str, float] = field(default_factory=dict)
    inputs: dict[str, Any] = field(default_factory=dict)
    outputs: dict[str, str] = field(default_factory=dict)
    simulation: dict[str, Any] = field(default_factory=dict)
    text: str | None = None
    source: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.graph, BondGraph):
            raise ModelError(f"a Model holds a BondGraph, got {self.graph!r}")
        if self.name is None:
            self.name = self.graph.name
        unknown = set(self.simulation) - set(SIMULATION_KEYS)
        if unknown:
            raise ModelError(f"unknown simulation setting(s) {', '.join(sorted(unknown))}; "
                             f"expected {', '.join(SIMULATION_KEYS)}")

    def system(self) -> System:
        """The graph's state equations with this model's outputs and parameter values.

        Raises
        ------
        ModelError
            From the derivation, or for a parameter value the model does not use.
        """
        return _with_defaults(self.graph.state_equations(outputs=self.outputs or None),
                              self.parameters)

    def setting(self, key: str) -> Any:
        """A simulation setting, or its default.

        Examples
        --------
        >>> Model(BondGraph(), simulation={"t_end": 2}).setting("t_end")
        2
        """
        return self.simulation.get(key, SIMULATION_KEYS[key])

    def times(self, t_end: float | None = None) -> np.ndarray:
        """The output times of the settings (``points`` from ``t_start`` to ``t_end``).

        Examples
        --------
        >>> Model(BondGraph(), simulation={"t_end": 1, "points": 3}).times()
        array([0. , 0.5, 1. ])
        """
        end = self.setting("t_end") if t_end is None else t_end
        return np.linspace(float(self.setting("t_start")), float(end), int(self.setting("points")))

    def simulate(self, t: Any = None, **options: Any) -> SimResult:
        """`System.simulate` with this model's initial states, inputs and settings.

        Parameters
        ----------
        t : float or array, optional
            As `System.simulate` takes it; default from the settings.
        **options
            Override ``x0``, ``inputs``, ``params``, ``method``, ``rtol``, ``atol``,
            ``max_step`` or pass ``events``.
        """
        return self.system().simulate(self.times() if t is None else t,
                                      **(self._simulate_options() | options))

    def _simulate_options(self) -> dict[str, Any]:
        solver = {key: self.setting(key) for key in ("method", "rtol", "atol", "max_step")}
        return {"x0": dict(self.initial), "inputs": dict(self.inputs), **solver}

    def __repr__(self) -> str:
        return f"<Model {self.name or ''}{' ' if self.name else ''}of {self.graph!r}>"


def _with_defaults(system: System, values: Mapping[str, Any]) -> System:
    """`system` with its parameter defaults replaced by `values` (a new System)."""
    if not values:
        return system
    from ..core.expressions import parse_expression

    by_name = {s.name: s for s in system.params}
    unknown = [name for name in values if name not in by_name]
    if unknown:
        used = ", ".join(by_name) or "none"
        raise ModelError(f"parameter(s) {', '.join(unknown)} not used by the model "
                         f"(its parameters: {used})")
    return system.replace(params={
        by_name[name]: parse_expression(value) if isinstance(value, str) else value
        for name, value in values.items()})
