"""``method="auto"``: the method and the route chosen for each model.

`simulate` without a method (the default, ``method="auto"``) looks at the model and the run:

1. **The route.** The CasADi route (`bondsim.simulate.casadi_route`: CVODES or IDAS with the
   model translated to CasADi, no Python in the solver's loop) whenever casadi is installed
   and the run has nothing that route leaves to Python: no events, no input given as a
   Python callable or noise, no piecewise function in the equations, no pivot of the state
   selection that can vanish, the default code back end. Otherwise the Python route (the
   adapters of `bondsim.simulate.solvers`), and ``res.stats["reason"]`` says why.
2. **Stiffness**, from the Jacobian at the start: the fastest decay rate (the largest
   ``-Re(lambda)`` of its eigenvalues) times the time span. A Gershgorin bound of the
   eigenvalues settles it without an eigenvalue computation when even the bound is small;
   otherwise the eigenvalues are computed (dense, up to 2,000 unknowns; beyond, the model is
   taken as stiff). From `bondsim.config.STIFF_FROM` on the model is stiff.
3. **The method.** On the CasADi route, CVODES with BDF formulas for a stiff model and Adams
   formulas otherwise (both with Newton iterations, so a misjudged model is still solved),
   IDAS for a model that keeps algebraic variables. On the Python route, IDA for such a model
   (`bondsim.config.METHOD_DAE`); CVODE (or BDF without scikit-sundae) for a stiff model or
   one of more than `bondsim.config.LSODA_UP_TO` unknowns; LSODA otherwise. A stiff model is
   thus never run on an explicit method or on LSODA by default.

``res.stats`` reports the result: ``method``, ``route`` and ``reason`` (the size, the
stiffness estimate and, for a fallback, the cause). A run that fails on the CasADi route is
repeated on the Python route, which names the time and the expression at fault.
"""

from __future__ import annotations

import hashlib
import math
import time
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .. import config
from ..core.errors import MissingDependency, ModelError, optional_import
from ..core.expressions import as_expression
from ..core.structure import state_pivots
from ..core.system import System
from .compiled import CompiledSystem, _check_backend, compile_system
from .options import SolverOptions
from .response import SolverStats, time_grid
from .result import SimResult
from .values import RunValues

__all__ = ["Choice", "choose_method", "stiffness", "simulate_auto"]


@dataclass(frozen=True)
class Choice:
    """What ``method="auto"`` chose for a run.

    Attributes
    ----------
    method : str
        The integrator (``CVODE`` or ``IDA`` on the CasADi route, any method of
        `bondsim.simulate.options.METHODS` on the Python route).
    route : str
        ``"casadi"`` or ``"python"``.
    stiff : bool or None
        The stiffness estimate (None where it was not needed).
    reason : str
        The account given in ``res.stats["reason"]``.

    Examples
    --------
    >>> Choice("LSODA", "python", False, "small and not stiff").route
    'python'
    """

    method: str
    route: str
    stiff: bool | None
    reason: str


