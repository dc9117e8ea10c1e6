"""Checkpoints of a run's chunks, so that an interrupted run can be resumed.

A run is split into tasks, one per (sweep member, frequency chunk), and for
a method that samples in blocks (:class:`~uqrail.interfaces.SampledMethod`:
monte-carlo) per sample chunk of each, a range of sample blocks; each
finished task's result (for a sample chunk, its partial result: the moments
of its blocks) is written atomically as a netCDF file into a parts folder
beside the output (``OUT.nc.parts``), with a manifest that identifies the run
(what the method computes: the study less its post-processors and output
settings, the method's settings, the seed and the plugin versions) and
records the chunk layout, the frequency index ranges of the chunks, and the
sample layout, the block ranges of the sample chunks.

``uqrail run --resume`` resumes on the recorded layouts whatever the cluster
or settings (a Dask cluster whose worker count changed gets the old chunks),
loads each part only if it carries the run's identity, the frequencies of its
chunk and the blocks of its sample chunk, and computes only the missing ones.
The methods treat frequencies independently, every chunk uses the run's seed
and a sample block's draws do not depend on the layout, so the resumed result
equals an uninterrupted run's. Post-processors are applied afresh on resume,
so a changed ``[[postprocess]]`` table keeps the finished chunks.

Only one run at a time may write an output: :class:`OutputLock` holds an OS
file lock on a hidden lock file beside it for the whole run, and removes the
file when it releases the lock.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from uqrail.errors import UqrailError
from uqrail.io import load, save

__all__ = ["ChunkStore", "OutputLock", "chunk_bounds"]

_MANIFEST = "manifest.json"
_FORMAT = "uqrail-checkpoints"
ATTR_RUN_DIGEST = "uqrail_run_digest"
ATTR_CHUNK = "uqrail_chunk"
ATTR_BLOCKS = "uqrail_sample_blocks"


def chunk_bounds(n_frequencies: int, n_chunks: int) -> list[tuple[int, int]]:
    """Index ranges ``[start, stop)`` of ``n_chunks`` near-equal frequency chunks.

    The split of :func:`numpy.array_split` (the first chunks one longer),
    never more chunks than frequencies.

    Parameters
    ----------
    n_frequencies : int
        Length of the frequency grid.
    n_chunks : int
        Chunks wanted (at least one).

    Returns
    -------
    list of (int, int)
    """
    n = max(1, min(int(n_chunks), int(n_frequencies)))
    size, extra = divmod(int(n_frequencies), n)
    bounds, start = [], 0
    for i in range(n):
        stop = start + size + (1 if i < extra else 0)
        bounds.append((start, stop))
        start = stop
    return bounds


#: Attempts at the lock file before giving up, should it keep being replaced meanwhile.
_LOCK_ATTEMPTS = 5


class OutputLock:
    """An exclusive lock on an output path, held for the whole run.

    A second run on the same output (with or without ``--force`` or
    ``--resume``) fails at once instead of sharing the checkpoint folder or
    the final file. The lock is an OS lock on the hidden file ``.OUT.nc.lock``
    beside the output (``flock`` on POSIX; :class:`filelock.FileLock`
    elsewhere), released when the process ends however it ends, and the
    file is removed when the lock is released.

    Removing a lock file races with a run that opened it just before: that run
    would then lock a file no longer at the path while a third run locks a new
    one. So the file is removed only while it is still locked, and a run holds
    the lock only if, once it has locked its file, the path still names that
    file; otherwise it opens the path again. A run that had opened the removed
    file locks it only after the remover's release, sees it gone and retries,
    so two runs never both hold the lock (the protocol of portage's and Nix's
    lock files). ``filelock`` keeps the file on POSIX by design and gives no
    way to remove it safely, hence ``fcntl`` here.

    Parameters
    ----------
    output : path
        The output file.
    """

    def __init__(self, output: str | Path) -> None:
        output = Path(output)
        self.output = output
        self.path = output.with_name(f".{output.name}.lock")
        self._fd: int | None = None
        self._fallback: Any = None

    def _busy(self) -> UqrailError:
        return UqrailError(
            f"another uqrail run is writing {self.output} (it holds {self.path}); wait for "
            "it to finish or choose another output"
        )

    def __enter__(self) -> OutputLock:
        try:
            import fcntl
        except ImportError:  # not POSIX: filelock's lock, whose file it handles itself
            return self._enter_filelock()
        for _ in range(_LOCK_ATTEMPTS):
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as exc:
                raise UqrailError(f"cannot lock {self.output}: {exc}") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                held = _names(self.path, fd)
            except BlockingIOError:
                os.close(fd)
                raise self._busy() from None
            except OSError as exc:
                os.close(fd)
                raise UqrailError(f"cannot lock {self.output}: {exc}") from None
            if held:
                self._fd = fd
                return self
            os.close(fd)  # removed by the run before us after we opened it: again
        raise UqrailError(f"cannot lock {self.output}: {self.path} keeps being replaced")

    def _enter_filelock(self) -> OutputLock:
        from filelock import FileLock, Timeout

        self._fallback = FileLock(self.path, timeout=0)
        try:
            self._fallback.acquire()
        except Timeout:
            raise self._busy() from None
        except OSError as exc:
            raise UqrailError(f"cannot lock {self.output}: {exc}") from None
        return self

    def __exit__(self, *exc: object) -> None:
        if self._fallback is not None:
            self._fallback.release()
            self._fallback = None
            return
        fd, self._fd = self._fd, None
        if fd is None:
            return
        try:
            if _names(self.path, fd):  # still locked: no run can hold this file now
                self.path.unlink()
        except OSError:
            pass  # left behind: harmless, the next run locks and removes it
        finally:
            os.close(fd)  # releases the lock


def _names(path: Path, fd: int) -> bool:
    """Whether ``path`` names the open file ``fd``."""
    try:
        return os.path.samestat(os.stat(path), os.fstat(fd))
    except FileNotFoundError:
        return False


def _read_manifest(folder: Path) -> dict[str, Any] | None:
    manifest = folder / _MANIFEST
    if not manifest.is_file():
        return None
    try:
        data = json.loads(manifest.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise UqrailError(
            f"the checkpoint manifest {manifest} is damaged ({exc}); start a fresh run with --force"
        ) from None
    if not isinstance(data, dict) or not isinstance(data.get("digest"), str):
        raise UqrailError(
            f"the checkpoint manifest {manifest} is damaged (no run digest); start a fresh run "
            "with --force"
        )
    return data


def _checked_layout(layout: Any, folder: Path) -> list[tuple[int, int]]:
    """A recorded layout: a non-empty list of integer ``[start, stop)`` with start < stop."""
    damaged = UqrailError(
        f"the checkpoint manifest in {folder} has a damaged chunk layout; start a fresh run "
        "with --force"
    )
    if not isinstance(layout, list) or not layout:
        raise damaged
    bounds = []
    for pair in layout:
        if (
            not isinstance(pair, list)
            or len(pair) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) for v in pair)
            or not 0 <= pair[0] < pair[1]
        ):
            raise damaged
        bounds.append((pair[0], pair[1]))
    return bounds


def _jsonable(value: Any) -> Any:
    """numpy values as the JSON of their Python equivalents (an array in full, never
    its shortened repr), anything else as its ``str``."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return str(value)


