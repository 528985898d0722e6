"""Equation-based (acausal) models: raw equations sorted by the shared structural engine."""

from .equation_model import EquationModel, Sorting

__all__ = ["EquationModel", "Sorting"]
