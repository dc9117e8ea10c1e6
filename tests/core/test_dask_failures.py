"""A Dask task that fails on its worker: one line naming the task, the cause and what to do,
exit status 1, no output file (only the finished tasks' checkpoints, which --resume uses).
The run connects to a LocalCluster of one thread started here (a process-free cluster
starts in about a second), the way ``--dask ADDRESS`` connects to any scheduler."""

import types

import pytest

import uqrail.compute
from uqrail.checkpoint import ChunkStore
from uqrail.cli import main
from uqrail.errors import TaskError

distributed = pytest.importorskip("distributed")

STUDY = """
[study]
seed = 9
[model]
name = "sdof"
[excitation]
name = "white-noise"
[frequency]
min = 5.0
max = 30.0
points = 12
[[uncertain]]
parameter = "k"
distribution = "normal"
std = 800.0
[method]
name = "monte-carlo"
samples = 40
chunk_size = 10
[compute]
frequency_chunks = 3
"""


_SOLVE_TASK = uqrail.compute._solve_task


def _failing_task(method, problem, task, seed, progress=False):
    """A task whose model raises on the worker above 20 Hz."""
    if problem.frequency.values[task.stop - 1] > 20.0:
        raise FloatingPointError("the model's matrix is singular at these frequencies\nmore")
    return _SOLVE_TASK(method, problem, task, seed, progress)


@pytest.fixture
def threaded_cluster():
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=False,
        dashboard_address=None,
        scheduler_kwargs={"dashboard": False},
    ) as cluster:
        yield cluster


def test_a_task_raising_on_its_worker_is_one_line_and_keeps_the_finished_chunks(
    tmp_path, monkeypatch, capsys, threaded_cluster
):
    monkeypatch.setattr(uqrail.compute, "_solve_task", _failing_task)
    study = tmp_path / "s.toml"
    study.write_text(STUDY)
    out = tmp_path / "o.nc"
    address = threaded_cluster.scheduler_address
    assert main(["run", str(study), "-o", str(out), "-q", "--dask", address]) == 1
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert lines[0].startswith("uqrail: error: the task of member 0 at ")
    assert (
        "raised FloatingPointError on its Dask worker: the model's matrix is singular at these "
        "frequencies; run the study in this process" in lines[0]
    )
    assert "Traceback" not in err
    assert not out.exists() and not list(tmp_path.glob(".o.nc*"))  # no output, no lock
    parts = ChunkStore.folder_for(out)
    done = len(list(parts.glob("member*-chunk*.nc"))) if parts.exists() else 0
    if done:  # the chunks below 20 Hz that finished first are kept for --resume
        assert len(lines) == 2 and "--resume" in lines[1]
    else:
        assert len(lines) == 1


def test_a_dead_worker_is_named_with_what_to_do():
    from distributed import KilledWorker

    worker = types.SimpleNamespace(address="tcp://127.0.0.1:40000")
    error = uqrail.compute.worker_failure(
        KilledWorker("solve-task-1", worker, 3), "the task of member 1 at 5-12 Hz"
    )
    assert isinstance(error, TaskError) and error.exit_status == 1
    message = str(error)
    assert "\n" not in message
    assert message.startswith(
        "a Dask worker died running the task of member 1 at 5-12 Hz (distributed.KilledWorker, "
        "last on tcp://127.0.0.1:40000), most often for lack of memory"
    )
    assert "[compute] frequency_chunks, sample_chunks" in message
    from distributed.client import FutureCancelledError

    # a worker that dies takes the scattered method and problems: the other tasks are dropped
    dropped = uqrail.compute.worker_failure(
        FutureCancelledError("solve-task-2", "already forgotten"), "the task of member 0 at 1-2 Hz"
    )
    assert str(dropped).startswith(
        "the Dask cluster dropped the task of member 0 at 1-2 Hz (FutureCancelledError): a "
        "worker died or left with the data sent to it, most often for lack of memory"
    )
    assert dropped.exit_status == 1 and "\n" not in str(dropped)
    other = uqrail.compute.worker_failure(ValueError(""), "the task of member 0 at 1-2 Hz")
    assert str(other).startswith(
        "the task of member 0 at 1-2 Hz raised ValueError on its Dask worker: no message;"
    )
