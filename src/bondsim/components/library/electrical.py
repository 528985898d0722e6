"""Analog electrical components: pins carry potential ``v`` and current ``i`` (into the pin).

Two-pin components extend `bondsim.components.OnePort`: the voltage ``v = p.v - n.v`` and
the current ``i`` from ``p`` to ``n`` through them. Every component declares its energy terms for
``SimResult.energy_balance`` (transducers are lossless and declare none).
"""

from __future__ import annotations

from typing import Any

from ...core.errors import ModelError
from ..component import Component, ComponentModel
from ..connectors import ELECTRICAL, ROTATIONAL
from ..interfaces import OnePort
from .rotational import Damper, Fixed, Inertia

__all__ = ["Resistor", "Inductor", "Capacitor", "VoltageSource", "CurrentSource", "Ground", "EMF",
           "ExcitedEMF", "DCMotor"]


class Resistor(OnePort):
    """``v = R*i``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``R`` (default 1.0): a number, a sympy expression or expression text.

    Examples
    --------
    >>> str(Resistor("R1", R=10).equations[-1])
    'v = R*i'
    """

    parameters = {"R": 1.0}

    def build(self) -> None:
        super().build()
        self.equation(self.v, self.param("R") * self.i)
        self.energy("dissipated", "R*i**2")


class Inductor(OnePort):
    """``L*der(i) = v``; state ``<name>_i``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``L`` (default 1.0): a number, a sympy expression or expression text.

    Examples
    --------
    >>> Inductor("L1").states
    [i]
    """

    parameters = {"L": 1.0}
    state_variables = ("i",)

    def build(self) -> None:
        super().build()
        self.equation(self.param("L") * self.der(self.i), self.v)
        self.energy("stored", "L*i**2/2")


class Capacitor(OnePort):
    """``C*der(v) = i``; state ``<name>_v``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``C`` (default 1.0): a number, a sympy expression or expression text.

    Examples
    --------
    >>> Capacitor("C1").states
    [v]
    """

    parameters = {"C": 1.0}
    state_variables = ("v",)

    def build(self) -> None:
        super().build()
        self.equation(self.param("C") * self.der(self.v), self.i)
        self.energy("stored", "C*v**2/2")


class VoltageSource(OnePort):
    """``p.v - n.v = V``; an input named after the source unless `V` is given (a number, or
    an expression of ``t``).

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``V`` (an input when not given): a number, a sympy expression or expression text.

    Examples
    --------
    >>> VoltageSource("u_a").signals
    ('V',)
    """

    parameters = {"V": None}
    signals = ("V",)

    def build(self) -> None:
        super().build()
        self.equation(self.v, self.param("V"))
        self.energy("supplied", "-v*i")


class CurrentSource(OnePort):
    """A current ``I`` from ``p`` to ``n`` through the source; an input unless given.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``I`` (an input when not given): a number, a sympy expression or expression text.

    Examples
    --------
    >>> CurrentSource("I0", I=0.1).values
    {'I': 0.1}
    """

    parameters = {"I": None}
    signals = ("I",)

    def build(self) -> None:
        super().build()
        self.equation(self.i, self.param("I"))
        self.energy("supplied", "-v*i")


class Ground(Component):
    """The reference potential ``p.v = 0``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        None: the ground has no parameters.

    Examples
    --------
    >>> list(Ground("gnd").ports)
    ['p']
    """

    def build(self) -> None:
        self.equation(self.add_port("p", ELECTRICAL).v, 0)


class EMF(OnePort):
    """An ideal electromechanical transducer (DC-motor gyrator) of constant ``psi``:
    ``v = psi*w``, ``flange.tau = -psi*i``, ``w = der(flange.phi)``.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``psi`` (default 1.0): a number, a sympy expression or expression text.

    Examples
    --------
    >>> sorted(EMF("emf").ports)
    ['flange', 'n', 'p']
    """

    parameters = {"psi": 1.0}

    def build(self) -> None:
        super().build()
        v, i = self.v, self.i
        flange = self.add_port("flange", ROTATIONAL)
        phi, w = self.state("phi", select="avoid"), self.variable("w")
        psi = self.param("psi")
        self.equation(flange.phi, phi)
        self.equation(w, self.der(phi))
        self.equation(v, psi * w)
        self.equation(flange.tau, -psi * i)


