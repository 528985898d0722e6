"""Translational mechanics: flanges carry position ``s`` and force ``f`` (Modelica's choice).

A flange force is the force the connection exerts *on* the component, positive along ``s``.
Ropes are 1-D too: a rope end's position is measured along the rope towards what holds it
(upwards for a rope hanging from a pulley or drum), and its tension is ``-f``.

Every component declares its energy terms (stored energy, supplied and dissipated power) for
``SimResult.energy_balance``.
"""

from __future__ import annotations

from ..component import Component
from ..connectors import ROTATIONAL, TRANSLATIONAL
from ..interfaces import PartialCompliant

__all__ = ["Mass", "Spring", "Damper", "Fixed", "Force", "Weight", "RackAndPinion", "RopeDrum",
           "Pulley"]


class Mass(Component):
    """A sliding mass ``m*der(v) = flange_a.f + flange_b.f``; states ``<name>_s``, ``<name>_v``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``m`` (default 1.0): a number, a sympy expression or expression text.

    Examples
    --------
    >>> Mass("cart", m=2.0).states
    [s, v]
    """

    parameters = {"m": 1.0}

    def build(self) -> None:
        a = self.add_port("flange_a", TRANSLATIONAL)
        b = self.add_port("flange_b", TRANSLATIONAL)
        s, v = self.state("s"), self.state("v")
        self.equation(a.s, s)
        self.equation(b.s, s)
        self.equation(self.der(s), v)
        self.equation(self.param("m") * self.der(v), a.f + b.f)
        self.energy("stored", "m*v**2/2")


class Spring(PartialCompliant):
    """A linear spring ``f = c*(s_rel - s_rel0)``, ``s_rel = flange_b.s - flange_a.s``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``c`` (default 1.0), ``s_rel0`` (default 0.0): numbers, sympy expressions
        or expression text.

    Examples
    --------
    >>> [str(eq) for eq in Spring("k1", c=100).equations][-1]
    'f = c*(s_rel - s_rel0)'
    """

    parameters = {"c": 1.0, "s_rel0": 0.0}

    def build(self) -> None:
        super().build()
        self.equation(self.f, self.param("c") * (self.s_rel - self.param("s_rel0")))
        self.energy("stored", "c*(s_rel - s_rel0)**2/2")


class Damper(PartialCompliant):
    """A linear damper ``f = d*der(s_rel)``; its relative position is a state the engine
    eliminates when the flanges fix it (as they usually do).

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``d`` (default 1.0): a number, a sympy expression or expression text.

    Examples
    --------
    >>> Damper("b1", d=0.5).selection
    {s_rel: 'avoid'}
    """

    parameters = {"d": 1.0}
    state_variables = ("s_rel",)

    def build(self) -> None:
        super().build()
        self.equation(self.f, self.param("d") * self.der(self.s_rel))
        self.energy("dissipated", "d*der(s_rel)**2")


class Fixed(Component):
    """A flange fixed at ``s0``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``s0`` (default 0.0): a number, a sympy expression or expression text.

    Examples
    --------
    >>> list(Fixed("wall").ports)
    ['flange']
    """

    parameters = {"s0": 0.0}

    def build(self) -> None:
        self.equation(self.add_port("flange", TRANSLATIONAL).s, self.param("s0"))


class Force(Component):
    """A force ``F`` pushing its flange along ``s``; an input named after the source unless
    `F` is given.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``F`` (an input when not given): a number, a sympy expression or expression text.

    Examples
    --------
    >>> Force("F").signals
    ('F',)
    """

    parameters = {"F": None}
    signals = ("F",)

    def build(self) -> None:
        self.equation(self.add_port("flange", TRANSLATIONAL).f, -self.param("F"))
        self.energy("supplied", "F*der(flange_s)")


class Weight(Component):
    """The weight ``m*g`` of a body on a vertical axis (``s`` pointing up): a force ``-m*g``
    on its flange, with the potential energy ``m*g*s`` as stored energy.

    Give it the same mass as the body it hangs on, e.g. ``Mass("m1", m="m1")`` and
    ``Weight("G1", m="m1")``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``m`` (default 1.0), ``g`` (default 9.81): a number, a sympy expression or expression text.

    Examples
    --------
    >>> [str(eq) for eq in Weight("G1", m="m1").equations]
    ['flange_f = g*m']
    """

    parameters = {"m": 1.0, "g": 9.81}

    def build(self) -> None:
        self.equation(self.add_port("flange", TRANSLATIONAL).f, self.param("m") * self.param("g"))
        self.energy("stored", "m*g*flange_s")


