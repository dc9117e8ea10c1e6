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
rotations.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["GmresResult", "batched_gmres"]

Operator = Callable[[np.ndarray], np.ndarray]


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

    Returns
    -------
    GmresResult
        Items with ``b = 0`` get ``x = 0``, no iterations, residual 0.
    """
    b = np.asarray(b, dtype=complex)
    nb, n = b.shape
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
        beta = np.where(done, 0.0, _norm(r))
        capacity = min(restart, 24) + 1
        v = np.zeros((nb, capacity, n), dtype=complex)
        v[:, 0] = r * np.where(beta > 0, 1.0 / np.where(beta > 0, beta, 1.0), 0.0)[:, None]
        columns: list[np.ndarray] = []  # the rotated Hessenberg columns, R of the QR
        cs = np.zeros((nb, restart))
        sn = np.zeros((nb, restart), dtype=complex)
        g = np.zeros((nb, restart + 1), dtype=complex)
        g[:, 0] = beta
        # steps this cycle per item: stops counting once its estimate meets tol
        steps = np.zeros(nb, dtype=np.int64)
        active = ~done
        k = 0
        for j in range(restart):
            k = j + 1
            if j + 2 > v.shape[1]:
                grow = min(restart + 1, 2 * v.shape[1]) - v.shape[1]
                v = np.concatenate([v, np.zeros((nb, grow, n), dtype=complex)], axis=1)
            w = matvec(precondition(v[:, j]))
            col = np.zeros((nb, j + 2), dtype=complex)
            _orthonormalise(v, j, w, col)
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
            active &= np.abs(g[:, j + 1]) > tol * safe
            if not active.any():
                break
        rmat = np.zeros((nb, k, k), dtype=complex)
        for i, column in enumerate(columns):
            rmat[:, : i + 1, i] = column[:, : i + 1]
        y = _triangular_solve(rmat, g[:, :k], steps)
        x = x + precondition((y[:, None, :] @ v[:, :k])[:, 0])
        iterations += steps
        r = b - matvec(x)
        residual = np.where(bnorm > 0, _norm(r) / safe, 0.0)
        done = residual <= tol
    return GmresResult(x, iterations, residual, done)


def _norm_rows(x: np.ndarray) -> np.ndarray:
    return np.sqrt(np.sum(x.real**2 + x.imag**2, axis=1))


#: Bytes of Krylov basis per block of items in :func:`_orthonormalise`: small
#: enough for a core's cache to hold it through both Gram–Schmidt passes.
_CACHE_BYTES = 1 << 20


def _orthonormalise(v: np.ndarray, j: int, w: np.ndarray, col: np.ndarray) -> None:
    """CGS2 of ``w`` against ``v[:, :j+1]``, in place: ``v[:, j+1]`` and ``col``.

    ``col[:, :j+1]`` gets the projections ``Vᴴ w`` of both passes summed and
    ``col[:, j+1]`` the norm of what remains, whose normalisation is
    ``v[:, j+1]``; an item whose remainder is zero to round-off against
    ``‖col‖`` (a lucky breakdown) gets ``0`` for both. ``w`` is not modified.
    """
    nb, _, n = v.shape
    k = j + 1
    per = max(1, _CACHE_BYTES // (v.itemsize * k * n))
    tiny = np.finfo(float).tiny
    for start in range(0, nb, per):
        sl = slice(start, start + per)
        basis = v[sl, :k]  # (b, k, n)
        rest = v[sl, k]  # (b, n), w minus its projections, normalised at the end
        rest[...] = w[sl]
        proj = col[sl, :k]
        for _ in range(2):
            c = np.conj(basis @ np.conj(rest)[:, :, None])[:, :, 0]  # Vᴴ w
            rest -= (c[:, None, :] @ basis)[:, 0]
            proj += c
        wn = _norm(rest)
        ok = wn > 1e-14 * (_norm_rows(proj) + wn) + tiny
        col[sl, k] = np.where(ok, wn, 0.0)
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
