"""Orthonormal polynomial chaos bases and the exact statistics of a PCE
surrogate of the pseudo response, shared by ``collocation`` and ``galerkin-pce``.

The surrogate of the pseudo output ``k`` under load case ``d`` is

    ỹ_kd(α) = Σ_j c_kjd ψ_j(α),      ψ_j(α) = Π_i p^(i)_{j_i}(α_i),

with ``p^(i)_n`` the orthonormal polynomials of parameter ``i``'s
distribution (``E[p_m p_n] = δ_mn``), evaluated by their three-term recurrence

    √β_{n+1} p_{n+1}(x) = (x − a_n) p_n(x) − √β_n p_{n−1}(x),   p_0 = 1,

whose coefficients ``a_n, β_n`` come from
:func:`chaospy.construct_recurrence_coefficients` (analytical for the classical
distributions, discretised Stieltjes otherwise). The recurrence is evaluated in
the parameter's own SI units, which stays accurate where chaospy's monomial
form of the same polynomials (``chaospy.generate_expansion``) loses all digits
at high order for a narrow distribution far from zero. Multiplication by
``α_i`` is the Jacobi matrix ``J_i`` (tridiagonal, ``a_n`` on the diagonal,
``√β_n`` beside it); its eigenvalues are the Gauss nodes of the distribution
and the squared first components of its eigenvectors the Gauss weights.

The surrogate PSD ``S_k(α) = Σ_d |ỹ_kd(α)|²`` is a polynomial of degree
``2·order`` per variable (tensor truncation) or in total (total-degree
truncation), and ``S_k²`` one of degree ``4·order``. Its mean is exactly
``Σ_j Σ_d |c_kjd|²`` (eq 4.22 of Xiang et al. 2016); its variance is
integrated exactly by Gauss quadrature with ``2·order + 1`` points per
variable (exact to degree ``4·order + 1``), evaluated by sum factorisation
over the tensor grid, or, for a total-degree basis whose Smolyak sparse grid
of Gauss rules of level ``2·order`` (exact to total degree ``4·order + 1``)
is the smaller (or whose tensor grid would be too large), on that sparse
grid. No sampling is involved.

A method that solved the system on a quadrature grid can instead take the
mean and variance of the PSD by that rule directly from the node responses
(``moments="quadrature"``, :func:`tensor_quadrature_moments`,
:class:`QuadratureMoments`): the cost of the node solves rather than of the
``(2·order + 1)^n`` grid. On a Gauss tensor grid of ``order + 1`` points per
variable the mean is the same as eq 4.22 (the rule is exact to degree
``2·order + 1``); the variance is the rule's estimate of the true one, not
the surrogate's, and converges at the same rate.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Literal, TypeVar

import chaospy
import numpy as np
import scipy.sparse as sp
import xarray as xr

from uqrail import schema
from uqrail.errors import ValidationError
from uqrail.parameters import ParameterSpace, distribution_key
from uqrail.problem import Problem
from uqrail_methods._common import chunk_slices, labelled_variable

__all__ = [
    "MAX_TENSOR_NODES",
    "MOMENTS",
    "Moments",
    "OrthonormalBasis",
    "QuadratureMoments",
    "Truncation",
    "check_moments",
    "gauss_rule",
    "multi_indices",
    "once_per_distribution",
    "pce_variables",
    "psd_mean_from_coefficients",
    "smolyak_gauss",
    "surrogate_moments",
    "tensor_quadrature_moments",
]

T = TypeVar("T")

Truncation = Literal["tensor", "total"]
#: Where the mean and SD of the PSD come from: exactly over the surrogate, or
#: by the quadrature rule over the node responses.
Moments = Literal["surrogate", "quadrature"]
MOMENTS: tuple[str, ...] = ("surrogate", "quadrature")

#: Largest tensor Gauss grid used for the exact variance of a surrogate; a
#: total-degree surrogate beyond it uses a Smolyak grid, a tensor one is refused.
MAX_TENSOR_NODES = 2_000_000

#: Complex numbers held at once while evaluating a surrogate (about 128 MiB).
_BUDGET = 1 << 23
#: Real numbers per block of the Smolyak moment quadrature (about 1 MiB: in cache).
_TENSOR_BLOCK = 1 << 17
#: Real numbers per block of the tensor-grid moment quadrature (512 KiB: its
#: batched GEMMs' intermediates stay in cache too; k_t order 2: 6.3 ms against
#: 7.9 ms with 1 MiB blocks).
_GRID_BLOCK = 1 << 16
#: Most leading node batches for which the tensor-grid moments use batched GEMMs.
_GRID_BATCHES = 256
#: Tensor grids larger than this are compared with the Smolyak grid of a
#: total-degree surrogate, and the smaller one is used.
_SPARSE_CHECK = 4096


def multi_indices(dimension: int, order: int, truncation: Truncation) -> np.ndarray:
    """Multi-indices of a tensor or total-degree truncated basis.

    Parameters
    ----------
    dimension : int
        Number of variables ``n``.
    order : int
        Highest degree per variable (tensor) or in total (total).
    truncation : {"tensor", "total"}
        ``max_i j_i <= order`` or ``Σ_i j_i <= order``.

    Returns
    -------
    ndarray of int, shape (n_terms, dimension)
        Graded (by total degree), then lexicographic within a degree; the
        first row is the constant term.
    """
    if truncation not in ("tensor", "total"):
        raise ValidationError(f"truncation must be 'tensor' or 'total', got {truncation!r}")
    rows = itertools.product(range(order + 1), repeat=dimension)
    if truncation == "total":
        rows = (r for r in rows if sum(r) <= order)
    ordered = sorted(rows, key=lambda r: (sum(r), r))
    return np.array(ordered, dtype=np.int64).reshape(len(ordered), dimension)


@dataclass(frozen=True, eq=False)
class OrthonormalBasis:
    """A truncated orthonormal polynomial basis of independent variables.

    Parameters
    ----------
    names : tuple of str
        Parameter names, in order.
    order : int
        Truncation order.
    truncation : {"tensor", "total"}
        Truncation rule of :func:`multi_indices`.
    indices : ndarray of int, shape (n_terms, n)
        Multi-index of each term; row 0 is the constant.
    alpha, beta : ndarray, shape (n, n_rec)
        Three-term recurrence coefficients ``a_k`` (SI units of the
        parameter) and ``β_k`` (its square; ``β_0 = 1``) of each variable's
        monic orthogonal polynomials, ``n_rec >= 2·order + 2``.
    """

    names: tuple[str, ...]
    order: int
    truncation: str
    indices: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray

    @classmethod
    def from_parameters(
        cls,
        parameters: ParameterSpace,
        order: int,
        truncation: Truncation,
        points: int | None = None,
    ) -> OrthonormalBasis:
        """The basis of the independent parameters' distributions.

        Parameters
        ----------
        parameters : ParameterSpace
            Uncertain parameters (independent).
        order : int
            Truncation order, >= 0.
        truncation : {"tensor", "total"}
        points : int, optional
            The largest Gauss rule the basis must give (:meth:`gauss_rule`);
            ``2·order + 1`` by default, which the exact surrogate moments
            need. At least ``order + 1``: each recurrence coefficient beyond
            costs a call of chaospy.

        Raises
        ------
        ValidationError
            When chaospy cannot give valid recurrence coefficients, or
            ``points`` is below ``order + 1``.
        """
        if points is None:
            points = 2 * order + 1
        if isinstance(points, bool) or not isinstance(points, int) or points < order + 1:
            raise ValidationError(f"points must be an integer >= order + 1, got {points!r}")
        size = points
        recurrences = once_per_distribution(
            [p.distribution for p in parameters], lambda d: _recurrence(size, d)
        )
        alpha, beta = [], []
        for p, coefficients in zip(parameters, recurrences, strict=True):
            a, b = np.asarray(coefficients[0], float), np.asarray(coefficients[1], float)
            if not _valid_recurrence(a, b):
                raise ValidationError(
                    f"uncertain parameter {p.name}: chaospy gave invalid three-term recurrence "
                    f"coefficients up to degree {size} for {p.distribution}; lower the order"
                )
            b = b.copy()
            b[0] = 1.0  # a probability measure: p_0 = 1
            alpha.append(a)
            beta.append(b)
        return cls(
            names=tuple(parameters.names),
            order=order,
            truncation=truncation,
            indices=multi_indices(len(parameters), order, truncation),
            alpha=np.array(alpha),
            beta=np.array(beta),
        )

    @property
    def dimension(self) -> int:
        """Number of variables."""
        return self.indices.shape[1]

    @property
    def n_terms(self) -> int:
        """Number of basis functions."""
        return self.indices.shape[0]

    def univariate(self, i: int, x: np.ndarray, degree: int | None = None) -> np.ndarray:
        """Orthonormal polynomials ``p_0 .. p_degree`` of variable ``i`` at ``x``.

        Parameters
        ----------
        i : int
            Variable number.
        x : ndarray
            Values of the parameter, its SI units.
        degree : int, optional
            Highest degree; :attr:`order` by default.

        Returns
        -------
        ndarray, shape (degree + 1, *x.shape)
            Dimensionless.
        """
        degree = self.order if degree is None else degree
        if degree + 1 > self.alpha.shape[1]:
            raise ValidationError(f"degree {degree} exceeds the stored recurrence")
        x = np.asarray(x, dtype=float)
        a, sqrt_b = self.alpha[i], np.sqrt(self.beta[i])
        out = np.empty((degree + 1, *x.shape))
        out[0] = 1.0
        if degree >= 1:
            out[1] = (x - a[0]) / sqrt_b[1]
        for n in range(1, degree):
            out[n + 1] = ((x - a[n]) * out[n] - sqrt_b[n] * out[n - 1]) / sqrt_b[n + 1]
        return out

    def evaluate(self, samples: np.ndarray) -> np.ndarray:
        """Every basis function at parameter samples.

        Parameters
        ----------
        samples : ndarray, shape (n, n_samples)
            Parameter values (SI), one row per variable.

        Returns
        -------
        ndarray, shape (n_samples, n_terms)
        """
        samples = np.atleast_2d(np.asarray(samples, dtype=float))
        out = np.ones((samples.shape[1], self.n_terms))
        for i in range(self.dimension):
            values = self.univariate(i, samples[i])  # (order+1, N)
            out *= values[self.indices[:, i]].T
        return out

    def jacobi_matrix(self, i: int, size: int | None = None) -> np.ndarray:
        """Jacobi matrix ``J_ij = E[p_j α p_k]`` of variable ``i``, ``size × size``.

        Multiplication by the parameter (SI units) in the orthonormal basis
        of degree < ``size``; ``order + 1`` by default.
        """
        size = self.order + 1 if size is None else size
        if size > self.alpha.shape[1]:
            raise ValidationError(f"Jacobi matrix of size {size} exceeds the stored recurrence")
        return _jacobi(self.alpha[i], self.beta[i], size)

    def gauss_rule(self, i: int, points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Gauss rule of variable ``i`` by the Golub-Welsch algorithm.

        Returns
        -------
        nodes : ndarray, shape (points,)
            Eigenvalues of the Jacobi matrix (SI units), ascending.
        weights : ndarray, shape (points,)
            Squared first components of the eigenvectors; they sum to 1.
        vectors : ndarray, shape (points, points)
            Orthonormal eigenvectors (columns): ``vectors[k, a] =
            √w_a p_k(x_a)`` up to the sign of each column.
        """
        nodes, vectors = np.linalg.eigh(self.jacobi_matrix(i, points))
        return nodes, vectors[0] ** 2, vectors

    def multiplication_matrix(self, i: int, shift: float) -> sp.csr_matrix:
        """``M_jk = E[ψ_j (α_i − shift) ψ_k]`` in the truncated basis.

        Nonzero only where the multi-indices ``j`` and ``k`` differ in
        component ``i`` alone, by at most one (the tridiagonal ``J_i``).

        Returns
        -------
        scipy.sparse.csr_matrix, shape (n_terms, n_terms)
            In the SI units of parameter ``i``.
        """
        position = {tuple(row): t for t, row in enumerate(self.indices.tolist())}
        a, sqrt_b = self.alpha[i], np.sqrt(self.beta[i])
        rows, cols, vals = [], [], []
        for k, row in enumerate(self.indices.tolist()):
            n = row[i]
            for step, value in ((0, a[n] - shift), (1, sqrt_b[n + 1]), (-1, sqrt_b[n])):
                if n + step < 0:
                    continue
                other = list(row)
                other[i] = n + step
                j = position.get(tuple(other))
                if j is not None and value != 0.0:
                    rows.append(j)
                    cols.append(k)
                    vals.append(value)
        return sp.csr_matrix((vals, (rows, cols)), shape=(self.n_terms, self.n_terms))


