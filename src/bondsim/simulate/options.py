"""`SolverOptions`: the one set of integrator settings, with the one set of defaults."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

from .. import config
from ..core.errors import ModelError

__all__ = ["SolverOptions", "METHODS", "SCIPY_METHODS", "SUNDIALS_METHODS", "AUTO"]

SCIPY_METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
SUNDIALS_METHODS = ("CVODE", "IDA")
METHODS = SCIPY_METHODS + SUNDIALS_METHODS
AUTO = "auto"  # the default: a method and a route chosen per model (bondsim.simulate.choice)


@dataclass(frozen=True)
class SolverOptions:
    """How to integrate: the method and its tolerances and limits.

    `System.simulate`, hybrid runs, sweeps, model files and the command line all build one of
    these, so they share its defaults (from `bondsim.config`).

    Parameters
    ----------
    method : str, optional
        ``"auto"`` (the default, `bondsim.config.METHOD_AUTO`): `simulate` chooses the method
        and the route from the model's size, stiffness and structure (see
        `bondsim.simulate.choice`); or ``RK45``, ``RK23``, ``DOP853``, ``Radau``, ``BDF``,
        ``LSODA`` (scipy), ``CVODE``, ``IDA`` (SUNDIALS, the ``[dae]`` extra). None is the
        same as ``"auto"``. Hybrid runs choose for each mode's stretch as `simulate`
        does on the Python route; `resolved` reads ``"auto"`` as
        `bondsim.config.METHOD_ODE` for explicit state equations and
        `bondsim.config.METHOD_DAE` for models that keep algebraic variables.
    rtol, atol : float
        Relative and absolute tolerances.
    max_step : float
        Largest step; ``inf`` leaves it to the solver.
    first_step : float, optional
        Size of the first step; None lets the solver choose.
    max_steps : int
        Steps one run may take before it stops with a `SimulationError` naming the time
        reached.

    Raises
    ------
    ModelError
        For an unknown method or a tolerance, step or count that is not a positive number.
    TypeError
        For a value of the wrong type.

    Examples
    --------
    >>> SolverOptions()
    SolverOptions(method='auto', rtol=1e-06, atol=1e-09, max_step=inf, first_step=None, \
max_steps=500000)
    >>> SolverOptions(method="BDF", rtol=1e-8).resolved(is_dae=False).method
    'BDF'
    >>> SolverOptions().resolved(is_dae=True).method
    'IDA'
    """

    method: str | None = config.METHOD_AUTO
    rtol: float = config.RTOL
    atol: float = config.ATOL
    max_step: float = math.inf
    first_step: float | None = None
    max_steps: int = config.MAX_STEPS

    def __post_init__(self) -> None:
        if self.method is None:
            object.__setattr__(self, "method", AUTO)
        if not isinstance(self.method, str):
            raise TypeError(f"method must be a string, got {self.method!r}")
        if self.method not in METHODS and self.method != AUTO:
            raise ModelError(
                f"unknown method {self.method!r}; choose one of {', '.join(METHODS)}, or "
                f"{AUTO} (the default)"
            )
        for name in ("rtol", "atol", "max_step", "first_step"):
            value = getattr(self, name)
            if value is None and name == "first_step":
                continue
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise TypeError(f"{name} must be a number, got {value!r}")
            if math.isnan(value) or value <= 0 or (math.isinf(value) and name != "max_step"):
                finite = "" if name == "max_step" else " finite"
                raise ModelError(f"{name} must be a positive{finite} number, got {value!r}")
        if isinstance(self.max_steps, bool) or not isinstance(self.max_steps, int):
            raise TypeError(f"max_steps must be an integer, got {self.max_steps!r}")
        if self.max_steps <= 0:
            raise ModelError(f"max_steps must be positive, got {self.max_steps}")

    def resolved(self, is_dae: bool) -> SolverOptions:
        """These options with ``"auto"`` read as the fixed default for a model of that kind.

        Parameters
        ----------
        is_dae : bool
            Whether the model keeps algebraic variables.

        Returns
        -------
        SolverOptions

        Examples
        --------
        >>> SolverOptions().resolved(is_dae=False).method
        'LSODA'
        """
        if self.method != AUTO:
            return self
        return replace(self, method=config.METHOD_DAE if is_dae else config.METHOD_ODE)

    @classmethod
    def from_mapping(cls, values: dict[str, Any], where: str = "solver options") -> SolverOptions:
        """Options from a mapping such as a model file's ``[simulation]`` table.

        Parameters
        ----------
        values : dict
            Keys among the fields of `SolverOptions`; other keys are an error.
        where : str
            What the mapping is, for the message.

        Returns
        -------
        SolverOptions

        Raises
        ------
        ModelError
            For an unknown key or a bad value.

        Examples
        --------
        >>> SolverOptions.from_mapping({"method": "Radau", "rtol": 1e-8}).rtol
        1e-08
        """
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ModelError(f"{where}: unknown option(s) {', '.join(unknown)}; "
                             f"known: {', '.join(sorted(known))}")
        return cls(**values)
