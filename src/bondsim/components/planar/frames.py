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
from ..component import Component
from ..connectors import FRAME

__all__ = ["World", "Fixed"]


def rotate(phi: Any, vx: Any, vy: Any) -> tuple[sympy.Expr, sympy.Expr]:
    """The vector (vx, vy) of a frame at angle `phi`, in world coordinates."""
    c, s = sympy.cos(phi), sympy.sin(phi)
    return c * vx - s * vy, s * vx + c * vy


def check_value(component: Component, name: str, minimum: float = 0.0,
                strict: bool = True) -> None:
    """Raise `ModelError` when the parameter `name` is a number below `minimum` (or at it,
    when `strict`)."""
    value = component.values[name]
    if isinstance(value, (int, float, sympy.Number)):
        value = float(value)
        if not math.isfinite(value) or value < minimum or (strict and value == minimum):
            bound = f"> {minimum:g}" if strict else f">= {minimum:g}"
            raise ModelError(f"{type(component).__name__} {component.name!r}: parameter "
                             f"{name} = {value:g} must be {bound}")


def check_unit(component: Component, x: str, y: str) -> None:
    """Raise `ModelError` when the parameters (x, y) are numbers not forming a unit vector."""
    vx, vy = component.values[x], component.values[y]
    if all(isinstance(v, (int, float, sympy.Number)) for v in (vx, vy)):
        if abs(math.hypot(float(vx), float(vy)) - 1.0) > 1e-9:
            raise ModelError(f"{type(component).__name__} {component.name!r}: ({x}, {y}) = "
                             f"({float(vx):g}, {float(vy):g}) must be a unit vector")


class World(Component):
    """The gravity field: acceleration ``g`` along the unit vector ``(nx, ny)``.

    Like Modelica's ``inner world``, it is found by name: a `Body` feels the gravity of the
    World named ``"world"`` (its flattened parameters ``world_g``, ``world_nx``, ``world_ny``);
    give the body ``world=...`` for a world of another name or inside a submodel
    (``"crane_world"``). A World has no ports and no equations.

    Parameters
    ----------
    name : str
        Usually ``"world"``.
    g : float, default 9.81
    nx, ny : float, default 0, -1
        The direction of gravity, a unit vector (default: along -y).

    Examples
    --------
    >>> World("world").values
    {'g': 9.81, 'nx': 0.0, 'ny': -1.0}
    """

    parameters = {"g": 9.81, "nx": 0.0, "ny": -1.0}

    def build(self) -> None:
        check_value(self, "g", strict=False)
        check_unit(self, "nx", "ny")


class Fixed(Component):
    """A frame fixed in the world at ``(x, y)`` with angle ``phi``.

    Examples
    --------
    >>> [str(eq) for eq in Fixed("ground", x=1.0).equations]
    ['frame_x = x', 'frame_y = y', 'frame_phi = phi']
    """

    parameters = {"x": 0.0, "y": 0.0, "phi": 0.0}

    def build(self) -> None:
        frame = self.add_port("frame", FRAME)
        for variable, value in zip(frame.across, ("x", "y", "phi")):
            self.equation(variable, self.param(value))
