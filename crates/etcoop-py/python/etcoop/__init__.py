"""etcoop: networked, event-triggered control of cooperative robot arms, from Python.

The simulator is the Rust one (``etcoop`` CLI); this package drives it in process::

    import etcoop
    r = etcoop.run("paper", set={"trigger.xi": 0.5})
    r.trace["px"]          # numpy array, the trace.csv column
    r.summary["metrics"]   # the summary.json section

    sc = etcoop.load("paper")          # an editable dict, validated like `etcoop run`
    sc["trigger"]["xi"] = 0.3
    sim = etcoop.Simulation(sc)
    sim.step(); sim.q; sim.lambda_hat

    records = etcoop.sweep("paper", params={"trigger.xi": [0.3, 0.5]}, seeds=10)
    records = etcoop.sweep("paper", params=..., seeds=10, client=dask_client)

The whole API is documented in docs/python.md.
"""
from __future__ import annotations

import concurrent.futures
import copy
import math
import os
from typing import (
    TYPE_CHECKING,
    Any,
    Dict,
    Iterable,
    List,
    Mapping,
    Optional,
    Sequence,
    Tuple,
    Union,
)

from . import _etcoop
from ._errors import ScenarioError, SimulationError
from ._notebook import Progress, Reporter
from ._etcoop import (
    Measurement,
    Model,
    Reference,
    RunResult,
    Simulation,
    TriggerContext,
    dynamics,
    export_urdf,
    trace_columns,
)
from ._linear import LinearModel, linearize

if TYPE_CHECKING:  # protocols of the typed stubs (no runtime object)
    from ._etcoop import ControllerLike, TriggerLike

__version__: str = _etcoop.__version__

__all__ = [
    "LinearModel",
    "Measurement",
    "Model",
    "Reference",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "Simulation",
    "SimulationError",
    "TriggerContext",
    "dynamics",
    "export_urdf",
    "linearize",
    "load",
    "run",
    "scenario_source",
    "scenarios",
    "sweep",
    "trace_columns",
]

Overrides = Union[Mapping[str, Any], Sequence[str], None]
ScenarioLike = Union[str, "os.PathLike[str]", Mapping[str, Any]]


def scenarios() -> List[Tuple[str, str]]:
    """The built-in scenarios as ``[(name, description)]`` (``etcoop scenarios``)."""
    return list(_etcoop.scenarios())


def scenario_source(name: str) -> str:
    """The commented TOML text of a built-in (``etcoop scenarios --print NAME``)."""
    return _etcoop.scenario_source(name)


class Scenario(dict):
    """A scenario as an editable dict (the TOML tree: tables are dicts, arrays lists).

    Edit it like any dict (``sc["trigger"]["xi"] = 0.3``) or by dotted path
    (``sc.set("arms.0.links.1.mass", 2.0)``, the ``--set`` syntax); :meth:`validate` checks it
    with the CLI's rules and raises :class:`ScenarioError` with ``.field``. Every function
    that takes a scenario (``run``, ``Simulation``, ``sweep``, ``Model``, ``dynamics``)
    validates it again.
    """

    origin: str

    def __init__(
        self, tree: Optional[Mapping[str, Any]] = None, origin: str = "scenario dict"
    ) -> None:
        super().__init__(tree if tree is not None else {})
        self.origin = origin

    def set(self, path: str, value: Any) -> "Scenario":
        """Set the field at a dotted path (``"trigger.xi"``, ``"arms.0.links.1.mass"``), as
        ``--set path=value`` does; returns ``self``. Missing tables are created (and then
        rejected by validation if they are not fields)."""
        _, tree = _etcoop.tree(self, {path: value}, validate=False)
        self.clear()
        self.update(tree)
        return self

    def get_path(self, path: str) -> Any:
        """The value at a dotted path (``KeyError``/``IndexError`` if absent)."""
        cur: Any = self
        for part in path.split("."):
            cur = cur[int(part)] if isinstance(cur, list) else cur[part]
        return cur

    def validate(self) -> "Scenario":
        """Check the scenario like ``etcoop run`` (raises :class:`ScenarioError`); returns ``self``."""
        _etcoop.validate(self)
        return self

    def to_toml(self) -> str:
        """The scenario as a TOML file ``etcoop run FILE`` reads."""
        return _etcoop.to_toml(self)

    def copy(self) -> "Scenario":  # type: ignore[override]
        """A deep copy (edits do not reach the original)."""
        return Scenario(copy.deepcopy(dict(self)), self.origin)

    def __deepcopy__(self, memo: Dict[int, Any]) -> "Scenario":
        return Scenario(copy.deepcopy(dict(self), memo), self.origin)

    def __reduce__(self):
        return (Scenario, (dict(self), self.origin))

    @property
    def name(self) -> str:
        """The scenario's ``name`` field."""
        return str(self.get("name", ""))

    def __repr__(self) -> str:
        return f"Scenario(name={self.name!r}, origin={self.origin!r})"