class RackAndPinion(Component):
    """An ideal rack and pinion of pinion radius ``r``: ``flange_t.s = r*flange_r.phi``,
    ``flange_r.tau + r*flange_t.f = 0`` (lossless).

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``r`` (default 1.0): a number, a sympy expression or expression text.

    Examples
    --------
    >>> [p.kind.name for p in RackAndPinion("rp").ports.values()]
    ['rotational', 'translational']
    """

    parameters = {"r": 1.0}

    def build(self) -> None:
        rot = self.add_port("flange_r", ROTATIONAL)
        tra = self.add_port("flange_t", TRANSLATIONAL)
        r = self.param("r")
        self.equation(tra.s, r * rot.phi)
        self.equation(rot.tau + r * tra.f, 0)


class RopeDrum(Component):
    """An ideal drum of radius ``r`` winding a rope: turning the drum by ``phi`` hauls the rope
    end in by ``r*phi`` (``rope.s = r*flange.phi``), and the rope tension loads the drum,
    ``flange.tau = r*tension`` with ``tension = -rope.f`` (lossless; put the drum's inertia
    on its flange).

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``r`` (default 1.0): a number, a sympy expression or expression text.

    Examples
    --------
    A winch of inertia J lifting a mass m: the drum accelerates at
    ``(tau - m*g*r)/(J + m*r**2)``.

    >>> import sympy
    >>> from bondsim.components import ComponentModel
    >>> from bondsim.components.library.rotational import Inertia, Torque
    >>> winch = ComponentModel("winch")
    >>> motor, drum_J, drum, load, weight = winch.add(
    ...     Torque("motor", tau="tau"), Inertia("J", J="J"), RopeDrum("drum", r="r"),
    ...     Mass("load", m="m"), Weight("G", m="m", g="g"))
    >>> winch.connect(motor.flange, drum_J.flange_a)
    >>> winch.connect(drum_J.flange_b, drum.flange)
    >>> winch.connect(drum.rope, load.flange_b)
    >>> winch.connect(load.flange_a, weight.flange)
    >>> system = winch.system()
    >>> sympy.simplify(system.f[list(system.states).index(sympy.Symbol("J_w"))])
    (-g*m*r + tau)/(J + m*r**2)
    """

    parameters = {"r": 1.0}

    def build(self) -> None:
        flange = self.add_port("flange", ROTATIONAL)
        rope = self.add_port("rope", TRANSLATIONAL)
        tension = self.variable("tension")
        self.equation(rope.s, self.param("r") * flange.phi)
        self.equation(tension, -rope.f)
        self.equation(flange.tau, self.param("r") * tension)


class Pulley(Component):
    """A fixed pulley of radius ``r`` redirecting a rope from end ``rope_a`` to ``rope_b``.

    Both ends' positions are measured along their strands towards the pulley (upwards for
    hanging strands), so hauling in one end pays out the other: ``rope_a.s + rope_b.s = -l``
    (``l`` the hanging length of rope). The tensions ``tension_a = -rope_a.f`` and
    ``tension_b = -rope_b.f`` are positive when the rope pulls.

    With ``J = 0`` (the default) the pulley is massless and frictionless: both tensions are
    equal. Otherwise it turns by ``phi`` (state ``<name>_phi``, ``<name>_w``) with
    ``rope_a.s = r*phi`` and ``J*der(w) = r*(tension_b - tension_a)``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``r`` (default 1.0), ``J`` (default 0.0), ``l`` (default 0.0): numbers, sympy
        expressions or expression text.

    Examples
    --------
    >>> Pulley("ideal").states, Pulley("wheel", r=0.1, J=0.02).states
    ([], [phi, w])
    """

    parameters = {"r": 1.0, "J": 0.0, "l": 0.0}

    def build(self) -> None:
        a = self.add_port("rope_a", TRANSLATIONAL)
        b = self.add_port("rope_b", TRANSLATIONAL)
        tension_a, tension_b = self.variable("tension_a"), self.variable("tension_b")
        self.equation(tension_a, -a.f)
        self.equation(tension_b, -b.f)
        self.equation(a.s + b.s, -self.param("l"))
        inertia = self.values["J"]
        if isinstance(inertia, (int, float)) and inertia == 0:
            self.equation(tension_a, tension_b)
            return
        phi, w = self.state("phi"), self.state("w")
        r = self.param("r")
        self.equation(a.s, r * phi)
        self.equation(self.der(phi), w)
        self.equation(self.param("J") * self.der(w), r * (tension_b - tension_a))
        self.energy("stored", "J*w**2/2")
