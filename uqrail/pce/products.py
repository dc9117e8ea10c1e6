"""Exact products of basis terms: the surrogate PSD on the doubled basis.

A surrogate ``y_d(α) = Σ_j c_jd ψ_j(α)`` of a pseudo response under load
cases ``d`` gives the PSD ``S(α) = Σ_d |y_d(α)|²``, a polynomial of degree
``2m`` per variable (tensor basis of order ``m``) or in total (total-degree
basis). It lies in the span of the :func:`doubled_basis` ``φ_k`` (order
``2m``, same truncation, same recurrences), with coefficients

    s_k = E[S φ_k] = Σ_{j,l} G_jl E[ψ_j ψ_l φ_k],    G_jl = Re Σ_d c_jd conj(c_ld).

For independent variables the triple products factorise,
``E[ψ_j ψ_l φ_k] = Π_i e_i(j_i, l_i, k_i)`` with ``e_i(a, b, c) = E[p_a p_b p_c]``
of variable ``i``, zero unless ``|a − b| <= c <= a + b``. So ``s`` is a sparse
matrix (:func:`triple_products`) applied to the pairs ``j <= l`` of terms
(:func:`psd_coefficients`), at a cost that grows with the number of pairs
and of their products (:func:`product_count`), not with the ``(2m + 1)^n``
nodes of a tensor Gauss grid. Then ``E[S] = s_0`` and ``Var S = Σ_{k≠0} s_k²``
(:func:`psd_moments`), a sum of squares with no cancellation.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from uqrail.pce.basis import OrthonormalBasis
from uqrail.pce.indices import multi_indices

if TYPE_CHECKING:
    import scipy.sparse as sp

__all__ = [
    "doubled_basis",
    "multi_index_positions",
    "product_count",
    "psd_coefficients",
    "psd_moments",
    "triple_products",
]

#: Pair products held at once by :func:`psd_coefficients` (16 MiB: 14 variables,
#: total order 2, 2000 rows: 0.50 s against 0.84 s with all rows at once).
_BLOCK = 1 << 21


def doubled_basis(basis: OrthonormalBasis) -> OrthonormalBasis:
    """The basis of order ``2·order`` and the same truncation, same recurrences.

    Parameters
    ----------
    basis : OrthonormalBasis
        A basis whose stored recurrence reaches degree ``2·order`` (that of
        :meth:`~uqrail.pce.OrthonormalBasis.from_parameters` by default).

    Returns
    -------
    OrthonormalBasis
        Terms in the order of :func:`~uqrail.pce.multi_indices` (row 0 the constant).
    """
    return basis.with_order(2 * basis.order)


def product_count(basis: OrthonormalBasis) -> int:
    """Number of triple products ``E[ψ_j ψ_l φ_k]`` that :func:`triple_products` forms.

    ``Σ_{j <= l} Π_i (2 min(j_i, l_i) + 1)`` over the pairs of terms, counted
    without forming them: for a full tensor or total-degree set of
    multi-indices by a recursion over the variables whose state is the pair
    of degrees used so far (``(order + 1)²`` states), otherwise pair by pair.

    Parameters
    ----------
    basis : OrthonormalBasis
        The basis of the surrogate.

    Returns
    -------
    int
        The count (the stored entries of the sparse matrix).
    """
    m, n = basis.order, basis.dimension
    full = basis.n_terms == multi_indices(n, m, basis.truncation).shape[0]  # type: ignore[arg-type]
    if not full:
        idx = basis.indices
        first, second = np.triu_indices(basis.n_terms)
        return int(np.prod(2 * np.minimum(idx[first], idx[second]) + 1, axis=1).sum())
    a = np.arange(m + 1)
    c = 2 * np.minimum.outer(a, a) + 1  # (m + 1, m + 1): c(a, b)
    total = basis.truncation == "total"

    def ordered(weight: np.ndarray) -> int:
        # Σ over ordered pairs (j, l) of Π_i weight[j_i, l_i], by the degrees used
        state = np.zeros((m + 1, m + 1), dtype=object)
        state[0, 0] = 1
        for _ in range(n):
            new = np.zeros_like(state)
            for u in range(m + 1):
                for v in range(m + 1):
                    if state[u, v] == 0:
                        continue
                    for x in range(m + 1):
                        for y in range(m + 1):
                            if weight[x, y] == 0:
                                continue
                            du, dv = (u + x, v + y) if total else (max(u, x), max(v, y))
                            if du <= m and dv <= m:
                                new[du, dv] += state[u, v] * int(weight[x, y])
            state = new
        return int(state.sum())

    # the pairs j <= l: half the ordered pairs plus half the diagonal ones
    return (ordered(c) + ordered(np.diag(np.diag(c)))) // 2


def triple_products(
    basis: OrthonormalBasis, doubled: OrthonormalBasis | None = None
) -> tuple[sp.csr_matrix, np.ndarray, np.ndarray]:
    """``(2 − δ_jl) E[ψ_j ψ_l φ_k]`` for the pairs ``j <= l`` of terms: sparse ``(K, P)``.

    Parameters
    ----------
    basis : OrthonormalBasis
        The basis ``ψ_j`` (tensor or total-degree, any term order).
    doubled : OrthonormalBasis, optional
        The basis ``φ_k``; :func:`doubled_basis` by default. It must hold
        every ``k`` with ``|j_i − l_i| <= k_i <= j_i + l_i``.

    Returns
    -------
    products : scipy.sparse.csr_matrix, shape (doubled.n_terms, P)
        Dimensionless.
    first, second : ndarray of int, shape (P,)
        The pairs ``(j, l)``, ``j <= l`` (``numpy.triu_indices`` order).

    Notes
    -----
    Each pair's ``k`` are formed variable by variable (each entry repeated
    for the values of ``k_i``); the univariate ``E[p_a p_b p_c]`` by the
    Gauss rule of ``2D + 1`` points (``D`` the largest degree), exact to
    degree ``4D + 1``.
    """
    import scipy.sparse as sp

    if doubled is None:
        doubled = doubled_basis(basis)
    n, t = basis.dimension, basis.n_terms
    first, second = np.triu_indices(t)
    degree = int(basis.indices.max(initial=0))
    tables = []
    for i in range(n):
        nodes, w, _ = basis.gauss_rule(i, 2 * degree + 1)
        v = basis.univariate(i, nodes, 2 * degree)  # (2·degree + 1, points)
        tables.append(np.einsum("ap,bp,cp,p->abc", v[: degree + 1], v[: degree + 1], v, w))
    # each product's k as mixed-radix integer keys, built variable by variable
    # from the degrees of its pair's terms in that variable (a few 1-D arrays
    # repeated per variable, not the n columns of k: 30 variables at order 2,
    # 1.5e5 products: a tenth of the time of the rows and a row-wise unique)
    degrees = np.ascontiguousarray(basis.indices.T)  # (n, t)
    left, right = first, second  # the pair's terms, per product
    owner = np.arange(first.size)
    value = np.where(first == second, 1.0, 2.0)
    radix = max(2 * degree, int(doubled.indices.max(initial=0))) + 1
    chunks = _key_chunks(n, radix)
    keys = [np.zeros(first.size, dtype=np.int64) for _ in chunks]
    for i in range(n):
        a, b = degrees[i][left], degrees[i][right]
        c = 2 * np.minimum(a, b) + 1
        if np.any(c > 1):
            start = np.cumsum(c) - c
            parent = np.repeat(np.arange(owner.size), c)
            local = np.arange(parent.size) - start[parent]
            owner, value, left, right = owner[parent], value[parent], left[parent], right[parent]
            a, b = a[parent], b[parent]
            keys = [key[parent] for key in keys]
        else:
            local = 0
        k_i = np.abs(a - b) + local
        chunk, place = divmod(i, chunks[0])
        keys[chunk] += k_i * radix**place
        value = value * tables[i][a, b, k_i]
    where = _positions(_keys(doubled.indices, radix, chunks), keys)
    products = sp.csr_matrix((value, (where, owner)), shape=(doubled.n_terms, first.size))
    return products, first, second


def _key_chunks(n: int, radix: int) -> list[int]:
    """Variables per int64 key (all but the last chunk full), for digits below ``radix``."""
    per = max(1, int(62 // np.log2(max(radix, 2))))
    while radix**per >= 2**62:  # guard the float logarithm
        per -= 1
    return [per] * (n // per) + ([n % per] if n % per else [])


def _keys(indices: np.ndarray, radix: int, chunks: list[int]) -> list[np.ndarray]:
    """Mixed-radix int64 keys of the rows of ``indices`` (digits below ``radix``), per chunk."""
    out, at = [], 0
    for size in chunks:
        powers = radix ** np.arange(size, dtype=np.int64)
        out.append(indices[:, at : at + size].astype(np.int64) @ powers)
        at += size
    return out


def multi_index_positions(table: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """The row of the multi-index ``table`` equal to each of ``rows``.

    By mixed-radix integer keys of the rows, ranked together: the cost is that of the
    two sets, not of a lookup table over every multi-index of the degree
    (``(order + 1)^n`` entries: 4^30 for 30 variables at degree 3).

    Parameters
    ----------
    table : ndarray of int, shape (T, n)
        Distinct multi-indices.
    rows : ndarray of int, shape (R, n)
        Multi-indices, each in ``table``.

    Returns
    -------
    ndarray of int, shape (R,)

    Raises
    ------
    ValueError
        When a row is not in the table.
    """
    radix = int(max(table.max(initial=0), rows.max(initial=0))) + 1
    chunks = _key_chunks(table.shape[1], radix)
    return _positions(_keys(table, radix, chunks), _keys(rows, radix, chunks))


def _positions(table: list[np.ndarray], rows: list[np.ndarray]) -> np.ndarray:
    """The row of the table whose keys equal those of each of ``rows`` (every one is in it)."""
    size = table[0].size
    inverse = np.zeros(size + rows[0].size, dtype=np.int64)
    unique = np.zeros(1)
    for t, r in zip(table, rows, strict=True):
        # dense ranks of this chunk combined with those so far, ranked again
        # (each below size + N: the product cannot overflow)
        rank_of, rank = np.unique(np.concatenate([t, r]), return_inverse=True)
        both = inverse * rank_of.size + rank.ravel()
        unique, inverse = np.unique(both, return_inverse=True)
        inverse = inverse.ravel()
    if unique.size != size:
        raise ValueError("a multi-index is not in the table (outside the doubled basis)")
    where = np.empty(unique.size, dtype=np.int64)
    where[inverse[:size]] = np.arange(size)
    return where[inverse[size:]]


def psd_coefficients(
    coef: np.ndarray,
    basis: OrthonormalBasis,
    products: tuple[sp.csr_matrix, np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Coefficients ``s_k`` of the surrogate PSD on the doubled basis.

    Parameters
    ----------
    coef : ndarray, shape (r, n_terms, q)
        Complex coefficients of ``r`` pseudo responses under ``q`` load
        cases on ``basis``.
    basis : OrthonormalBasis
        Their basis.
    products : tuple, optional
        :func:`triple_products` of ``basis`` (formed here by default).

    Returns
    -------
    ndarray, shape (r, K)
        ``s_k = Σ_{j<=l} (2 − δ_jl) G_jl E[ψ_j ψ_l φ_k]``, on the terms of
        :func:`doubled_basis` (or of the ``doubled`` the products were formed
        on), PSD units.
    """
    matrix, first, _ = triple_products(basis) if products is None else products
    r_total, t, q = coef.shape
    if first.size != t * (t + 1) // 2:
        raise ValueError("the products were formed on another basis")
    a = np.concatenate([coef.real, coef.imag], axis=2).transpose(1, 2, 0)  # (t, 2q, r)
    out = np.empty((r_total, matrix.shape[0]))
    gram = np.empty(first.size * min(r_total, max(1, _BLOCK // first.size)))
    for start in range(0, r_total, max(1, _BLOCK // first.size)):
        block = np.ascontiguousarray(a[:, :, start : start + max(1, _BLOCK // first.size)])
        r = block.shape[2]
        g = gram[: first.size * r].reshape(first.size, r)
        # the pairs (j, l >= j) lie in numpy.triu_indices order: row j's in one run,
        # G_jl = Σ_x a_jx a_lx by broadcasting, without gathering the terms
        at = 0
        for j in range(t):
            run = g[at : at + t - j]
            np.multiply(block[j:, 0], block[j, 0], out=run)
            for x in range(1, 2 * q):
                run += block[j:, x] * block[j, x]
            at += t - j
        out[start : start + r] = (matrix @ g).T
    return out


def psd_moments(
    coef: np.ndarray,
    basis: OrthonormalBasis,
    products: tuple[sp.csr_matrix, np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Exact mean and variance of the surrogate PSD from its :func:`psd_coefficients`.

    Parameters
    ----------
    coef : ndarray, shape (r, n_terms, q)
        Complex coefficients on ``basis``.
    basis : OrthonormalBasis
        Their basis.
    products : tuple, optional
        :func:`triple_products` of ``basis`` on :func:`doubled_basis` (row 0
        the constant term).

    Returns
    -------
    mean : ndarray, shape (r,)
        ``s_0 = Σ_j Σ_d |c_jd|²``, PSD units.
    variance : ndarray, shape (r,)
        ``Σ_{k≠0} s_k²``, PSD units squared.
    """
    s = psd_coefficients(coef, basis, products)
    return s[:, 0], np.einsum("rk,rk->r", s[:, 1:], s[:, 1:])