def stiffness(jacobian: Any, span: float) -> tuple[bool, float, str]:
    """Whether a model is stiff over `span`, from its Jacobian at the start.

    Parameters
    ----------
    jacobian : ndarray, scipy sparse matrix or tuple
        The Jacobian of the state equations in the states, or its sparse entries as
        ``(rows, cols, values, size)``.
    span : float
        The time span of the run.

    Returns
    -------
    stiff : bool
        True when the fastest decay rate times the span reaches `bondsim.config.STIFF_FROM`.
    rate : float
        The fastest decay rate (or its Gershgorin bound).
    how : str
        How the rate was found, for the account.

    Examples
    --------
    >>> stiffness(np.array([[-1.0, 0.0], [0.0, -1e5]]), 10.0)[:2]
    (True, 100000.0)
    >>> stiffness(np.array([[0.0, 1.0], [-4.0, -0.1]]), 10.0)[0]
    False
    """
    if isinstance(jacobian, tuple):  # (rows, cols, values, size): the sparse entries
        rows, _, data, size = jacobian
    else:
        from scipy import sparse

        matrix = sparse.coo_matrix(jacobian)
        rows, data, size = matrix.row, matrix.data, matrix.shape[0]
    data = np.asarray(data, dtype=float)
    if size == 0 or data.size == 0:
        return False, 0.0, "a Jacobian without entries"
    if not np.all(np.isfinite(data)):
        return True, float("inf"), "a Jacobian that is not finite at the start"
    bound = float(np.max(np.bincount(np.asarray(rows), weights=np.abs(data), minlength=size)))
    if bound * span < config.STIFF_FROM:
        return False, bound, "Gershgorin bound of the eigenvalues"
    if size > 2000:
        return True, bound, "Gershgorin bound (too many unknowns for eigenvalues)"
    dense = np.zeros((size, size))
    np.add.at(dense, (np.asarray(rows), np.asarray(jacobian[1] if isinstance(jacobian, tuple)
                                                   else matrix.col)), data)
    eigenvalues = np.linalg.eigvals(dense)
    rate = float(max(np.max(-eigenvalues.real), 0.0))
    return rate * span >= config.STIFF_FROM, rate, "eigenvalues of the Jacobian"


def choose_method(system: System, jacobian: Any, span: float,
                  route: str = "python") -> Choice:
    """The method ``method="auto"`` takes for `system` on a route.

    Parameters
    ----------
    system : System
    jacobian : ndarray or scipy sparse matrix
        Jacobian of the state equations at the start (ignored for a DAE).
    span : float
        Time span of the run.
    route : {"python", "casadi"}

    Returns
    -------
    Choice

    Examples
    --------
    >>> import sympy
    >>> x = sympy.Symbol("x")
    >>> choose_method(System([x], [-1e6 * x]), np.array([[-1e6]]), 1.0).method in (
    ...     "CVODE", "BDF")
    True
    >>> choose_method(System([x], [-x]), np.array([[-1.0]]), 1.0).method
    'LSODA'
    """
    size = len(system.states) + len(system.algebraic)
    if system.is_dae:
        method = "IDA" if route == "casadi" else config.METHOD_DAE
        what = "IDAS" if route == "casadi" else method
        return Choice(method, route, None, f"{size} unknowns with algebraic variables: {what}")
    stiff, rate, how = stiffness(jacobian, span)
    account = (f"{size} unknowns, {'stiff' if stiff else 'not stiff'} (fastest decay rate "
               f"{rate:.3g} x span {span:.3g} {'>=' if stiff else '<'} {config.STIFF_FROM:g}, "
               f"{how})")
    if route == "casadi":
        formulas = "BDF" if stiff else "Adams"
        return Choice("CVODE", route, stiff, f"{account}: CasADi CVODES, {formulas} formulas")
    if stiff or size > config.LSODA_UP_TO:
        try:
            optional_import("sksundae", "dae", "CVODE")
            method = "CVODE"
        except MissingDependency:
            method = "BDF"
        why = "stiff" if stiff else f"more than {config.LSODA_UP_TO} unknowns"
        return Choice(method, route, stiff, f"{account}: {method} ({why})")
    return Choice(config.METHOD_ODE, route, stiff, f"{account}: {config.METHOD_ODE}")


class _Defaults:
    """The parameters and their defaults of a System, to resolve a run's values without
    compiling the System's Python code (the CasADi route does not need it)."""

    parameters = CompiledSystem.parameters

    def __init__(self, system: System):
        self.params = list(system.params)
        self.defaults = dict(system.params)


_DEFAULTS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _defaults(system: System) -> _Defaults:
    found = _DEFAULTS.get(system)
    if found is None:
        found = _DEFAULTS[system] = _Defaults(system)
    return found