def gauss_rule(distribution: chaospy.Distribution, points: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss nodes and weights of a univariate distribution (Golub-Welsch).

    From the distribution's three-term recurrence (:func:`_recurrence`), the
    coefficients ``chaospy.generate_quadrature(points - 1, distribution,
    rule="gaussian")`` also starts from; where chaospy has them analytically
    the two rules agree node for node, without chaospy's symbolic rebuilding
    of the coefficients, which costs about 15 ms per variable.

    Parameters
    ----------
    distribution : chaospy.Distribution
        Univariate distribution (SI units).
    points : int
        Number of nodes, >= 1.

    Returns
    -------
    nodes : ndarray, shape (points,)
        Ascending, SI units.
    weights : ndarray, shape (points,)
        Positive, summing to 1.

    Raises
    ------
    ValidationError
        When the recurrence coefficients are not finite or not positive.
    """
    a, b = _recurrence(points, distribution)
    if not _valid_recurrence(a[:points], b[:points]):
        raise ValidationError(
            f"chaospy gave invalid three-term recurrence coefficients up to degree {points} "
            f"for {distribution}; lower the quadrature order"
        )
    nodes, vectors = np.linalg.eigh(_jacobi(a, b, points))
    return nodes, vectors[0] ** 2


def once_per_distribution(
    distributions: Sequence[chaospy.Distribution], compute: Callable[[chaospy.Distribution], T]
) -> list[T]:
    """``[compute(d) for d in distributions]``, computed once per distinct law.

    Distributions are of one law when their :func:`uqrail.parameters.distribution_key`
    is equal (chaospy compares by identity only); one without a key is its own.
    Identical marginals are common (the four primary suspensions of a vehicle),
    and each first call of a chaospy distribution's ``ttr`` or ``inv`` costs
    about 0.1–0.2 ms of its Python machinery.
    """
    done: dict[object, T] = {}
    out = []
    for d in distributions:
        key = distribution_key(d)
        if key is None:
            key = ("object", id(d))  # the objects live until the call returns
        if key not in done:
            done[key] = compute(d)
        out.append(done[key])
    return out


def _valid_recurrence(a: np.ndarray, b: np.ndarray) -> bool:
    """Finite recurrence coefficients with ``b_k > 0`` for ``k ≥ 1``."""
    return bool(np.all(np.isfinite(a)) and np.all(np.isfinite(b)) and np.all(b[1:] > 0))


def _jacobi(a: np.ndarray, b: np.ndarray, size: int) -> np.ndarray:
    """The symmetric tridiagonal Jacobi matrix ``size × size`` of the recurrence ``(a, b)``."""
    off = np.sqrt(b[1:size])
    return np.diag(a[:size]) + np.diag(off, 1) + np.diag(off, -1)


def _recurrence(order: int, distribution: chaospy.Distribution) -> np.ndarray:
    """Recurrence coefficients ``(2, order + 1)`` of a univariate distribution.

    The numbers of :func:`chaospy.construct_recurrence_coefficients` (default
    Stieltjes method): where the distribution has an analytical three-term
    recurrence, chaospy's ``analytical_stieltjes`` takes it from
    ``distribution.ttr`` and then builds the orthogonal polynomials
    symbolically, which costs tens of milliseconds per parameter; this takes
    the same ``ttr`` values directly. Otherwise it falls back to chaospy.
    """
    try:
        coefficients = np.array(distribution.ttr(np.arange(order + 1)[None, :]), dtype=float)
    except NotImplementedError:
        (coefficients,) = chaospy.construct_recurrence_coefficients(order, distribution)
        return np.asarray(coefficients, dtype=float)
    coefficients = coefficients.reshape(2, order + 1)
    coefficients[1, 0] = 1.0
    return coefficients


def psd_mean_from_coefficients(coef: np.ndarray) -> np.ndarray:
    """Mean PSD of a surrogate, ``Σ_j Σ_d |c_kjd|²`` (eq 4.22, orthonormal basis).

    Parameters
    ----------
    coef : ndarray, shape (p, n_freq, n_terms, q)
        Complex coefficients.

    Returns
    -------
    ndarray, shape (p, n_freq)
    """
    return np.sum(coef.real**2 + coef.imag**2, axis=(2, 3))


def surrogate_moments(
    coef: np.ndarray, basis: OrthonormalBasis, max_tensor_nodes: int = MAX_TENSOR_NODES
) -> tuple[np.ndarray, np.ndarray]:
    """Exact mean and standard deviation of the surrogate PSD.

    Parameters
    ----------
    coef : ndarray, shape (p, n_freq, n_terms, q)
        Complex coefficients of the pseudo outputs on ``basis``.
    basis : OrthonormalBasis
        The basis they belong to.
    max_tensor_nodes : int
        Largest tensor grid ``(2·order + 1)^n`` evaluated; beyond it a
        total-degree surrogate uses a Smolyak grid and a tensor one raises.

    Returns
    -------
    mean : ndarray, shape (p, n_freq)
        ``Σ |c|²`` (eq 4.22), PSD units.
    std : ndarray, shape (p, n_freq)
        ``√E[(S − mean)²]`` by Gauss quadrature exact for the surrogate.
    """
    mean = psd_mean_from_coefficients(coef)
    points = 2 * basis.order + 1
    n = basis.dimension
    sparse = None
    if basis.truncation == "total" and points**n > _SPARSE_CHECK:
        # a total-degree surrogate: the Smolyak grid is usually far smaller
        sparse = _smolyak_gauss(basis, 2 * basis.order)
        if sparse[0].shape[1] >= points**n and points**n <= max_tensor_nodes:
            sparse = None
    if sparse is None and points**n <= max_tensor_nodes:
        first, second = _tensor_moments(coef, basis, mean)
    elif basis.truncation == "total":
        first, second = _sparse_moments(coef, basis, mean, sparse)
    else:
        raise ValidationError(
            f"the exact variance of a tensor surrogate of order {basis.order} in {n} variables "
            f"needs {points}^{n} Gauss nodes (> {max_tensor_nodes}); use moments='quadrature', "
            "truncation='total' or a lower order"
        )
    # E[(S − S0)²] − (E[S − S0])² with S0 the mean of eq 4.22: no cancellation,
    # since E[S − S0] is round-off.
    variance = np.maximum(second - first**2, 0.0)
    return mean, np.sqrt(variance)


def check_moments(moments: object) -> None:
    """Raise :class:`~uqrail.errors.ValidationError` unless ``moments`` is in :data:`MOMENTS`."""
    if moments not in MOMENTS:
        raise ValidationError(f"moments must be 'surrogate' or 'quadrature', got {moments!r}")


def _psd_at_nodes(y: np.ndarray) -> np.ndarray:
    """``Σ_d |y_kd|²`` over the trailing load-case axis of complex ``y``.

    Summed load case by load case: a reduction over a short trailing axis is
    several times slower in numpy than the elementwise adds."""
    out = np.square(y[..., 0].real)
    out += np.square(y[..., 0].imag)  # in place: one temporary fewer
    for d in range(1, y.shape[-1]):
        out += np.square(y[..., d].real) + np.square(y[..., d].imag)
    return out


def tensor_quadrature_moments(
    y: np.ndarray, weights: list[np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """Mean and SD of the PSD by a tensor quadrature rule over node responses.

    Parameters
    ----------
    y : ndarray, shape (p, q, m_1, …, m_n, *rest)
        Complex pseudo responses of ``p`` outputs to ``q`` load cases at the
        nodes of the tensor grid (the layout of
        :meth:`~uqrail_methods.affine.AffineSolver.tensor_outputs_grid`).
    weights : list of ndarray
        The 1-D weights ``(m_i,)`` of each node axis (non-negative, summing to 1).

    Returns
    -------
    mean, std : ndarray, shape (p, *rest)
        ``Σ_a w_a S(α_a)`` and ``√(Σ_a w_a (S(α_a) − mean)²)`` (two passes:
        no cancellation), PSD units.
    """
    n = len(weights)
    w = np.ones(())
    for wi in weights:
        w = np.multiply.outer(w, wi)
    s = _psd_at_nodes(np.moveaxis(y, 1, -1))  # (p, *nodes, *rest), a view moved
    p, rest = s.shape[0], s.shape[1 + n :]
    s = s.reshape(p, w.size, -1)
    w = w.ravel()
    mean = np.matmul(w, s)  # (p, R)
    s -= mean[:, None]
    s *= s
    return mean.reshape(p, *rest), np.sqrt(np.matmul(w, s)).reshape(p, *rest)


class QuadratureMoments:
    """Mean and SD of the PSD by a quadrature rule, from node responses in chunks.

    The weighted sums of ``S − S_0`` and ``(S − S_0)²`` are accumulated with
    ``S_0`` the PSD at the node of largest weight in the first chunk (the
    centre of a Gauss or Smolyak grid, not an extreme corner), so that the
    variance ``E[(S − S_0)²] − E[S − S_0]²`` loses few digits to cancellation
    (``(mean − S_0)²`` is of the order of the variance). A rule with negative
    weights (a Smolyak grid) can give a negative variance estimate; it is
    reported as 0.
    """

    def __init__(self) -> None:
        self._shift: np.ndarray | None = None
        self._first: np.ndarray | float = 0.0
        self._second: np.ndarray | float = 0.0

    def add(self, weights: np.ndarray, y: np.ndarray) -> None:
        """Add nodes with ``weights (c,)`` and complex responses ``y (c, *rest, q)``."""
        s = _psd_at_nodes(y)
        w = np.asarray(weights, dtype=float)
        if self._shift is None:
            self._shift = s[int(np.argmax(w))].copy()
        s -= self._shift
        self._first = self._first + np.tensordot(w, s, axes=1)
        s *= s
        self._second = self._second + np.tensordot(w, s, axes=1)

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        """``(mean, std)`` of shape ``rest``, PSD units."""
        if self._shift is None:
            raise ValueError("no nodes were added")
        first = np.asarray(self._first)
        variance = np.maximum(np.asarray(self._second) - first**2, 0.0)
        return self._shift + first, np.sqrt(variance)


def _tensor_moments(
    coef: np.ndarray, basis: OrthonormalBasis, shift: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``E[S − shift]`` and ``E[(S − shift)²]`` on the tensor Gauss grid.

    Sum factorisation: the coefficients of a block of rows, as a real array
    ``(m+1, …, m+1, rows, 2q)`` (real and imaginary parts side by side), are
    contracted with each variable's table of polynomial values in turn, by
    GEMMs that make no transposition copies. Blocks hold at most
    :data:`_GRID_BLOCK` (batched) or :data:`_TENSOR_BLOCK` real numbers, so
    they stay in cache.
    """
    p, nf, n_terms, q = coef.shape
    m, n = basis.order, basis.dimension
    points = 2 * m + 1
    values, weights = [], np.ones(())
    for i in range(n):
        nodes, w, _ = basis.gauss_rule(i, points)
        values.append(basis.univariate(i, nodes))  # (m + 1, points)
        weights = np.multiply.outer(weights, w)
    weights = weights.ravel()
    rows = coef.reshape(p * nf, n_terms, q)
    shift = shift.reshape(p * nf)
    first = np.empty(p * nf)
    second = np.empty(p * nf)
    grid = points**n
    size = (m + 1) ** n
    where = np.ravel_multi_index(tuple(basis.indices.T), (m + 1,) * n)
    per_row = 2 * q * max(grid, size)
    # Few variables: contract variable i's degree axis (after the i node axes
    # already made) into a node axis in its place, by batched GEMMs that read
    # contiguous rows (k_t, order 2: 6.3 ms against 7.9). Many: one GEMM per
    # variable that contracts the leading axis and appends the node axis (a
    # batch per leading node would cost a call each: 8 variables, 78 125).
    batched = points ** (n - 1) <= _GRID_BATCHES
    tables = [np.ascontiguousarray(v.T) for v in values]  # (points, m + 1)
    block = _GRID_BLOCK if batched else _TENSOR_BLOCK
    for sl in chunk_slices(p * nf, max(1, block // per_row)):
        r = sl.stop - sl.start
        dense = np.zeros((size, r, q), dtype=complex)
        dense[where] = rows[sl].transpose(1, 0, 2)
        a = dense.view(float)  # (size, r, 2q)
        if batched:
            for i in range(n):
                a = np.matmul(tables[i], a.reshape(points**i, m + 1, -1))
            a = a.reshape(grid, r, 2 * q)
        else:
            for i in range(n):
                a = a.reshape(m + 1, -1).T @ values[i]
            a = np.moveaxis(a.reshape(r, 2 * q, grid), -1, 0)  # a view, nodes first
        d = a[..., 0] ** 2 - shift[sl]  # S − shift at the nodes, (grid, r)
        for k in range(1, 2 * q):
            d += a[..., k] ** 2
        first[sl] = weights @ d
        d *= d
        second[sl] = weights @ d
    return first.reshape(p, nf), second.reshape(p, nf)


def _sparse_moments(
    coef: np.ndarray,
    basis: OrthonormalBasis,
    shift: np.ndarray,
    grid: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """``E[S − shift]`` and ``E[(S − shift)²]`` on a Smolyak Gauss grid of level 2·order.

    The Smolyak combination of Gauss rules with ``l + 1`` points at level
    ``l`` is exact for polynomials of total degree ``2L + 1`` at level ``L``;
    the grid is built from the same Golub-Welsch rules as the tensor path.
    The surrogate is evaluated at the nodes by one real GEMM per block of
    nodes (real and imaginary parts side by side).
    """
    p, nf, n_terms, q = coef.shape
    nodes, weights = grid if grid is not None else _smolyak_gauss(basis, 2 * basis.order)
    flat = np.ascontiguousarray(coef.transpose(2, 0, 1, 3)).reshape(n_terms, p * nf * q)
    flat = flat.view(float)  # (T, rows·q·2)
    shift = shift.reshape(p * nf)
    first = np.zeros(p * nf)
    second = np.zeros(p * nf)
    per_node = max(n_terms, 2 * p * nf * q)
    for sl in chunk_slices(nodes.shape[1], max(1, _TENSOR_BLOCK // per_node)):
        y = (basis.evaluate(nodes[:, sl]) @ flat).reshape(-1, p * nf, 2 * q)
        d = -shift[None, :] + y[..., 0] ** 2
        for k in range(1, 2 * q):
            d += y[..., k] ** 2
        first += weights[sl] @ d
        d *= d
        second += weights[sl] @ d
    return first.reshape(p, nf), second.reshape(p, nf)


def _smolyak_gauss(basis: OrthonormalBasis, level: int) -> tuple[np.ndarray, np.ndarray]:
    """:func:`smolyak_gauss` from the rules of ``basis`` (its stored recurrence)."""
    n = basis.dimension
    return _smolyak(
        [[basis.gauss_rule(i, k + 1)[:2] for k in range(level + 1)] for i in range(n)], level
    )


def smolyak_gauss(
    distributions: Sequence[chaospy.Distribution], level: int
) -> tuple[np.ndarray, np.ndarray]:
    """Smolyak sparse grid (combination technique) of Gauss rules, level ``level``.

    The grid of ``chaospy.generate_quadrature(level, joint, rule="gaussian",
    sparse=True)`` (the same nodes and weights, in lexicographic order), from
    the 1-D rules of :func:`gauss_rule` with ``k + 1`` points at level ``k``.

    Parameters
    ----------
    distributions : sequence of chaospy.Distribution
        One univariate distribution per variable (independent).
    level : int
        Smolyak level, >= 0 (exact for total degree ``2·level + 1``).

    Returns
    -------
    nodes : ndarray, shape (n, N)
        SI units, repeated nodes merged.
    weights : ndarray, shape (N,)
        Some negative; they sum to 1.
    """
    rules = [[gauss_rule(d, k + 1) for k in range(level + 1)] for d in distributions]
    return _smolyak(rules, level)


def _smolyak(
    rules: list[list[tuple[np.ndarray, np.ndarray]]], level: int
) -> tuple[np.ndarray, np.ndarray]:
    """The combination technique on 1-D rules ``rules[i][k]`` (``k + 1`` points)."""
    n = len(rules)
    all_nodes, all_weights = [], []
    for levels in _compositions(n, max(0, level - n + 1), level):
        total = sum(levels)
        factor = (-1) ** (level - total) * math.comb(n - 1, level - total)
        grids = [rules[i][levels[i]] for i in range(n)]
        mesh = np.meshgrid(*[g[0] for g in grids], indexing="ij")
        weights = np.ones(())
        for g in grids:
            weights = np.multiply.outer(weights, g[1])
        all_nodes.append(np.stack([m.ravel() for m in mesh]).reshape(n, -1))
        all_weights.append(factor * weights.ravel())
    nodes, inverse = np.unique(np.concatenate(all_nodes, axis=1), axis=1, return_inverse=True)
    weights = np.bincount(
        inverse.ravel(), weights=np.concatenate(all_weights), minlength=nodes.shape[1]
    )
    return nodes, weights


def _compositions(n: int, low: int, high: int) -> Iterator[tuple[int, ...]]:
    """Tuples of ``n`` non-negative integers with ``low <= sum <= high``."""
    if n == 0:
        if low <= 0:
            yield ()
        return
    for first in range(high + 1):
        for rest in _compositions(n - 1, low - first, high - first):
            yield (first, *rest)


def pce_variables(
    problem: Problem, basis: OrthonormalBasis, coef: np.ndarray
) -> dict[str, xr.Variable]:
    """Labelled ``pce_coef`` and ``pce_multi_index`` of a result (their
    ``load_case`` and ``parameter`` coordinates come with the result dataset).

    Parameters
    ----------
    problem : Problem
        The solved problem.
    basis : OrthonormalBasis
        Basis of the coefficients, over the problem's parameters.
    coef : ndarray, shape (p, n_freq, n_terms, q)
        Complex coefficients, output unit × Hz^-1/2.
    """
    if tuple(basis.names) != tuple(problem.parameters.names):
        raise ValueError(f"basis over {basis.names}, problem over {problem.parameters.names}")
    return {
        schema.VAR_PCE_COEF: labelled_variable(problem, schema.VAR_PCE_COEF, coef),
        schema.VAR_PCE_MULTI_INDEX: labelled_variable(
            problem, schema.VAR_PCE_MULTI_INDEX, basis.indices.astype(np.int64)
        ),
    }
