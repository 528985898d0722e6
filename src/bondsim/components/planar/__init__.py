"""Planar mechanics after Modelica PlanarMechanics: bodies, rods, joints, line forces and
sources connected at frames (`FRAME`: ``x``, ``y``, ``phi`` across; ``fx``, ``fy``, ``tau``
through, world coordinates).

Bodies feel the gravity of the `World` named ``"world"``; joints keep their coordinates as
states (``select="prefer"``) and bodies' absolute coordinates are eliminated
(``select="avoid"``), so a chain of bodies on joints reduces to the joint coordinates.

A parameter given as a number becomes a parameter symbol with that default
(``rod_rx = 0.0``); given as text (``rx="0"``, ``ry="-l1"``) it enters the equations as
written, which keeps the reduced equations of long chains compact (and lets a component model
share parameter names with a Lagrangian one).

Examples
--------
A pendulum: a point mass on a rod of length 0.5 hanging from a hinge.

>>> from bondsim.components import ComponentModel
>>> model = ComponentModel("pendulum")
>>> world, ground, hinge, rod, bob = model.add(
...     World("world"), Fixed("ground"), Revolute("hinge"),
...     FixedTranslation("rod", rx=0.0, ry=-0.5), Body("bob", m=1.0, I=0.0))
>>> model.connect(ground.frame, hinge.frame_a); model.connect(hinge.frame_b, rod.frame_a)
>>> model.connect(rod.frame_b, bob.frame_a)
>>> system = model.system()
>>> system.states
[hinge_phi, hinge_w]
"""

from ..connectors import FRAME
from .forces import Damper, Spring, SpringDamper
from .frames import Fixed, World
from .joints import Prismatic, Revolute
from .parts import Body, FixedTranslation
from .sources import Torque, WorldForce

__all__ = ["FRAME", "World", "Fixed", "Body", "FixedTranslation", "Revolute", "Prismatic",
           "Spring", "Damper", "SpringDamper", "WorldForce", "Torque"]