def _fast_route_refusal(system: System, events: Any, backend: str) -> str | None:
    """Why the run cannot take the CasADi route before anything is translated, or None."""
    if backend != "python":
        return f"backend={backend!r} runs on the Python route"
    if system.is_dae and system.dependent:
        algebraic = set(system.algebraic)
        if any(as_expression(pivot).free_symbols & algebraic
               for _, pivot in state_pivots(system)):
            return ("a pivot of the state selection holds an algebraic variable; the Python "
                    "route watches it")
    try:
        optional_import("casadi", "fast", "the CasADi route")
    except MissingDependency:
        return "casadi is not installed (pip install 'bondsim[fast]')"
    return None


def simulate_auto(system: System, t: Any, x0: Mapping[Any, Any] | Sequence[float] | None,
                  inputs: Any, params: Mapping[Any, Any] | None, events: Any, z0: Any,
                  backend: str, options: SolverOptions, partial: bool) -> SimResult:
    """`simulate` with ``method="auto"``: choose the route and the method, and run.

    Parameters
    ----------
    system : System
    t, x0, inputs, params, events, z0, backend, partial
        As for `bondsim.simulate.run.simulate`.
    options : SolverOptions
        With ``method="auto"``; the tolerances and limits are kept.

    Returns
    -------
    SimResult
        With ``stats["route"]`` and ``stats["reason"]`` saying what was chosen and why.

    Examples
    --------
    >>> import sympy
    >>> x, k = sympy.symbols("x k")
    >>> res = simulate_auto(System([x], [-k * x]), 1, {"x": 1}, None, {"k": 2}, None, None,
    ...                     "python", SolverOptions(), False)
    >>> round(float(res["x"][-1]), 4), res.stats["method"] in ("CVODE", "LSODA")
    (0.1353, True)
    """
    from .run import _check_signals, _integrate

    _check_backend(backend)
    width = (len(system.states) + len(system.algebraic) + len(system.inputs)
             + len(system.outputs))
    times = time_grid(t, variables=width)
    if times.size < 2:
        raise ModelError("simulate needs an end time or at least two output times")
    refusal = _fast_route_refusal(system, events, backend)
    compiled = None if refusal is None else compile_system(system, backend)
    values = RunValues.resolve(system, params=params, x0=x0, inputs=inputs, z0=z0,
                               compiled=compiled if compiled is not None else _defaults(system))
    t0, t1 = float(times[0]), float(times[-1])
    span = t1 - t0
    _check_signals(system, values, t0, t1)
    model = None
    if refusal is None:
        from .casadi_route import Unsupported, casadi_model

        try:
            model = casadi_model(system, values.signals)
        except Unsupported as why:
            refusal = str(why)
    y0 = np.concatenate([values.x0, values.z0])
    if model is not None:
        choice = _casadi_choice(system, model, t0, span, y0, values.params)
        if events or model.switches:  # located between CasADi's runs
            from .casadi_events import run_with_events

            res = run_with_events(system, model, times, values, options, choice, events)
        else:
            res = _run_casadi(system, model, times, values, options, choice)
        if isinstance(res, SimResult):
            return res
        refusal = res  # the CasADi run failed: the Python route says where and why
    if compiled is None:
        compiled = compile_system(system, backend)
    jac = None
    if not system.is_dae:
        try:
            jac = compiled.jac(t0, values.x0, values.u(t0), list(values.params), sparse=True)
        except Exception:  # noqa: BLE001 - a model that fails at its start fails in the run
            jac = np.full((1, 1), np.inf)
    choice = choose_method(system, jac, span, "python")
    reason = f"{choice.reason}; not on the CasADi route: {refusal}"
    opts = replace(options, method=choice.method)
    res = _integrate(system, compiled, times, values, opts, events, partial)
    return replace(res, stats=replace(res.stats, route="python", reason=reason))


