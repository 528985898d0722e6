"""Rotational mechanics: flanges carry angle ``phi`` and torque ``tau``.

A flange torque is the torque the connection exerts *on* the component, positive along ``phi``.
Every component declares its energy terms for ``SimResult.energy_balance``.
"""

from __future__ import annotations

from ..component import Component
from ..connectors import ROTATIONAL
from ..interfaces import PartialRotationalCompliant

__all__ = ["Inertia", "Spring", "Damper", "Fixed", "Torque", "IdealGear"]


class Inertia(Component):
    """A rotor ``J*der(w) = flange_a.tau + flange_b.tau``; states ``<name>_phi``, ``<name>_w``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``J`` (default 1.0): a number, a sympy expression or expression text.

    Examples
    --------
    >>> Inertia("rotor", J=0.01).states
    [phi, w]
    """

    parameters = {"J": 1.0}

    def build(self) -> None:
        a = self.add_port("flange_a", ROTATIONAL)
        b = self.add_port("flange_b", ROTATIONAL)
        phi, w = self.state("phi"), self.state("w")
        self.equation(a.phi, phi)
        self.equation(b.phi, phi)
        self.equation(self.der(phi), w)
        self.equation(self.param("J") * self.der(w), a.tau + b.tau)
        self.energy("stored", "J*w**2/2")


class Spring(PartialRotationalCompliant):
    """A torsion spring ``tau = c*(phi_rel - phi_rel0)``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``c`` (default 1.0), ``phi_rel0`` (default 0.0): a number, a sympy expression or expression
        text.

    Examples
    --------
    >>> Spring("shaft", c=50).values
    {'c': 50, 'phi_rel0': 0.0}
    """

    parameters = {"c": 1.0, "phi_rel0": 0.0}

    def build(self) -> None:
        super().build()
        self.equation(self.tau, self.param("c") * (self.phi_rel - self.param("phi_rel0")))
        self.energy("stored", "c*(phi_rel - phi_rel0)**2/2")


class Damper(PartialRotationalCompliant):
    """A viscous rotational damper ``tau = d*der(phi_rel)``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``d`` (default 1.0): a number, a sympy expression or expression text.

    Examples
    --------
    >>> Damper("bearing", d=0.1).selection
    {phi_rel: 'avoid'}
    """

    parameters = {"d": 1.0}
    state_variables = ("phi_rel",)

    def build(self) -> None:
        super().build()
        self.equation(self.tau, self.param("d") * self.der(self.phi_rel))
        self.energy("dissipated", "d*der(phi_rel)**2")


class Fixed(Component):
    """A flange fixed at the angle ``phi0``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``phi0`` (default 0.0): a number, a sympy expression or expression text.

    Examples
    --------
    >>> Fixed("housing").values
    {'phi0': 0.0}
    """

    parameters = {"phi0": 0.0}

    def build(self) -> None:
        self.equation(self.add_port("flange", ROTATIONAL).phi, self.param("phi0"))


class Torque(Component):
    """A torque ``tau`` driving its flange; an input named after the source unless given.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``tau`` (an input when not given): a number, a sympy expression or expression text.

    Examples
    --------
    >>> Torque("T", tau=2.0).values
    {'tau': 2.0}
    """

    parameters = {"tau": None}
    signals = ("tau",)

    def build(self) -> None:
        self.equation(self.add_port("flange", ROTATIONAL).tau, -self.param("tau"))
        self.energy("supplied", "tau*der(flange_phi)")


class IdealGear(Component):
    """A lossless gear of ratio ``phi_a/phi_b``: ``phi_a = ratio*phi_b``,
    ``ratio*tau_a + tau_b = 0``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``ratio`` (default 1.0): a number, a sympy expression or expression text.

    Examples
    --------
    >>> [str(eq) for eq in IdealGear("g", ratio=3).equations]
    ['flange_a_phi = flange_b_phi*ratio', 'flange_a_tau*ratio + flange_b_tau = 0']
    """

    parameters = {"ratio": 1.0}

    def build(self) -> None:
        a = self.add_port("flange_a", ROTATIONAL)
        b = self.add_port("flange_b", ROTATIONAL)
        ratio = self.param("ratio")
        self.equation(a.phi, ratio * b.phi)
        self.equation(ratio * a.tau + b.tau, 0)