def _digest(identity: dict) -> str:
    text = json.dumps(identity, sort_keys=True, default=_jsonable)
    return hashlib.sha256(text.encode()).hexdigest()


class ChunkStore:
    """A folder of finished task results of one run.

    Parameters
    ----------
    folder : path
        The parts folder (``OUT.nc.parts`` for output ``OUT.nc``).
    identity : dict
        What identifies the run; a resumed run must match it exactly.
    resume : bool
        Reuse parts already in the folder; otherwise an existing folder is
        an error (an interrupted run would be silently lost).

    Notes
    -----
    The folder is created lazily, when the first chunk is stored, so that a
    run that fails before finishing any chunk leaves nothing behind.
    """

    def __init__(self, folder: str | Path, identity: dict, resume: bool = False) -> None:
        self.folder = Path(folder)
        self.identity = identity
        self.digest = _digest(identity)
        self._layout: list[tuple[int, int]] | None = None
        self._sample_layout: list[tuple[int, int]] | None = None
        self._resumed = False
        if self.folder.exists() or self.folder.is_symlink():
            if not self.folder.is_dir() or self.folder.is_symlink():
                raise UqrailError(
                    f"{self.folder} exists and is not a checkpoint folder; remove it or choose "
                    "another output"
                )
            if not resume:
                raise UqrailError(
                    f"{self.folder} holds the parts of an interrupted run; pass --resume to "
                    "continue it, or --force to start over"
                )
            manifest = _read_manifest(self.folder)
            if manifest is None or manifest["digest"] != self.digest:
                raise UqrailError(
                    f"the parts in {self.folder} belong to a different run (study, method "
                    "settings, seed or plugin versions changed); pass --force to start over"
                )
            self._resumed = True
            layout = manifest.get("layout")
            if layout is not None:
                self._layout = _checked_layout(layout, self.folder)
            samples = manifest.get("sample_layout")
            if samples is not None:
                self._sample_layout = _checked_layout(samples, self.folder)
        elif resume:
            raise UqrailError(f"nothing to resume: no parts of an interrupted run in {self.folder}")

    @staticmethod
    def stored_identity(folder: str | Path) -> dict | None:
        """The identity recorded in a parts folder's manifest, if any."""
        manifest = _read_manifest(Path(folder))
        run = None if manifest is None else manifest.get("run")
        return run if isinstance(run, dict) else None

    @staticmethod
    def is_checkpoint_folder(folder: str | Path) -> bool:
        """Whether ``folder`` is a real folder holding a uqrail checkpoint manifest."""
        folder = Path(folder)
        if folder.is_symlink() or not folder.is_dir():
            return False
        try:
            return _read_manifest(folder) is not None
        except UqrailError:  # a damaged manifest of ours is still ours
            return True

    @staticmethod
    def folder_for(output: str | Path) -> Path:
        """The parts folder of an output file."""
        output = Path(output)
        return output.with_name(output.name + ".parts")

    def layout(self, n_frequencies: int, n_chunks: int) -> list[tuple[int, int]]:
        """The chunk layout of the run: the recorded one, or a new one of ``n_chunks``.

        Parameters
        ----------
        n_frequencies : int
            Length of the frequency grid of every sweep member.
        n_chunks : int
            Chunks for a run that has recorded none.

        Returns
        -------
        list of (int, int)
            Index ranges ``[start, stop)`` covering the grid.
        """
        if self._layout is None:
            self._layout = chunk_bounds(n_frequencies, n_chunks)
            return self._layout
        self._check_cover(self._layout, n_frequencies, "chunk layout", "frequencies")
        return self._layout

    def sample_layout(self, n_blocks: int, n_chunks: int) -> list[tuple[int, int]]:
        """The sample layout of the run: the recorded one, or a new one of ``n_chunks``.

        A resumed run that recorded none was not split over samples: one chunk.

        Parameters
        ----------
        n_blocks : int
            Sample blocks of the method's run.
        n_chunks : int
            Sample chunks for a fresh run.

        Returns
        -------
        list of (int, int)
            Block ranges ``[start, stop)`` covering the blocks.
        """
        if self._sample_layout is None:
            self._sample_layout = chunk_bounds(n_blocks, 1 if self._resumed else n_chunks)
            return self._sample_layout
        self._check_cover(self._sample_layout, n_blocks, "sample layout", "sample blocks")
        return self._sample_layout

    def _check_cover(self, layout: list[tuple[int, int]], n: int, what: str, of: str) -> None:
        starts = [a for a, _ in layout]
        stops = [b for _, b in layout]
        if starts[0] != 0 or stops[-1] != n or starts[1:] != stops[:-1]:
            raise UqrailError(
                f"the {what} recorded in {self.folder} does not cover the {n} {of} of the "
                "study; start a fresh run with --force"
            )

    def _write_manifest(self) -> None:
        manifest = self.folder / _MANIFEST
        tmp = manifest.with_name(manifest.name + ".part")
        content = {
            "format": _FORMAT,
            "digest": self.digest,
            "run": self.identity,
            "layout": self._layout,
            "sample_layout": self._sample_layout,
        }
        tmp.write_text(json.dumps(content, default=_jsonable))
        tmp.replace(manifest)

    def _path(self, member: int, chunk: int, piece: int | None) -> Path:
        samples = "" if piece is None else f"-samples{piece:04d}"
        return self.folder / f"member{member:03d}-chunk{chunk:04d}{samples}.nc"

    def _blocks(self, piece: int | None) -> list[int] | None:
        if piece is None:
            return None
        if self._sample_layout is None:
            raise UqrailError("a sample chunk of a run without a sample layout")
        return list(self._sample_layout[piece])

    def get(
        self, member: int, chunk: int, frequency: Sequence[float], piece: int | None = None
    ) -> xr.Dataset | None:
        """The stored result of a task, or ``None``.

        Parameters
        ----------
        member, chunk : int
            The task.
        frequency : sequence of float
            The chunk's frequencies, Hz; a part whose frequencies differ is refused.
        piece : int, optional
            The sample chunk (of :meth:`sample_layout`); ``None`` for a run not
            split over samples. A part of other blocks is refused.

        Raises
        ------
        UqrailError
            A part that cannot be read, or that belongs to another run or chunk.
        """
        path = self._path(member, chunk, piece)
        if not path.is_file():
            return None
        try:
            result = load(path)
        except (OSError, ValueError, KeyError, RuntimeError, IndexError, TypeError) as exc:
            raise UqrailError(
                f"the checkpoint {path} is damaged ({exc}); delete it to compute that chunk "
                "again, or start a fresh run with --force"
            ) from None
        frequencies = result.coords.get("frequency")
        same = frequencies is not None and np.array_equal(frequencies.values, frequency)
        blocks = result.attrs.get(ATTR_BLOCKS)
        blocks = None if blocks is None else np.atleast_1d(blocks).tolist()
        same = same and blocks == self._blocks(piece)
        if result.attrs.get(ATTR_RUN_DIGEST) != self.digest or not same:
            raise UqrailError(
                f"the checkpoint {path} does not belong to this run or chunk; delete it to "
                "compute that chunk again, or start a fresh run with --force"
            )
        result.attrs.pop(ATTR_RUN_DIGEST)
        result.attrs.pop(ATTR_CHUNK, None)
        result.attrs.pop(ATTR_BLOCKS, None)
        return result

    def put(self, member: int, chunk: int, result: xr.Dataset, piece: int | None = None) -> None:
        """Store a finished task's result (atomically), labelled with the run's identity
        (and, for a sample chunk ``piece``, with its blocks)."""
        path = self._path(member, chunk, piece)
        labelled = result.copy(deep=False)
        labelled.attrs = {**result.attrs, ATTR_RUN_DIGEST: self.digest, ATTR_CHUNK: chunk}
        blocks = self._blocks(piece)
        if blocks is not None:
            labelled.attrs[ATTR_BLOCKS] = blocks
        try:
            if not self.folder.exists():
                self.folder.mkdir(parents=True)
            if not (self.folder / _MANIFEST).exists():
                self._write_manifest()
            save(labelled, path)
        except OSError as exc:
            raise UqrailError(f"cannot write the checkpoint {path}: {exc}") from None

    def done(self) -> int:
        """How many task results are stored."""
        if not self.folder.is_dir():
            return 0
        return len(list(self.folder.glob("member*-chunk*.nc")))

    def clear(self) -> None:
        """Remove the parts folder (after the result is safely written)."""
        shutil.rmtree(self.folder, ignore_errors=True)
