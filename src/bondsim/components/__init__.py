"""Equation-based (acausal) models: raw equations sorted by the shared structural engine."""

from .equation_model import EquationModel, Sorting

__all__ = ["EquationModel", "Sorting"]

from . import library, planar  # noqa: E402
from .bondgraph import BondGraphComponent  # noqa: E402
from .component import Component, ComponentModel, connect  # noqa: E402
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
from .interfaces import (  # noqa: E402
    OnePort,
    PartialCompliant,
    PartialElement1D,
    PartialRotationalCompliant,
    PartialTwoPort,
)

__all__ += ["OnePort", "PartialCompliant", "PartialRotationalCompliant", "PartialTwoPort",
            "PartialElement1D"]
__all__ += ["Component", "ComponentModel", "connect", "ConnectorType", "Port", "TRANSLATIONAL",
            "ROTATIONAL", "ELECTRICAL", "HYDRAULIC", "THERMAL", "FRAME", "library", "planar"]


def __getattr__(name: str):
    # `Model` was renamed so that no two public classes share a name (bondsim.io.Model)
    if name == "Model":
        import warnings

        warnings.warn("bondsim.components.Model is deprecated; use "
                      "bondsim.components.ComponentModel", DeprecationWarning, stacklevel=2)
        return ComponentModel
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
