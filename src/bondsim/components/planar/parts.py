"""Rigid parts: a body with mass and inertia, and a massless rigid rod."""

from __future__ import annotations

from typing import Any

import sympy

from ..component import Component, _check_name
from ..connectors import FRAME
from .frames import check_value, number, rotate

__all__ = ["Body", "FixedTranslation"]


class Body(Component):
    """A rigid body of mass ``m`` and inertia ``I`` about its centre of mass, with one frame
    ``frame_a`` at the centre of mass (Newton-Euler equations, world coordinates).

    States ``x``, ``y``, ``phi``, ``vx``, ``vy``, ``w``, all ``select="avoid"``: when the body
    hangs on joints its absolute coordinates are what the engine eliminates, so the joint
    coordinates stay states. ``I=0`` (a number, or the text ``"0"``) makes a point mass: no
    rotational states, no torque taken, its angle is the one of the frame it is attached to.

    Gravity is the one of the `World` named `world` (its variables ``<world>_gx``,
    ``<world>_gy``; without a World they are parameters without values). Stored energy:
    kinetic plus the potential ``-m (gx x + gy y)``.

    Parameters
    ----------
    name : str
    world : str, default "world"
        The flattened name of the World whose gravity the body feels.
    m : float, default 1
        Mass, > 0.
    I : float, default 0.1
        Inertia about the centre of mass, >= 0; the number 0 (or text ``"0"``) makes a
        point mass.

    Raises
    ------
    ModelError
        For a mass <= 0 or a negative inertia.

    Examples
    --------
    >>> body = Body("bob", m=2.0, I=0.0)
    >>> body.states
    [x, y, vx, vy]
    >>> print(body.equations[-1])
    dvy/dt*m = frame_a_fy + m*world_gy
    """

    parameters = {"m": 1.0, "I": 0.1}

    def __init__(self, name: str, world: str = "world", **values: Any):
        self.world = _check_name(world, "World")
        super().__init__(name, **values)

    def build(self) -> None:
        check_value(self, "m")
        check_value(self, "I", strict=False)
        point = number(self.values["I"]) == 0
        frame = self.add_port("frame_a", FRAME)
        m, inertia = self.param("m"), self.param("I")
        # the world's flattened variables: global names, which flattening leaves as they are
        gx, gy = (sympy.Symbol(f"{self.world}_{v}") for v in ("gx", "gy"))
        x, y = self.state("x", "avoid"), self.state("y", "avoid")
        phi = None if point else self.state("phi", "avoid")
        vx, vy = self.state("vx", "avoid"), self.state("vy", "avoid")
        w = None if point else self.state("w", "avoid")
        self.equation(frame.x, x)
        self.equation(frame.y, y)
        self.equation(self.der(x), vx)
        self.equation(self.der(y), vy)
        stored = m * (vx**2 + vy**2) / 2 - m * (gx * x + gy * y)
        if point:
            self.equation(frame.tau, 0)
        else:
            self.equation(frame.phi, phi)
            self.equation(self.der(phi), w)
            self.equation(inertia * self.der(w), frame.tau)
            stored += inertia * w**2 / 2
        self.equation(m * self.der(vx), frame.fx + m * gx)
        self.equation(m * self.der(vy), frame.fy + m * gy)
        self.energy("stored", stored)


class FixedTranslation(Component):
    """A massless rigid rod: ``frame_b`` sits at ``(rx, ry)`` in ``frame_a`` coordinates, with
    the same angle; the forces balance and so do the torques about ``frame_a``.

    Parameters
    ----------
    name : str
    rx, ry : float, default 1, 0
        The position of ``frame_b`` in ``frame_a`` coordinates; a number 0 is structural
        (the terms it cancels vanish), other values are parameters.

    Examples
    --------
    >>> rod = FixedTranslation("rod", rx=0.0, ry=-0.5)
    >>> print(rod.equations[0])
    frame_b_x = frame_a_x - ry*sin(frame_a_phi)
    """

    parameters = {"rx": 1.0, "ry": 0.0}

    def build(self) -> None:
        a = self.add_port("frame_a", FRAME)
        b = self.add_port("frame_b", FRAME)
        rx, ry = (self.constant(k) if number(self.values[k]) == 0 else self.param(k)
                  for k in ("rx", "ry"))  # a zero offset is structural: its terms vanish
        rx, ry = rotate(a.phi, rx, ry)
        self.equation(b.x, a.x + rx)
        self.equation(b.y, a.y + ry)
        self.equation(b.phi, a.phi)
        self.equation(a.fx + b.fx, 0)
        self.equation(a.fy + b.fy, 0)
        self.equation(a.tau + b.tau + rx * b.fy - ry * b.fx, 0)