def _casadi_choice(system: System, model: Any, t0: float, span: float, y0: np.ndarray,
                   p: Sequence[float]) -> Choice:
    """`choose_method` on the CasADi route, kept per model for a start met again (a run
    repeated with the same values does not evaluate the Jacobian again)."""
    key = (t0, span, y0.tobytes(), tuple(p))
    choices = model.__dict__.setdefault("choices", {})
    found = choices.get(key)
    if found is None:
        jac = None if system.is_dae else model.jacobian_entries(t0, y0, p)
        found = choose_method(system, jac, span, "casadi")
        if len(choices) >= 16:
            choices.pop(next(iter(choices)))
        choices[key] = found
    return found


def _run_casadi(system: System, model: Any, times: np.ndarray, values: RunValues,
                options: SolverOptions, choice: Choice) -> SimResult | str:
    """The run on the CasADi route, in stretches between the inputs' breakpoints; the reason
    for the Python route instead when it fails."""
    from .casadi_route import short_of_jump

    start = time.perf_counter()
    p = list(values.params)
    t0, t1 = float(times[0]), float(times[-1])
    edges = [b for b in values.breakpoints if t0 < b < t1] + [t1]
    y_now = np.concatenate([values.x0, values.z0])
    y = np.empty((times.size, y_now.size))
    y[0] = y_now
    filled = 1
    t_now = t0
    counts = {"nfev": 0, "njev": 0, "nlu": 0, "steps": 0, "rejected": 0}
    started = None
    if system.is_dae:  # IDAS starts from Newton's root (its IDACalcIC gives up on hard loops)
        started = _consistent_start(model, t0, y_now, p)
        y_now = y[0] = y_now if started is None else started
    for edge in edges:
        if system.is_dae and t_now > t0:  # after an input's jump: z on its next piece
            found = _consistent_start(model, t_now, y_now, p)
            y_now = y_now if found is None else found
            if times[filled - 1] == t_now:  # the jump's instant is an output time
                y[filled - 1] = y_now
        wanted = times[(times > t_now) & (times <= edge)]
        grid = wanted if wanted.size and wanted[-1] == edge else np.append(wanted, edge)
        grid = short_of_jump(grid, t_now, edge, t1)
        try:
            with np.errstate(all="ignore"):
                target = y[filled:filled + grid.size] if grid.size == wanted.size else None
                samples, spent = model.integrate(t_now, grid, y_now, p, options, choice.stiff,
                                                 out=target)
        except RuntimeError as error:
            lines = [line for line in str(error).strip().splitlines() if line.strip()]
            return f"CasADi's {'IDAS' if system.is_dae else 'CVODES'} failed " \
                   f"({lines[-1].strip() if lines else 'no message'})"
        for key in counts:
            counts[key] += spent[key]
        if samples is not target:
            y[filled:filled + wanted.size] = samples[: wanted.size]
        filled += wanted.size
        y_now, t_now = samples[-1], float(edge)
        if counts["steps"] > options.max_steps:
            return f"the run needs more than max_steps = {options.max_steps} steps"
    if system.is_dae and started is None:  # Newton failed: IDAS's own consistent start
        y[0, model.n_states:] = _idas_start(model, times, y, p, options)
    if not _finite(y):
        return "the solution is not finite"
    inputs = _input_rows(model, values.signals, times)
    outputs = model.outputs_at(times, y, p)
    if inputs is None or not _finite(outputs):
        return "an input or an output is not finite"
    n = model.n_states
    wall = time.perf_counter() - start
    stats = SolverStats(choice.method, counts["nfev"], counts["njev"], counts["nlu"],
                        counts["steps"], counts["rejected"], 0, wall, route="casadi",
                        reason=f"{choice.reason}; {model.reason}")
    return SimResult(t=times, x=y[:, :n].T, u=inputs, y=outputs.T, z=y[:, n:].T,
                     system=system, params=p, status=0,
                     message="reached the end", stats=stats, events=[])


def _finite(values: np.ndarray) -> bool:
    """Whether every entry is finite: a NaN or an infinity makes the sum NaN or infinite, so
    a finite sum settles it in one pass (an overflowing sum of finite entries is checked
    entry by entry)."""
    with np.errstate(all="ignore"):
        if math.isfinite(float(np.add.reduce(values.ravel(order="K")))):  # no copy
            return True
    return bool(np.all(np.isfinite(values)))


