"""Partial components to build on, after the Modelica Standard Library's ``Interfaces``.

Each partial declares the ports, the variables and the equations every component of its
shape shares; a component extends one and adds its own law in `build` after calling
``super().build()``. The variables are attributes (``self.v``, ``self.i``; ``self.s_rel``,
``self.f``; ...), and `state_variables` names those that are states of the component.

============================  ==========================  ===================================
partial                       ports                       variables
============================  ==========================  ===================================
`OnePort`                     pins ``p``, ``n``           ``v = p.v - n.v``, ``i`` p -> n
`PartialCompliant`            flanges ``flange_a/_b``     ``s_rel = s_b - s_a``, force ``f``
`PartialRotationalCompliant`  flanges ``flange_a/_b``     ``phi_rel = phi_b - phi_a``, ``tau``
`PartialTwoPort`              hydraulic ``a``, ``b``      ``dp = a.p - b.p``, flow ``q`` a -> b
`PartialElement1D`            thermal ``a``, ``b``        ``dT = a.T - b.T``, heat ``Q`` a -> b
============================  ==========================  ===================================

Examples
--------
A diode-like resistor with a law of its own, on top of `OnePort`:

>>> class QuadraticResistor(OnePort):
...     parameters = {"k": 1.0}
...     def build(self):
...         super().build()
...         self.equation(self.v, self.param("k") * self.i * abs(self.i))
...         self.energy("dissipated", "v*i")
>>> [str(eq) for eq in QuadraticResistor("D1").equations]
['v = -n_v + p_v', 'p_i = i', 'n_i = -i', 'v = i*k*Abs(i)']
"""

from __future__ import annotations

from typing import ClassVar

from ..core.errors import ModelError
from .component import Component
from .connectors import ELECTRICAL, HYDRAULIC, ROTATIONAL, THERMAL, TRANSLATIONAL, ConnectorType

__all__ = ["OnePort", "PartialCompliant", "PartialRotationalCompliant", "PartialTwoPort",
           "PartialElement1D"]


class _Partial(Component):
    """Two ports, a difference of their across variables and a through variable between them.

    Subclasses set the connector, the port names and the names of the two variables; the
    difference is taken ``first - second`` (`difference_sign` +1) or ``second - first`` (-1),
    and the through variable enters at the port `through_into` and leaves at the other.
    """

    connector: ClassVar[ConnectorType]
    port_names: ClassVar[tuple[str, str]]
    difference: ClassVar[str]
    through: ClassVar[str]
    difference_sign: ClassVar[int] = 1
    through_into: ClassVar[int] = 0
    #: variables of the partial that are states of the component; names listed here that
    #: are relative positions are states the engine eliminates first (``select="avoid"``)
    state_variables: ClassVar[tuple[str, ...]] = ()
    avoid: ClassVar[bool] = False

    def build(self) -> None:
        """Declare the two ports, the two variables and the three shared equations."""
        first, second = (self.add_port(name, self.connector) for name in self.port_names)
        unknown = set(self.state_variables) - {self.difference, self.through}
        if unknown:
            raise ModelError(f"{type(self).__name__}: state_variables {sorted(unknown)} are "
                             f"not among {self.difference}, {self.through}")
        made = {}
        for name in (self.difference, self.through):
            if name in self.state_variables:
                made[name] = self.state(name, select="avoid" if self.avoid else "default")
            else:
                made[name] = self.variable(name)
            setattr(self, name, made[name])
        a, b = first.across, second.across
        into, out = (first, second) if self.through_into == 0 else (second, first)
        self.equation(made[self.difference], a - b if self.difference_sign > 0 else b - a)
        self.equation(into.through, made[self.through])
        self.equation(out.through, -made[self.through])


class OnePort(_Partial):
    """An electrical component with two pins: voltage ``v = p.v - n.v`` across it and the
    current ``i`` from ``p`` to ``n`` through it (Modelica's ``OnePort``).

    Subclasses add the law between ``self.v`` and ``self.i`` in `build` after
    ``super().build()``; `state_variables` makes ``"v"`` (a capacitor) or ``"i"`` (an
    inductor) a state.

    Parameters
    ----------
    name : str
    **values
        The component's parameters (see `Component`).

    Examples
    --------
    >>> class Conductance(OnePort):
    ...     parameters = {"G": 1.0}
    ...     def build(self):
    ...         super().build()
    ...         self.equation(self.i, self.param("G") * self.v)
    >>> str(Conductance("G1").equations[-1])
    'i = G*v'
    """

    connector = ELECTRICAL
    port_names = ("p", "n")
    difference, through = "v", "i"


