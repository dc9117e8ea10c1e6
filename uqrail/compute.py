"""Where a study runs: in this process, or on a dask.distributed cluster.

Each sweep member (speed) is split into frequency chunks and each (member,
chunk) is one task: the methods treat frequencies independently (the
parameter samples, nodes and bases do not depend on frequency, and the same
seed gives every chunk the same samples), so concatenating the chunks along
``frequency`` gives the unchunked result; see the user guide for how close
(results of different chunk layouts agree to round-off, those of one layout
bit for bit, locally or on Dask). A method that samples in blocks
(:class:`~uqrail.interfaces.SampledMethod`: monte-carlo) is split over
samples as well, into ``sample_chunks`` ranges of blocks per frequency chunk;
their partial results merge to the unsplit result bit for bit, whatever the
number of sample chunks. Only the reduced moments of each task travel back,
so memory stays bounded whatever the sample count. Post-processors run
afterwards on the whole frequency range.

On Dask the method and the sweep members are sent to every worker once
(``Client.scatter``) and each task names its frequency range and blocks, so a
task carries a few numbers and a worker keeps the model's cached track
condensation from one task to the next.

Security: Dask's protocol unpickles what the scheduler sends, so connecting
to a scheduler runs whatever it chooses. Only the command line (``--dask
ADDRESS``) or the environment variable :data:`ADDRESS_VARIABLE` may name a
remote scheduler, never a study file; a LocalCluster listens on 127.0.0.1
only, on ports chosen by the system, with no dashboard.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import xarray as xr
from tqdm.auto import tqdm

from uqrail import schema
from uqrail.checkpoint import ChunkStore, chunk_bounds
from uqrail.errors import ResultError, StudyError, TaskError, UqrailError, ValidationError
from uqrail.grid import FrequencyGrid
from uqrail.interfaces import SampledMethod, UQMethod
from uqrail.problem import Problem

__all__ = [
    "ADDRESS_VARIABLE",
    "BLAS_THREADS_VARIABLE",
    "CONNECT_TIMEOUT_S",
    "DEFAULT_BLAS_THREADS",
    "WORKER_CONFIG",
    "WORKER_ENVIRONMENT",
    "ComputeSettings",
    "blas_threads",
    "check_finite",
    "check_study_compute_table",
    "default_address",
    "describe_task",
    "local_cluster",
    "quiet_compute_failures",
    "solve_locally",
    "solve_on_dask",
    "worker_failure",
]

#: Environment variable that may name a remote Dask scheduler (as ``--dask ADDRESS`` does).
ADDRESS_VARIABLE = "UQRAIL_DASK_ADDRESS"
#: Seconds to wait for a remote scheduler before giving up.
CONNECT_TIMEOUT_S = 5.0
#: Environment variable that sets the BLAS threads of an in-process solve.
BLAS_THREADS_VARIABLE = "UQRAIL_BLAS_THREADS"
#: BLAS threads of an in-process solve unless a study or the environment says otherwise.
#: The kernels are many small batched products (10-100 DOFs, thousands of frequencies and
#: samples), which a second BLAS thread does not speed up: on a 2-core host busy with other
#: work, eight variables at total order 2 (examples/xiang2016/all.toml) ran 4.7 times slower
#: with 2 threads than with 1, and the paper's k_t case alike within 5 %
#: (benchmarks/blas_threads.py measures it on the host at hand).
DEFAULT_BLAS_THREADS = 1
#: ``distributed.nanny.pre-spawn-environ`` entries for the workers of a LocalCluster.
#: The Nanny's default ``MALLOC_TRIM_THRESHOLD_ = 65536`` makes glibc hand freed
#: memory back to the system at once, so every batched kernel's fresh temporaries
#: fault their pages in again (the Monte Carlo kernels run several times slower);
#: ``None`` removes the setting, so the workers use glibc's default, as this process does.
WORKER_ENVIRONMENT: dict[str, str | None] = {"MALLOC_TRIM_THRESHOLD_": None}
#: Dask configuration of the workers of a LocalCluster: no statistical profiler (it samples
#: the computing thread every 10 ms for a dashboard the cluster does not serve).
WORKER_CONFIG: dict[str, Any] = {"distributed.worker.profile.enabled": False}


@dataclass(frozen=True)
class ComputeSettings:
    """How a study is executed.

    Parameters
    ----------
    scheduler : {"local", "dask"}
        ``"local"`` runs in this process; ``"dask"`` submits tasks to a
        dask.distributed cluster.
    address : str, optional
        Scheduler address (``tcp://host:8786``); without one, a LocalCluster
        of ``workers`` processes is started for the run. Only the command
        line or :data:`ADDRESS_VARIABLE` sets it for a study (see
        :func:`check_study_compute_table`).
    workers : int
        Worker processes of the LocalCluster (ignored with an address).
    frequency_chunks : int, optional
        Frequency chunks per sweep member (tasks, and checkpoints); on Dask
        twice the workers by default, locally one. A resumed run keeps the
        layout it recorded.
    sample_chunks : int, optional
        Sample chunks per frequency chunk of a method that samples in blocks
        (monte-carlo: blocks of ``chunk_size`` samples): each is a task and a
        checkpoint; one by default. The result does not depend on it, bit for
        bit. A resumed run keeps the layout it recorded.
    blas_threads : int, optional
        BLAS threads of an in-process solve (threadpoolctl); by default
        :data:`BLAS_THREADS_VARIABLE` from the environment, else
        :data:`DEFAULT_BLAS_THREADS`. Dask workers run with one (distributed's
        own worker setting).
    """

    scheduler: Literal["local", "dask"] = "local"
    address: str | None = None
    workers: int = 2
    frequency_chunks: int | None = None
    sample_chunks: int | None = None
    blas_threads: int | None = None

    def __post_init__(self) -> None:
        if self.scheduler not in ("local", "dask"):
            raise ValidationError(f"scheduler must be 'local' or 'dask', got {self.scheduler!r}")
        if int(self.workers) != self.workers or self.workers < 1:
            raise ValidationError(f"workers must be an integer >= 1, got {self.workers!r}")
        chunks = self.frequency_chunks
        if chunks is not None and (int(chunks) != chunks or chunks < 1):
            raise ValidationError(f"frequency_chunks must be an integer >= 1, got {chunks!r}")
        pieces = self.sample_chunks
        if pieces is not None and (isinstance(pieces, bool) or int(pieces) != pieces or pieces < 1):
            raise ValidationError(f"sample_chunks must be an integer >= 1, got {pieces!r}")
        threads = self.blas_threads
        if threads is not None and (
            isinstance(threads, bool) or int(threads) != threads or threads < 1
        ):
            raise ValidationError(f"blas_threads must be an integer >= 1, got {threads!r}")
        if self.address is not None and not isinstance(self.address, str):
            raise ValidationError(f"address must be a string, got {self.address!r}")


def blas_threads(settings: ComputeSettings) -> int:
    """The BLAS threads of an in-process solve (see :class:`ComputeSettings`).

    Raises
    ------
    UqrailError
        :data:`BLAS_THREADS_VARIABLE` set to something other than an integer >= 1.
    """
    if settings.blas_threads is not None:
        return int(settings.blas_threads)
    raw = os.environ.get(BLAS_THREADS_VARIABLE)
    if not raw:
        return DEFAULT_BLAS_THREADS
    try:
        value = int(raw)
    except ValueError:
        value = 0
    if value < 1:
        raise UqrailError(f"{BLAS_THREADS_VARIABLE} must be an integer >= 1, got {raw!r}")
    return value


#: What a BLAS library reads for its thread count when it is loaded (OpenBLAS,
#: scipy's OpenBLAS among them, MKL, BLIS).
BLAS_LOAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS")


@contextlib.contextmanager
def blas_environment(threads: int) -> Iterator[None]:
    """Give a BLAS library first loaded inside the block ``threads`` threads.

    threadpoolctl limits the libraries loaded when the limit is set; scipy's BLAS
    (a library of its own beside numpy's) is loaded by the first method that imports
    scipy.linalg, often inside the run. Importing scipy up front would make every run
    wait for it (about a third of a deterministic run's start-up); the load-time
    variables :data:`BLAS_LOAD_VARIABLES` reach it instead. They are set for the block
    (as threadpoolctl sets the loaded libraries, over what the environment said) and
    restored after it, and a BLAS library loaded inside is then given the thread count
    the process's other BLAS libraries had before the block (the machine's cores if
    there were none), as threadpoolctl restores those.
    """
    from threadpoolctl import ThreadpoolController

    before = ThreadpoolController().select(user_api="blas")
    known = [c.filepath for c in before.lib_controllers]
    default = max((c.num_threads for c in before.lib_controllers), default=os.cpu_count() or 1)
    previous = {name: os.environ.get(name) for name in BLAS_LOAD_VARIABLES}
    os.environ.update(dict.fromkeys(BLAS_LOAD_VARIABLES, str(threads)))
    try:
        yield
    finally:
        for name, value in previous.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
        after = ThreadpoolController().select(user_api="blas")
        loaded = [c for c in after.lib_controllers if c.filepath not in known]
        for controller in loaded:
            controller.set_num_threads(default)


def check_study_compute_table(table: Mapping[str, Any]) -> None:
    """Refuse what a study file's ``[compute]`` table may not say.

    A study file may ask for a LocalCluster, never name a remote scheduler:
    Dask unpickles what the scheduler sends, so a study file that chose the
    host would run that host's code. The command line (``--dask ADDRESS``)
    and :data:`ADDRESS_VARIABLE` name one.

    Raises
    ------
    StudyError
        For ``address``.
    """
    if "address" in table:
        raise StudyError(
            "compute.address",
            "a study file may not name a Dask scheduler (connecting runs code the scheduler "
            f"sends); give it on the command line, --dask ADDRESS, or in {ADDRESS_VARIABLE}",
        )


#: A task: (member, frequency chunk, sample chunk or None for a run not split over samples).
TaskKey = tuple[int, int, int | None]


@dataclass(frozen=True)
class _Task:
    start: int
    stop: int
    blocks: tuple[int, int] | None


def _frequency_chunk(problem: Problem, start: int, stop: int) -> Problem:
    f = problem.frequency.values
    if start == 0 and stop == f.size:
        return problem
    return dataclasses.replace(problem, frequency=FrequencyGrid(f[start:stop]))


def _solve_task(
    method: UQMethod,
    problem: Problem,
    task: _Task,
    seed: int | None,
    progress: bool = False,
) -> xr.Dataset:
    """The result of one task: a frequency chunk's, or the partial result of its blocks."""
    chunk = _frequency_chunk(problem, task.start, task.stop)
    if task.blocks is None:
        return method.run(chunk, rng=seed, progress=progress)
    assert isinstance(method, SampledMethod)
    return method.run_blocks(chunk, task.blocks, rng=seed, progress=progress)


def _tasks(
    method: UQMethod,
    problems: tuple[Problem, ...],
    settings: ComputeSettings,
    n_chunks: int,
    store: ChunkStore | None,
) -> dict[TaskKey, _Task]:
    """Every task of the run, on the recorded layouts of ``store`` where it has them."""
    n = len(problems[0].frequency)
    bounds = chunk_bounds(n, n_chunks) if store is None else store.layout(n, n_chunks)
    pieces: list[tuple[int, int] | None] = [None]
    if isinstance(method, SampledMethod):
        n_blocks = method.sample_blocks(problems[0])
        wanted = settings.sample_chunks or 1
        split = (
            chunk_bounds(n_blocks, wanted)
            if store is None
            else store.sample_layout(n_blocks, wanted)
        )
        if len(split) > 1:
            pieces = list(split)
    tasks = {}
    for i in range(len(problems)):
        for j, (start, stop) in enumerate(bounds):
            for k, blocks in enumerate(pieces):
                tasks[i, j, None if blocks is None else k] = _Task(start, stop, blocks)
    return tasks


def _stored(
    store: ChunkStore | None, key: TaskKey, task: _Task, problems: tuple[Problem, ...]
) -> xr.Dataset | None:
    if store is None:
        return None
    frequency = problems[key[0]].frequency.values[task.start : task.stop]
    return store.get(key[0], key[1], frequency, key[2])


def _combined(
    method: UQMethod,
    parts: dict[TaskKey, xr.Dataset],
    tasks: dict[TaskKey, _Task],
    problems: tuple[Problem, ...],
    seed: int | None,
) -> dict[tuple[int, int], xr.Dataset]:
    """The result of every (member, frequency chunk): its task's, or its sample chunks'
    partial results merged (:meth:`SampledMethod.combine_blocks`)."""
    out: dict[tuple[int, int], xr.Dataset] = {}
    for (i, j, k), part in parts.items():
        if k is None:
            out[i, j] = part
    pending = sorted({(i, j) for i, j, k in parts if k is not None})
    for i, j in pending:
        keys = sorted(key for key in parts if key[:2] == (i, j))
        task = tasks[keys[0]]
        chunk = _frequency_chunk(problems[i], task.start, task.stop)
        assert isinstance(method, SampledMethod)
        out[i, j] = method.combine_blocks(chunk, [parts[key] for key in keys], rng=seed)
        check_finite(out[i, j], method.name)
    return out


def check_finite(result: xr.Dataset, method: str, where: str = "") -> None:
    """Refuse a result with non-finite numbers (the inputs are finite by construction).

    Raises
    ------
    ResultError
        Naming the variable, how many values and the first frequency.
    """
    for name, var in result.data_vars.items():
        if var.dtype.kind not in "fc":
            continue
        bad = ~np.isfinite(var.values)
        if bad.any():
            at = ""
            if schema.DIM_FREQUENCY in var.dims:
                axis = var.dims.index(schema.DIM_FREQUENCY)
                first = int(
                    np.argmax(np.moveaxis(bad, axis, -1).reshape(-1, bad.shape[axis]).any(0))
                )
                at = f", first at {float(result[schema.DIM_FREQUENCY].values[first]):.6g} Hz"
            raise ResultError(
                f"{method}{where}: {int(bad.sum())} non-finite values in {name!r}{at}; the "
                "result is not written (the model may be ill-conditioned there)"
            )


def _assemble(
    parts: dict[tuple[int, int], xr.Dataset], problems: tuple[Problem, ...]
) -> list[xr.Dataset]:
    """One result per member from the results of its frequency chunks."""
    results = []
    for i, problem in enumerate(problems):
        keys = sorted(k for k in parts if k[0] == i)
        chunks = [parts[k] for k in keys]
        result = chunks[0] if len(chunks) == 1 else _join(chunks)
        frequency = result.coords.get(schema.DIM_FREQUENCY)
        if frequency is None or not np.array_equal(frequency.values, problem.frequency.values):
            raise ResultError(
                "the chunks of the run do not add up to the study's frequency grid; start a "
                "fresh run with --force"
            )
        results.append(result)
    return results


def solve_locally(
    method: UQMethod,
    problems: tuple[Problem, ...],
    seed: int | None,
    settings: ComputeSettings,
    progress: bool = False,
    store: ChunkStore | None = None,
) -> list[xr.Dataset]:
    """Solve every problem in this process, chunk by chunk, checkpointing to ``store``.

    Parameters
    ----------
    method : UQMethod
        The configured method.
    problems : tuple of Problem
        The sweep members.
    seed : int or None
        Seed of every chunk.
    settings : ComputeSettings
        The chunking (``frequency_chunks`` and ``sample_chunks``, one by default).
    progress : bool
        Show progress bars.
    store : ChunkStore, optional
        Where finished chunks are kept and found again on resume (on its
        recorded layout).

    Returns
    -------
    list of xarray.Dataset
        One result per problem.

    Raises
    ------
    ResultError
        A chunk with non-finite numbers (it is not stored).
    """
    from threadpoolctl import threadpool_limits

    tasks = _tasks(method, problems, settings, settings.frequency_chunks or 1, store)
    parts: dict[TaskKey, xr.Dataset] = {}
    bar = tqdm(tasks.items(), desc="chunks", disable=not progress or len(tasks) < 2, leave=False)
    threads = blas_threads(settings)
    for key, task in bar:
        stored = _stored(store, key, task, problems)
        if stored is None:
            with blas_environment(threads), threadpool_limits(limits=threads, user_api="blas"):
                stored = _solve_task(method, problems[key[0]], task, seed, progress)
            check_finite(stored, method.name)
            if store is not None:
                store.put(key[0], key[1], stored, key[2])
        parts[key] = stored
    return _assemble(_combined(method, parts, tasks, problems, seed), problems)


def _join(parts: list[xr.Dataset]) -> xr.Dataset:
    return xr.concat(
        parts,
        dim=schema.DIM_FREQUENCY,
        data_vars="minimal",
        coords="minimal",
        compat="override",
        combine_attrs="override",
        join="exact",
    )


def local_cluster(workers: int) -> Any:
    """The LocalCluster a run starts: ``workers`` processes of one thread on loopback,
    no dashboard, the workers' environment of :data:`WORKER_ENVIRONMENT` and
    configuration of :data:`WORKER_CONFIG`.

    Parameters
    ----------
    workers : int
        Worker processes.

    Returns
    -------
    distributed.LocalCluster
        Started; the caller closes it.
    """
    import dask
    from distributed import LocalCluster

    environ = {f"distributed.nanny.pre-spawn-environ.{k}": v for k, v in WORKER_ENVIRONMENT.items()}
    with dask.config.set({**environ, **WORKER_CONFIG}):
        return LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            # the scheduler always serves HTTP; a system-chosen loopback port,
            # not 8787, and no dashboard
            dashboard_address="127.0.0.1:0",
            scheduler_kwargs={"dashboard": False},
        )


def _connect(address: str | None, workers: int) -> tuple[Any, Any]:
    """A client, and the LocalCluster it owns (``None`` for a remote scheduler)."""
    from distributed import Client

    if address is None:
        cluster = local_cluster(workers)
        return Client(cluster), cluster
    if "://" not in address and ":" not in address:
        raise UqrailError(f"dask scheduler address {address!r}: give it as tcp://HOST:PORT")
    try:
        client = Client(address, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as exc:
        raise UqrailError(
            f"cannot reach the Dask scheduler at {address} within {CONNECT_TIMEOUT_S:g} s "
            f"({type(exc).__name__}: {exc})"
        ) from None
    return client, None


def solve_on_dask(
    method: UQMethod,
    problems: tuple[Problem, ...],
    seed: int | None,
    settings: ComputeSettings,
    progress: bool = False,
    store: ChunkStore | None = None,
) -> list[xr.Dataset]:
    """Solve every problem with ``method`` as frequency- (and sample-) chunk tasks on Dask.

    Parameters
    ----------
    method : UQMethod
        The configured method (pickled to the workers).
    problems : tuple of Problem
        The sweep members.
    seed : int or None
        Seed of every task (the local run's seed).
    settings : ComputeSettings
        Cluster address, workers and chunking.
    progress : bool
        Show a progress bar over tasks.
    store : ChunkStore, optional
        Finished tasks are kept there as they arrive and skipped on resume,
        on the layout it recorded whatever the cluster's size now.

    Returns
    -------
    list of xarray.Dataset
        One result per problem, as :meth:`UQMethod.run` would give locally.

    Raises
    ------
    UqrailError
        dask.distributed missing, or a scheduler that cannot be reached.
    ResultError
        A chunk with non-finite numbers.
    TaskError
        A task whose workers died, or that raised an exception on its worker
        (:func:`worker_failure`); the tasks finished before it are in ``store``.
    """
    try:
        import distributed  # noqa: F401
    except ImportError as exc:  # the optional extra
        raise ValidationError(
            "scheduler = 'dask' needs dask.distributed: pip install 'uqrail[dask]'"
        ) from exc
    from distributed import as_completed

    client, cluster = _connect(settings.address, settings.workers)
    try:
        n_chunks = settings.frequency_chunks or 2 * max(
            1, len(client.scheduler_info().get("workers", {})) or settings.workers
        )
        tasks = _tasks(method, problems, settings, n_chunks, store)
        parts: dict[TaskKey, xr.Dataset] = {}
        todo = {}
        for key, task in tasks.items():
            stored = _stored(store, key, task, problems)
            if stored is not None:
                parts[key] = stored
            else:
                todo[key] = task
        futures = {}
        if cluster is not None:  # its workers print to this terminal: uqrail reports failures
            client.run(quiet_compute_failures)
        if todo:
            # the method and the members once to every worker, not once per task
            shared = client.scatter([method, *problems], broadcast=True, hash=False)
            for key, task in todo.items():
                future = client.submit(
                    _solve_task, shared[0], shared[1 + key[0]], task, seed, pure=False
                )
                futures[future] = key
        bar = tqdm(total=len(futures), desc="dask tasks", disable=not progress, leave=False)
        for future in as_completed(list(futures)):
            key = futures[future]
            try:
                parts[key] = future.result()
            except UqrailError:
                raise  # raised on purpose on the worker: its own message
            except Exception as exc:
                task = describe_task(key, tasks[key], problems)
                raise worker_failure(exc, task) from exc
            check_finite(parts[key], method.name)
            if store is not None:
                store.put(key[0], key[1], parts[key], key[2])
            bar.update()
        bar.close()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return _assemble(_combined(method, parts, tasks, problems, seed), problems)


class _NoComputeFailed(logging.Filter):
    """Drops a Dask worker's "Compute Failed" record (the task's exception and traceback)."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not str(record.msg).startswith("Compute Failed")


def quiet_compute_failures() -> None:
    """Keep a Dask worker from logging a failed task's traceback (run on the workers of
    the LocalCluster a run starts, which print to its terminal): the run reports the
    failure in one line (:func:`worker_failure`). Every other record is kept."""
    logger = logging.getLogger("distributed.worker")
    if not any(isinstance(f, _NoComputeFailed) for f in logger.filters):
        logger.addFilter(_NoComputeFailed())


def describe_task(key: TaskKey, task: _Task, problems: tuple[Problem, ...]) -> str:
    """A task in words: its sweep member, frequencies and sample blocks."""
    f = problems[key[0]].frequency.values[task.start : task.stop]
    where = f"the task of member {key[0]} at {f[0]:.4g}-{f[-1]:.4g} Hz"
    if task.blocks is not None:
        where += f", sample blocks {task.blocks[0]}-{task.blocks[1] - 1}"
    return where


def worker_failure(exc: BaseException, task: str) -> TaskError:
    """The error of a Dask task that failed on its worker, in one line: the cause and what
    to do.

    Parameters
    ----------
    exc : BaseException
        What ``Future.result()`` raised: ``distributed.KilledWorker`` when the task's
        workers died (killed for memory, say) as many times as the scheduler allows; a
        ``CancelledError`` when the cluster dropped the task, as it does when a worker dies
        with the method and problems sent to it; otherwise the exception the task raised
        on its worker.
    task : str
        The task in words (:func:`describe_task`).

    Returns
    -------
    TaskError
    """
    from concurrent.futures import CancelledError

    from distributed import KilledWorker

    remedy = (
        "most often for lack of memory: give the workers more memory or make the tasks "
        "smaller ([compute] frequency_chunks, sample_chunks), then run again"
    )
    if isinstance(exc, KilledWorker):
        worker = getattr(getattr(exc, "last_worker", None), "address", None)
        last = f", last on {worker}" if worker else ""
        return TaskError(
            f"a Dask worker died running {task} (distributed.KilledWorker{last}), {remedy}"
        )
    if isinstance(exc, CancelledError):
        return TaskError(
            f"the Dask cluster dropped {task} ({type(exc).__name__}): a worker died or left "
            f"with the data sent to it, {remedy}"
        )
    message = str(exc).strip().splitlines()[0] if str(exc).strip() else "no message"
    return TaskError(
        f"{task} raised {type(exc).__name__} on its Dask worker: {message}; run the study "
        "in this process (without --dask, [compute] scheduler = 'local') to see where"
    )


def default_address() -> str | None:
    """The remote scheduler named by :data:`ADDRESS_VARIABLE`, if any."""
    return os.environ.get(ADDRESS_VARIABLE) or None
