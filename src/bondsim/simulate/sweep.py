"""Parameter sweeps and Monte Carlo runs, in parallel processes or on a Dask cluster."""

from __future__ import annotations

import itertools
import os
import re
import sys
import weakref
from collections.abc import Callable, Mapping
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.errors import BondsimError, ModelError, optional_import
from ..core.symbols import resolve_values
from ..core.system import System
from .compiled import compile_system
from .options import AUTO
from .run import simulate, solver_options
from .values import RunValues

__all__ = ["sweep", "SweepTable"]

_METRIC = re.compile(r"(?P<kind>final|max|min|mean|peak)\((?P<name>\w+)\)")


@dataclass(frozen=True)
class SweepTable:
    """One row per run: the parameter values and the chosen metrics.

    Attributes
    ----------
    columns : dict
        Column name -> numpy array; parameters first, then metrics, then ``error`` (the
        message of a run that failed, or an empty string).

    Examples
    --------
    >>> table = SweepTable({"k": np.array([1.0, 2.0]), "x_end": np.array([0.5, 0.2])})
    >>> len(table), table["k"].tolist()
    (2, [1.0, 2.0])
    """

    columns: dict[str, np.ndarray]

    def __len__(self) -> int:
        return len(next(iter(self.columns.values()))) if self.columns else 0

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    @property
    def rows(self) -> list[dict[str, Any]]:
        """The table as one dict per run, column name -> value."""
        return [{k: v[i] for k, v in self.columns.items()} for i in range(len(self))]

    def to_dataframe(self):
        """A pandas DataFrame of the table.

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        MissingDependency
            Without pandas.

        Examples
        --------
        >>> SweepTable({"k": np.array([1.0, 2.0])}).to_dataframe().shape
        (2, 1)
        """
        pd = optional_import("pandas", "pandas", "to_dataframe")
        return pd.DataFrame(self.columns)


@dataclass(frozen=True)
class _Reduction:
    """A named metric such as ``max(q_k)`` (a class, so that it pickles to workers)."""

    kind: str
    name: str

    def __call__(self, result) -> float:
        values = result[self.name]
        if self.kind == "final":
            return float(values[-1])
        if self.kind == "peak":
            return float(np.max(np.abs(values)))
        return float({"max": np.max, "min": np.min, "mean": np.mean}[self.kind](values))


def _metric(spec: Any) -> Callable:
    if callable(spec):
        return spec
    match = _METRIC.fullmatch(str(spec).replace(" ", ""))
    if not match:
        raise ModelError(
            f"metric {spec!r}: give a callable of the SimResult or one of final(x), max(x), "
            "min(x), mean(x), peak(x) (largest absolute value)"
        )
    return _Reduction(match["kind"], match["name"])


def _runs(system: System, space: Mapping[Any, Any], samples: int | None,
          seed: int | None) -> tuple[list[str], list[dict]]:
    given = resolve_values(space, list(system.params), "parameter")
    names = [s.name for s in given]
    random = {s: v for s, v in given.items() if hasattr(v, "rvs")}
    if random:
        if samples is None:
            raise ModelError("a sweep over distributions needs samples=")
        rng = np.random.default_rng(seed)
        values = {}
        for symbol, spec in given.items():
            if symbol in random:
                values[symbol] = np.asarray(spec.rvs(size=samples, random_state=rng), float)
            else:
                choices = np.atleast_1d(np.asarray(spec, float))
                values[symbol] = rng.choice(choices, size=samples)
        return names, [{s.name: float(values[s][i]) for s in given} for i in range(samples)]
    grids = [np.atleast_1d(np.asarray(v, float)) for v in given.values()]
    return names, [dict(zip(names, map(float, combo))) for combo in itertools.product(*grids)]


# the model a worker process received once, through the pool's initializer
_WORKER: dict[str, Any] = {}


def _worker_args(system: System, options: dict, metrics: dict) -> tuple:
    """What a worker process receives once: the System, the run options, the metrics and
    the System's compiled code: the CasADi translation when the runs take the CasADi route
    (`bondsim.simulate.choice`), else the generated Python code. Pickled together, the code
    and the System arrive as one piece, and the code is registered for that System in the
    worker (`_register`), so that no worker translates or compiles the model again."""
    return (system, options, metrics, _compiled_for(system, options))


def _compiled_for(system: System, options: dict) -> tuple:
    """("casadi", signals, model) when the runs of a sweep take the CasADi route, else
    ("python", None, the compiled Python code)."""
    backend = options.get("backend", "python")
    opts = options.get("options")
    if backend == "python" and not options.get("events") and (
            opts is None or opts.method == AUTO):
        from .casadi_route import Unsupported, casadi_model
        from .choice import _defaults, _fast_route_refusal

        if _fast_route_refusal(system, None, backend) is None:
            try:
                values = RunValues.resolve(system, inputs=options.get("inputs"),
                                           compiled=_defaults(system))
                return ("casadi", values.signals, casadi_model(system, values.signals))
            except (Unsupported, BondsimError, TypeError):
                pass  # the runs say why, each in its row
    return ("python", None, compile_system(system, backend))


