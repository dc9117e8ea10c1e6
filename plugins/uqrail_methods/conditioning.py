"""Scaled condition numbers of an affine system over its parameters' range.

Used by ``galerkin-pce`` to warn where the system (and so every Galerkin
block) is near-singular: at the nominal point at every frequency, and at
both ends of each variable's range.

numpy has ``linalg.cond``, but it takes an SVD per matrix, which would cost
as much as the whole solve; the 1-norm estimate here needs ``D`` and ``D⁻¹``
only, and for a rank-one derivative (a spring, a damper, a mass) ``D⁻¹`` at
an end is a Sherman–Morrison update of the nominal one, which is screened by
a bound from vectors before any matrix is formed.
"""

from __future__ import annotations

import numpy as np

from uqrail_methods.affine import AffineSolver

__all__ = [
    "coarse_rank_one_condition_bounds",
    "rank_one_condition_bounds",
    "scaled_condition",
    "worst_scaled_condition",
]

#: Relative margin added to the rank-one bounds, which can be tight to round-off.
ROUND_OFF_MARGIN = 1e-10

#: Frequency stride of the exact check at the ends of a variable whose
#: derivative is not of rank one (each end costs a batched inverse there).
DENSE_STRIDE = 4


def modulus(a: np.ndarray) -> np.ndarray:
    """``|Re a| + |Im a|`` elementwise, real: a norm on ℂ that is submultiplicative
    (``m(ab) ≤ m(a) m(b)``) and within √2 of ``|a|``."""
    a = np.ascontiguousarray(a, dtype=complex)
    parts = np.abs(a.view(float))  # re, im side by side along the last axis
    return parts[..., 0::2] + parts[..., 1::2]


