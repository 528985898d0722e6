"""Heat transfer components: ports carry temperature ``T`` and heat flow ``Q`` (into the port).

Heat is energy: a heat capacity stores ``C*T`` and sources and reservoirs supply heat flows,
while conduction only moves heat (nothing is dissipated), for
``SimResult.energy_balance``.
"""

from __future__ import annotations

from ..component import Component
from ..connectors import THERMAL
from ..interfaces import PartialElement1D

__all__ = ["HeatCapacitor", "ThermalConductor", "FixedTemperature", "HeatFlowSource"]


class HeatCapacitor(Component):
    """A lumped heat capacity ``C*der(T) = port.Q``; state ``<name>_T``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``C`` (default 1.0): a number, a sympy expression or expression text.

    Examples
    --------
    >>> HeatCapacitor("body", C=450.0).states
    [T]
    """

    parameters = {"C": 1.0}

    def build(self) -> None:
        port = self.add_port("port", THERMAL)
        T = self.state("T")
        self.equation(port.T, T)
        self.equation(self.param("C") * self.der(T), port.Q)
        self.energy("stored", "C*T")


class ThermalConductor(PartialElement1D):
    """Conduction ``Q = G*(a.T - b.T)`` from port ``a`` to port ``b``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``G`` (default 1.0): a number, a sympy expression or expression text.

    Examples
    --------
    >>> str(ThermalConductor("wall", G=2).equations[-1])
    'Q = G*dT'
    """

    parameters = {"G": 1.0}

    def build(self) -> None:
        super().build()
        self.equation(self.Q, self.param("G") * self.dT)


class FixedTemperature(Component):
    """A port held at the temperature ``T0`` (ambient).

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``T0`` (default 293.15): a number, a sympy expression or expression text.

    Examples
    --------
    >>> FixedTemperature("ambient", T0=293.15).values
    {'T0': 293.15}
    """

    parameters = {"T0": 293.15}

    def build(self) -> None:
        self.equation(self.add_port("port", THERMAL).T, self.param("T0"))
        self.energy("supplied", "-port_Q")


class HeatFlowSource(Component):
    """A heat flow ``Q`` delivered out of its port; an input named after the source unless
    given.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``Q`` (an input when not given): a number, a sympy expression or expression text.

    Examples
    --------
    >>> HeatFlowSource("heater").signals
    ('Q',)
    """

    parameters = {"Q": None}
    signals = ("Q",)

    def build(self) -> None:
        self.equation(self.add_port("port", THERMAL).Q, -self.param("Q"))
        self.energy("supplied", "Q")