def _register(system: System, shipped: tuple) -> None:
    """Make the shipped code the cached code of `system` in this process."""
    kind, signals, code = shipped
    if kind == "casadi":
        from .casadi_route import register

        register(system, signals, code)


def _init_worker(system: System, options: dict, metrics: dict, shipped: Any = None) -> None:
    if shipped is not None:
        _register(system, shipped)
    _WORKER.update(system=system, options=options, metrics=metrics, shipped=shipped)


def _run(params: dict, system: System | None = None, options: dict | None = None,
         metrics: dict | None = None) -> dict:
    system = system if system is not None else _WORKER["system"]
    options = options if options is not None else _WORKER["options"]
    metrics = metrics if metrics is not None else _WORKER["metrics"]
    row: dict[str, Any] = {}
    from .casadi_route import without_compilation

    try:
        with without_compilation():  # every run has parameters of its own
            result = simulate(system, params=params, **options)
        for name, metric in metrics.items():
            row[name] = float(metric(result))
        row["error"] = ""
    except Exception as error:  # a failed run is a row of the table, not the end of it
        row = {name: np.nan for name in metrics} | {"error": f"{type(error).__name__}: {error}"}
    return row


# The (System, compiled code) pair scattered to a cluster, per System and client, kept while
# the System lives: a System swept again on the same client finds its pair, and its
# translation already warm, on the workers (no second shipping, no second set-up there).
_SCATTERED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _scattered(client: Any, system: System, shipped: tuple) -> Any:
    """The future of the scattered ``(system, shipped)`` pair on `client`'s workers."""
    kind, signals, code = shipped
    try:
        key: Any = (client.id, kind, id(code), tuple(signals or ()))
        hash(key)
    except TypeError:  # a signal holding something unhashable: shipped every time
        key = None
    kept = _SCATTERED.setdefault(system, {})
    found = kept.get(key) if key is not None else None
    if found is not None and found[1] is code and found[0].status == "finished":
        return found[0]
    # under a key of its own (hash=False): a key derived from the content would be shared
    # with an earlier sweep's, whose release could drop it from the workers
    [future] = client.scatter([(system, shipped)], broadcast=True, hash=False)
    if key is not None:
        if len(kept) >= 4:
            kept.pop(next(iter(kept)))
        kept[key] = (future, code)  # the code held too: its id stays its own
    return future


def _run_chunk(chunk: list, pair: tuple, options: dict, metrics: dict) -> list:
    """`_run` over a chunk of runs on a Dask worker, from the scattered (System, compiled
    code) pair."""
    system, shipped = pair
    if _WORKER.get("pair") is not pair:  # once per pair and worker
        _register(system, shipped)
        _WORKER["pair"] = pair
        _keep_arrays_off_mmap()
    return [_run(params, system, options, metrics) for params in chunk]


def _keep_arrays_off_mmap() -> None:
    """On a Dask worker: glibc's allocator back to serving arrays of up to 4 MiB from its heap.

    Dask's nanny starts workers with ``MALLOC_TRIM_THRESHOLD_`` set, and setting it fixes
    glibc's mmap threshold at 128 KiB, so each run's output (1,001 times x 32 states is 256
    KiB) is mapped and unmapped anew, its pages faulted in every run: 5-8 % of a short run
    (`benchmarks/README.md`, sweeps). The trim threshold Dask asks for is kept."""
    if not os.environ.get("MALLOC_TRIM_THRESHOLD_") or not sys.platform.startswith("linux"):
        return
    import ctypes

    try:
        libc = ctypes.CDLL("libc.so.6")
        libc.mallopt(-3, 4 * 2**20)  # M_MMAP_THRESHOLD
    except (OSError, AttributeError):
        pass  # not glibc: nothing to tune


