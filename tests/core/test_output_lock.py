"""The lock on an output: removed when released (after a normal run, a failed run and a
compare run), and still exclusive, between processes and against a run that opened the
lock file just before its holder removed it."""

import fcntl
import subprocess
import sys
import textwrap

import pytest

from uqrail import checkpoint
from uqrail.checkpoint import OutputLock
from uqrail.cli import main
from uqrail.errors import UqrailError

STUDY = """
[study]
seed = 5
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
distribution = "semicircle"
std = 500.0
[method]
name = "collocation"
order = 3
[compare]
methods = ["collocation", "monte-carlo"]
[compare.settings.monte-carlo]
samples = 50
"""


def _study(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(STUDY)
    return path


def _lock_files(tmp_path):
    return sorted(p.name for p in tmp_path.glob(".*.lock"))


def test_a_normal_run_and_a_compare_run_leave_no_lock_file(tmp_path):
    study = _study(tmp_path)
    assert main(["run", str(study), "-o", str(tmp_path / "o.nc"), "-q"]) == 0
    assert main(["compare", str(study), "-o", str(tmp_path / "c.nc")]) == 0
    assert (tmp_path / "o.nc").is_file() and (tmp_path / "c.nc").is_file()
    assert _lock_files(tmp_path) == []


@pytest.mark.parametrize("error", [UqrailError("the run failed"), RuntimeError("a bug")])
def test_a_failed_run_leaves_no_lock_file(tmp_path, monkeypatch, capsys, error):
    import uqrail.runner

    seen = []

    def failing(*args, **kwargs):
        seen.append(_lock_files(tmp_path))  # held while the run computes
        raise error

    monkeypatch.setattr(uqrail.runner, "run_built", failing)
    out = tmp_path / "o.nc"
    if isinstance(error, UqrailError):
        assert main(["run", str(_study(tmp_path)), "-o", str(out), "-q"]) == 2
        assert "the run failed" in capsys.readouterr().err
    else:
        with pytest.raises(RuntimeError, match="a bug"):
            main(["run", str(_study(tmp_path)), "-o", str(out), "-q"])
    assert seen == [[".o.nc.lock"]]
    assert _lock_files(tmp_path) == [] and not out.exists()


def test_two_writers_exclude_each_other_in_one_process_and_across_processes(tmp_path, capsys):
    out = tmp_path / "o.nc"
    with OutputLock(out) as lock:
        assert lock.path.is_file()
        with pytest.raises(UqrailError, match="another uqrail run is writing"), OutputLock(out):
            pass
        assert lock.path.is_file()  # the refused writer removed nothing
    assert not lock.path.exists()
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            textwrap.dedent(
                f"""
                import sys
                from uqrail.checkpoint import OutputLock
                with OutputLock({str(out)!r}):
                    print("held", flush=True)
                    sys.stdin.readline()
                """
            ),
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        study = _study(tmp_path)
        assert main(["run", str(study), "-o", str(out), "-q"]) == 2
        assert "another uqrail run is writing" in capsys.readouterr().err
        assert _lock_files(tmp_path) == [".o.nc.lock"]
    finally:
        holder.communicate("\n", timeout=60)
    assert holder.returncode == 0 and _lock_files(tmp_path) == []
    assert main(["run", str(study), "-o", str(out), "-q"]) == 0
    assert _lock_files(tmp_path) == []


def test_a_writer_that_opened_the_removed_file_does_not_share_the_lock(tmp_path, monkeypatch):
    """The race of removing a lock file: B opens the file, A (its holder) removes it and
    releases, C creates a new file and locks it, then B locks the old one. B must see that
    the path no longer names its file, open it again, and find C holding it."""
    out = tmp_path / "o.nc"
    a, b, c = OutputLock(out), OutputLock(out), OutputLock(out)
    a.__enter__()
    real_flock = fcntl.flock
    calls = []

    def flock_after_a_released(fd, operation):
        calls.append(fd)
        if len(calls) == 1:  # B, between its open and its lock
            a.__exit__(None, None, None)
            assert not a.path.exists()
            c.__enter__()  # C: a new file at the path, locked
        return real_flock(fd, operation)

    monkeypatch.setattr(fcntl, "flock", flock_after_a_released)
    with pytest.raises(UqrailError, match="another uqrail run is writing"):
        b.__enter__()
    monkeypatch.setattr(fcntl, "flock", real_flock)
    assert len(calls) == 3  # B on the removed file, C, B again on C's file
    assert c.path.is_file() and checkpoint._names(c.path, c._fd)
    c.__exit__(None, None, None)
    assert not c.path.exists()
