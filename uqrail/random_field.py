"""Random fields along a line: correlation kernels and the Karhunen–Loève discretisation.

A Gaussian field ``G(x)`` of zero mean and unit variance with correlation
``ρ(|x − y|)`` is written on a grid of points as

``G(x_i) = Σ_j √λ_j φ_j(x_i) ξ_j``,  ξ_j independent standard normal,

with ``(λ_j, φ_j)`` the eigenpairs of the correlation (Karhunen–Loève), largest first,
kept until they hold a stated fraction of the variance. On the grid's points alone (the
sleepers of a track, say) the field is a random vector and its KL is the eigen-decomposition
of the correlation matrix, exact for the vector: that is the default. With quadrature
``weights`` the same routine is the Nyström approximation of the continuous eigenproblem
``∫ ρ(x, y) φ(y) dy = λ φ(x)``, converging to its eigenpairs as the grid is refined.

The truncated sum has variance ``σ²_m(x_i) = Σ_j λ_j φ_j(x_i)² < 1`` (the captured share,
point by point), so the expansion is scaled to unit variance at each point,

``Ĝ(x_i) = Σ_j √λ_j φ_j(x_i) ξ_j / σ_m(x_i)``

(:meth:`KarhunenLoeve.gaussian`), the usual correction of truncated KL and EOLE expansions
(Li & Der Kiureghian 1993; Sudret & Der Kiureghian 2000; UQLab's random-field practice):
the marginal of ``Ĝ`` is exactly standard normal at every point, and what the
truncation loses is the finer detail of the correlation, not variance.

A field with another marginal law is the translation ``F⁻¹(Φ(Ĝ(x)))`` of the Gaussian one
(:meth:`KarhunenLoeve.translate`), of marginal ``F`` exactly at every point; its correlation
is then not exactly ``ρ``, which is the correlation of the underlying Gaussian field.

The eigenproblem is solved by :func:`scipy.linalg.eigh` (LAPACK's symmetric solver); no
library at hand discretises a field on a given grid by KL with a stated captured variance
(``chaospy`` and ``openturns``' KL classes need their own meshes and process objects).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uqrail.errors import ValidationError

__all__ = [
    "CORRELATIONS",
    "DEFAULT_CAPTURED_VARIANCE",
    "KarhunenLoeve",
    "correlation",
    "karhunen_loeve",
]

#: Fraction of the variance a KL discretisation keeps unless told otherwise.
DEFAULT_CAPTURED_VARIANCE = 0.95


def _exponential(d: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.exp(-np.abs(d))


def _squared_exponential(d: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.exp(-(d * d))


#: Correlation kernels of the distance over the correlation length ``ℓ``: exponential
#: ``exp(−|d|/ℓ)`` (Markov, rough) and squared-exponential ``exp(−(d/ℓ)²)`` (smooth);
#: both fall to ``1/e`` at ``d = ℓ``.
CORRELATIONS: dict[str, Callable[[NDArray[np.float64]], NDArray[np.float64]]] = {
    "exponential": _exponential,
    "squared-exponential": _squared_exponential,
}


def correlation(kind: str, distance: ArrayLike, length: float) -> NDArray[np.float64]:
    """The correlation ``ρ(d)`` of a kernel of :data:`CORRELATIONS`.

    Parameters
    ----------
    kind : str
        ``"exponential"`` or ``"squared-exponential"``.
    distance : array_like
        Distances, m (any sign).
    length : float
        Correlation length ``ℓ``, m, > 0.

    Returns
    -------
    ndarray
        Of the shape of ``distance``.
    """
    if kind not in CORRELATIONS:
        raise ValidationError(f"correlation must be one of {', '.join(CORRELATIONS)}, got {kind!r}")
    if not (isinstance(length, int | float) and np.isfinite(length) and length > 0):
        raise ValidationError(f"length: a correlation length must be > 0 m, got {length!r}")
    return CORRELATIONS[kind](np.asarray(distance, dtype=float) / float(length))


@dataclass(frozen=True)
class KarhunenLoeve:
    """A truncated Karhunen–Loève expansion of a unit Gaussian field on a grid.

    Attributes
    ----------
    positions : ndarray, shape (n,)
        The grid, m.
    eigenvalues : ndarray, shape (m,)
        ``λ_j``, decreasing (with weights: the continuous eigenvalues, m).
    modes : ndarray, shape (n, m)
        ``φ_j`` at the grid points (orthonormal under the weights).
    captured : float
        Fraction of the field's variance the kept terms hold, ``Σ_kept λ / Σ_all λ``.
    """

    positions: NDArray[np.float64]
    eigenvalues: NDArray[np.float64]
    modes: NDArray[np.float64]
    captured: float

    @property
    def terms(self) -> int:
        """Number of KL variables ``m``."""
        return self.eigenvalues.size

    @property
    def variance(self) -> NDArray[np.float64]:
        """Variance of the truncated sum at each grid point, ``σ²_m(x_i) = Σ_j λ_j φ_j(x_i)²``
        (the share of the unit variance it captures there), shape (n,)."""
        return (self.modes * self.modes) @ self.eigenvalues

    def gaussian(self, xi: ArrayLike) -> NDArray[np.float64]:
        """The Gaussian field at the grid, ``Σ_j √λ_j φ_j ξ_j / σ_m``: the truncated sum
        scaled to unit variance at each point (:attr:`variance`).

        Parameters
        ----------
        xi : array_like, shape (..., m)
            Values of the KL variables (standard normal germs).

        Returns
        -------
        ndarray, shape (..., n)
        """
        xi = np.asarray(xi, dtype=float)
        if xi.shape[-1] != self.terms:
            raise ValidationError(f"give {self.terms} KL variables, got shape {xi.shape}")
        return (xi * np.sqrt(self.eigenvalues)) @ (self.modes / np.sqrt(self.variance)[:, None]).T

    def covariance(self) -> NDArray[np.float64]:
        """The covariance of :meth:`gaussian` at the grid, ``D Φ Λ Φᵀ D`` with
        ``D = diag(1/σ_m)``: a correlation matrix (unit diagonal), shape (n, n)."""
        scaled = self.modes / np.sqrt(self.variance)[:, None]
        return (scaled * self.eigenvalues) @ scaled.T

    def translate(self, xi: ArrayLike, inverse_cdf: Callable[[NDArray], NDArray]) -> NDArray:
        """A field of another marginal law: ``F⁻¹(Φ(G))`` at the grid, ``G`` the unit-variance
        field of :meth:`gaussian` (so the marginal is ``F`` exactly at every point).

        Parameters
        ----------
        xi : array_like, shape (..., m)
            KL variables.
        inverse_cdf : callable
            ``F⁻¹`` of the marginal (e.g. a chaospy distribution's ``inv``).

        Returns
        -------
        ndarray, shape (..., n)
        """
        g = self.gaussian(xi)
        import scipy.special

        u = scipy.special.ndtr(g)
        eps = np.finfo(float).eps
        u = np.clip(u, eps, 1.0 - eps)
        return np.asarray(inverse_cdf(u.ravel()), dtype=float).reshape(g.shape)


def karhunen_loeve(
    positions: ArrayLike,
    kind: str,
    length: float,
    *,
    captured_variance: float = DEFAULT_CAPTURED_VARIANCE,
    weights: ArrayLike | None = None,
    max_terms: int | None = None,
) -> KarhunenLoeve:
    """Karhunen–Loève discretisation of a unit Gaussian field on a grid.

    Parameters
    ----------
    positions : array_like, shape (n,)
        Grid points, m (distinct).
    kind : str
        Correlation kernel, a key of :data:`CORRELATIONS`.
    length : float
        Correlation length, m, > 0.
    captured_variance : float
        Keep the fewest terms whose eigenvalues sum to at least this fraction of the
        total, in (0, 1] (default 0.95).
    weights : array_like, shape (n,), optional
        Quadrature weights of the grid (m): the Nyström approximation of the continuous
        eigenpairs. Without them, the exact KL of the field at the grid's points.
    max_terms : int, optional
        Keep at most this many terms (the captured fraction is then what they hold); only
        those eigenpairs are computed.

    Returns
    -------
    KarhunenLoeve
    """
    x = np.asarray(positions, dtype=float)
    if x.ndim != 1 or x.size == 0 or not np.all(np.isfinite(x)):
        raise ValidationError("positions must be a non-empty 1-D array of finite values, m")
    if np.unique(x).size != x.size:
        raise ValidationError("positions must be distinct")
    if not (isinstance(captured_variance, int | float) and 0.0 < captured_variance <= 1.0):
        raise ValidationError(
            f"captured_variance must be a fraction in (0, 1], got {captured_variance!r}"
        )
    C = correlation(kind, x[:, None] - x[None, :], length)
    if weights is None:
        w = np.ones(x.size)
    else:
        w = np.asarray(weights, dtype=float)
        if w.shape != x.shape or not np.all(w > 0):
            raise ValidationError("weights must be positive, one per position")
    root = np.sqrt(w)
    A = root[:, None] * C * root[None, :]
    total = float(np.trace(A))  # the sum of all the eigenvalues
    # with a cap on the terms, only the largest eigenpairs are computed
    top = None if max_terms is None else [max(0, x.size - int(max_terms)), x.size - 1]
    import scipy.linalg

    lam, v = scipy.linalg.eigh(A, subset_by_index=top)
    lam, v = lam[::-1], v[:, ::-1]
    lam = np.clip(lam, 0.0, None)  # round-off below zero in the tail
    share = np.cumsum(lam) / total
    m = int(np.searchsorted(share, captured_variance * (1.0 - 1e-12)) + 1)
    m = max(1, min(m, lam.size))
    modes = v[:, :m] / root[:, None]
    return KarhunenLoeve(x, lam[:m].copy(), modes, float(share[m - 1]))