def load(name_or_path: ScenarioLike, set: Overrides = None) -> Scenario:
    """Load a built-in (``"paper"``) or a TOML file, apply overrides and validate.

    ``set`` is a dict ``{"trigger.xi": 0.5, "network": {"kind": "bernoulli"}}`` (Python
    values) or a list of ``"path=value"`` strings (parsed exactly as ``--set``). Raises
    :class:`ScenarioError` (with ``.field``) when the scenario is invalid.
    """
    origin, tree = _etcoop.tree(name_or_path, set, validate=True)
    return Scenario(tree, origin)


def run(
    scenario: ScenarioLike,
    set: Overrides = None,
    controller: Optional["ControllerLike"] = None,
    trigger: Optional["TriggerLike"] = None,
    wall_time: bool = True,
    progress: Progress = None,
) -> RunResult:
    """Run a scenario to the end (``etcoop run``) and return its :class:`RunResult`.

    ``scenario`` is a built-in name, a file path or a :class:`Scenario`/dict; ``set`` as in
    :func:`load`. ``controller`` (an object with ``update(measurement, reference) -> tau``)
    and ``trigger`` (``decide(ctx) -> bool``) replace the scenario's blocks. A diverged run is
    returned (``result.diverged``), not raised; a run that cannot start raises
    :class:`SimulationError`; an exception in a Python block propagates with its traceback.
    ``wall_time=False`` leaves ``wall_time_s`` out of the summary (``--no-wall-time``).

    ``progress``: ``None`` (default) shows a tqdm bar of the steps once the run has lasted 1 s,
    when tqdm is installed (silent otherwise); ``True`` shows it from the start, ``False``
    never; a callable is called as ``f(steps_done, total_steps)`` about every 100 ms and at
    the end. Progress does not change the result (the loop is stepped in pieces).
    """
    with Reporter(progress, "etcoop.run", "step") as report:
        return _etcoop.run(scenario, set, controller, trigger, wall_time, report)


# ----------------------------------------------------------------------------- sweeps


def _plan_payload(
    scenario: ScenarioLike, set: Overrides
) -> Scenario:
    origin, tree = _etcoop.tree(scenario, set, validate=False)
    return Scenario(tree, origin)


def _run_chunk(
    scenario: Scenario,
    params: List[Tuple[str, List[Any]]],
    seeds: int,
    start: int,
    stop: int,
    jobs: int = 1,
) -> List[Dict[str, Any]]:
    """Run the indices ``start..stop`` of a sweep (what each Dask/Ray task does)."""
    return list(
        _etcoop.sweep_run(
            scenario, params, seeds, None, start=start, stop=stop, jobs=jobs, validate=False
        )
    )


# Default chunks per worker thread: enough that the last chunks to finish leave little idle time
# (the tail is about 1/16 of a worker's share), few enough that the per-task cost (a few ms)
# is negligible against runs of tens of milliseconds.
CHUNKS_PER_WORKER = 16


def _chunks(n: int, size: int) -> List[Tuple[int, int]]:
    return [(a, min(a + size, n)) for a in range(0, n, size)]


def _is_dask(client: Any) -> bool:
    mod = type(client).__module__ or ""
    return mod.startswith("distributed") or (
        hasattr(client, "scatter") and hasattr(client, "gather") and hasattr(client, "submit")
    )


def _is_ray(client: Any) -> bool:
    return client == "ray" or getattr(client, "__name__", None) == "ray"


