"""Ideal joints: massless, lossless, one degree of freedom each, optionally driven through a
1D flange (a motor, a damper, a drum)."""

from __future__ import annotations

from typing import Any

from ..component import Component
from ..connectors import FRAME, ROTATIONAL, TRANSLATIONAL
from .frames import check_unit, rotate

__all__ = ["Revolute", "Prismatic"]


class Revolute(Component):
    """A revolute joint: ``frame_b`` turns by the angle ``phi`` about the common origin.

    States ``phi`` and ``w`` (``select="prefer"``), so models of bodies on joints keep the
    joint angles as states. Without a flange the joint transmits no torque about its axis;
    with ``use_flange=True`` the rotational flange ``flange_a`` (angle ``phi``) carries it,
    to be connected to `~bondsim.components.library.rotational` components (a motor torque,
    a damper).

    Parameters
    ----------
    name : str
    use_flange : bool, default False
    **values
        None: a revolute joint has no parameters (any keyword is a `ModelError`).

    Examples
    --------
    >>> joint = Revolute("hinge", use_flange=True)
    >>> list(joint.ports), joint.selection
    (['frame_a', 'frame_b', 'flange_a'], {phi: 'prefer', w: 'prefer'})
    """

    def __init__(self, name: str, use_flange: bool = False, **values: Any):
        self.use_flange = bool(use_flange)
        super().__init__(name, **values)

    def build(self) -> None:
        a = self.add_port("frame_a", FRAME)
        b = self.add_port("frame_b", FRAME)
        phi, w = self.state("phi", "prefer"), self.state("w", "prefer")
        self.equation(b.x, a.x)
        self.equation(b.y, a.y)
        self.equation(b.phi, a.phi + phi)
        self.equation(self.der(phi), w)
        self.equation(a.fx + b.fx, 0)
        self.equation(a.fy + b.fy, 0)
        self.equation(a.tau + b.tau, 0)
        if self.use_flange:
            flange = self.add_port("flange_a", ROTATIONAL)
            self.equation(flange.phi, phi)
            self.equation(flange.tau + b.tau, 0)  # the flange's torque drives frame_b
        else:
            self.equation(b.tau, 0)


class Prismatic(Component):
    """A prismatic joint: ``frame_b`` slides by ``s`` along the unit vector ``(rx, ry)``
    fixed in ``frame_a``, with the same angle.

    States ``s`` and ``v`` (``select="prefer"``). Without a flange the joint transmits no
    force along its axis; with ``use_flange=True`` the translational flange ``flange_a``
    (position ``s``) carries it: a force source, or a drum through a
    `~bondsim.components.library.translational.RackAndPinion` (a rope of controlled length).

    Parameters
    ----------
    name : str
    use_flange : bool, default False
    rx, ry : float, default 1, 0
        The axis in ``frame_a`` coordinates, a unit vector (numbers are put in the
        equations as they are: the axis is structural).

    Raises
    ------
    ModelError
        When (rx, ry) are numbers that do not form a unit vector.

    Examples
    --------
    >>> rope = Prismatic("rope", use_flange=True, rx=0.0, ry=-1.0)
    >>> rope.states, rope.flange_a
    ([s, v], Port(rope.flange_a, translational))
    """

    parameters = {"rx": 1.0, "ry": 0.0}

    def __init__(self, name: str, use_flange: bool = False, **values: Any):
        self.use_flange = bool(use_flange)
        super().__init__(name, **values)

    def build(self) -> None:
        check_unit(self, "rx", "ry")
        a = self.add_port("frame_a", FRAME)
        b = self.add_port("frame_b", FRAME)
        s, v = self.state("s", "prefer"), self.state("v", "prefer")
        ex, ey = rotate(a.phi, self.constant("rx"), self.constant("ry"))  # a fixed axis
        self.equation(b.x, a.x + s * ex)
        self.equation(b.y, a.y + s * ey)
        self.equation(b.phi, a.phi)
        self.equation(self.der(s), v)
        self.equation(a.fx + b.fx, 0)
        self.equation(a.fy + b.fy, 0)
        # the force across the axis as its own unknown, so that the torque balance (which a
        # zero stroke s degenerates) is not what fixes the direction of frame_b's force
        normal = self.variable("f_normal")
        self.equation(normal, ex * b.fy - ey * b.fx)
        self.equation(a.tau + b.tau + s * normal, 0)
        axial = ex * b.fx + ey * b.fy  # what frame_b pushes back along the axis
        if self.use_flange:
            flange = self.add_port("flange_a", TRANSLATIONAL)
            self.equation(flange.s, s)
            self.equation(flange.f + axial, 0)
        else:
            self.equation(axial, 0)
