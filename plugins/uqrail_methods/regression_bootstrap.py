"""Bootstrap of a regression PCE fitted on an experimental design: the Sobol
indices and the SD of the PSD of replicate surrogates (``regression-pce`` with
``bootstrap = B``).

The replicates are those of the wild bootstrap of least squares (Wu 1986;
Davidson and Flachaire 2008): on the design's own points and on the terms
selected for each band (the basis is not selected again: the interval is that
of the coefficients' estimation on the chosen basis), replicate ``b`` refits
the responses ``ŷ_n + v_bn r̃_n``, with ``r̃_n = r_n / √(1 − h_n)`` the
residuals of the fit scaled by their leverages and ``v_bn = ±1`` Rademacher
signs from the run's generator, one sign per design point shared by every
output, frequency, load case and part (so the replicates keep the dependence
of the pseudo responses that the PSD and the aggregated indices need). Its
coefficients are ``ĉ + (AᵀA)⁻¹Aᵀ (v_b ∘ r̃)``: one QR per band, then a
product per replicate. The replicate surrogate's PSD is projected on the
doubled basis by the triple products (:func:`uqrail.pce.psd_coefficients`;
the stored basis is a total-degree one) and its indices and SD follow
(:func:`uqrail.pick_freeze.spectral_indices`). The ``sobol`` post-processor
turns them into percentile intervals.

Why not resample the design points (the pairs bootstrap): with the usual two
or three points per term, a resampled design holds about 63 % distinct points,
close to or below the number of terms; the refits are then near-singular and
the intervals far too wide (1.5 to 2.7 times the spread of the estimates over
independent designs on a degree-5, 56-term fit on 120 points, where the wild
bootstrap is within 25 %). The wild bootstrap keeps the design, is exact in
its variance for heteroscedastic residuals (the truncation error of a PCE is
one), and costs no refactorisation.

Cost: one QR per band, then per replicate a product with the residuals and a
projection of the PSD; the replicates hold ``B (2n + 1) p n_freq`` numbers.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from uqrail.pce import OrthonormalBasis, doubled_basis, psd_coefficients, triple_products
from uqrail.pick_freeze import spectral_indices

__all__ = ["bootstrap_indices", "wild_coefficients"]

#: Numbers held at once in a block of replicate coefficients (64 MiB of floats).
_BUDGET = 1 << 23


def wild_coefficients(
    psi: np.ndarray,
    columns: np.ndarray,
    supports: Sequence[tuple[np.ndarray, np.ndarray]],
    signs: np.ndarray,
) -> np.ndarray:
    """Least-squares coefficients and their wild-bootstrap replicates.

    Parameters
    ----------
    psi : ndarray, shape (N, T)
        The basis at the design points.
    columns : ndarray, shape (N, M)
        Real targets.
    supports : sequence of (terms, cols)
        For each group, the basis terms it is fitted on (fewer than ``N``)
        and its columns.
    signs : ndarray, shape (R, N)
        Multipliers ``v_bn`` of the replicates (a row of zeros gives the fit itself).

    Returns
    -------
    ndarray, shape (R, T, M)
        Zero outside each group's terms.
    """
    t = psi.shape[1]
    out = np.zeros((signs.shape[0], t, columns.shape[1]))
    for terms, cols in supports:
        a = psi[:, terms]
        q, r = np.linalg.qr(a)
        y = columns[:, cols]
        b = q.T @ y
        fitted = q @ b
        leverage = np.sum(q * q, axis=1)
        scale = 1.0 / np.maximum(1.0 - leverage, 1e-12)
        resid = (y - fitted) * scale[:, None]  # (N, m)
        # Qᵀ (v ∘ r̃) for every replicate: (k, N) @ (R, N, m) → (R, k, m)
        moved = np.einsum("nk,rn,nm->rkm", q, signs, resid, optimize=True) + b
        import scipy.linalg

        coef = scipy.linalg.solve_triangular(r, moved.transpose(1, 0, 2).reshape(len(terms), -1))
        out[:, terms[:, None], cols] = coef.reshape(len(terms), signs.shape[0], -1).transpose(
            1, 0, 2
        )
    return out


def bootstrap_indices(
    psi: np.ndarray,
    columns: np.ndarray,
    supports: Sequence[tuple[np.ndarray, np.ndarray]],
    basis: OrthonormalBasis,
    shape: tuple[int, int, int],
    replicates: int,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """First-order and total indices and SD of the PSD of each bootstrap replicate.

    Parameters
    ----------
    psi, columns, supports
        As :func:`wild_coefficients`; the columns are the real and imaginary
        parts of the pseudo responses in the order ``(frequency, output, load
        case, part)``.
    basis : OrthonormalBasis
        The basis of ``psi``'s columns (the stored one, or its terms in use).
    shape : (n_freq, p, q)
        Frequencies, outputs and load cases of the columns.
    replicates : int
        ``B``.
    rng : numpy.random.Generator
        Draws the signs.

    Returns
    -------
    first, total : ndarray, shape (B, n, p, n_freq)
    std : ndarray, shape (B, p, n_freq)
        PSD units.
    """
    nf, p, q = shape
    n_points, t = psi.shape
    doubled = doubled_basis(basis)
    products = triple_products(basis, doubled)
    d = basis.dimension
    signs = rng.choice(np.array([-1.0, 1.0]), size=(replicates, n_points))
    first = np.empty((replicates, d, p, nf))
    total = np.empty_like(first)
    std = np.empty((replicates, p, nf))
    per_replicate = max(t * columns.shape[1], n_points * columns.shape[1], p * nf * doubled.n_terms)
    block = max(1, _BUDGET // per_replicate)
    for start in range(0, replicates, block):
        sl = slice(start, min(start + block, replicates))
        b = sl.stop - sl.start
        c = wild_coefficients(psi, columns, supports, signs[sl]).reshape(b, t, nf, p, q, 2)
        c = (c[..., 0] + 1j * c[..., 1]).transpose(0, 3, 2, 1, 4)  # (b, p, nf, T, q)
        s = psd_coefficients(c.reshape(b * p * nf, t, q), basis, products)
        f, g = spectral_indices(doubled.indices, s)  # (d, b·p·nf)
        first[sl] = f.reshape(d, b, p, nf).transpose(1, 0, 2, 3)
        total[sl] = g.reshape(d, b, p, nf).transpose(1, 0, 2, 3)
        std[sl] = np.sqrt(np.einsum("rk,rk->r", s[:, 1:], s[:, 1:])).reshape(b, p, nf)
    return first, total, std