class PartialCompliant(_Partial):
    """A translational component between two flanges: relative position
    ``s_rel = flange_b.s - flange_a.s`` and the force ``f`` it transmits (``flange_b.f = f``,
    ``flange_a.f = -f``), Modelica's ``PartialCompliant``.

    ``state_variables = ("s_rel",)`` makes the relative position a state the engine
    eliminates first (a damper's, fixed by the flanges as a rule).

    Parameters
    ----------
    name : str
    **values
        The component's parameters (see `Component`).

    Examples
    --------
    A hardening spring ``f = c*s_rel + c3*s_rel**3``:

    >>> class HardeningSpring(PartialCompliant):
    ...     parameters = {"c": 1.0, "c3": 0.1}
    ...     def build(self):
    ...         super().build()
    ...         self.equation(self.f, self.param("c") * self.s_rel
    ...                       + self.param("c3") * self.s_rel**3)
    ...         self.energy("stored", "c*s_rel**2/2 + c3*s_rel**4/4")
    >>> str(HardeningSpring("k").equations[-1])
    'f = c*s_rel + c3*s_rel**3'
    """

    connector = TRANSLATIONAL
    port_names = ("flange_a", "flange_b")
    difference, through = "s_rel", "f"
    difference_sign, through_into = -1, 1
    avoid = True


class PartialRotationalCompliant(_Partial):
    """A rotational component between two flanges: relative angle
    ``phi_rel = flange_b.phi - flange_a.phi`` and the torque ``tau`` it transmits
    (``flange_b.tau = tau``, ``flange_a.tau = -tau``).

    ``state_variables = ("phi_rel",)`` makes the relative angle a state the engine
    eliminates first.

    Parameters
    ----------
    name : str
    **values
        The component's parameters (see `Component`).

    Examples
    --------
    >>> class FrictionBrake(PartialRotationalCompliant):
    ...     parameters = {"mu": 1.0}
    ...     state_variables = ("phi_rel",)
    ...     def build(self):
    ...         super().build()
    ...         self.equation(self.tau, self.param("mu") * self.der(self.phi_rel))
    >>> FrictionBrake("brake").selection
    {phi_rel: 'avoid'}
    """

    connector = ROTATIONAL
    port_names = ("flange_a", "flange_b")
    difference, through = "phi_rel", "tau"
    difference_sign, through_into = -1, 1
    avoid = True


class PartialTwoPort(_Partial):
    """A hydraulic component between ports ``a`` and ``b``: the pressure drop
    ``dp = a.p - b.p`` and the volume flow ``q`` from ``a`` to ``b`` (``a.q = q``,
    ``b.q = -q``).

    ``state_variables = ("q",)`` makes the flow a state (a pipe's inertance).

    Parameters
    ----------
    name : str
    **values
        The component's parameters (see `Component`).

    Examples
    --------
    >>> class LaminarPipe(PartialTwoPort):
    ...     parameters = {"R": 1.0}
    ...     def build(self):
    ...         super().build()
    ...         self.equation(self.dp, self.param("R") * self.q)
    >>> [str(eq) for eq in LaminarPipe("pipe").equations]
    ['dp = a_p - b_p', 'a_q = q', 'b_q = -q', 'dp = R*q']
    """

    connector = HYDRAULIC
    port_names = ("a", "b")
    difference, through = "dp", "q"


class PartialElement1D(_Partial):
    """A heat-transfer component between ports ``a`` and ``b``: the temperature difference
    ``dT = a.T - b.T`` and the heat flow ``Q`` from ``a`` to ``b`` (Modelica's
    ``Element1D``).

    Parameters
    ----------
    name : str
    **values
        The component's parameters (see `Component`).

    Examples
    --------
    >>> class Radiation(PartialElement1D):
    ...     parameters = {"Gr": 1.0, "sigma": 5.67e-8}
    ...     def build(self):
    ...         super().build()
    ...         self.equation(self.Q, self.param("Gr") * self.param("sigma")
    ...                       * (self.ports["a"].T**4 - self.ports["b"].T**4))
    >>> str(Radiation("rad").equations[-1])
    'Q = Gr*sigma*(a_T**4 - b_T**4)'
    """

    connector = THERMAL
    port_names = ("a", "b")
    difference, through = "dT", "Q"
