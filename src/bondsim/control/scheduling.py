"""Gain scheduling: gains designed on linearizations at a family of operating points,
interpolated in a scheduling variable, applied to the nonlinear plant.

The scheduled law is ``u = u0(σ) - K(σ) (x - x0(σ))``, each of ``x0``, ``u0`` and ``K``
interpolated linearly between the design points and held beyond the end points.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy

from ..core.errors import ModelError
from ..core.symbols import resolve_values
from ..core.system import LinearSystem, System
from .controllers import _name

__all__ = ["GainSchedule", "gain_schedule"]


def _interpolant(sigma: sympy.Symbol, grid: np.ndarray, values: np.ndarray) -> sympy.Expr:
    """Piecewise-linear interpolation of `values` over `grid`, constant outside."""
    if np.allclose(values, values[0]):
        return sympy.Float(values[0])
    pieces = [(sympy.Float(values[0]), sigma <= grid[0])]
    for k in range(grid.size - 1):
        slope = (values[k + 1] - values[k]) / (grid[k + 1] - grid[k])
        pieces.append((sympy.Float(values[k]) + sympy.Float(slope) * (sigma - grid[k]),
                       sigma <= grid[k + 1]))
    pieces.append((sympy.Float(values[-1]), True))
    return sympy.Piecewise(*pieces)


@dataclass(frozen=True)
class GainSchedule:
    """Gains designed at operating points, from `gain_schedule`.

    Attributes
    ----------
    variable : str
        The scheduling variable.
    values : numpy.ndarray
        Its value at each design point (increasing).
    x0, u0 : numpy.ndarray
        Operating states (points x states) and inputs (points x inputs).
    gains : numpy.ndarray
        points x inputs x states.
    states, inputs : tuple of str
        The plant's names.

    Examples
    --------
    >>> schedule = GainSchedule("x", np.array([0.0, 1.0]), np.zeros((2, 1)), np.zeros((2, 1)),
    ...                         np.array([[[1.0]], [[3.0]]]), ("x",), ("u",))
    >>> schedule.gain(0.25)
    array([[1.5]])
    """

    variable: str
    values: np.ndarray
    x0: np.ndarray
    u0: np.ndarray
    gains: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]

    def gain(self, sigma: float) -> np.ndarray:
        """K interpolated at `sigma` (inputs x states).

        Parameters
        ----------
        sigma : float
            Value of the scheduling variable; held at the end values outside the grid.

        Returns
        -------
        numpy.ndarray

        Examples
        --------
        >>> schedule = GainSchedule("a", np.array([0.0, 1.0]), np.zeros((2, 1)),
        ...                         np.zeros((2, 1)), np.array([[[1.0]], [[3.0]]]), ("x",),
        ...                         ("u",))
        >>> schedule.gain(0.5)
        array([[2.]])
        """
        flat = self.gains.reshape(self.values.size, -1)
        out = [np.interp(sigma, self.values, flat[:, j]) for j in range(flat.shape[1])]
        return np.array(out).reshape(self.gains.shape[1:])

    def controller(self, scheduling: str | None = None, name: str | None = "schedule"
                   ) -> System:
        """The scheduled state-feedback law as a static `System`.

        Parameters
        ----------
        scheduling : str, optional
            Name of the signal σ is read from: default the scheduling variable itself (a
            state of the plant, so an input of the same name that `interconnect` connects to
            that state), or any other name (an external input such as a reference).
        name : str, optional
            Name of the System.

        Returns
        -------
        System
            Inputs: the plant's state names (and the scheduling signal if it is not one of
            them); outputs: the plant's input names.

        Examples
        --------
        >>> schedule = GainSchedule("x", np.array([0.0, 1.0]), np.zeros((2, 1)),
        ...                         np.zeros((2, 1)), np.array([[[1.0]], [[3.0]]]), ("x",),
        ...                         ("u",))
        >>> law = schedule.controller()
        >>> law.inputs, law.outputs
        ([x], [u])
        """
        x = [sympy.Symbol(s) for s in self.states]
        sigma = sympy.Symbol(_name(scheduling, "scheduling", optional=True) or self.variable)
        inputs = x + ([sigma] if sigma not in x else [])
        law = []
        for i in range(len(self.inputs)):
            expr = _interpolant(sigma, self.values, self.u0[:, i])
            for j, xj in enumerate(x):
                k = _interpolant(sigma, self.values, self.gains[:, i, j])
                expr -= k * (xj - _interpolant(sigma, self.values, self.x0[:, j]))
            law.append(expr)
        return System([], [], inputs=inputs, outputs=list(self.inputs), g=law, name=name)


def gain_schedule(system: System, points: Sequence[tuple[Any, Any]],
                  design: Callable[[LinearSystem], Any], variable: str,
                  params: Mapping[Any, Any] | None = None) -> GainSchedule:
    """Linearize `system` at each operating point and design a gain there.

    Parameters
    ----------
    system : System
        The nonlinear plant.
    points : sequence of (x0, u0)
        Operating points (usually equilibria), states and inputs by name or position.
    design : callable
        ``design(lin) -> K`` (inputs x states) on the numeric linearization, e.g.
        ``lambda lin: place(lin, [-2, -3])``.
    variable : str
        A state or input of `system` whose values at the points schedule the gains.
    params : mapping, optional
        Parameter values for the linearizations.

    Returns
    -------
    GainSchedule

    Raises
    ------
    ModelError
        For fewer than two points, an unknown variable, repeated scheduling values, or a
        design returning a gain of the wrong shape.

    Examples
    --------
    ``dx/dt = -x**3 + u`` around ``x0 = 1, 2`` (``u0 = x0**3``), poles at -5:

    >>> x, u = sympy.symbols("x u")
    >>> plant = System([x], [-x**3 + u], inputs=[u])
    >>> schedule = gain_schedule(plant, [({"x": 1}, {"u": 1}), ({"x": 2}, {"u": 8})],
    ...                          lambda lin: 5 + lin.A, "x")
    >>> schedule.gains.ravel().tolist()
    [2.0, -7.0]
    """
    if len(points) < 2:
        raise ModelError("gain_schedule needs at least two operating points")
    names = [s.name for s in (*system.states, *system.inputs)]
    if variable not in names:
        raise ModelError(f"gain_schedule: {variable!r} is not a state or input of the plant; "
                         f"choose one of {', '.join(names)}")
    n, m = len(system.states), len(system.inputs)
    sigma, X0, U0, gains = [], [], [], []
    for k, (x0, u0) in enumerate(points):
        xs = resolve_values(x0, system.states, "state")
        us = resolve_values(u0, system.inputs, "input")
        X0.append([float(xs.get(s, 0.0)) for s in system.states])
        U0.append([float(us.get(s, 0.0)) for s in system.inputs])
        lin = system.linearize(x0=xs, u0=us).numeric(params)
        K = np.atleast_2d(np.asarray(design(lin), dtype=float))
        if K.shape != (m, n):
            raise ModelError(f"gain_schedule: the design returned a gain of shape {K.shape} "
                             f"at point {k}, expected {(m, n)} (inputs x states)")
        gains.append(K)
        sigma.append((X0[-1] + U0[-1])[names.index(variable)])
    order = np.argsort(sigma)
    values = np.asarray(sigma, dtype=float)[order]
    if np.any(np.diff(values) <= 0):
        raise ModelError(f"gain_schedule: two operating points have the same {variable} = "
                         f"{values[np.argmin(np.diff(values))]}; schedule on another variable")
    return GainSchedule(variable, values, np.asarray(X0)[order], np.asarray(U0)[order],
                        np.asarray(gains)[order], tuple(s.name for s in system.states),
                        tuple(s.name for s in system.inputs))
