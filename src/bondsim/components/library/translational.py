"""Translational mechanics: flanges carry position ``s`` and force ``f`` (Modelica's choice).

A flange force is the force the connection exerts *on* the component, positive along ``s``.
"""

from __future__ import annotations

from ..component import Component
from ..connectors import ROTATIONAL, TRANSLATIONAL

__all__ = ["Mass", "Spring", "Damper", "Fixed", "Force", "RackAndPinion"]


class _Compliant(Component):
    """Two flanges, a relative position ``s_rel = s_b - s_a`` and a force ``f`` through."""

    def compliant(self, s_rel_is_state: bool = False):
        a = self.add_port("flange_a", TRANSLATIONAL)
        b = self.add_port("flange_b", TRANSLATIONAL)
        s_rel = self.state("s_rel", select="avoid") if s_rel_is_state else self.variable("s_rel")
        f = self.variable("f")
        self.equation(s_rel, b.s - a.s)
        self.equation(b.f, f)
        self.equation(a.f, -f)
        return s_rel, f


class Mass(Component):
    """A sliding mass ``m*der(v) = flange_a.f + flange_b.f``; states ``<name>_s``, ``<name>_v``.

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


class Spring(_Compliant):
    """A linear spring ``f = c*(s_rel - s_rel0)``, ``s_rel = flange_b.s - flange_a.s``.

    Examples
    --------
    >>> [str(eq) for eq in Spring("k1", c=100).equations][-1]
    'f = c*(s_rel - s_rel0)'
    """

    parameters = {"c": 1.0, "s_rel0": 0.0}

    def build(self) -> None:
        s_rel, f = self.compliant()
        self.equation(f, self.param("c") * (s_rel - self.param("s_rel0")))


class Damper(_Compliant):
    """A linear damper ``f = d*der(s_rel)``; its relative position is a state the engine
    eliminates when the flanges fix it (as they usually do).

    Examples
    --------
    >>> Damper("b1", d=0.5).selection
    {s_rel: 'avoid'}
    """

    parameters = {"d": 1.0}

    def build(self) -> None:
        s_rel, f = self.compliant(s_rel_is_state=True)
        self.equation(f, self.param("d") * self.der(s_rel))


class Fixed(Component):
    """A flange fixed at ``s0``.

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

    Examples
    --------
    >>> Force("F").signals
    ('F',)
    """

    parameters = {"F": None}
    signals = ("F",)

    def build(self) -> None:
        self.equation(self.add_port("flange", TRANSLATIONAL).f, -self.param("F"))


class RackAndPinion(Component):
    """An ideal rack and pinion of pinion radius ``r``: ``flange_t.s = r*flange_r.phi``,
    ``flange_r.tau + r*flange_t.f = 0`` (lossless).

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
