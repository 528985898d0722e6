"""Bond-graph elements: sources, storage, resistors, two-ports, junctions and sensors.

An element holds its name and the values the user gave (numbers, sympy expressions or
strings); the graph turns them into equations once it knows every name in the model.
"""

from __future__ import annotations

import keyword
from typing import Any, ClassVar

from ..core.errors import ModelError

__all__ = [
    "Element", "Se", "Sf", "MSe", "MSf", "R", "C", "I", "TF", "GY", "MTF", "MGY",
    "Zero", "One", "Sensor", "De", "Df", "Dq", "Dp", "KINDS",
]


class Element:
    """Base class of every bond-graph element.

    Parameters
    ----------
    name : str
        A Python identifier, unique in its graph.
    causality : str, optional
        Fixed causality of the element's bond (storage: ``"integral"`` or ``"derivative"``;
        R: ``"effort_in"`` when the R receives effort, ``"flow_in"`` when it receives flow).
    prefer : str, optional
        Preferred causality, same words; used where the choice is free.
    **values
        The element's parameters by key (see each class).
    """

    kind: ClassVar[str] = ""
    #: number of bonds: 1, 2, or None for any (junctions), 0 for sensors
    ports: ClassVar[int | None] = 1
    keys: ClassVar[tuple[str, ...]] = ()
    causalities: ClassVar[tuple[str, ...]] = ()
    #: a one-port's standard power direction: "in" (passive) or "out" (sources)
    orientation: ClassVar[str] = "in"

    def __init__(self, name: str, *, causality: str | None = None, prefer: str | None = None,
                 **values: Any):
        if not isinstance(name, str) or not name.isidentifier() or keyword.iskeyword(name):
            raise ModelError(f"{self.kind} element name {name!r} is not a valid identifier")
        self.name = name
        self.key: str | None = None
        self.value: Any = None
        self.causality: str | None = None
        self.prefer: str | None = None
        #: line and column of the text model where the element's value was given, for messages
        self.line: int | None = None
        self.column: int | None = None
        for key, value in values.items():
            if value is not None:
                self.set(key, value)
        for key, value in (("causality", causality), ("prefer", prefer)):
            if value is not None:
                self.set(key, value)

    def set(self, key: str, value: Any) -> None:
        """Give the element's parameter `key` (or ``causality``/``prefer``) a value.

        Raises
        ------
        ModelError
            For a key the element does not have, or a second constitutive key.
        """
        if key in ("causality", "prefer"):
            if value not in self.causalities:
                allowed = ", ".join(self.causalities) or "none (the element fixes it)"
                raise ModelError(f"{self.label}: {key} {value!r} is not one of {allowed}")
            setattr(self, key, value)
            return
        if key not in self.keys:
            allowed = ", ".join(self.keys) or "none"
            raise ModelError(f"{self.label}: unknown parameter {key!r}; allowed: {allowed}")
        if self.key is not None and self.key != key:
            raise ModelError(f"{self.label}: give only one of {self.key} and {key}")
        self.key, self.value = key, value

    @property
    def label(self) -> str:
        """``KIND:NAME`` as written in the bond-list syntax."""
        return f"{self.kind}:{self.name}"

    def __repr__(self) -> str:
        value = f", {self.key}={self.value!r}" if self.key else ""
        return f"{type(self).__name__}({self.name!r}{value})"


class Source(Element):
    orientation = "out"


class Se(Source):
    """Effort source: ``e = effort``; without a value its effort is an input named after it.

    Examples
    --------
    >>> Se("F").label
    'Se:F'
    """

    kind = "Se"
    keys = ("effort",)

    def __init__(self, name: str, effort: Any = None):
        super().__init__(name, effort=effort)


class Sf(Source):
    """Flow source: ``f = flow``; without a value its flow is an input named after it.

    Examples
    --------
    >>> Sf("Q", flow=2).value
    2
    """

    kind = "Sf"
    keys = ("flow",)

    def __init__(self, name: str, flow: Any = None):
        super().__init__(name, flow=flow)


class MSe(Se):
    """Modulated effort source: the effort may depend on time, inputs, states and signals.

    Examples
    --------
    >>> MSe("u", effort="-K*speed").kind
    'MSe'
    """

    kind = "MSe"


class MSf(Sf):
    """Modulated flow source: the flow may depend on time, inputs, states and signals.

    Examples
    --------
    >>> MSf("pump", flow="a*sin(w*t)").kind
    'MSf'
    """

    kind = "MSf"


class R(Element):
    """Resistor: ``e = resistance*f``, or nonlinear ``effort = expr(f)`` or ``flow = expr(e)``.

    The default resistance is the symbol named after the element.

    Examples
    --------
    >>> R("orifice", flow="Cd*sign(e)*sqrt(abs(e))").key
    'flow'
    """

    kind = "R"
    keys = ("resistance", "effort", "flow")
    causalities = ("effort_in", "flow_in")

    def __init__(self, name: str, resistance: Any = None, effort: Any = None, flow: Any = None,
                 *, causality: str | None = None, prefer: str | None = None):
        super().__init__(name, resistance=resistance, effort=effort, flow=flow,
                         causality=causality, prefer=prefer)


