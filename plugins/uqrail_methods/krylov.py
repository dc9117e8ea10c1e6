"""Restarted GMRES for a batch of independent systems, vectorised with numpy.

Every frequency of a Galerkin system is its own linear system; instead of one
``scipy.sparse.linalg.gmres`` call per frequency, :func:`batched_gmres` runs
the Arnoldi process on all of them at once (the batch is the leading axis of
every array), so each iteration is a handful of batched matrix products.

Right preconditioning (``A M⁻¹ u = b``, ``x = M⁻¹ u``) makes the GMRES
residual the true one, ``‖b − A x‖``; each item stops at
``‖b − A x‖ <= tol ‖b‖``, checked on the true residual at the end of every
restart cycle. Orthogonalisation is classical Gram–Schmidt applied twice
(CGS2), by batched matrix–vector products against the basis (``conj(V w̄)``
for the projections ``Vᴴ w``, so the basis needs no conjugated copy), a
block of items at a time so that each block's basis stays in cache through
both passes; the least-squares problems are updated by complex Givens
rotations. Given the operators of any subset of the items (``restrict``),
the items whose residual estimates meet the tolerance leave the batch as a
cycle goes on (their Krylov vectors stay where they are, the others are
worked on stretch by stretch of consecutive items), so that the later
iterations cost in proportion to the items still iterating.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

__all__ = ["GmresResult", "batched_gmres"]

Operator = Callable[[np.ndarray], np.ndarray]


class _Operators(NamedTuple):
    """``A``, ``M⁻¹`` and, where given, ``A M⁻¹`` in one call, item by item."""

    matvec: Operator
    precondition: Operator
    preconditioned: Operator | None = None

    def arnoldi(self, v: np.ndarray) -> np.ndarray:
        """``A M⁻¹ v``."""
        if self.preconditioned is None:
            return self.matvec(self.precondition(v))
        return self.preconditioned(v)


#: ``items -> (matvec, precondition[, preconditioned])`` of those items alone.
Restrict = Callable[[np.ndarray], tuple[Operator | None, ...]]


@dataclass(frozen=True)
class GmresResult:
    """Solutions ``(B, N)``, iterations ``(B,)``, relative residuals ``(B,)``, convergence."""

    x: np.ndarray
    iterations: np.ndarray
    residual: np.ndarray
    converged: np.ndarray


def _norm(x: np.ndarray) -> np.ndarray:
    return np.sqrt(np.vecdot(x, x).real)


def batched_gmres(
    matvec: Operator,
    precondition: Operator,
    b: np.ndarray,
    *,
    tol: float,
    restart: int,
    cycles: int,
    preconditioned: Operator | None = None,
    restrict: Restrict | None = None,
) -> GmresResult:
    """Solve ``A_k x_k = b_k`` for every item ``k`` of a batch.

    Parameters
    ----------
    matvec, precondition : callable
        ``(B, N) -> (B, N)``: ``A x`` and ``M⁻¹ x`` item by item.
    b : ndarray, shape (B, N)
        Right-hand sides.
    tol : float
        Relative residual ``‖b − A x‖ / ‖b‖`` to reach.
    restart : int
        Krylov vectors per cycle.
    cycles : int
        Restart cycles at most (so at most ``restart · cycles`` iterations).
    preconditioned : callable, optional
        ``A M⁻¹ x`` in one call, for the Arnoldi steps, where that is cheaper
        than ``matvec(precondition(x))``.
    restrict : callable, optional
        ``items -> (matvec, precondition)`` or ``(matvec, precondition,
        preconditioned)``: the operators of the items ``items`` (increasing
        indices into the batch) alone, ``(b, N) -> (b, N)``. Given, it
        supplies the operators of every cycle, which works on the items not
        yet converged only, and an item leaves the batch once its residual
        estimate meets ``tol`` (the items that have left are dropped whenever
        they make up a quarter of the batch); the results are those without
        it, to round-off.

    Returns
    -------
    GmresResult
        Items with ``b = 0`` get ``x = 0``, no iterations, residual 0.
    """
    b = np.asarray(b, dtype=complex)
    nb = b.shape[0]
    bnorm = _norm(b)
    safe = np.where(bnorm > 0, bnorm, 1.0)
    x = np.zeros_like(b)
    r = b.copy()
    residual = np.where(bnorm > 0, 1.0, 0.0)
    iterations = np.zeros(nb, dtype=np.int64)
    done = residual <= tol
    for _ in range(cycles):
        if done.all():
            break
        if restrict is None:
            ops = _Operators(matvec, precondition, preconditioned)
            beta = np.where(done, 0.0, _norm(r))
            update, steps = _cycle(ops, r, beta, ~done, tol * safe, restart, None)
            x = x + precondition(update)
            iterations += steps
            r = b - matvec(x)
            residual = np.where(bnorm > 0, _norm(r) / safe, 0.0)
        else:
            items = np.flatnonzero(~done)
            ops = _Operators(*restrict(items))
            r_items = r[items]
            update, steps = _cycle(
                ops,
                r_items,
                _norm(r_items),
                np.ones(items.size, dtype=bool),
                tol * safe[items],
                restart,
                (items, restrict),
            )
            x[items] += ops.precondition(update)
            iterations[items] += steps
            r[items] = b[items] - ops.matvec(x[items])
            residual[items] = np.where(bnorm[items] > 0, _norm(r[items]) / safe[items], 0.0)
        done = residual <= tol
    return GmresResult(x, iterations, residual, done)


#: The items that have met the tolerance are dropped from a cycle's batch once
#: they are at least this fraction of it (:func:`batched_gmres` with ``restrict``).
_DROP_FRACTION = 0.25

#: Bytes of Krylov basis per block of items in :func:`_orthonormalise`: small
#: enough for a core's cache to hold it through both Gram–Schmidt passes.
_CACHE_BYTES = 1 << 20


def _cycle(
    ops: _Operators,
    r: np.ndarray,
    beta: np.ndarray,
    active: np.ndarray,
    bound: np.ndarray,
    restart: int,
    subsets: tuple[np.ndarray, Restrict] | None,
) -> tuple[np.ndarray, np.ndarray]:
    """One restart cycle from the residuals ``r (B, N)`` of norms ``beta``.

    Returns the unpreconditioned updates ``V y`` (the new ``x`` is
    ``x + M⁻¹ V y``) and the steps taken per item: an item stops counting
    once its least-squares residual is at most ``bound``, and an item not
    ``active`` at the start takes none (``beta`` is 0 for it). With
    ``subsets = (items, restrict)`` (the batch's indices and
    :func:`batched_gmres`'s ``restrict``), the items that have stopped are
    finished and dropped from the batch as they accumulate.

    The items still in the batch are ``rows`` (of the cycle's batch); their
    Krylov vectors are the rows ``slots`` of ``v``, worked on stretch by
    stretch of consecutive slots (``runs``), so that dropping items moves no
    vectors (unless the stretches get short: then they are moved together).
    Every other per-item array holds those items alone, in order.
    """
    nb, n = r.shape
    update = np.zeros((nb, n), dtype=complex)
    steps_out = np.zeros(nb, dtype=np.int64)
    rows = slots = np.arange(nb)
    runs = _runs(slots)
    capacity = min(restart, 24) + 1
    v = np.zeros((nb, capacity, n), dtype=complex)
    v[:, 0] = r * np.where(beta > 0, 1.0 / np.where(beta > 0, beta, 1.0), 0.0)[:, None]
    columns: list[np.ndarray] = []  # the rotated Hessenberg columns, R of the QR
    cs = np.zeros((nb, restart))
    sn = np.zeros((nb, restart), dtype=complex)
    g = np.zeros((nb, restart + 1), dtype=complex)
    g[:, 0] = beta
    steps = np.zeros(nb, dtype=np.int64)
    active = active.copy()
    k = 0
    for j in range(restart):
        k = j + 1
        if j + 2 > v.shape[1]:  # more room, for the items still in the batch alone
            grown = np.zeros((rows.size, min(restart + 1, 2 * v.shape[1]), n), dtype=complex)
            for lo, hi, at in runs:
                grown[at : at + hi - lo, : j + 1] = v[lo:hi, : j + 1]
            v, slots = grown, np.arange(rows.size)
            runs = _runs(slots)
        w = ops.arnoldi(_gather(v, runs, j))
        col = np.zeros((rows.size, j + 2), dtype=complex)
        _orthonormalise(v, runs, j, w, col)
        for i in range(j):  # previous rotations
            t = cs[:, i] * col[:, i] + sn[:, i] * col[:, i + 1]
            col[:, i + 1] = -np.conj(sn[:, i]) * col[:, i] + cs[:, i] * col[:, i + 1]
            col[:, i] = t
        a, bb = col[:, j], col[:, j + 1]
        rr = np.sqrt(np.abs(a) ** 2 + np.abs(bb) ** 2)
        absa = np.abs(a)
        phase = np.where(absa > 0, a / np.where(absa > 0, absa, 1.0), 1.0)
        cs[:, j] = np.where(rr > 0, absa / np.where(rr > 0, rr, 1.0), 1.0)
        sn[:, j] = np.where(rr > 0, phase * np.conj(bb) / np.where(rr > 0, rr, 1.0), 0.0)
        col[:, j] = np.where(rr > 0, phase * rr, 0.0)
        col[:, j + 1] = 0.0
        columns.append(col)
        g[:, j + 1] = -np.conj(sn[:, j]) * g[:, j]
        g[:, j] = cs[:, j] * g[:, j]
        steps = np.where(active, j + 1, steps)
        active &= np.abs(g[:, j + 1]) > bound
        if not active.any():
            break
        idle = ~active
        if subsets is not None and np.count_nonzero(idle) >= _DROP_FRACTION * idle.size:
            # finish the items that have stopped, then go on with the others alone
            stopped = rows[idle]
            update[stopped] = _combination(v, slots[idle], columns, g, steps, k, idle)
            steps_out[stopped] = steps[idle]
            keep = active
            rows, slots, bound, steps = rows[keep], slots[keep], bound[keep], steps[keep]
            cs, sn, g, active = cs[keep], sn[keep], g[keep], active[keep]
            columns = [c[keep] for c in columns]
            runs = _runs(slots)
            if len(runs) > 1 + rows.size // 16:  # scattered: move the vectors together
                for lo, hi, at in runs:  # downwards, in order: numpy buffers overlaps
                    v[at : at + hi - lo, : j + 2] = v[lo:hi, : j + 2]
                v, slots = v[: rows.size], np.arange(rows.size)
                runs = _runs(slots)
            items, restrict = subsets
            ops = _Operators(*restrict(items[rows]))
    update[rows] = _combination(v, slots, columns, g, steps, k, None)
    steps_out[rows] = steps
    return update, steps_out


def _runs(slots: np.ndarray) -> list[tuple[int, int, int]]:
    """``(lo, hi, at)`` per stretch of consecutive values of the increasing
    ``slots``: ``slots[at : at + hi - lo]`` is ``lo, …, hi - 1``."""
    if slots.size == 0:
        return []
    cuts = np.flatnonzero(np.diff(slots) != 1) + 1
    starts = [0, *cuts.tolist()]
    stops = [*cuts.tolist(), slots.size]
    return [(int(slots[a]), int(slots[b - 1]) + 1, a) for a, b in zip(starts, stops, strict=True)]


def _gather(v: np.ndarray, runs: list[tuple[int, int, int]], j: int) -> np.ndarray:
    """The Krylov vectors ``j`` of the items in ``runs``, ``(b, N)``."""
    if len(runs) == 1:
        lo, hi, _ = runs[0]
        return v[lo:hi, j]
    return np.concatenate([v[lo:hi, j] for lo, hi, _ in runs])


def _combination(
    v: np.ndarray,
    slots: np.ndarray,
    columns: list[np.ndarray],
    g: np.ndarray,
    steps: np.ndarray,
    k: int,
    which: np.ndarray | None,
) -> np.ndarray:
    """``V y`` of the items ``which`` (a mask; ``None``: all) whose vectors are
    the rows ``slots`` of ``v``; ``y`` the least-squares solution over their
    first ``steps`` Krylov vectors."""
    pick = slice(None) if which is None else which
    m = slots.size
    rmat = np.zeros((m, k, k), dtype=complex)
    for i, column in enumerate(columns):
        rmat[:, : i + 1, i] = column[pick, : i + 1]
    y = _triangular_solve(rmat, g[pick, :k], steps[pick])
    out = np.empty((m, v.shape[2]), dtype=complex)
    for lo, hi, at in _runs(slots):
        out[at : at + hi - lo] = (y[at : at + hi - lo, None, :] @ v[lo:hi, :k])[:, 0]
    return out


def _norm_rows(x: np.ndarray) -> np.ndarray:
    return np.sqrt(np.sum(x.real**2 + x.imag**2, axis=1))


def _orthonormalise(
    v: np.ndarray, runs: list[tuple[int, int, int]], j: int, w: np.ndarray, col: np.ndarray
) -> None:
    """CGS2 of ``w`` against ``v[:, :j+1]``, in place: ``v[:, j+1]`` and ``col``.

    The items are the rows of ``v`` in ``runs`` (:func:`_runs`), in order the
    rows of ``w`` and ``col``. ``col[:, :j+1]`` gets the projections ``Vᴴ w``
    of both passes summed and ``col[:, j+1]`` the norm of what remains, whose
    normalisation is ``v[:, j+1]``; an item whose remainder is zero to
    round-off against ``‖col‖`` (a lucky breakdown) gets ``0`` for both.
    ``w`` is not modified.
    """
    n = v.shape[2]
    k = j + 1
    per = max(1, _CACHE_BYTES // (v.itemsize * k * n))
    tiny = np.finfo(float).tiny
    for lo, hi, at in runs:
        for start in range(lo, hi, per):
            stop = min(start + per, hi)
            here = slice(at + start - lo, at + stop - lo)  # in w and col
            basis = v[start:stop, :k]  # (b, k, n)
            rest = v[start:stop, k]  # (b, n): w less its projections
            rest[...] = w[here]
            proj = col[here, :k]
            for _ in range(2):
                c = np.conj(basis @ np.conj(rest)[:, :, None])[:, :, 0]  # Vᴴ w
                rest -= (c[:, None, :] @ basis)[:, 0]
                proj += c
        rest = v[lo:hi, k]
        here = slice(at, at + hi - lo)
        wn = _norm(rest)
        ok = wn > 1e-14 * (_norm_rows(col[here, :k]) + wn) + tiny
        col[here, k] = np.where(ok, wn, 0.0)
        rest *= np.where(ok, 1.0 / np.where(ok, wn, 1.0), 0.0)[:, None]
        if not ok.all():
            rest[~ok] = 0.0


def _triangular_solve(r: np.ndarray, g: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """``y`` of ``R[:s, :s] y = g[:s]`` per item (``s = steps``), zero beyond ``s``.

    Columns at or beyond an item's step count are replaced by the identity, so
    whatever the later Arnoldi steps left there does not reach ``y[:s]``.
    """
    k = g.shape[1]
    if k == 0:
        return g
    keep = np.arange(k)[None, :] < steps[:, None]  # (B, k)
    r = np.where(keep[:, None, :], r, 0.0)
    diag = np.arange(k)
    r[:, diag, diag] = np.where(keep, r[:, diag, diag], 1.0)
    rhs = np.where(keep, g, 0.0)
    y = np.zeros_like(rhs)
    for i in range(k - 1, -1, -1):
        acc = rhs[:, i] - np.einsum("bk,bk->b", r[:, i, i + 1 :], y[:, i + 1 :])
        d = r[:, i, i]
        y[:, i] = np.where(d != 0, acc / np.where(d != 0, d, 1.0), 0.0)
    return y
