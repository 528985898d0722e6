"""The bondsim exception hierarchy.

Every message names the element, bond, parameter or text line at fault and, where it can,
says what would fix it.
"""

from __future__ import annotations

__all__ = [
    "BondsimError",
    "ModelError",
    "CausalityError",
    "ParseError",
    "SimulationError",
    "StructureError",
    "ConvergenceError",
    "DesignError",
    "MissingDependency",
    "optional_import",
]


import importlib
from types import ModuleType


class BondsimError(Exception):
    """Base class of every error bondsim raises on purpose.

    Catch it to handle any failure bondsim reports about a model, a file or a run; a wrong
    argument *type* is a plain `TypeError` instead.

    Examples
    --------
    >>> issubclass(ModelError, BondsimError), issubclass(MissingDependency, ImportError)
    (True, True)
    """


class ModelError(BondsimError, ValueError):
    """A model is malformed: a missing element, a wrong number of bonds, an unknown parameter.

    Raised while a model is built or derived, and for bad values handed to a back end (an
    unknown parameter name, a NaN parameter value).

    Examples
    --------
    >>> str(ModelError("element 'k' has no bond"))
    "element 'k' has no bond"
    """


class CausalityError(ModelError):
    """Causality cannot be assigned, e.g. two effort sources impose effort on one 0-junction.

    Examples
    --------
    >>> issubclass(CausalityError, ModelError)
    True
    """


class StructureError(ModelError):
    """The equations are singular, over- or under-determined: no unknown is left for an
    equation, or no equation for an unknown, found by the structural analysis.

    Examples
    --------
    >>> issubclass(StructureError, ModelError)
    True
    """


class DesignError(BondsimError, ValueError):
    """A control design is infeasible: uncontrollable modes for pole placement, poles asked
    with the wrong multiplicity, a Riccati equation without a stabilizing solution.

    Examples
    --------
    >>> issubclass(DesignError, BondsimError)
    True
    """


class ParseError(ModelError):
    """A text model or an expression could not be read.

    Parameters
    ----------
    message : str
        What is wrong and what was expected.
    line : int, optional
        1-based line number in the text, when known.
    column : int, optional
        1-based column, when known.
    source : str, optional
        The file name or the offending text line, for the message.

    Examples
    --------
    >>> str(ParseError("expected '->'", line=3, column=7))
    "line 3, column 7: expected '->'"
    """

    def __init__(
        self,
        message: str,
        line: int | None = None,
        column: int | None = None,
        source: str | None = None,
    ):
        self.message = message
        self.line = line
        self.column = column
        self.source = source
        super().__init__(self._format())

    def _format(self) -> str:
        where = []
        if self.source:
            where.append(self.source)
        if self.line is not None:
            where.append(f"line {self.line}")
        if self.column is not None:
            where.append(f"column {self.column}")
        return f"{', '.join(where)}: {self.message}" if where else self.message


class SimulationError(BondsimError, RuntimeError):
    """A simulation could not be run or failed; the message names the time the solver reached.

    Examples
    --------
    >>> issubclass(SimulationError, RuntimeError)
    True
    """


class ConvergenceError(BondsimError, RuntimeError):
    """An iteration did not converge: Newton on algebraic equations, an equilibrium or trim
    search, a tuning or fitting optimisation.

    Examples
    --------
    >>> issubclass(ConvergenceError, BondsimError)
    True
    """


class MissingDependency(BondsimError, ImportError):
    """An optional package is not installed; the message names the pip extra that brings it.

    Parameters
    ----------
    module : str
        The module that could not be imported, e.g. ``"control"``.
    extra : str
        The bondsim extra that installs it, e.g. ``"control"``; or a plain package name.
    feature : str
        What needed it, for the message.

    Examples
    --------
    >>> print(MissingDependency("control", "control", "pole placement"))
    pole placement needs the 'control' package: pip install 'bondsim[control]'
    """

    def __init__(self, module: str, extra: str, feature: str):
        self.module, self.extra, self.feature = module, extra, feature
        install = f"pip install 'bondsim[{extra}]'" if extra in _EXTRAS else f"pip install {extra}"
        super().__init__(f"{feature} needs the {module!r} package: {install}", name=module)


_EXTRAS = ("control", "dae", "fast", "plot", "units", "dask", "edit", "test")


def optional_import(module: str, extra: str, feature: str) -> ModuleType:
    """Import an optional dependency, or raise `MissingDependency` naming its pip extra.

    Parameters
    ----------
    module : str
        Module to import (``"control"``, ``"sksundae"``, ``"matplotlib.pyplot"``).
    extra : str
        The bondsim extra that provides it (``"control"``, ``"dae"``, ``"plot"``, ...), or a
        package name for pip when no extra has it.
    feature : str
        What needs it, e.g. ``"method 'CVODE'"``.

    Returns
    -------
    module

    Raises
    ------
    MissingDependency
        If the import fails.

    Examples
    --------
    >>> optional_import("math", "test", "arithmetic").sqrt(4.0)
    2.0
    >>> optional_import("no_such_module_here", "plot", "plotting")
    Traceback (most recent call last):
    ...
    bondsim.core.errors.MissingDependency: plotting needs the 'no_such_module_here' package: \
pip install 'bondsim[plot]'
    """
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingDependency(module.partition(".")[0], extra, feature) from None