def _input_rows(model: Any, signals: Sequence[Any], times: np.ndarray) -> np.ndarray | None:
    """The inputs at each time (one row an input), None when one is not finite. The rows of a
    grid and signals met before are kept on the model (signals are values, the grid is
    recognised by its bytes), and the result gets its own copy."""
    try:
        key = (tuple(signals), times.size, hashlib.sha1(times.tobytes()).digest())
        found = model.__dict__.setdefault("input_rows", {}).get(key)
    except (TypeError, ValueError):  # a signal holding something unhashable
        key, found = None, None
    if found is not None:
        return found.copy()
    rows = np.empty((len(signals), times.size))
    for row, signal in zip(rows, signals):
        row[:] = signal(times)
    if not _finite(rows):
        return None
    if key is not None:
        kept = model.__dict__["input_rows"]
        if len(kept) >= 16:
            kept.pop(next(iter(kept)))
        kept[key] = rows.copy()
    return rows


def _residual_entries(model: Any, t: float, y: np.ndarray,
                      p: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """The residuals of the CasADi model at ``(t, y)`` and the entries of their Jacobian in
    the algebraic variables (at ``model.__dict__["newton_pattern"]``)."""
    n = model.n_states
    buffer, evaluate = model.dae.buffer()  # CasADi's numeric buffers: no matrix conversions
    arguments = [np.array([float(t)]), np.ascontiguousarray(y[:n], dtype=float),
                 np.ascontiguousarray(y[n:], dtype=float), model.hoisted(p).copy(),
                 np.zeros(0)]
    for k, array in enumerate(arguments):
        buffer.set_arg(k, memoryview(array))
    r = np.zeros(model.n_algebraic)
    buffer.set_res(1, memoryview(r))  # the residuals alone
    evaluate()
    rows, cols, values, _ = model.jacobian_entries(t, y, p)
    block = model.__dict__.get("newton_block")
    if block is None:
        block = model.__dict__["newton_block"] = (rows >= n) & (cols >= n)
        model.__dict__["newton_pattern"] = (rows[block] - n, cols[block] - n)
    return r, values[block]


def _consistent_start(model: Any, t: float, y: np.ndarray,
                      p: Sequence[float]) -> np.ndarray | None:
    """`y` with its algebraic part solved from the residuals at `t` by Newton's method (the
    routine of the Python route, `bondsim.simulate.compiled.newton_algebraic`): IDAS's own
    initial correction (IDACalcIC) gives up on strongly nonlinear loops that Newton solves
    from the same guess. None when Newton does not converge, for IDAS to try."""
    from ..core.errors import ConvergenceError
    from .compiled import newton_algebraic

    def evaluate(trial: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r, values = _residual_entries(model, t, trial, p)
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(values))):
            raise ConvergenceError(f"the residuals are not finite at t = {t:g}")
        return r, values

    y = np.asarray(y, dtype=float)
    try:
        if "newton_pattern" not in model.__dict__:  # the pattern, before Newton reads it
            _residual_entries(model, t, y, p)
        z = newton_algebraic(evaluate, y, model.n_states, model.__dict__["newton_pattern"],
                             t, "of the model")
    except (ConvergenceError, RuntimeError):
        return None
    return np.concatenate([y[: model.n_states], z])


def _idas_start(model: Any, times: np.ndarray, y: np.ndarray, p: list,
                options: SolverOptions) -> np.ndarray:
    """The algebraic variables at the start that satisfy the residuals, from IDAS run over a
    vanishing first stretch (its consistent initial values), where Newton did not converge."""
    first = float(times[0])
    tiny = (float(times[1]) - first) * 1e-9
    try:
        start, _ = model.integrate(first, np.array([first + tiny]), y[0], p, options, True)
        return start[0, model.n_states:]
    except RuntimeError:
        return y[0, model.n_states:]
