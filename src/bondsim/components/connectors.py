"""Connector types (across and through variables, one pair or several) and the ports that
carry them.

A port's through variable is positive when it flows *into* the component at that port, as in
Modelica: connected ports share their across variables and their through variables sum to zero,
pair by pair (a planar frame: equal ``x``, ``y``, ``phi``; ``fx``, ``fy``, ``tau`` summing to
zero).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import sympy

from ..core.errors import ModelError

if TYPE_CHECKING:
    from .component import Component

__all__ = ["ConnectorType", "Port", "TRANSLATIONAL", "ROTATIONAL", "ELECTRICAL", "HYDRAULIC",
           "THERMAL", "FRAME"]

# a port's own attributes, which a variable name would hide
_RESERVED = frozenset({"component", "name", "kind", "across", "through", "pairs", "variables"})


def _names(names: str | tuple[str, ...]) -> tuple[str, ...]:
    return (names,) if isinstance(names, str) else tuple(names)


@dataclass(frozen=True)
class ConnectorType:
    """A physical domain's connector: the names of its across and through variables.

    Parameters
    ----------
    name : str
    across, through : str or tuple of str
        One variable each, or as many across as through variables; the i-th across and the
        i-th through variable form a pair (equal at a connection; summing to zero).

    Raises
    ------
    ModelError
        When the counts differ or a name is not an identifier, repeated or reserved.

    Examples
    --------
    >>> ELECTRICAL
    ConnectorType(name='electrical', across='v', through='i')
    >>> frame = ConnectorType("frame", across=("x", "y", "phi"), through=("fx", "fy", "tau"))
    >>> frame.pairs
    (('x', 'fx'), ('y', 'fy'), ('phi', 'tau'))
    """

    name: str
    across: str | tuple[str, ...]
    through: str | tuple[str, ...]

    def __post_init__(self) -> None:
        for field in ("across", "through"):
            if not isinstance(getattr(self, field), str):
                object.__setattr__(self, field, tuple(getattr(self, field)))
        across, through = _names(self.across), _names(self.through)
        if not across or len(across) != len(through):
            raise ModelError(f"connector {self.name!r}: {len(across)} across and "
                             f"{len(through)} through variables; give as many of each (>= 1)")
        names = across + through
        for n in names:
            if not isinstance(n, str) or not n.isidentifier() or n in _RESERVED:
                raise ModelError(f"connector {self.name!r}: variable name {n!r} must be an "
                                 f"identifier other than {', '.join(sorted(_RESERVED))}")
        if len(set(names)) != len(names):
            raise ModelError(f"connector {self.name!r}: variable names {names} repeat")

    @property
    def pairs(self) -> tuple[tuple[str, str], ...]:
        """(across, through) name pairs."""
        return tuple(zip(_names(self.across), _names(self.through)))

    @property
    def variables(self) -> tuple[str, ...]:
        """Every variable name, the across ones first."""
        return _names(self.across) + _names(self.through)


TRANSLATIONAL = ConnectorType("translational", "s", "f")  # position, force
ROTATIONAL = ConnectorType("rotational", "phi", "tau")  # angle, torque
ELECTRICAL = ConnectorType("electrical", "v", "i")  # potential, current
HYDRAULIC = ConnectorType("hydraulic", "p", "q")  # pressure, volume flow
THERMAL = ConnectorType("thermal", "T", "Q")  # temperature, heat flow
# a planar frame: position and angle; force (world coordinates) and torque on the component
FRAME = ConnectorType("frame", across=("x", "y", "phi"), through=("fx", "fy", "tau"))


class Port:
    """A connector instance of a component, e.g. ``mass1.flange_a``.

    Its variables are reached by their names (``port.s``, ``port.f``, ``frame.fx``) or as
    `across` and `through` (a symbol each for a one-pair connector, tuples otherwise); they are
    the component's local symbols ``<port>_<variable>``.

    Parameters
    ----------
    component : Component
        The component the port belongs to.
    name : str
        The port's name.
    kind : ConnectorType
        Its connector.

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
        self.variables = {v: sympy.Symbol(f"{name}_{v}") for v in kind.variables}
        self.pairs = tuple((self.variables[a], self.variables[f]) for a, f in kind.pairs)
        self.across = self._shaped(kind.across)
        self.through = self._shaped(kind.through)

    def _shaped(self, names: str | tuple[str, ...]) -> sympy.Symbol | tuple[sympy.Symbol, ...]:
        return (self.variables[names] if isinstance(names, str)
                else tuple(self.variables[n] for n in names))

    def __getattr__(self, item: str) -> sympy.Symbol:
        variables = self.__dict__.get("variables")
        if variables is None or item.startswith("__"):
            raise AttributeError(item)
        if item in variables:
            return variables[item]
        kind = self.kind
        raise AttributeError(f"port {self} has no variable {item!r}; a {kind.name} port has "
                             f"{', '.join(_names(kind.across))} (across) and "
                             f"{', '.join(_names(kind.through))} (through)")

    def __str__(self) -> str:
        return f"{self.component.name}.{self.name}"

    def __repr__(self) -> str:
        return f"Port({self}, {self.kind.name})"


def check_compatible(a: Port, b: Port) -> None:
    """Raise `ModelError` unless the two ports are of the same connector type."""
    if not isinstance(a, Port) or not isinstance(b, Port):
        raise ModelError(f"connect() takes two ports, got {a!r} and {b!r}")
    if a.kind != b.kind:
        raise ModelError(f"cannot connect {a} ({a.kind.name}: {', '.join(a.kind.variables)}) "
                         f"to {b} ({b.kind.name}: {', '.join(b.kind.variables)}); use a "
                         "transducer (EMF, RackAndPinion, ...) or a joint with a flange")
