"""Sources acting on a frame: a force and torque given in world coordinates, or a torque."""

from __future__ import annotations

from ..component import Component
from ..connectors import FRAME

__all__ = ["WorldForce", "Torque"]


class WorldForce(Component):
    """A force ``(fx, fy)`` (world coordinates) and a torque ``tau`` acting on ``frame_b``.

    Each of them not given is an input ``<name>_fx``, ``<name>_fy``, ``<name>_tau``; give
    ``0`` for what is absent. Supplied power: the force times the velocity of the frame's
    origin plus the torque times its angular velocity.

    Parameters
    ----------
    name : str
    fx, fy : float, str or None
        The force in world coordinates; None (default) makes it an input.
    tau : float, str or None
        The torque; None (default) makes it an input.

    Examples
    --------
    >>> WorldForce("push", fy=0.0, tau=0.0).values
    {'fx': None, 'fy': 0.0, 'tau': 0.0}
    """

    parameters = {"fx": None, "fy": None, "tau": None}
    signals = ("fx", "fy", "tau")

    def build(self) -> None:
        frame = self.add_port("frame_b", FRAME)
        for through, value in zip(frame.through, self.parameters):
            self.equation(through, -self.param(value))
        self.energy("supplied", "fx*der(frame_b_x) + fy*der(frame_b_y) + tau*der(frame_b_phi)")


class Torque(Component):
    """A torque ``tau`` acting on ``frame_b``, an input named after the source unless given.

    Parameters
    ----------
    name : str
    tau : float, str or None
        The torque; None (default) makes it the input ``<name>``.

    Examples
    --------
    >>> Torque("motor").signals
    ('tau',)
    """

    parameters = {"tau": None}
    signals = ("tau",)

    def build(self) -> None:
        frame = self.add_port("frame_b", FRAME)
        self.equation(frame.fx, 0)
        self.equation(frame.fy, 0)
        self.equation(frame.tau, -self.param("tau"))
        self.energy("supplied", "tau*der(frame_b_phi)")
