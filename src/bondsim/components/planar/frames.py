"""The world (gravity) and frames fixed in it.

A planar frame carries its origin ``x``, ``y`` and angle ``phi`` (world coordinates) and the
force ``fx``, ``fy`` (world coordinates) and torque ``tau`` the connection exerts *on* the
component at that frame (`FRAME`).
"""

from __future__ import annotations

import math
from typing import Any

import sympy

from ...core.errors import ModelError
from ...core.expressions import parse_expression
from ..component import Component
from ..connectors import FRAME

__all__ = ["World", "Fixed"]


def rotate(phi: Any, vx: Any, vy: Any) -> tuple[sympy.Expr, sympy.Expr]:
    """The vector (vx, vy) of a frame at angle `phi`, in world coordinates.

    Examples
    --------
    >>> rotate(sympy.Symbol("phi"), 0, 2)
    (-2*sin(phi), 2*cos(phi))
    """
    c, s = sympy.cos(phi), sympy.sin(phi)
    return c * vx - s * vy, s * vx + c * vy


def number(value: Any) -> float | None:
    """A parameter value as a float when it is a number (or text of one), else None.

    Examples
    --------
    >>> number(2), number("-1"), number("l1"), number(None)
    (2.0, -1.0, None, None)
    """
    if isinstance(value, str):
        value = parse_expression(value)
    if isinstance(value, (int, float, sympy.Number)):
        return float(value)
    return None


def check_value(component: Component, name: str, minimum: float = 0.0,
                strict: bool = True) -> None:
    """Raise `ModelError` when the parameter `name` is a number below `minimum` (or at it,
    when `strict`)."""
    value = number(component.values[name])
    if value is not None:
        if not math.isfinite(value) or value < minimum or (strict and value == minimum):
            bound = f"> {minimum:g}" if strict else f">= {minimum:g}"
            raise ModelError(f"{type(component).__name__} {component.name!r}: parameter "
                             f"{name} = {value:g} must be {bound}")


def check_unit(component: Component, x: str, y: str) -> None:
    """Raise `ModelError` when the parameters (x, y) are numbers not forming a unit vector."""
    vx, vy = number(component.values[x]), number(component.values[y])
    if vx is not None and vy is not None and abs(math.hypot(vx, vy) - 1.0) > 1e-9:
        raise ModelError(f"{type(component).__name__} {component.name!r}: ({x}, {y}) = "
                         f"({vx:g}, {vy:g}) must be a unit vector")


class World(Component):
    """The gravity field: acceleration ``g`` along the unit vector ``(nx, ny)``.

    Like Modelica's ``inner world``, it is found by name: a `Body` feels the gravity of the
    World named ``"world"`` through its variables ``world_gx``, ``world_gy`` (the gravity
    vector); give the body ``world=...`` for a world of another name or inside a submodel
    (``"crane_world"``). A World has no ports.

    Parameters
    ----------
    name : str
        Usually ``"world"``.
    g : float, default 9.81
    nx, ny : float, default 0, -1
        The direction of gravity; numbers are put in the equations as they are.
        The direction of gravity, a unit vector (default: along -y).

    Raises
    ------
    ModelError
        For a negative ``g`` or a direction that is not a unit vector.

    Examples
    --------
    >>> [str(eq) for eq in World("world").equations]
    ['gx = 0', 'gy = -1.0*g']
    """

    parameters = {"g": 9.81, "nx": 0.0, "ny": -1.0}

    def build(self) -> None:
        check_value(self, "g", strict=False)
        check_unit(self, "nx", "ny")
        g, nx, ny = self.param("g"), self.constant("nx"), self.constant("ny")
        self.equation(self.variable("gx"), g * nx)
        self.equation(self.variable("gy"), g * ny)


class Fixed(Component):
    """A frame fixed in the world at ``(x, y)`` with angle ``phi``. Numbers are put in the
    equations as they are (a fixed frame's place is structural); text such as ``y="h"``
    keeps a parameter.

    Parameters
    ----------
    name : str
    x, y : float or str, default 0
        The origin, in world coordinates.
    phi : float or str, default 0
        The angle of the frame.

    Examples
    --------
    >>> [str(eq) for eq in Fixed("ground", x=1.0, phi="phi0").equations]
    ['frame_x = 1.00000000000000', 'frame_y = 0.0', 'frame_phi = phi']
    """

    parameters = {"x": 0.0, "y": 0.0, "phi": 0.0}

    def build(self) -> None:
        frame = self.add_port("frame", FRAME)
        for variable, value in zip(frame.across, ("x", "y", "phi")):
            self.equation(variable, self.constant(value))