class Storage(Element):
    causalities = ("integral", "derivative")


class C(Storage):
    """Capacitor (spring, tank): state ``q_<name>``, ``e = q/compliance`` by default.

    Also ``stiffness`` (``e = stiffness*q``) or a nonlinear ``effort = expr(q)``. The default
    compliance is the symbol named after the element.

    Examples
    --------
    >>> C("spring", effort="k*q + k3*q**3").key
    'effort'
    """

    kind = "C"
    keys = ("compliance", "stiffness", "effort")

    def __init__(self, name: str, compliance: Any = None, stiffness: Any = None,
                 effort: Any = None, *, causality: str | None = None, prefer: str | None = None):
        super().__init__(name, compliance=compliance, stiffness=stiffness, effort=effort,
                         causality=causality, prefer=prefer)


class I(Storage):  # the textbook name of the element
    """Inertia (mass, inductance): state ``p_<name>``, ``f = p/inertance`` by default.

    Also ``mass`` (the same as inertance) or a nonlinear ``flow = expr(p)``. The default
    inertance is the symbol named after the element.

    Examples
    --------
    >>> I("m").label
    'I:m'
    """

    kind = "I"
    keys = ("inertance", "mass", "flow")

    def __init__(self, name: str, inertance: Any = None, mass: Any = None, flow: Any = None,
                 *, causality: str | None = None, prefer: str | None = None):
        super().__init__(name, inertance=inertance, mass=mass, flow=flow,
                         causality=causality, prefer=prefer)


class TwoPort(Element):
    ports = 2
    keys = ("modulus",)

    def __init__(self, name: str, modulus: Any = None):
        super().__init__(name, modulus=modulus)


class TF(TwoPort):
    """Transformer: ``e1 = m*e2``, ``f2 = m*f1`` (port 1 the bond in, port 2 the bond out).

    Examples
    --------
    >>> TF("gear", modulus="n").value
    'n'
    """

    kind = "TF"


class GY(TwoPort):
    """Gyrator: ``e1 = r*f2``, ``e2 = r*f1``.

    Examples
    --------
    >>> GY("motor", modulus="Km").kind
    'GY'
    """

    kind = "GY"


class MTF(TF):
    """Modulated transformer; the modulus may depend on time, inputs, states and signals.

    Examples
    --------
    >>> MTF("arm", modulus="l*cos(q_theta)").kind
    'MTF'
    """

    kind = "MTF"


class MGY(GY):
    """Modulated gyrator; the modulus may depend on time, inputs, states and signals.

    Examples
    --------
    >>> MGY("field", modulus="k*i_f").kind
    'MGY'
    """

    kind = "MGY"


class Junction(Element):
    ports = None


class Zero(Junction):
    """0-junction: common effort, signed flows sum to zero.

    Examples
    --------
    >>> Zero("n1").label
    '0:n1'
    """

    kind = "0"


class One(Junction):
    """1-junction: common flow, signed efforts sum to zero.

    Examples
    --------
    >>> One("v").label
    '1:v'
    """

    kind = "1"


class Sensor(Element):
    """A sensor reads a signal from the element or junction it is attached to; it adds no bond.

    Its signal is named after the sensor, becomes an output and may be used in modulated
    elements.
    """

    ports = 0

    def __init__(self, name: str, at: str | Element | None = None):
        super().__init__(name)
        self.at = at.name if isinstance(at, Element) else at


class De(Sensor):
    """Effort sensor: the effort of a 0-junction or of a one-port's bond.

    Examples
    --------
    >>> De("pressure", at="n1").at
    'n1'
    """

    kind = "De"


class Df(Sensor):
    """Flow sensor: the flow of a 1-junction or of a one-port's bond.

    Examples
    --------
    >>> Df("speed", at="v").at
    'v'
    """

    kind = "Df"


class Dq(Sensor):
    """Displacement sensor: ``q`` of a C, or the integral of the flow elsewhere (a new state).

    Examples
    --------
    >>> Dq("x", at="k").kind
    'Dq'
    """

    kind = "Dq"


class Dp(Sensor):
    """Momentum sensor: ``p`` of an I, or the integral of the effort elsewhere (a new state).

    Examples
    --------
    >>> Dp("impulse", at="m").kind
    'Dp'
    """

    kind = "Dp"


#: element classes by the kind written in the bond-list syntax
KINDS: dict[str, type[Element]] = {
    cls.kind: cls
    for cls in (Se, Sf, MSe, MSf, R, C, I, TF, GY, MTF, MGY, Zero, One, De, Df, Dq, Dp)
}
