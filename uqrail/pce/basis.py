"""The orthonormal polynomial basis of independent uncertain parameters.

``ψ_j(α) = Π_i p^(i)_{j_i}(α_i)`` with ``p^(i)_n`` the orthonormal
polynomials of parameter ``i``'s distribution, evaluated by their
three-term recurrence (:mod:`uqrail.pce.recurrence`) in the parameter's own
SI units, which stays accurate where chaospy's monomial form of the same
polynomials (``chaospy.generate_expansion``) loses all digits at high order
for a narrow distribution far from zero.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from uqrail.errors import ValidationError
from uqrail.parameters import ParameterSpace
from uqrail.pce.indices import Truncation, multi_indices, truncation_of
from uqrail.pce.recurrence import (
    jacobi_matrix,
    once_per_distribution,
    recurrence_coefficients,
    valid_recurrence,
)
from uqrail.pce.smolyak import smolyak_grid

if TYPE_CHECKING:
    import scipy.sparse as sp

__all__ = ["OrthonormalBasis"]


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
        Truncation rule of :func:`~uqrail.pce.multi_indices`.
    indices : ndarray of int, shape (n_terms, n)
        Multi-index of each term; row 0 is the constant.
    alpha, beta : ndarray, shape (n, n_rec)
        Three-term recurrence coefficients ``a_k`` (SI units of the
        parameter) and ``β_k`` (its square; ``β_0 = 1``) of each variable's
        monic orthogonal polynomials, ``n_rec >= order + 2``.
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
            Truncation rule of :func:`~uqrail.pce.multi_indices`.
        points : int, optional
            The largest Gauss rule the basis must give (:meth:`gauss_rule`);
            ``2·order + 1`` by default, which the exact surrogate moments
            need (and univariate degrees up to ``2·order``). At least
            ``order + 1``: each recurrence coefficient beyond costs a call of
            chaospy.

        Returns
        -------
        OrthonormalBasis
            Terms in the order of :func:`~uqrail.pce.multi_indices`.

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
            [p.distribution for p in parameters], lambda d: recurrence_coefficients(size, d)
        )
        alpha, beta = [], []
        for p, coefficients in zip(parameters, recurrences, strict=True):
            a, b = np.asarray(coefficients[0], float), np.asarray(coefficients[1], float)
            if not valid_recurrence(a, b):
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

    @classmethod
    def from_multi_indices(
        cls, parameters: ParameterSpace, indices: np.ndarray, points: int | None = None
    ) -> OrthonormalBasis:
        """The basis whose terms are ``indices``, in their order (a stored surrogate's).

        The order and truncation are read off the set (:func:`~uqrail.pce.truncation_of`);
        the recurrence coefficients are those of :meth:`from_parameters`.

        Parameters
        ----------
        parameters : ParameterSpace
            Uncertain parameters (independent), one per column of ``indices``.
        indices : ndarray of int, shape (n_terms, n)
            A complete tensor or total-degree set of multi-indices, any row order.
        points : int, optional
            As in :meth:`from_parameters`.

        Returns
        -------
        OrthonormalBasis

        Raises
        ------
        ValidationError
            When ``indices`` is not such a set over ``parameters``.
        """
        indices = np.asarray(indices)
        if indices.ndim != 2 or indices.shape[1] != len(parameters):
            raise ValidationError(
                f"multi-indices of shape {indices.shape} for {len(parameters)} parameters"
            )
        order, truncation = truncation_of(indices)
        basis = cls.from_parameters(parameters, order, truncation, points)
        return cls(
            names=basis.names,
            order=order,
            truncation=truncation,
            indices=indices.astype(np.int64),
            alpha=basis.alpha,
            beta=basis.beta,
        )

    def with_order(self, order: int) -> OrthonormalBasis:
        """The basis of another order and the same truncation and recurrences.

        Parameters
        ----------
        order : int
            The new order; its univariate degrees must lie within the stored
            recurrence (``order + 1 <= n_rec``).

        Returns
        -------
        OrthonormalBasis
            Terms in the order of :func:`~uqrail.pce.multi_indices`.

        Raises
        ------
        ValidationError
            When the stored recurrence is too short.
        """
        if order + 1 > self.alpha.shape[1]:
            raise ValidationError(f"order {order} exceeds the stored recurrence")
        return OrthonormalBasis(
            names=self.names,
            order=order,
            truncation=self.truncation,
            indices=multi_indices(self.dimension, order, self.truncation),  # type: ignore[arg-type]
            alpha=self.alpha,
            beta=self.beta,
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
            # only the terms of degree > 0 in variable i: its p_0 is exactly 1, and on many
            # variables most terms have degree 0 in each (30 variables at total degree 3:
            # a tenth of them have degree > 0 in a given one)
            rows = np.flatnonzero(self.indices[:, i])
            if rows.size == 0:
                continue
            values = self.univariate(i, samples[i])  # (order + 1, N)
            out[:, rows] *= values[self.indices[rows, i]].T
        return out

    def jacobi_matrix(self, i: int, size: int | None = None) -> np.ndarray:
        """Jacobi matrix ``J_jk = E[p_j α p_k]`` of variable ``i``, ``size × size``.

        Multiplication by the parameter (SI units) in the orthonormal basis
        of degree < ``size``.

        Parameters
        ----------
        i : int
            Variable number.
        size : int, optional
            ``order + 1`` by default.

        Returns
        -------
        ndarray, shape (size, size)
        """
        size = self.order + 1 if size is None else size
        if size > self.alpha.shape[1]:
            raise ValidationError(f"Jacobi matrix of size {size} exceeds the stored recurrence")
        return jacobi_matrix(self.alpha[i], self.beta[i], size)

    def gauss_rule(self, i: int, points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Gauss rule of variable ``i`` by the Golub-Welsch algorithm.

        Parameters
        ----------
        i : int
            Variable number.
        points : int
            Number of nodes, at most the stored recurrence's length.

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

    def smolyak_rule(self, level: int) -> tuple[np.ndarray, np.ndarray]:
        """The Smolyak grid of Gauss rules of level ``level`` from the stored recurrences.

        :func:`~uqrail.pce.smolyak_gauss` of the parameters' distributions,
        with the rules of :meth:`gauss_rule`.

        Parameters
        ----------
        level : int
            Smolyak level, at most the stored recurrence's length − 1 (exact
            for total degree ``2·level + 1``).

        Returns
        -------
        nodes : ndarray, shape (n, N)
            SI units.
        weights : ndarray, shape (N,)
        """
        rules = [
            [self.gauss_rule(i, k + 1)[:2] for k in range(level + 1)] for i in range(self.dimension)
        ]
        return smolyak_grid(rules, level)

    def multiplication_matrix(self, i: int, shift: float) -> sp.csr_matrix:
        """``M_jk = E[ψ_j (α_i − shift) ψ_k]`` in the truncated basis.

        Nonzero only where the multi-indices ``j`` and ``k`` differ in
        component ``i`` alone, by at most one (the tridiagonal ``J_i``).

        Parameters
        ----------
        i : int
            Variable number.
        shift : float
            Subtracted from the parameter, its SI units.

        Returns
        -------
        scipy.sparse.csr_matrix, shape (n_terms, n_terms)
            In the SI units of parameter ``i``.
        """
        import scipy.sparse as sp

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
