"""`simulate`: integrate a System with scipy's solvers or SUNDIALS (CVODE, IDA)."""

from __future__ import annotations

import time
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..core.errors import ConvergenceError, ModelError, SimulationError
from ..core.symbols import resolve_values
from ..core.system import System
from .compiled import CompiledSystem, NewtonODE, compile_system
from .events import compile_events
from .result import SimResult

__all__ = ["simulate", "METHODS"]

SCIPY_METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
SUNDIALS_METHODS = ("CVODE", "IDA")
METHODS = SCIPY_METHODS + SUNDIALS_METHODS
_IMPLICIT = ("Radau", "BDF", "LSODA")
_MAX_EVENTS = 10_000


def _times(t: Any) -> np.ndarray:
    times = np.atleast_1d(np.asarray(t, dtype=float))
    if times.size == 1:
        times = np.linspace(0.0, float(times[0]), 1001)
    elif times.size == 2:
        times = np.linspace(times[0], times[1], 1001)
    if not np.all(np.diff(times) > 0) or not np.all(np.isfinite(times)):
        raise ModelError("simulation times must be finite and strictly increasing")
    return times


def _input_function(system: System, inputs: Any):
    """u(t) as a list, and the input breakpoints."""
    from .signals import as_signal

    if isinstance(inputs, Mapping) or inputs is None:
        given = resolve_values(inputs, system.inputs, "input")
    else:
        given = resolve_values(list(inputs), system.inputs, "input")
    values = [given.get(u, 0.0) for u in system.inputs]
    signals = [as_signal(v) for v in values]
    breakpoints = sorted({b for s in signals for b in s.breakpoints})
    if all(isinstance(v, (int, float)) for v in values):
        constant = [float(v) for v in values]

        def u(t: float) -> list[float]:
            return constant
    else:
        def u(t: float) -> list[float]:
            return [float(s(t)) for s in signals]

    return u, breakpoints


def simulate(
    system: System,
    t: Any,
    x0: Mapping[Any, Any] | Sequence[float] | None = None,
    inputs: Mapping[Any, Any] | Sequence[Any] | None = None,
    params: Mapping[Any, Any] | None = None,
    method: str | None = None,
    rtol: float = 1e-6,
    atol: float = 1e-9,
    max_step: float = np.inf,
    events: Sequence[Any] | None = None,
    z0: Mapping[Any, Any] | Sequence[float] | None = None,
    backend: str = "python",
) -> SimResult:
    """Simulate `system`; see `System.simulate`."""
    if method is None:
        method = "IDA" if system.is_dae else "LSODA"
    if method not in METHODS:
        raise ModelError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    times = _times(t)
    compiled = compile_system(system, backend)
    p = compiled.parameters(params)
    x = np.zeros(compiled.n_states)
    for symbol, value in resolve_values(x0, system.states, "state").items():
        x[system.states.index(symbol)] = float(value)
    z = np.zeros(compiled.n_algebraic)
    for symbol, value in resolve_values(z0, system.algebraic, "algebraic variable").items():
        z[system.algebraic.index(symbol)] = float(value)
    u, breakpoints = _input_function(system, inputs)
    compiled_events = compile_events(events, system, compiled)
    runner = _run_scipy if method in SCIPY_METHODS else _run_sundials
    model, y_now = compiled, np.concatenate([x, z])
    if system.is_dae and method != "IDA":  # ODE methods: Newton on the residuals
        model, y_now = NewtonODE(compiled, z), x
        compiled_events = [(spec, *_along_residuals(model, condition, reset))
                           for spec, condition, reset in compiled_events]

    start = time.perf_counter()
    stats = {"nfev": 0, "njev": 0, "nlu": 0, "steps": 0, "rejected": None, "events": 0}
    # Integrate piecewise, from breakpoint to breakpoint of the inputs, restarting after every
    # event that resets states.
    edges = [b for b in breakpoints if times[0] < b < times[-1]] + [times[-1]]
    t_now = times[0]
    out_t: list = []
    out_y: list = []
    log: list = []
    status, message = 0, "reached the end"
    for edge in edges:
        while status == 0 and t_now < edge:
            segment = times[(times > t_now) & (times <= edge)]
            seg_t, seg_y, t_now, y_end, event, passing = runner(
                model, method, t_now, edge, y_now, segment, u, p, rtol, atol, max_step,
                compiled_events, stats,
            )
            first = 0 if not out_t else 1  # each segment repeats its starting point
            out_t.extend(seg_t[first:])
            out_y.extend(seg_y[first:])
            log.extend((compiled_events[i][0].label, te, ye[: compiled.n_states])
                       for i, te, ye in passing)
            y_now = np.array(y_end, dtype=float)
            if event is None:
                continue
            spec, _, reset = compiled_events[event]
            log.append((spec.label, t_now, y_now[: compiled.n_states].copy()))
            if spec.terminal:
                status, message = 1, f"stopped by event {spec.label!r} at t = {t_now:g}"
            elif len(log) >= _MAX_EVENTS:
                status, message = 1, f"stopped after {_MAX_EVENTS} events"
                warnings.warn(message, stacklevel=3)
            else:
                y_now[: compiled.n_states] = reset(t_now, y_now, u(t_now), p)[: compiled.n_states]
        if status:
            break
    stats["events"] = len(log)
    if method in SUNDIALS_METHODS:
        stats["steps"] = stats["nlu"] = None  # scikit-sundae does not report them
    stats["wall_time"] = time.perf_counter() - start
    if model is not compiled:
        model.guess = z
        out_y = [model.full(tk, yk, u(tk), p) for tk, yk in zip(out_t, out_y)]
    return _result(system, compiled, np.array(out_t), np.array(out_y), u, p, status,
                   message, stats, log)