class ExcitedEMF(Component):
    """The air gap of a separately excited DC machine: the flux follows the field current,
    ``psi = k_f*i_f``, and the armature sees ``v = psi*w``, ``flange.tau = -psi*i``.

    The field pins ``field_p``, ``field_n`` carry the field current ``i_f`` with no voltage
    across them: put the field winding's resistance and inductance in series with them
    (see `DCMotor`). Lossless, like `EMF`.

    Parameters
    ----------
    name : str
        The component's name; its flattened variables are ``<name>_<variable>``.
    **values
        ``k_f`` (default 1.0): a number, a sympy expression or expression text.

    Examples
    --------
    >>> sorted(ExcitedEMF("airgap").ports)
    ['field_n', 'field_p', 'flange', 'n', 'p']
    >>> [str(eq) for eq in ExcitedEMF("airgap").equations][-3:]
    ['psi = i_f*k_f', 'v = psi*w', 'flange_tau = -i*psi']
    """

    parameters = {"k_f": 1.0}

    def build(self) -> None:
        p, n = self.add_port("p", ELECTRICAL), self.add_port("n", ELECTRICAL)
        fp, fn = self.add_port("field_p", ELECTRICAL), self.add_port("field_n", ELECTRICAL)
        flange = self.add_port("flange", ROTATIONAL)
        v, i, i_f = self.variable("v"), self.variable("i"), self.variable("i_f")
        psi, w = self.variable("psi"), self.variable("w")
        phi = self.state("phi", select="avoid")
        self.equation(v, p.v - n.v)
        self.equation(p.i, i)
        self.equation(n.i, -i)
        self.equation(fp.v, fn.v)
        self.equation(fp.i, i_f)
        self.equation(fn.i, -i_f)
        self.equation(flange.phi, phi)
        self.equation(w, self.der(phi))
        self.equation(psi, self.param("k_f") * i_f)
        self.equation(v, psi * w)
        self.equation(flange.tau, -psi * i)


class DCMotor(ComponentModel):
    """A DC motor: the armature circuit (``Ra``, ``La``), the EMF, and the rotor (inertia
    ``J``, viscous bearing friction ``B_m`` to the housing), with a separately excited field
    circuit (``Rf``, ``Lf``, flux ``psi = k_f*i_f``) or a constant field ``psi``.

    Ports: the armature pins ``p`` and ``n``, the shaft ``flange`` and, with a separate field,
    the field pins ``field_p`` and ``field_n``. Inner components: ``Ra``, ``La``, ``emf``,
    ``rotor``, ``bearing``, ``housing`` (and ``Rf``, ``Lf``); flattened names follow them,
    e.g. ``motor_La_i``, ``motor_rotor_w``, ``motor_emf_psi``.

    Parameters
    ----------
    name : str
    field : {"constant", "separate"}
        ``"constant"`` uses `EMF` with the flux `psi`; ``"separate"`` uses `ExcitedEMF` fed
        by the field circuit.
    **values
        ``R_a``, ``L_a``, ``J``, ``B_m`` and ``psi`` (constant field) or ``R_f``, ``L_f``,
        ``k_f`` (separate field): numbers, symbols or expression text, as for components.
        Missing ones get the name of the value (``R_a`` ...) as a parameter without default.

    Raises
    ------
    ModelError
        For an unknown field mode or value.

    Examples
    --------
    Armature-controlled with a constant field, free shaft: the steady speed is
    ``psi*u_a/(R_a*B_m + psi**2)``.

    >>> from bondsim.components.library.rotational import Torque
    >>> drive = ComponentModel("drive")
    >>> motor, u_a, gnd, load = drive.add(DCMotor("motor"), VoltageSource("u_a"),
    ...                                   Ground("gnd"), Torque("load", tau=0.0))
    >>> drive.connect(u_a.p, motor.p); drive.connect(u_a.n, motor.n)
    >>> drive.connect(u_a.n, gnd.p); drive.connect(motor.flange, load.flange)
    >>> system = drive.system()
    >>> [x.name for x in system.states]
    ['motor_La_i', 'motor_rotor_phi', 'motor_rotor_w']
    """

    _VALUES = {"constant": ("R_a", "L_a", "J", "B_m", "psi"),
               "separate": ("R_a", "L_a", "J", "B_m", "R_f", "L_f", "k_f")}

    def __init__(self, name: str, field: str = "constant", **values: Any):
        super().__init__(name)
        if field not in self._VALUES:
            raise ModelError(f"DCMotor {name!r}: field={field!r}; use 'constant' or 'separate'")
        unknown = sorted(set(values) - set(self._VALUES[field]))
        if unknown:
            raise ModelError(f"DCMotor {name!r} (field={field!r}): unknown value(s) "
                             f"{', '.join(unknown)}; it takes {', '.join(self._VALUES[field])}")
        value = {k: values.get(k, k) for k in self._VALUES[field]}
        Ra, La = self.add(Resistor("Ra", R=value["R_a"]), Inductor("La", L=value["L_a"]))
        if field == "constant":
            emf = self.add(EMF("emf", psi=value["psi"]))
        else:
            emf, Rf, Lf = self.add(ExcitedEMF("emf", k_f=value["k_f"]),
                                   Resistor("Rf", R=value["R_f"]), Inductor("Lf", L=value["L_f"]))
            self.connect(Rf.n, Lf.p)
            self.connect(Lf.n, emf.field_p)
            self.port("field_p", Rf.p)
            self.port("field_n", emf.field_n)
        rotor, bearing, housing = self.add(Inertia("rotor", J=value["J"]),
                                           Damper("bearing", d=value["B_m"]), Fixed("housing"))
        self.connect(Ra.n, La.p)
        self.connect(La.n, emf.p)
        self.connect(emf.flange, rotor.flange_a)
        self.connect(rotor.flange_a, bearing.flange_a)
        self.connect(bearing.flange_b, housing.flange)
        self.port("p", Ra.p)
        self.port("n", emf.n)
        self.port("flange", rotor.flange_b)
