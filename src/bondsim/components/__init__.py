"""Equation-based (acausal) models: raw equations sorted by the shared structural engine."""

from .equation_model import EquationModel, Sorting

__all__ = ["EquationModel", "Sorting"]

from . import library, planar  # noqa: E402
from .bondgraph import BondGraphComponent  # noqa: E402
from .component import Component, Model, connect  # noqa: E402
from .connectors import (  # noqa: E402
    ELECTRICAL,
    FRAME,
    HYDRAULIC,
    ROTATIONAL,
    THERMAL,
    TRANSLATIONAL,
    ConnectorType,
    Port,
)

__all__ += ["BondGraphComponent"]
__all__ += ["Component", "Model", "connect", "ConnectorType", "Port", "TRANSLATIONAL",
            "ROTATIONAL", "ELECTRICAL", "HYDRAULIC", "THERMAL", "FRAME", "library", "planar"]