def _along_residuals(model: NewtonODE, condition, reset):
    """An event's condition and reset for the states alone, the algebraic variables solved."""
    def along(t, x, u, p):
        return condition(t, model.full(t, x, u, p), u, p)

    if reset is None:
        return along, None

    def reset_states(t, x, u, p):
        return reset(t, model.full(t, x, u, p), u, p)[: model.n_states]

    return along, reset_states


def _result(system, compiled: CompiledSystem, t, y, u, p, status, message, stats, log):
    """Keep the requested output times (and event instants), compute inputs and outputs."""
    n = compiled.n_states
    inputs = np.array([u(tk) for tk in t]).reshape(t.size, compiled.n_inputs)
    outputs = np.zeros((t.size, len(system.outputs)))
    if system.outputs:
        outputs[:] = [compiled.outputs(tk, y[k], inputs[k], p) for k, tk in enumerate(t)]
    return SimResult(t=t, x=y[:, :n].T.copy(), u=inputs.T.copy(), y=outputs.T.copy(),
                     z=y[:, n:].T.copy(), system=system, params=p, status=status,
                     message=message, stats=stats, events=log)


def _event_functions(events, u, p):
    functions = []
    for spec, condition, reset in events:
        def g(t, x, condition=condition):
            return condition(t, x, u(t), p)

        g.direction = spec.direction
        g.terminal = spec.terminal or reset is not None
        functions.append(g)
    return functions


def _run_scipy(compiled, method, t0, t1, y0, segment, u, p, rtol, atol, max_step, events,
               stats):
    """One segment with solve_ivp: (times, states, end time, end state, event, passing)."""
    from scipy.integrate import solve_ivp

    def fun(t, x):
        return compiled.rhs(t, x, u(t), p)

    options: dict[str, Any] = {"rtol": rtol, "atol": atol, "max_step": max_step}
    if method in _IMPLICIT:
        sparse = compiled.sparse and method != "LSODA"

        def jac(t, x):
            return compiled.jac(t, x, u(t), p, sparse=sparse)

        options["jac"] = jac
    functions = _event_functions(events, u, p)
    try:
        sol = solve_ivp(fun, (t0, t1), y0, method=method, dense_output=True,
                        events=functions or None, **options)
    except (ValueError, ZeroDivisionError, OverflowError, ArithmeticError) as error:
        raise SimulationError(f"{method} failed after t = {t0:g}: {error}") from None
    if sol.status < 0:
        raise SimulationError(f"{method} failed: {sol.message}")
    for key in ("nfev", "njev", "nlu"):
        stats[key] += int(getattr(sol, key))
    stats["steps"] += max(len(sol.t) - 1, 0)
    event, passing = None, []
    t_end, y_end = sol.t[-1], sol.y[:, -1]
    for i, g in enumerate(functions):
        for te, ye in zip(sol.t_events[i], sol.y_events[i]):
            if g.terminal and sol.status == 1 and te == t_end:
                event = i
            else:
                passing.append((i, float(te), ye))
    inside = segment[segment < t_end] if event is not None else segment[segment <= t_end]
    values = sol.sol(inside).T if inside.size else np.zeros((0, y0.size))
    inside, values = np.append(t0, inside), np.vstack([y0, values])
    if event is not None:
        inside, values = np.append(inside, t_end), np.vstack([values, y_end])
    return inside, values, float(t_end), y_end, event, passing


