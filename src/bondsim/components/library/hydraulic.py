"""Hydraulic components: ports carry pressure ``p`` and volume flow ``q`` (into the port).

Pressures are gauge pressures (relative to ambient); two-port components have the pressure
drop ``dp = a.p - b.p`` and the flow ``q`` from ``a`` to ``b``. Every component declares its
energy terms (hydraulic energy ``p*dV``) for ``SimResult.energy_balance``.
"""

from __future__ import annotations

import sympy

from ..component import Component
from ..connectors import HYDRAULIC
from ..interfaces import PartialTwoPort

__all__ = ["Volume", "Tank", "Orifice", "LinearOrifice", "PipeInertance", "FixedPressure",
           "PressureSource", "FlowSource"]


class Volume(Component):
    """A hydraulic capacitance ``C*der(p) = port.q``; state ``<name>_p``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``C`` (default 1.0): a number, a sympy expression or expression text.

    Examples
    --------
    >>> Volume("V1", C=1e-9).states
    [p]
    """

    parameters = {"C": 1.0}

    def build(self) -> None:
        port = self.add_port("port", HYDRAULIC)
        p = self.state("p")
        self.equation(port.p, p)
        self.equation(self.param("C") * self.der(p), port.q)
        self.energy("stored", "C*p**2/2")


class Tank(Component):
    """An open tank of area ``A``: ``A*der(h) = port.q``, ``port.p = rho*g*h``; state
    ``<name>_h``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``A`` (default 1.0), ``rho`` (default 1000.0), ``g`` (default 9.81): a number, a sympy
        expression or expression text.

    Examples
    --------
    >>> Tank("tank1", A=2.0).values
    {'A': 2.0, 'rho': 1000.0, 'g': 9.81}
    """

    parameters = {"A": 1.0, "rho": 1000.0, "g": 9.81}

    def build(self) -> None:
        port = self.add_port("port", HYDRAULIC)
        h = self.state("h")
        self.equation(port.p, self.param("rho") * self.param("g") * h)
        self.equation(self.param("A") * self.der(h), port.q)
        self.energy("stored", "rho*g*A*h**2/2")


class Orifice(PartialTwoPort):
    """A turbulent orifice ``q = Cd*sign(dp)*sqrt(|dp|)`` (`Cd` lumps area and density).

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``Cd`` (default 1.0): a number, a sympy expression or expression text.

    Examples
    --------
    >>> str(Orifice("valve").equations[-1])
    'q = Cd*sqrt(Abs(dp))*sign(dp)'
    """

    parameters = {"Cd": 1.0}

    def build(self) -> None:
        super().build()
        dp = self.dp
        self.equation(self.q, self.param("Cd") * sympy.sign(dp) * sympy.sqrt(sympy.Abs(dp)))
        self.energy("dissipated", "dp*q")


class LinearOrifice(PartialTwoPort):
    """A laminar restriction ``dp = R*q``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``R`` (default 1.0): a number, a sympy expression or expression text.

    Examples
    --------
    >>> str(LinearOrifice("R1").equations[-1])
    'dp = R*q'
    """

    parameters = {"R": 1.0}

    def build(self) -> None:
        super().build()
        self.equation(self.dp, self.param("R") * self.q)
        self.energy("dissipated", "R*q**2")


class PipeInertance(PartialTwoPort):
    """The fluid inertance of a pipe ``I*der(q) = dp`` (``I = rho*l/A``); state ``<name>_q``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``I`` (default 1.0): a number, a sympy expression or expression text.

    Examples
    --------
    >>> PipeInertance("pipe").states
    [q]
    """

    parameters = {"I": 1.0}
    state_variables = ("q",)

    def build(self) -> None:
        super().build()
        self.equation(self.param("I") * self.der(self.q), self.dp)
        self.energy("stored", "I*q**2/2")


class FixedPressure(Component):
    """A reservoir at the pressure ``p0`` (ambient by default).

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``p0`` (default 0.0): a number, a sympy expression or expression text.

    Examples
    --------
    >>> FixedPressure("ambient").values
    {'p0': 0.0}
    """

    parameters = {"p0": 0.0}

    def build(self) -> None:
        self.equation(self.add_port("port", HYDRAULIC).p, self.param("p0"))
        self.energy("supplied", "-p0*port_q")


class PressureSource(Component):
    """A pressure ``P`` imposed at its port; an input named after the source unless given.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``P`` (an input when not given): a number, a sympy expression or expression text.

    Examples
    --------
    >>> PressureSource("pump").signals
    ('P',)
    """

    parameters = {"P": None}
    signals = ("P",)

    def build(self) -> None:
        self.equation(self.add_port("port", HYDRAULIC).p, self.param("P"))
        self.energy("supplied", "-P*port_q")


class FlowSource(Component):
    """A volume flow ``Q`` delivered out of its port; an input named after the source unless
    given.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``Q`` (an input when not given): a number, a sympy expression or expression text.

    Examples
    --------
    >>> FlowSource("q_in").signals
    ('Q',)
    """

    parameters = {"Q": None}
    signals = ("Q",)

    def build(self) -> None:
        self.equation(self.add_port("port", HYDRAULIC).q, -self.param("Q"))
        self.energy("supplied", "Q*port_p")
