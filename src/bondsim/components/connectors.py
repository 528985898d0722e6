"""Connector types (an across and a through variable each) and the ports that carry them.

A port's through variable is positive when it flows *into* the component at that port, as in
Modelica: connected ports share their across variable and their through variables sum to zero.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import sympy

from ..core.errors import ModelError

if TYPE_CHECKING:
    from .component import Component

__all__ = ["ConnectorType", "Port", "TRANSLATIONAL", "ROTATIONAL", "ELECTRICAL", "HYDRAULIC",
           "THERMAL"]


@dataclass(frozen=True)
class ConnectorType:
    """A physical domain's connector: the names of its across and through variables.

    Examples
    --------
    >>> ELECTRICAL
    ConnectorType(name='electrical', across='v', through='i')
    """

    name: str
    across: str
    through: str


TRANSLATIONAL = ConnectorType("translational", "s", "f")  # position, force
ROTATIONAL = ConnectorType("rotational", "phi", "tau")  # angle, torque
ELECTRICAL = ConnectorType("electrical", "v", "i")  # potential, current
HYDRAULIC = ConnectorType("hydraulic", "p", "q")  # pressure, volume flow
THERMAL = ConnectorType("thermal", "T", "Q")  # temperature, heat flow


class Port:
    """A connector instance of a component, e.g. ``mass1.flange_a``.

    Its variables are reached by their names (``port.s``, ``port.f``) or as `across` and
    `through`; they are the component's local symbols ``<port>_<variable>``.

    Examples
    --------
    >>> from bondsim.components.library.translational import Mass
    >>> port = Mass("mass1").flange_a
    >>> port, port.s, port.through
    (Port(mass1.flange_a, translational), flange_a_s, flange_a_f)
    """

    def __init__(self, component: Component, name: str, kind: ConnectorType):
        self.component = component
        self.name = name
        self.kind = kind
        self.across = sympy.Symbol(f"{name}_{kind.across}")
        self.through = sympy.Symbol(f"{name}_{kind.through}")

    def __getattr__(self, item: str) -> sympy.Symbol:
        kind = self.__dict__.get("kind")
        if kind is not None and item == kind.across:
            return self.across
        if kind is not None and item == kind.through:
            return self.through
        raise AttributeError(f"port {self} has no variable {item!r}; a {kind.name} port has "
                             f"{kind.across} (across) and {kind.through} (through)")

    def __str__(self) -> str:
        return f"{self.component.name}.{self.name}"

    def __repr__(self) -> str:
        return f"Port({self}, {self.kind.name})"


def check_compatible(a: Port, b: Port) -> None:
    """Raise `ModelError` unless the two ports are of the same connector type."""
    if not isinstance(a, Port) or not isinstance(b, Port):
        raise ModelError(f"connect() takes two ports, got {a!r} and {b!r}")
    if a.kind != b.kind:
        raise ModelError(f"cannot connect {a} ({a.kind.name}: {a.kind.across}, "
                         f"{a.kind.through}) to {b} ({b.kind.name}: {b.kind.across}, "
                         f"{b.kind.through}); use a transducer (EMF, RackAndPinion, ...)")