def _run_sundials(compiled, method, t0, t1, y0, segment, u, p, rtol, atol, max_step, events,
                  stats):
    """One segment with CVODE or IDA; same contract as `_run_scipy`."""
    try:
        from sksundae import cvode, ida
    except ImportError:
        raise SimulationError(
            f"method {method!r} needs scikit-sundae: pip install 'bondsim[dae]'"
        ) from None
    n, m = compiled.n_states, compiled.n_algebraic
    options: dict[str, Any] = {"rtol": rtol, "atol": atol, "max_num_steps": 100_000}
    if np.isfinite(max_step):
        options["max_step"] = max_step
    functions = _event_functions(events, u, p)
    if functions:
        def eventsfn(t, y, out, *rest):
            x = np.asarray(y)
            out[:] = [g(t, x) for g in functions]

        eventsfn.terminal = [g.terminal for g in functions]
        eventsfn.direction = [g.direction for g in functions]
        options["eventsfn"], options["num_events"] = eventsfn, len(functions)
    times = np.concatenate([[t0], segment[segment < t1], [t1]])
    if method == "CVODE":
        def rhsfn(t, y, yp):
            stats["nfev"] += 1
            yp[:] = compiled.rhs(t, np.asarray(y), u(t), p)

        def jacfn(t, y, yp, JJ):
            stats["njev"] += 1
            JJ[:, :] = compiled.jac(t, np.asarray(y), u(t), p, sparse=False)

        sol = cvode.CVODE(rhsfn, jacfn=jacfn, **options).solve(times, y0)
    else:
        def resfn(t, y, yp, res):
            stats["nfev"] += 1
            y = np.asarray(y)
            res[:n] = np.asarray(yp[:n]) - compiled.rhs(t, y, u(t), p)
            res[n:] = compiled.residuals(t, y, u(t), p)

        positions, diagonal, sparsity = _ida_pattern(compiled)
        signs = np.where(compiled.jac_pattern[0] < n, -1.0, 1.0)  # F = [x' - f; r]

        def jacfn(t, y, yp, res, cj, JJ):
            stats["njev"] += 1
            values = np.zeros((n + m) ** 2 if sparsity is None else sparsity.nnz)
            values[positions] = signs * compiled.jac_values(t, np.asarray(y), u(t), p)
            values[diagonal] += cj
            if sparsity is None:
                JJ[:, :] = values.reshape(n + m, n + m, order="F")
            else:
                JJ[:] = values

        if sparsity is not None:
            options |= {"linsolver": "sparse", "sparsity": sparsity}
        yp0 = np.concatenate([compiled.rhs(t0, y0, u(t0), p), _algebraic_rates(
            compiled, t0, (t1 - t0) * 1e-7, y0, u, p)])
        with warnings.catch_warnings():  # sksundae notes that its difference Jacobian over
            warnings.simplefilter("ignore", UserWarning)  # the sparsity yields to jacfn
            solver = ida.IDA(resfn, jacfn=jacfn, algebraic_idx=list(range(n, n + m)) or None,
                             calc_initcond="yp0" if m else None,
                             calc_init_dt=(t1 - t0) * 1e-3 if m else 0.0, **options)
        sol = solver.solve(times, y0, yp0)
    if not sol.success:
        raise SimulationError(f"{method} failed: {sol.message}")
    seg_t, seg_y = np.asarray(sol.t), np.asarray(sol.y)  # y[0]: consistent initial values
    event, passing = None, []
    if sol.t_events is not None:
        for te, ie, ye in zip(sol.t_events, sol.i_events, sol.y_events):
            for i in np.flatnonzero(ie):
                if functions[i].terminal and te == seg_t[-1]:
                    event = int(i)
                else:
                    passing.append((int(i), float(te), np.asarray(ye)))
    t_end, y_end = float(seg_t[-1]), seg_y[-1]
    keep = np.isin(seg_t, segment) if event is None else seg_t < t_end
    keep[0] = True
    seg_t, seg_y = seg_t[keep], seg_y[keep]
    if event is not None:
        seg_t, seg_y = np.append(seg_t, t_end), np.vstack([seg_y, y_end])
    return seg_t, seg_y, t_end, y_end, event, passing


def _ida_pattern(compiled: CompiledSystem):
    """Where IDA's Jacobian ``dF/dy + cj dF/dy'`` of ``F = [x' - f; r]`` takes the entries
    of the model's Jacobian and the ``cj`` of the states' diagonal: positions in its
    column-major dense array (small models) or in the column-major nonzeros of its sparsity
    pattern (returned too, for the sparse solver; None when dense)."""
    from scipy.sparse import csc_matrix

    size, n = compiled.n_states + compiled.n_algebraic, compiled.n_states
    rows, cols = compiled.jac_pattern
    keys = cols.astype(np.int64) * size + rows
    diagonal = np.arange(n, dtype=np.int64) * (size + 1)
    if not compiled.sparse:
        return keys, diagonal, None
    union = np.union1d(keys, diagonal)  # sorted: by column, then by row
    sparsity = csc_matrix((np.ones(len(union)), (union % size, union // size)),
                          shape=(size, size))
    sparsity.sort_indices()
    return np.searchsorted(union, keys), np.searchsorted(union, diagonal), sparsity


def _algebraic_rates(compiled: CompiledSystem, t0: float, dt: float, y0: np.ndarray, u,
                     p) -> np.ndarray:
    """dz/dt at the start, by a difference: z solved at the start (from the guess in `y0`)
    and a small step `dt` along the state equations. IDA starts its first step from these;
    zeros, while the inputs or the motion already move the algebraic variables, fail its
    error test at tight tolerances. Zeros when Newton fails (IDA corrects the start)."""
    n, m = compiled.n_states, compiled.n_algebraic
    if not m:
        return np.zeros(0)
    try:
        start = np.array(y0, dtype=float)
        start[n:] = compiled.solve_algebraic(t0, start, u(t0), p)
        ahead = start.copy()
        ahead[:n] += dt * compiled.rhs(t0, start, u(t0), p)
        return (compiled.solve_algebraic(t0 + dt, ahead, u(t0 + dt), p) - start[n:]) / dt
    except (SimulationError, ConvergenceError):
        return np.zeros(m)
