"""Component libraries, one module a physical domain (after the Modelica Standard Library)."""

from . import electrical, hydraulic, rotational, thermal, translational

__all__ = ["electrical", "hydraulic", "rotational", "thermal", "translational"]