def sweep(
    scenario: ScenarioLike,
    params: Union[Mapping[str, Iterable[Any]], Sequence[Tuple[str, Iterable[Any]]], None] = None,
    seeds: int = 1,
    client: Any = None,
    set: Overrides = None,
    jobs: int = 0,
    chunk_size: Optional[int] = None,
    progress: Progress = None,
) -> List[Dict[str, Any]]:
    """Run a grid of field values × seeds and return one record (a dict) per run.

    ``params`` maps dotted paths to the values to sweep (``{"network.loss_prob": [0, 0.2,
    0.4], "trigger.xi": [0.3, 0.5]}``); the grid is their Cartesian product, the last path
    fastest, and every point runs with ``seed = 1..seeds``. Run ``i = point · seeds + (seed −
    1)``; the records come back in that order, whatever runs them:

    * ``client=None``: locally on ``jobs`` threads (0: all cores; rayon, the GIL released);
    * a ``dask.distributed.Client``: chunks of ``chunk_size`` runs (default: about
      ``CHUNKS_PER_WORKER`` = 16 per worker thread) as tasks on its workers;
    * ``"ray"`` or the ``ray`` module: the chunks as Ray tasks (``ray.init()`` first);
    * a ``concurrent.futures.Executor`` (e.g. ``ProcessPoolExecutor``): the chunks as futures.

    A record holds ``index``, ``point``, ``params`` (path → value), ``seed``, ``diverged``,
    ``diverged_at_s``, ``error`` (why a run could not start, else ``None``) and the
    summary.json sections (``communication``, ``metrics``, ``network``, ``samples``, …,
    without ``wall_time_s``). Every grid point is validated before any run starts (a
    :class:`ScenarioError` names the point and the field). Records are identical whatever the
    engine and the number of workers.

    ``progress``: ``None`` (default) shows a tqdm bar of the runs done once the sweep has
    lasted 1 s, when tqdm is installed (silent otherwise); ``True`` from the start; ``False``
    never; a callable is called as ``f(runs_done, runs)`` as runs (locally) or chunks (on a
    cluster or executor) finish. Progress does not change the records.
    """
    payload = _plan_payload(scenario, set)
    plist: List[Tuple[str, List[Any]]] = []
    if params is not None:
        items = params.items() if isinstance(params, Mapping) else params
        for path, values in items:
            if isinstance(values, (str, bytes)):
                raise TypeError(f"params[{path!r}]: expected a sequence of values, got a str")
            plist.append((str(path), list(values)))
    _points, n = _etcoop.sweep_size(payload, plist, seeds, None, validate=True)
    with Reporter(progress, "etcoop.sweep", "run") as report:
        return _sweep_on(client, payload, plist, seeds, n, jobs, chunk_size, report)


def _sweep_on(
    client: Any,
    payload: Scenario,
    plist: List[Tuple[str, List[Any]]],
    seeds: int,
    n: int,
    jobs: int,
    chunk_size: Optional[int],
    report: Any,
) -> List[Dict[str, Any]]:
    if client is None:
        return list(
            _etcoop.sweep_run(
                payload, plist, seeds, None, jobs=jobs, validate=False, progress=report
            )
        )
    parts: List[List[Dict[str, Any]]]
    if _is_ray(client):
        import ray  # noqa: F401  (an optional dependency)

        workers = max(1, int(ray.cluster_resources().get("CPU", 1)))
        size = chunk_size or max(1, math.ceil(n / (CHUNKS_PER_WORKER * workers)))
        ref = ray.put(payload)
        task = ray.remote(_run_chunk)
        chunks = _chunks(n, size)
        futures = [task.remote(ref, plist, seeds, a, b) for a, b in chunks]
        if report is not None:
            ray_runs = {f: b - a for f, (a, b) in zip(futures, chunks)}
            pending, done = list(futures), 0
            report(0, n)
            while pending:
                ready, pending = ray.wait(pending, num_returns=1)
                done += sum(ray_runs[f] for f in ready)
                report(done, n)
        parts = ray.get(futures)
    elif _is_dask(client):
        try:
            workers = max(1, sum(client.nthreads().values()))
        except Exception:  # a client without workers yet
            workers = 1
        size = chunk_size or max(1, math.ceil(n / (CHUNKS_PER_WORKER * workers)))
        [remote] = client.scatter([payload], broadcast=True, hash=False)
        chunks = _chunks(n, size)
        futures = [
            client.submit(_run_chunk, remote, plist, seeds, a, b, pure=False)
            for a, b in chunks
        ]
        if report is not None:
            from distributed import as_completed

            dask_runs = {f.key: b - a for f, (a, b) in zip(futures, chunks)}
            done = 0
            report(0, n)
            for f in as_completed(futures):
                done += dask_runs[f.key]
                report(done, n)
        parts = client.gather(futures)
    elif isinstance(client, concurrent.futures.Executor):
        workers = getattr(client, "_max_workers", None) or os.cpu_count() or 1
        size = chunk_size or max(1, math.ceil(n / (CHUNKS_PER_WORKER * workers)))
        chunks = _chunks(n, size)
        futures = [client.submit(_run_chunk, payload, plist, seeds, a, b) for a, b in chunks]
        if report is not None:
            pool_runs = {id(f): b - a for f, (a, b) in zip(futures, chunks)}
            done = 0
            report(0, n)
            for f in concurrent.futures.as_completed(futures):
                done += pool_runs[id(f)]
                report(done, n)
        parts = [f.result() for f in futures]
    else:
        raise TypeError(
            "client: expected None, a dask.distributed.Client, 'ray' or a "
            f"concurrent.futures.Executor, got {type(client).__name__}"
        )
    return [r for part in parts for r in part]