def _scaled_column_sums(mod: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """``s_j Σ_i s_i m_ij`` of moduli ``(..., n, n)`` and scales ``(..., n)``."""
    return np.einsum("...i,...ij->...j", scale, mod) * scale


def _jacobi_scale(diagonal: np.ndarray) -> np.ndarray:
    """``|D_jj|^-1/2`` (guarded against a zero diagonal)."""
    return 1.0 / np.sqrt(np.maximum(np.abs(diagonal), 1e-300))


def scaled_condition(d: np.ndarray, inverse: np.ndarray | None = None) -> np.ndarray:
    """1-norm condition numbers of ``(..., n, n)`` matrices after Jacobi scaling,
    within a factor 2 (the modulus taken as ``|Re| + |Im|``).

    ``A = S D S`` with ``S = diag(|D_jj|^-1/2)`` has ``A⁻¹ = S⁻¹ D⁻¹ S⁻¹``, so
    both norms come from ``D`` and ``D⁻¹`` with the scaling applied to their
    moduli; a known ``inverse`` is used as it is, otherwise one batched
    inverse is taken. A singular matrix gives ``inf``.
    """
    if inverse is None:
        try:
            inverse = np.linalg.inv(d)
        except np.linalg.LinAlgError:
            return _one_by_one(d)
    scale = _jacobi_scale(np.diagonal(d, axis1=-2, axis2=-1))
    forward = _scaled_column_sums(modulus(d), scale).max(axis=-1)
    backward = _scaled_column_sums(modulus(inverse), 1.0 / scale).max(axis=-1)
    return forward * backward


def _one_by_one(d: np.ndarray) -> np.ndarray:
    """:func:`scaled_condition` with ``inf`` for the singular matrices only: a batch
    with a singular matrix makes numpy's batched inverse fail as a whole, so the
    singular ones are found first by one batched LU (``slogdet``, whose sign is 0
    for an exactly singular matrix) and the others inverted together."""
    sign, _ = np.linalg.slogdet(d)
    regular = sign != 0
    out = np.full(d.shape[:-2], np.inf)
    if regular.any():
        try:
            out[regular] = scaled_condition(d[regular], np.linalg.inv(d[regular]))
        except np.linalg.LinAlgError:  # the same factorisation: not expected
            pass
    return out


def updated_inverse(
    inverse: np.ndarray, u: np.ndarray, v: np.ndarray, shifts: np.ndarray
) -> np.ndarray:
    """``(D + s Σ_r u_r v_r)⁻¹`` for each shift ``s`` from ``D⁻¹ (..., n, n)`` by one
    Sherman–Morrison step per rank-one term (``u (..., n, R)``, ``v (..., R, n)``),
    ``(len(shifts), ..., n, n)``; a step whose denominator vanishes leaves
    ``inf``/``nan``, which :func:`scaled_condition` passes on."""
    s = np.asarray(shifts, dtype=float).reshape(-1, *([1] * inverse.ndim))
    inverse = np.broadcast_to(inverse, (s.shape[0], *inverse.shape))
    for r in range(u.shape[-1]):
        x = inverse @ u[..., :, r : r + 1]  # (k, ..., n, 1)
        y = v[..., r : r + 1, :] @ inverse  # (k, ..., 1, n)
        den = 1.0 + s * (v[..., r : r + 1, :] @ x)  # (k, ..., 1, 1)
        inverse = inverse - (s / den) * (x @ y)
    return inverse


def _shared_terms(
    d0: np.ndarray,
    inverse: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    derivative_diagonals: np.ndarray,
    inverse_u: np.ndarray | None,
) -> tuple[np.ndarray, ...]:
    """What both rank-one bounds are built from: the Jacobi scaling ``(nf, n)``,
    the scaled column sums of the moduli of ``D0`` and ``D0⁻¹`` ``(nf, n)``,
    ``z = vᵀ x`` (``x = D0⁻¹ u``), ``‖S0 u‖₁`` and ``‖S0⁻¹ x‖₁`` ``(nf, k)``, and
    the nominal and derivative diagonals DOF-first, ``(n, nf, 1)`` and ``(n, nf, k)``."""
    diagonal = np.diagonal(d0, axis1=-2, axis2=-1)
    scale = _jacobi_scale(diagonal)
    forward0 = _scaled_column_sums(modulus(d0), scale)
    backward0 = _scaled_column_sums(modulus(inverse), 1.0 / scale)
    x = inverse @ u if inverse_u is None else inverse_u  # (nf, n, k)
    z = np.einsum("fkn,fnk->fk", v, x)
    a = np.einsum("fn,fnk->fk", scale, modulus(u))
    p = np.einsum("fn,fnk->fk", 1.0 / scale, modulus(x))
    diagonal_t = _dof_first(diagonal[:, None, :])
    derivative_t = _dof_first(derivative_diagonals)
    return scale, forward0, backward0, z, a, p, diagonal_t, derivative_t


def _spread(diagonal_t: np.ndarray, derivative_t: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``max λ² / min λ²`` over the DOFs, ``λ_j² = |D0_jj| / |D0_jj + s ∂D_jj|``,
    ``(nf, k)`` from the DOF-first ``(n, nf, 1)`` and ``(n, nf, k)`` diagonals."""
    lam2 = np.abs(diagonal_t) / np.abs(diagonal_t + s * derivative_t)
    return lam2.max(axis=0) / lam2.min(axis=0)


def coarse_rank_one_condition_bounds(
    d0: np.ndarray,
    inverse: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    derivative_diagonals: np.ndarray,
    shifts: np.ndarray,
    inverse_u: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Upper bounds of :func:`rank_one_condition_bounds` from norms of vectors
    alone, and the nominal value: the screening's first stage.

    ``S0`` is the nominal Jacobi scaling, ``m`` the modulus, ``F_j`` and
    ``B_j`` the scaled column sums of ``D0`` and ``D0⁻¹`` (``F0``, ``B0`` their
    maxima over the DOFs), ``x = D0⁻¹ u``, ``y = vᵀ D0⁻¹`` and
    ``c = max_j s_j m(v_j)``. Column ``j`` of ``S0 u vᵀ S0`` sums to
    ``‖S0 u‖₁ s_j m(v_j) ≤ ‖S0 u‖₁ c``, and column ``j`` of ``S0⁻¹ x y S0⁻¹``
    to ``‖S0⁻¹ x‖₁ m(y_j) / s_j``, where
    ``m(y_j) / s_j ≤ Σ_i s_i m(v_i) · m(D0⁻¹_ij) / (s_i s_j) ≤ c B_j``. So
    the tighter bound's forward norm is at most ``F0 + |s| ‖S0 u‖₁ c`` and,
    column by column, its backward one at most
    ``max_j B_j (1 + m(s/δ) ‖S0⁻¹ x‖₁ c) = B0 (1 + m(s/δ) ‖S0⁻¹ x‖₁ c)``: no
    ``y`` is formed and no maximum over the DOFs is taken per shift. Twice the
    round-off margin of the tighter bound keeps each of these at or above it
    in floating point too (the two round differently). Parameters and
    returns as :func:`rank_one_condition_bounds`.
    """
    shifts = np.asarray(shifts, dtype=float)
    scale, forward0, backward0, z, a, p, diagonal_t, derivative_t = _shared_terms(
        d0, inverse, u, v, derivative_diagonals, inverse_u
    )
    forward0, backward0 = forward0.max(axis=-1)[:, None], backward0.max(axis=-1)[:, None]
    c = (scale[:, None, :] * modulus(v)).max(axis=-1)  # max_j s_j m(v_j)
    bounds = np.empty((d0.shape[0], *shifts.shape))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for e in range(shifts.shape[1]):
            s = shifts[:, e]  # (k,)
            forward = forward0 + (np.abs(s) * a) * c
            backward = backward0 * (1.0 + (modulus(s / (1.0 + s * z)) * p) * c)
            spread = _spread(diagonal_t, derivative_t, s)
            bounds[..., e] = (1.0 + 2.0 * ROUND_OFF_MARGIN) * spread * forward * backward
    return bounds, (forward0 * backward0)[:, 0]


def rank_one_condition_bounds(
    d0: np.ndarray,
    inverse: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    derivative_diagonals: np.ndarray,
    shifts: np.ndarray,
    inverse_u: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Upper bounds of :func:`scaled_condition` of ``D0 + s_e u_k v_kᵀ`` per
    frequency, rank-one term ``k`` and shift ``s_e``, from vectors only, and
    the nominal value itself.

    With ``x = D0⁻¹ u``, ``y = vᵀ D0⁻¹`` and ``δ = 1 + s vᵀ x``,
    ``(D0 + s u vᵀ)⁻¹ = D0⁻¹ − (s/δ) x y``. The modulus ``m`` being a
    submultiplicative norm on ℂ, each column sum of either matrix, scaled by
    the nominal Jacobi scaling ``S0``, is at most the nominal one plus ``|s|``
    (or ``m(s/δ)``, ``δ`` being complex) times that of the outer product, which
    factorises. The
    shifted system's own scaling is ``S0 Λ`` (``λ_j² = |D0_jj| / |D_jj|``),
    which changes the product of the two norms by at most
    ``max λ² / min λ²``. A bound is ``inf``/``nan`` where ``δ`` or a shifted
    diagonal entry vanishes.

    Parameters
    ----------
    d0, inverse : ndarray, shape (n_freq, n, n)
        ``D0`` and ``D0⁻¹``.
    u : ndarray, shape (n_freq, n, k)
    v : ndarray, shape (n_freq, k, n)
        Term ``k`` of the derivatives is ``u[..., k] v[..., k, :]``.
    derivative_diagonals : ndarray, shape (n_freq, k, n)
        The diagonal of each term's whole derivative (``∂D`` itself).
    shifts : ndarray, shape (k, e)
        ``s`` of each term.
    inverse_u : ndarray, shape (n_freq, n, k), optional
        ``D0⁻¹ u``, when already formed.

    Returns
    -------
    bounds : ndarray, shape (n_freq, k, e)
    nominal : ndarray, shape (n_freq,)
        :func:`scaled_condition` of ``D0``.
    """
    shifts = np.asarray(shifts, dtype=float)
    scale, forward0, backward0, z, a, p, diagonal_t, derivative_t = _shared_terms(
        d0, inverse, u, v, derivative_diagonals, inverse_u
    )
    # the outer products' scaled column sums a_k b_kj and p_k q_kj; the DOF
    # axis goes first, so that the maxima over it are elementwise (numpy
    # reduces a short last axis slowly)
    b = _dof_first(scale[:, None, :] * modulus(v))  # (n, nf, k)
    q = _dof_first(modulus(v @ inverse) / scale[:, None, :])  # y = vᵀ D0⁻¹
    forward0_t, backward0_t = _dof_first(forward0[:, None, :]), _dof_first(backward0[:, None, :])
    bounds = np.empty((d0.shape[0], *shifts.shape))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for e in range(shifts.shape[1]):
            s = shifts[:, e]  # (k,)
            forward = (forward0_t + (np.abs(s) * a) * b).max(axis=0)  # (nf, k)
            # the modulus of the complex s/δ (|Re| + |Im|, up to √2 above |s/δ|)
            ratio = modulus(s / (1.0 + s * z))
            backward = (backward0_t + (ratio * p) * q).max(axis=0)
            spread = _spread(diagonal_t, derivative_t, s)
            # a margin for round-off, as the bound can be tight
            bounds[..., e] = (1.0 + ROUND_OFF_MARGIN) * spread * forward * backward
    return bounds, forward0.max(axis=-1) * backward0.max(axis=-1)


def worst_scaled_condition(
    solver: AffineSolver, ends: np.ndarray, limit: float
) -> tuple[float, float | None]:
    """The largest scaled condition number found, and the frequency it is at.

    It is taken over the nominal system at every frequency and, for each
    variable ``i``, the systems with ``α_i`` at ``ᾱ_i + ends[i, 0]`` and
    ``ᾱ_i + ends[i, 1]`` (the others nominal):

    - a rank-one derivative on the low-rank path is checked at every
      frequency, by :func:`coarse_rank_one_condition_bounds` first, by
      :func:`rank_one_condition_bounds` only if one of those exceeds
      ``limit``, and exactly only where that bound exceeds it too (up to the
      rank truncation of :func:`~uqrail_methods.affine.low_rank_factors`,
      neither bound is below the exact value, so nothing above ``limit`` is
      missed);
    - any other derivative exactly at every :data:`DENSE_STRIDE`-th frequency.

    Values found to be below ``limit`` by the bound alone are not reported,
    so a result at or below ``limit`` means "nothing above ``limit``".
    Once the nominal system is above ``limit`` the ends are not checked.

    Parameters
    ----------
    solver : AffineSolver
        The affine system.
    ends : ndarray, shape (n_par, 2)
        Shifts of the ends of each variable's range from its nominal value.
    limit : float
        The condition number above which a value counts.

    Returns
    -------
    worst : float
        ``inf`` where a system is singular.
    frequency_index : int or None
        Index of the frequency of ``worst``, ``None`` if nothing exceeds ``limit``.
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        try:
            inverse = solver.inverse0
            if inverse is None:
                inverse = np.linalg.inv(solver.d0)
        except np.linalg.LinAlgError:
            inverse = None
        rank_one = [
            (i, d)
            for i, d in solver.dd
            if inverse is not None and solver.low_rank and solver.rank_of[i] == 1
        ]
        if rank_one:
            columns = [int(np.flatnonzero(solver.group == i)[0]) for i, _ in rank_one]
            terms = (
                solver.d0,
                inverse,
                solver.u[:, :, columns],
                solver.v[:, columns, :],
                np.stack([np.diagonal(d, axis1=-2, axis2=-1) for _, d in rank_one], axis=1),
                ends[[i for i, _ in rank_one]],
                None if solver.inverse_u is None else solver.inverse_u[:, :, columns],
            )
            # the coarse bounds first; the tighter ones only where they do not screen
            bounds, nominal = coarse_rank_one_condition_bounds(*terms)
            if not (bounds <= limit).all():  # a nan counts
                bounds, nominal = rank_one_condition_bounds(*terms)
        else:
            nominal = scaled_condition(solver.d0, inverse)
        worst, where = _worst(nominal, np.arange(solver.n_freq))
        if not worst <= limit or inverse is None:
            return worst, (where if not worst <= limit else None)
        if rank_one:
            flagged = ~(bounds <= limit)  # a nan counts
            for t, e in zip(*np.nonzero(flagged.any(axis=0)), strict=True):
                i, d = rank_one[t]
                frequencies = np.flatnonzero(flagged[:, t, e])
                exact = _exact(solver, d, inverse, i, ends[i, e : e + 1], frequencies)
                worst, where = max((worst, where), _worst(exact[0], frequencies))
        sub = np.arange(0, solver.n_freq, DENSE_STRIDE)
        screened = {i for i, _ in rank_one}
        for i, d in solver.dd:
            if i in screened:
                continue
            exact = _exact(solver, d, inverse, i, ends[i], sub)
            for row in exact:
                worst, where = max((worst, where), _worst(row, sub))
    return worst, (where if not worst <= limit else None)


def _exact(
    solver: AffineSolver,
    d: np.ndarray,
    inverse: np.ndarray,
    i: int,
    shifts: np.ndarray,
    frequencies: np.ndarray,
) -> np.ndarray:
    """Exact scaled condition numbers ``(len(shifts), len(frequencies))`` with
    variable ``i`` shifted (Sherman–Morrison updates on the low-rank path)."""
    shifts = np.asarray(shifts, dtype=float)
    systems = solver.d0[frequencies] + shifts[:, None, None, None] * d[frequencies]
    known = None
    if solver.low_rank:
        columns = solver.group == i
        u = solver.u[frequencies][:, :, columns]
        v = solver.v[frequencies][:, columns, :]
        known = updated_inverse(inverse[frequencies], u, v, shifts)
    return scaled_condition(systems, known)


def _dof_first(a: np.ndarray) -> np.ndarray:
    """``(nf, k, n)`` as a contiguous ``(n, nf, k)``."""
    return np.ascontiguousarray(np.moveaxis(a, -1, 0))


def _worst(values: np.ndarray, frequencies: np.ndarray) -> tuple[float, int]:
    """The largest value (``inf`` for a ``nan``) and its frequency index."""
    values = np.where(np.isnan(values), np.inf, values)
    k = int(np.argmax(values))
    return float(values[k]), int(frequencies[k])