def _progress(done: int, total: int, show: bool) -> None:
    if show:
        width = 30
        filled = width * done // total
        sys.stderr.write(f"\rsweep [{'#' * filled}{'.' * (width - filled)}] {done}/{total}")
        if done == total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def sweep(
    system: System,
    space: Mapping[Any, Any],
    t: Any,
    metrics: Mapping[str, Any] | None = None,
    *,
    samples: int | None = None,
    seed: int | None = None,
    client: Any = None,
    processes: int | None = None,
    progress: bool | None = None,
    **options: Any,
) -> SweepTable:
    """Simulate `system` for every parameter combination and tabulate metrics.

    Parameters
    ----------
    system : System
    space : mapping
        Parameter name -> sequence of values (a full grid over all of them), or -> a scipy
        distribution (anything with ``rvs``) for Monte Carlo with `samples` draws; fixed
        sequences are then sampled uniformly.
    t : float or array
        Simulation times, as for `System.simulate`.
    metrics : mapping, optional
        Column name -> callable of the `SimResult` (a module-level function, so that it
        pickles to worker processes), or text ``final(x)``, ``max(x)``, ``min(x)``,
        ``mean(x)``, ``peak(x)``. Default: the final value of every state.
    samples, seed : int, optional
        Monte Carlo draws and the random seed.
    client : distributed.Client, optional
        Run on this Dask cluster (the ``[dask]`` extra) instead of local processes.
    processes : int, optional
        Local worker processes; default the number of cores, 1 runs in this process.
    progress : bool, optional
        Show a progress bar on stderr; default for sweeps of more than 20 runs.
    **options
        Passed to `bondsim.simulate.run.simulate` (``x0``, ``inputs``, ``events``,
        ``options`` or the solver keywords ``method``, ``rtol``, ...).

    Returns
    -------
    SweepTable

    Examples
    --------
    >>> import sympy
    >>> x, k = sympy.symbols("x k")
    >>> table = sweep(System([x], [-k * x]), {"k": [1, 2]}, 1, {"x_end": "final(x)"},
    ...               x0={"x": 1}, processes=1)
    >>> np.round(table["x_end"], 4).tolist()  # exp(-k)
    [0.3679, 0.1353]
    """
    unknown = set(options) - {"x0", "inputs", "method", "rtol", "atol", "max_step",
                              "first_step", "max_steps", "options", "events", "z0", "backend"}
    if unknown:
        raise ModelError(f"sweep got unknown option(s) {', '.join(sorted(unknown))}")
    settings = {k: options.pop(k) for k in ("method", "rtol", "atol", "max_step",
                                            "first_step", "max_steps") if k in options}
    # one SolverOptions for every run, checked before any run starts
    options["options"] = solver_options(options.pop("options", None), **settings)
    names, runs = _runs(system, space, samples, seed)
    if metrics is None:
        metrics = {f"final({s.name})": f"final({s.name})" for s in system.states}
    metric_fns = {name: _metric(spec) for name, spec in metrics.items()}
    options = dict(options, t=t)
    shipped = _worker_args(system, options, metric_fns)  # compiled here, once
    show = len(runs) > 20 if progress is None else progress
    rows: list[dict] = []
    if client is not None:
        # the System and its compiled code in one piece: unpickled together on a worker,
        # the code registers itself for that System there
        # the pair under a key of its own (hash=False): a key derived from its content would
        # be shared with an earlier sweep's, whose release could drop it from the workers
        future = _scattered(client, system, shipped[3])
        workers = max(len(client.scheduler_info().get("workers", {})), 1)
        # two chunks a worker (work stealing evens them out): one task a run costs the
        # scheduler more than a short run, and each task is a round trip (4 a worker: 0.89x
        # the local processes' throughput, 2: 0.93-0.98x; benchmarks/README.md)
        size = max(1, -(-len(runs) // (2 * workers)))
        chunks = [runs[i:i + size] for i in range(0, len(runs), size)]
        futures = client.map(_run_chunk, chunks, pair=future, options=options,
                             metrics=metric_fns, pure=False)
        from distributed import as_completed

        order = {f.key: i for i, f in enumerate(futures)}
        results: list = [None] * len(chunks)
        done_runs = 0
        # the results come with the completions (no round trip per future for each)
        for done, result in as_completed(futures, with_results=True):
            results[order[done.key]] = result
            done_runs += len(chunks[order[done.key]])
            _progress(done_runs, len(runs), show)
        rows = [row for chunk in results for row in chunk]
    elif (processes or os.cpu_count() or 1) == 1 or len(runs) == 1:
        for k, params in enumerate(runs, start=1):
            rows.append(_run(params, system, options, metric_fns))
            _progress(k, len(runs), show)
    else:
        workers = processes or os.cpu_count() or 1
        # two chunks a worker: each task is a round trip through the parent's queues
        chunk = max(1, -(-len(runs) // (2 * workers)))
        with ProcessPoolExecutor(max_workers=workers, initializer=_init_worker,
                                 initargs=shipped) as pool:
            for k, row in enumerate(pool.map(_run, runs, chunksize=chunk), start=1):
                rows.append(row)
                _progress(k, len(runs), show)
    columns = {name: np.array([run[name] for run in runs]) for name in names}
    for name in [*metric_fns, "error"]:
        columns[name] = np.array([row[name] for row in rows])
    return SweepTable(columns)
