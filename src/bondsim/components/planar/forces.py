"""Line-force elements between two frames: a spring, a damper and both in parallel.

The force acts along the line joining the frame origins, on each frame's origin (no torque);
a positive force ``f`` is a tension pulling the frames together. The direction is undefined
when the origins meet.
"""

from __future__ import annotations

import sympy

from ..component import Component
from ..connectors import FRAME
from .frames import check_value

__all__ = ["Spring", "Damper", "SpringDamper"]


class _LineForce(Component):
    """Two frames, the distance ``s`` between their origins and the tension ``f``."""

    def line(self, s_is_state: bool) -> tuple[sympy.Symbol, sympy.Symbol]:
        a = self.add_port("frame_a", FRAME)
        b = self.add_port("frame_b", FRAME)
        # a damper needs der(s): s is then a state, which the frames' positions fix
        s = self.state("s", "avoid") if s_is_state else self.variable("s")
        f = self.variable("f")
        dx, dy = b.x - a.x, b.y - a.y
        self.equation(s, sympy.sqrt(dx**2 + dy**2))
        self.equation(b.fx, f * dx / s)
        self.equation(b.fy, f * dy / s)
        self.equation(a.fx + b.fx, 0)
        self.equation(a.fy + b.fy, 0)
        self.equation(a.tau, 0)
        self.equation(b.tau, 0)
        return s, f


class Spring(_LineForce):
    """A linear spring ``f = c*(s - s_unstretched)`` between the frame origins.

    Parameters
    ----------
    name : str
    c : float, default 1
        Stiffness, >= 0.
    s_unstretched : float, default 0
        Length at zero force, >= 0.

    Examples
    --------
    >>> print(Spring("k", c=100.0).equations[-1])
    f = c*(s - s_unstretched)
    """

    parameters = {"c": 1.0, "s_unstretched": 0.0}

    def build(self) -> None:
        check_value(self, "c", strict=False)
        check_value(self, "s_unstretched", strict=False)
        s, f = self.line(s_is_state=False)
        self.equation(f, self.param("c") * (s - self.param("s_unstretched")))
        self.energy("stored", "c*(s - s_unstretched)**2/2")


class Damper(_LineForce):
    """A linear damper ``f = d*der(s)`` between the frame origins.

    Parameters
    ----------
    name : str
    d : float, default 1
        Damping coefficient, >= 0.

    Examples
    --------
    >>> Damper("b", d=0.5).selection
    {s: 'avoid'}
    """

    parameters = {"d": 1.0}

    def build(self) -> None:
        check_value(self, "d", strict=False)
        s, f = self.line(s_is_state=True)
        self.equation(f, self.param("d") * self.der(s))
        self.energy("dissipated", "d*der(s)**2")


class SpringDamper(_LineForce):
    """A spring and a damper in parallel: ``f = c*(s - s_unstretched) + d*der(s)``.

    Parameters
    ----------
    name : str
    c : float, default 1
        Stiffness, >= 0.
    d : float, default 1
        Damping coefficient, >= 0.
    s_unstretched : float, default 0
        Length at zero force, >= 0.

    Examples
    --------
    >>> SpringDamper("suspension", c=1e4, d=50.0).values
    {'c': 10000.0, 'd': 50.0, 's_unstretched': 0.0}
    """

    parameters = {"c": 1.0, "d": 1.0, "s_unstretched": 0.0}

    def build(self) -> None:
        for name in self.parameters:
            check_value(self, name, strict=False)
        s, f = self.line(s_is_state=True)
        c, d, s0 = (self.param(p) for p in ("c", "d", "s_unstretched"))
        self.equation(f, c * (s - s0) + d * self.der(s))
        self.energy("stored", "c*(s - s_unstretched)**2/2")
        self.energy("dissipated", "d*der(s)**2")
