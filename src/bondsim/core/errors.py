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
]


class BondsimError(Exception):
    """Base class of every error bondsim raises on purpose."""


class ModelError(BondsimError, ValueError):
    """A model is malformed: a missing element, a wrong number of bonds, an unknown parameter."""


class CausalityError(ModelError):
    """Causality cannot be assigned, e.g. two effort sources impose effort on one 0-junction."""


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
    """A simulation could not be run or failed."""
