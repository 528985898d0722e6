"""Analog electrical components: pins carry potential ``v`` and current ``i`` (into the pin).

Two-pin components have the voltage ``v = p.v - n.v`` and the current ``i`` from ``p`` to
``n`` through them.
"""

from __future__ import annotations

from ..component import Component
from ..connectors import ELECTRICAL, ROTATIONAL

__all__ = ["Resistor", "Inductor", "Capacitor", "VoltageSource", "CurrentSource", "Ground", "EMF"]


class _TwoPin(Component):
    def pins(self, v_is_state: bool = False, i_is_state: bool = False):
        p, n = self.add_port("p", ELECTRICAL), self.add_port("n", ELECTRICAL)
        v = self.state("v") if v_is_state else self.variable("v")
        i = self.state("i") if i_is_state else self.variable("i")
        self.equation(v, p.v - n.v)
        self.equation(p.i, i)
        self.equation(n.i, -i)
        return v, i


class Resistor(_TwoPin):
    """``v = R*i``.

    Examples
    --------
    >>> str(Resistor("R1", R=10).equations[-1])
    'v = R*i'
    """

    parameters = {"R": 1.0}

    def build(self) -> None:
        v, i = self.pins()
        self.equation(v, self.param("R") * i)


class Inductor(_TwoPin):
    """``L*der(i) = v``; state ``<name>_i``.

    Examples
    --------
    >>> Inductor("L1").states
    [i]
    """

    parameters = {"L": 1.0}

    def build(self) -> None:
        v, i = self.pins(i_is_state=True)
        self.equation(self.param("L") * self.der(i), v)


class Capacitor(_TwoPin):
    """``C*der(v) = i``; state ``<name>_v``.

    Examples
    --------
    >>> Capacitor("C1").states
    [v]
    """

    parameters = {"C": 1.0}

    def build(self) -> None:
        v, i = self.pins(v_is_state=True)
        self.equation(self.param("C") * self.der(v), i)


class VoltageSource(_TwoPin):
    """``p.v - n.v = V``; an input named after the source unless `V` is given (a number, or
    an expression of ``t``).

    Examples
    --------
    >>> VoltageSource("u_a").signals
    ('V',)
    """

    parameters = {"V": None}
    signals = ("V",)

    def build(self) -> None:
        v, _ = self.pins()
        self.equation(v, self.param("V"))


class CurrentSource(_TwoPin):
    """A current ``I`` from ``p`` to ``n`` through the source; an input unless given.

    Examples
    --------
    >>> CurrentSource("I0", I=0.1).values
    {'I': 0.1}
    """

    parameters = {"I": None}
    signals = ("I",)

    def build(self) -> None:
        _, i = self.pins()
        self.equation(i, self.param("I"))


class Ground(Component):
    """The reference potential ``p.v = 0``.

    Examples
    --------
    >>> list(Ground("gnd").ports)
    ['p']
    """

    def build(self) -> None:
        self.equation(self.add_port("p", ELECTRICAL).v, 0)


class EMF(_TwoPin):
    """An ideal electromechanical transducer (DC-motor gyrator) of constant ``psi``:
    ``v = psi*w``, ``flange.tau = -psi*i``, ``w = der(flange.phi)``.

    Examples
    --------
    >>> sorted(EMF("emf").ports)
    ['flange', 'n', 'p']
    """

    parameters = {"psi": 1.0}

    def build(self) -> None:
        v, i = self.pins()
        flange = self.add_port("flange", ROTATIONAL)
        phi, w = self.state("phi", select="avoid"), self.variable("w")
        psi = self.param("psi")
        self.equation(flange.phi, phi)
        self.equation(w, self.der(phi))
        self.equation(v, psi * w)
        self.equation(flange.tau, -psi * i)
