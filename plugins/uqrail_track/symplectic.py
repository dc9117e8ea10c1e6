"""Infinite periodic track by the symplectic (wave) method, eqs 3.6-3.14.

State vector at interface ``k`` (between cells ``k-1`` and ``k``): ``y_k = (u_k, p_k)``
with ``u = (w, theta)`` and ``p`` the force/moment that the left part of the chain exerts
on cell ``k`` (i.e. the force applied on cell ``k`` at its left interface). Then
``y_{k+1} = S y_k`` (eq 3.6) and ``S^T J S = J`` (eq 3.8). Eigenvalues pair as ``mu``,
``1/mu``: ``|mu| < 1`` are waves decaying to the right (right-going), ``|mu| > 1`` waves
decaying to the left (left-going). ``P_alpha = N_a X_a^{-1}`` is the dynamic stiffness of
the semi-infinite chain to the right of an interface, ``P_beta = -N_b X_b^{-1}`` that of the
chain to its left (eq 3.14).

The receptance of the infinite track at arbitrary points is the solution of one small
system: every bay holding a point gets its own mesh (a node at each point, see
:mod:`uqrail_track.mesh`) and is condensed onto its two interfaces, its point loads becoming
interface forces plus its response with both interfaces held fixed
(:func:`uqrail_track.cell.bay_condensation`); the uniform stretches of ``m`` plain cells
between such bays are replaced by their exact two-interface dynamic stiffness, built from
the waves with decaying powers ``mu^m`` only (:func:`segment_stiffness`); the two
semi-infinite ends by ``P_beta`` and ``P_alpha``. The interfaces then form a chain, a block
tridiagonal system with 2 x 2 blocks, solved by one block ``L D L^T`` sweep. The same
discrete rail is used for every load, so the receptance matrix is symmetric to round-off.
All work is batched over frequency, the 2 x 2 block algebra elementwise with frequency as
the last axis; the waves come from the closed-form split :func:`wave_basis_from_blocks` (the
eigen-solver route :func:`wave_basis` of ``S`` gives the same waves and is kept as the
reference).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from itertools import accumulate

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import as_frequencies, as_parameters, as_positions
from .cell import InterfaceBlocks, _BayCondenser, support_stiffness_of
from .mesh import DEFAULT_NODE_TOLERANCE, layout_positions, position_dofs, standard_nodes
from .parameters import CELL_PARAMETERS, TrackParameters

__all__ = [
    "SET_BUDGET",
    "WaveBasis",
    "interface_stiffness",
    "receptance",
    "receptance_sets",
    "segment_stiffness",
    "symplectic_unit",
    "transfer_matrix",
    "wave_basis",
    "wave_basis_from_blocks",
]

ComplexArray = NDArray[np.complex128]

#: |log|mu|| below which a wave counts as propagating and its direction is set by power flow.
UNIT_CIRCLE_TOLERANCE = 1e-9


def _mm(A: ComplexArray, B: ComplexArray, out: ComplexArray | None = None) -> ComplexArray:
    """Products of small matrices with inner size 2, frequency last.

    ``A``: shape (..., p, 2, nf), ``B``: shape (..., 2, q, nf); returns (..., p, q, nf),
    written into ``out`` when given. Elementwise over frequency, which beats stacked
    ``matmul`` for such small matrices.
    """
    out = np.multiply(A[..., :, 0, None, :], B[..., None, 0, :, :], out=out)
    out += A[..., :, 1, None, :] * B[..., None, 1, :, :]
    return out


def _inv2(A: ComplexArray) -> ComplexArray:
    """Inverses of 2 x 2 matrices, shape (..., 2, 2, nf), by the adjugate."""
    a, b, c, d = A[..., 0, 0, :], A[..., 0, 1, :], A[..., 1, 0, :], A[..., 1, 1, :]
    det = a * d - b * c
    out = np.empty(A.shape, dtype=np.promote_types(A.dtype, np.float64))
    # with the entries in the order (a, b, c, d), the adjugate is (d, -b, -c, a)
    shape = (*A.shape[:-3], 4, A.shape[-1])
    entries, adjugate = A.reshape(shape), out.reshape(shape)
    adjugate[..., ::3, :] = entries[..., ::-3, :]
    np.negative(entries[..., 1:3, :], out=adjugate[..., 1:3, :])
    out /= det[..., None, None, :]
    return out


def _freq_last(A: ComplexArray) -> ComplexArray:
    """Move the leading frequency axis of a stack of matrices to the end, contiguous."""
    return np.ascontiguousarray(np.moveaxis(A, 0, -1))


def _freq_first(A: ComplexArray) -> ComplexArray:
    """Move the trailing frequency axis to the front, as a contiguous array."""
    return np.ascontiguousarray(np.moveaxis(A, -1, 0))


def symplectic_unit(n0: int = 2) -> NDArray[np.float64]:
    """Return ``J = [[0, I], [-I, 0]]`` of eq 3.8, shape (2 n0, 2 n0)."""
    eye = np.eye(n0)
    zero = np.zeros((n0, n0))
    return np.block([[zero, eye], [-eye, zero]])


def transfer_matrix(blocks: InterfaceBlocks) -> ComplexArray:
    """Transfer matrix ``S`` of one cell (eq 3.6), batched over frequency.

    Parameters
    ----------
    blocks : InterfaceBlocks
        Condensed cell blocks (physical or nondimensional; ``S`` comes in the same units).

    Returns
    -------
    ndarray, shape (nf, 4, 4), complex
        ``(u_b, p_b) = S (u_a, p_a)``.
    """
    G_aa, G_ab, G_ba, G_bb = blocks.G_aa, blocks.G_ab, blocks.G_ba, blocks.G_bb
    n0 = G_aa.shape[-1]
    eye = np.broadcast_to(np.eye(n0), G_ab.shape)
    rhs = np.concatenate((G_aa, eye), axis=-1)
    sol = np.linalg.solve(G_ab, rhs)  # [G_ab^-1 G_aa, G_ab^-1]
    S_aa = -sol[..., :n0]
    S_ab = sol[..., n0:]
    S_ba = -G_ba - G_bb @ S_aa
    S_bb = -G_bb @ S_ab
    top = np.concatenate((S_aa, S_ab), axis=-1)
    bottom = np.concatenate((S_ba, S_bb), axis=-1)
    return np.concatenate((top, bottom), axis=-2)


@dataclass(frozen=True)
class WaveBasis:
    """Wave split of the cell transfer matrix (eqs 3.9-3.10).

    Attributes
    ----------
    mu_right : ndarray, shape (nf, n0)
        Propagation constants of the right-going waves, ``|mu| <= 1``.
    X_right, N_right : ndarray, shape (nf, n0, n0)
        Displacement and force parts of their eigenvectors (columns), ``X_a``, ``N_a``.
    mu_left : ndarray, shape (nf, n0)
        Propagation constants of the left-going waves, ``|mu| >= 1``.
    X_left, N_left : ndarray, shape (nf, n0, n0)
        ``X_b``, ``N_b``.
    """

    mu_right: ComplexArray
    X_right: ComplexArray
    N_right: ComplexArray
    mu_left: ComplexArray
    X_left: ComplexArray
    N_left: ComplexArray


def wave_basis(S: ComplexArray, *, unit_tolerance: float = UNIT_CIRCLE_TOLERANCE) -> WaveBasis:
    """Split the eigenvectors of ``S`` into right- and left-going waves.

    Rule: an eigenpair with ``|log|mu|| > unit_tolerance`` is right-going when ``|mu| < 1``.
    One closer to the unit circle (an undamped pass band) is right-going when it carries
    power to the right, ``Im(u^H p) > 0`` (time factor ``exp(i omega t)``, ``omega > 0``).
    The ``n0`` eigenpairs with the smallest key (``log|mu|``, or ``-+unit_tolerance/2`` for
    the propagating ones) are taken as right-going, so the split is always ``n0 / n0``.

    Parameters
    ----------
    S : ndarray, shape (nf, 2 n0, 2 n0)
        Transfer matrices.
    unit_tolerance : float
        Tolerance on ``|log|mu||``.

    Returns
    -------
    WaveBasis
    """
    n0 = S.shape[-1] // 2
    mu, V = np.linalg.eig(S)
    log_mod = np.log(np.abs(mu))
    flux = np.imag(np.sum(np.conj(V[..., :n0, :]) * V[..., n0:, :], axis=-2))
    key = np.where(np.abs(log_mod) > unit_tolerance, log_mod, -0.5 * unit_tolerance * np.sign(flux))
    order = np.argsort(key, axis=-1, kind="stable")
    right, left = order[..., :n0], order[..., n0:]
    mu_r = np.take_along_axis(mu, right, axis=-1)
    mu_l = np.take_along_axis(mu, left, axis=-1)
    V_r = np.take_along_axis(V, right[..., None, :], axis=-1)
    V_l = np.take_along_axis(V, left[..., None, :], axis=-1)
    return WaveBasis(
        mu_r, V_r[..., :n0, :], V_r[..., n0:, :], mu_l, V_l[..., :n0, :], V_l[..., n0:, :]
    )


def _sqrt_major(c: ComplexArray, d2: ComplexArray) -> ComplexArray:
    """Return ``c + s`` with ``s = ±sqrt(d2)`` chosen so that no cancellation occurs."""
    s = np.sqrt(d2)
    np.negative(s, out=s, where=np.real(np.conj(c) * s) < 0.0)
    s += c
    return s


def wave_basis_from_blocks(
    blocks: InterfaceBlocks, *, unit_tolerance: float = UNIT_CIRCLE_TOLERANCE
) -> WaveBasis:
    """Closed-form wave split for two interface DOFs (``n0 = 2``), batched.

    Same waves as :func:`wave_basis` applied to :func:`transfer_matrix`, without an
    iterative eigensolver. A wave ``u_{k+1} = mu u_k`` solves
    ``Q(mu) u = (G_ba / mu + G_aa + G_bb + mu G_ab) u = 0``; ``mu² det Q(mu)`` is a
    palindromic quartic ``c4 mu^4 + c3 mu^3 + c2 mu² + c3 mu + c4``, so with
    ``z = mu + 1/mu`` it is the quadratic ``c4 z² + c3 z + c2 - 2 c4 = 0``. Each root ``z``
    gives the pair ``mu``, ``1/mu`` (cancellation-free formulas). ``X`` is the null vector
    of ``Q(mu)`` and ``N = (G_aa + mu G_ab) X`` is the force on the cell at its left
    interface. Direction: the member of each pair with ``|mu| < 1`` goes right, unless
    ``|log|mu|| <= unit_tolerance`` (an undamped pass band), where the member that carries
    power to the right (``Im(X^H N) > 0``) does.

    Parameters
    ----------
    blocks : InterfaceBlocks
        Condensed cell blocks with 2 x 2 blocks (nondimensional ones recommended).
    unit_tolerance : float
        Tolerance on ``|log|mu||``.

    Returns
    -------
    WaveBasis
    """
    if blocks.G_aa.shape[-1] != 2:
        raise ValueError("wave_basis_from_blocks needs two DOFs per interface")
    G_aa, G_ab, G_ba, G_bb = (
        _freq_last(B) for B in (blocks.G_aa, blocks.G_ab, blocks.G_ba, blocks.G_bb)
    )
    mu_r, X_r, N_r, mu_l, X_l, N_l = _wave_split(G_aa, G_ab, G_ba, G_bb, unit_tolerance)
    return WaveBasis(
        _freq_first(mu_r),
        _freq_first(X_r),
        _freq_first(N_r),
        _freq_first(mu_l),
        _freq_first(X_l),
        _freq_first(N_l),
    )


def _wave_split(
    G_aa: ComplexArray,
    G_ab: ComplexArray,
    G_ba: ComplexArray,
    G_bb: ComplexArray,
    unit_tolerance: float = UNIT_CIRCLE_TOLERANCE,
) -> tuple[ComplexArray, ...]:
    """:func:`wave_basis_from_blocks` on blocks of shape (2, 2, nf), frequency last.

    Returns ``mu_right`` (2, nf), ``X_right``, ``N_right`` (2 DOFs, 2 waves, nf), then the
    same for the left-going waves.
    """
    A0, A1, A2 = G_ba, G_aa + G_bb, G_ab
    a, b, c = A0[0, 0], A1[0, 0], A2[0, 0]
    d, e, g = A0[1, 1], A1[1, 1], A2[1, 1]
    p, q, r = A0[0, 1], A1[0, 1], A2[0, 1]
    s, t, v = A0[1, 0], A1[1, 0], A2[1, 0]
    # det = (a + b mu + c mu²)(d + e mu + g mu²) - (p + q mu + r mu²)(s + t mu + v mu²)
    c4 = 0.5 * ((c * g - r * v) + (a * d - p * s))
    c3 = 0.5 * ((b * g + c * e - q * v - r * t) + (a * e + b * d - p * t - q * s))
    c2 = a * g + b * e + c * d - p * v - q * t - r * s
    c0 = c2 - 2.0 * c4
    major = _sqrt_major(c3, c3 * c3 - 4.0 * c4 * c0)
    major *= -0.5
    z = np.empty((2, c4.size), dtype=major.dtype)
    np.divide(major, c4, out=z[0])
    np.divide(c0, major, out=z[1])
    # both members of each pair at once, waves (small_1, small_2, big_1, big_2)
    mu = np.empty((4, z.shape[-1]), dtype=z.dtype)
    big = mu[2:]
    np.multiply(0.5, _sqrt_major(z, z * z - 4.0), out=big)
    small = np.divide(1.0, big, out=mu[:2])

    # X is the null vector of Q(mu) = A0 / mu + A1 + mu A2 from its larger row
    Q = np.multiply(A0[:, :, None], 1.0 / mu)  # (2, 2, 4, nf)
    Q += A1[:, :, None]
    Q += A2[:, :, None] * mu
    size = np.abs(Q)
    size *= size
    first = size[0, 1] + size[0, 0] >= size[1, 1] + size[1, 0]
    X = np.where(first, Q[0, ::-1], Q[1, ::-1])  # (2 DOFs, 4 waves, nf)
    np.negative(X[1], out=X[1])
    # N = (G_aa + mu G_ab) X: the force on the cell at its left interface
    Gm = np.multiply(G_ab[:, :, None], mu)  # (2, 2, 4, nf)
    Gm += G_aa[:, :, None]
    N = Gm[:, 0] * X[0]  # (2 DOFs, 4 waves, nf)
    N += Gm[:, 1] * X[1]
    Xs, Xg, Ns, Ng = X[:, :2], X[:, 2:], N[:, :2], N[:, 2:]
    near = np.abs(np.log(np.abs(small))) <= unit_tolerance
    if not near.any():  # no wave on the unit circle: nothing to swap
        return small, Xs, Ns, big, Xg, Ng
    XN = np.conj(X) * N
    flux = np.imag(XN[0] + XN[1])
    swap = near & (flux[2:] > flux[:2])
    return (
        np.where(swap, big, small),
        np.where(swap, Xg, Xs),
        np.where(swap, Ng, Ns),
        np.where(swap, small, big),
        np.where(swap, Xs, Xg),
        np.where(swap, Ns, Ng),
    )


@dataclass(frozen=True)
class _ChainWaves:
    """The waves of a :class:`WaveBasis` in the form the chain needs, frequency last.

    ``mu_a``, ``mu_b``: shape (2, nf), right-going ``mu`` and left-going ``1/mu`` (both of
    modulus <= 1); ``P_alpha``, ``P_beta`` (eq 3.14) and the products the stretches of
    plain cells need (see :meth:`segments`): shape (2, 2, nf).
    """

    mu_a: ComplexArray
    mu_b: ComplexArray
    P_alpha: ComplexArray
    P_beta: ComplexArray
    C: ComplexArray
    PX_a: ComplexArray
    PX_b: ComplexArray
    X_a_inv: ComplexArray

    @classmethod
    def of(cls, waves: WaveBasis) -> _ChainWaves:
        """From a :class:`WaveBasis` (frequency first)."""
        if waves.X_right.shape[-1] != 2:
            raise ValueError("the chain needs two DOFs per interface")
        return cls.from_split(
            *(
                _freq_last(a)
                for a in (
                    waves.mu_right,
                    waves.X_right,
                    waves.N_right,
                    waves.mu_left,
                    waves.X_left,
                    waves.N_left,
                )
            )
        )

    @classmethod
    def of_bay(cls, G: ComplexArray, support: ComplexArray | None = None) -> _ChainWaves:
        """The waves of the chain of condensed bays ``G`` (shape (4, 4, nf)), with
        ``support`` added at the bay's first interface DOF (a sleeper's own support)."""
        if support is not None:
            G = G.copy()
            G[0, 0] += support
        return cls.from_split(*_wave_split(G[:2, :2], G[:2, 2:], G[2:, :2], G[2:, 2:]))

    @classmethod
    def from_split(
        cls,
        mu_right: ComplexArray,
        X_a: ComplexArray,
        N_a: ComplexArray,
        mu_left: ComplexArray,
        X_b: ComplexArray,
        N_b: ComplexArray,
    ) -> _ChainWaves:
        """From the frequency-last output of :func:`_wave_split`."""
        # both wave families at once: X = (X_a, X_b), N = (N_a, N_b)
        X = np.array((X_a, X_b))
        X_inv = _inv2(X)
        NX = _mm(np.array((N_a, N_b)), X_inv)
        P_alpha = NX[0]
        P_beta = -NX[1]
        P = P_alpha + P_beta
        PX = _mm(P, X)
        C = _mm(X_inv[0], X_b)
        return cls(mu_right, 1.0 / mu_left, P_alpha, P_beta, C, PX[0], PX[1], X_inv[0])

    def segments(self, n_cells: ArrayLike) -> ComplexArray:
        """Two-interface stiffnesses of stretches of plain cells, shape (ns, 4, 4, nf).

        Exact closed form of :func:`segment_stiffness` by 2 x 2 blocks. The waves give
        ``u_0 = X_a a + X_b L_b b``, ``u_m = X_a L_a a + X_b b`` with
        ``L_a = diag(mu_a^m)``, ``L_b = diag(mu_b^m)``; with ``P = P_alpha + P_beta``,
        ``C = X_a^{-1} X_b`` and ``W = (C - L_a C L_b)^{-1}`` the blocks on ``(u_0, u_m)``
        are

        ``P_alpha + P X_b L_b W L_a X_a^{-1}``, ``-P X_b L_b W X_a^{-1}``,
        ``-P X_b W L_a X_a^{-1}``, ``P_beta + P X_a L_a C L_b W X_a^{-1}``,

        where only decaying powers appear and the diagonal ``L`` act elementwise.
        """
        m = np.asarray(n_cells, dtype=np.int64)[:, None, None]
        la, lb = self.mu_a**m, self.mu_b**m  # (ns, 2, nf)
        # diag(l) A is l[:, :, None] * A (rows scaled), A diag(l) is A * l[:, None] (columns)
        LCL = la[:, :, None] * self.C * lb[:, None]
        W = _inv2(self.C - LCL)
        LW = lb[:, :, None] * W
        Xi = self.X_a_inv
        out = np.empty((m.shape[0], 4, 4, self.mu_a.shape[-1]), dtype=complex)
        _mm(self.PX_b, _mm(LW * la[:, None], Xi), out=out[:, :2, :2])
        out[:, :2, :2] += self.P_alpha
        minus_PX_b = -self.PX_b
        _mm(minus_PX_b, _mm(LW, Xi), out=out[:, :2, 2:])
        _mm(minus_PX_b, _mm(W * la[:, None], Xi), out=out[:, 2:, :2])
        _mm(self.PX_a, _mm(_mm(LCL, W), Xi), out=out[:, 2:, 2:])
        out[:, 2:, 2:] += self.P_beta
        return out


def interface_stiffness(waves: WaveBasis) -> tuple[ComplexArray, ComplexArray]:
    """Dynamic stiffnesses of the two semi-infinite chains at an interface (eq 3.14).

    Parameters
    ----------
    waves : WaveBasis
        Wave split (two DOFs per interface).

    Returns
    -------
    P_alpha, P_beta : ndarray, shape (nf, 2, 2)
        ``P_alpha = N_a X_a^{-1}``: the chain to the right of the interface, so that it
        exerts ``-P_alpha u`` on what lies to its left. ``P_beta = -N_b X_b^{-1}``: the chain
        to the left, exerting ``-P_beta u`` on what lies to its right.
    """
    chain = _ChainWaves.of(waves)
    return _freq_first(chain.P_alpha), _freq_first(chain.P_beta)


def segment_stiffness(waves: WaveBasis, n_cells: int) -> ComplexArray:
    """Dynamic stiffness of a stretch of ``n_cells`` plain cells on its two end interfaces.

    Inside the stretch ``y_k = Phi_a mu_a^k a + Phi_b (1/mu_b)^(m-k) b``, so only decaying
    powers appear and the result is well conditioned for any length. It is evaluated in
    closed form by 2 x 2 blocks (two DOFs per interface).

    Parameters
    ----------
    waves : WaveBasis
        Wave split of the plain cell.
    n_cells : int
        Number of cells ``m >= 1``.

    Returns
    -------
    ndarray, shape (nf, 4, 4)
        Maps ``(u_0, u_m)`` to the forces applied on the stretch at its two ends.
    """
    if n_cells < 1:
        raise ValueError(f"n_cells must be >= 1, got {n_cells}")
    seg = _ChainWaves.of(waves).segments([n_cells])[0]
    return _freq_first(seg)


def receptance(
    frequency_hz: ArrayLike,
    positions_m: ArrayLike,
    params: TrackParameters | None = None,
    *,
    node_tolerance: float = DEFAULT_NODE_TOLERANCE,
) -> ComplexArray:
    """Rail receptance of the infinite periodic track at arbitrary points.

    Parameters
    ----------
    frequency_hz : array_like, shape (nf,)
        Frequencies, Hz (>= 0; a scalar gives ``nf = 1``).
    positions_m : array_like, shape (n,)
        Points along the rail, m; ``x = 0`` is on a sleeper, any real values, in any order,
        repeats allowed.
    params : TrackParameters, optional
        Track parameters; Table 1 when omitted.
    node_tolerance : float
        Fraction of ``L`` under which a point shares the element of a nearby sleeper or
        point instead of getting its own node (see :mod:`uqrail_track.mesh`).

    Returns
    -------
    ndarray, shape (nf, n, n), complex
        ``alpha[f, i, j]``: vertical rail displacement (m, upward positive) at
        ``positions_m[i]`` due to a unit harmonic vertical force (N, upward positive) at
        ``positions_m[j]``, time factor ``exp(i 2 pi f t)``, in m/N. A point receptance is
        positive real at low frequency and has ``Im <= 0`` (the track absorbs power).

    Notes
    -----
    Each bay holding points is condensed onto its two interfaces
    (:func:`~uqrail_track.cell.bay_condensation`), which also gives the point loads as
    interface forces ``F`` and the response with both interfaces held fixed ``R``. The
    interfaces form a chain (bays, stretches of plain cells, the semi-infinite ends), whose
    stiffness ``S`` is block tridiagonal with 2 x 2 blocks; with its block factorisation
    ``S = L D L^T``, the receptance is ``R + F^T S^{-1} F = R + sum_j Ft_j^T D_j^{-1} Ft_j``,
    ``Ft = L^{-1} F``, one sweep along the chain. The frequencies are handled in batches,
    elementwise (frequency last) for the 2 x 2 blocks; the only Python loops run over the
    (few) bays that hold points and the interfaces of the chain.
    """
    p = as_parameters(params)
    f = as_frequencies(frequency_hz)
    x = as_positions(positions_m)
    omega = 2.0 * np.pi * f
    alpha = _Chain(x, p, node_tolerance).receptance(omega, _BayCondenser(omega, p), 1)[0]
    return np.multiply(alpha, p.L**3 / p.EI, out=np.empty(alpha.shape, dtype=complex))


_NON_NEGATIVE = frozenset({"c_p", "c_b", "c_f"})
#: (set, frequency) entries of one batch of :func:`receptance_sets`.
SET_BUDGET = 2**12


def receptance_sets(
    frequency_hz: ArrayLike,
    positions_m: ArrayLike,
    params: TrackParameters | None = None,
    values: Mapping[str, ArrayLike] | None = None,
    *,
    node_tolerance: float = DEFAULT_NODE_TOLERANCE,
    budget: int = SET_BUDGET,
) -> ComplexArray:
    """Rail receptance of the infinite periodic track at many parameter sets at once.

    The sets go, with the frequencies, along the one batch axis of :func:`receptance`
    (``budget`` entries at a time), so the condensation of the bays, the wave split and the
    sweep along the chain are each done once per batch, not once per set. The
    nondimensional rail depends on ``omega² m_r L⁴ / EI`` only: while ``m_r / EI`` is that
    of ``params`` in every set, the bays are condensed once for all sets and only the
    support (pads, sleepers, ballast, subgrade) differs; otherwise each set's rail is that
    of ``params`` at a scaled frequency.

    Parameters
    ----------
    frequency_hz : array_like, shape (nf,)
        Frequencies, Hz (>= 0).
    positions_m : array_like, shape (n,)
        Points along the rail, m, as for :func:`receptance`.
    params : TrackParameters, optional
        The geometry (``L``, ``elements_per_bay``) and the values not in ``values``;
        Table 1 when omitted.
    values : mapping of str to array_like, optional
        Some of :data:`~uqrail_track.parameters.CELL_PARAMETERS`, each a 1-D array of one
        length ``n_sets``, SI.
    node_tolerance : float
        As in :func:`receptance`.
    budget : int
        Most (set, frequency) entries per batch (memory grows with it).

    Returns
    -------
    ndarray, shape (n_sets, nf, n, n), complex
        ``alpha[s, f, i, j]`` of set ``s``, m/N, as :func:`receptance` gives it.

    Raises
    ------
    ValueError
        For an unknown name, arrays of different lengths or not 1-D, a value that is not
        finite, a non-positive mass, stiffness or rigidity, or a negative damping.
    """
    p = as_parameters(params)
    f = as_frequencies(frequency_hz)
    x = as_positions(positions_m)
    sets = _parameter_sets(p, values)
    n_sets = sets["EI"].size
    omega = 2.0 * np.pi * f
    chain = _Chain(x, p, node_tolerance)
    # the rail of set s at omega behaves as the rail of p at omega * sqrt(ratio[s])
    ratio = (sets["m_r"] / sets["EI"]) / (p.m_r / p.EI)
    scale = p.L**3 / sets["EI"]  # nondimensional receptance to m/N, per set
    support = support_stiffness_of(omega, {k: v[:, None] for k, v in sets.items()})
    support *= scale[:, None]
    shared = bool(np.all(ratio == 1.0))
    rail = _BayCondenser(omega, p, support=np.zeros(f.size)) if shared else None
    out = np.empty((n_sets, f.size, x.size, x.size), dtype=complex)
    step = max(1, int(budget) // max(1, f.size))
    for start in range(0, n_sets, step):
        sl = slice(start, min(n_sets, start + step))
        count = sl.stop - sl.start
        if rail is not None:
            condenser = _TiledCondenser(rail, support[sl].ravel(), count)
            w = np.tile(omega, count)
        else:
            stretch = 1.0 / np.sqrt(ratio[sl])
            w = (omega[None, :] / stretch[:, None]).ravel()
            condenser = _BayCondenser(
                w, p, support=support[sl].ravel(), stretch=np.repeat(stretch, f.size)
            )
        out[sl] = chain.receptance(w, condenser, count) * scale[sl, None, None, None]
    return out


def _parameter_sets(
    p: TrackParameters, values: Mapping[str, ArrayLike] | None
) -> dict[str, NDArray[np.float64]]:
    """Every cell parameter as a checked 1-D array of one length (``params`` where not given)."""
    given = {}
    for name, value in (values or {}).items():
        if name not in CELL_PARAMETERS:
            raise ValueError(
                f"{name!r} is not a cell parameter that can vary between sets; "
                f"those are {', '.join(CELL_PARAMETERS)}"
            )
        arr = np.asarray(value, dtype=float)
        if arr.ndim != 1 or arr.size == 0:
            raise ValueError(f"{name}: give a non-empty 1-D array of values, got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name}: values must be finite")
        if name in _NON_NEGATIVE and np.any(arr < 0.0):
            raise ValueError(f"{name}: a damping must be >= 0, got {float(arr.min())!r}")
        if name not in _NON_NEGATIVE and np.any(arr <= 0.0):
            raise ValueError(f"{name}: values must be > 0, got {float(arr.min())!r}")
        given[name] = arr
    sizes = {a.size for a in given.values()}
    if len(sizes) > 1:
        raise ValueError(f"the parameter arrays differ in length: {sorted(sizes)}")
    n = sizes.pop() if sizes else 1
    return {
        k: given[k] if k in given else np.full(n, float(getattr(p, k))) for k in CELL_PARAMETERS
    }


class _TiledCondenser:
    """The bays condensed once at ``nf`` frequencies, repeated for ``count`` sets that share
    the rail and differ in their support (``support``, shape (count * nf,), set-major)."""

    def __init__(self, rail: _BayCondenser, support: ComplexArray, count: int) -> None:
        self.rail = rail
        self.support = support
        self.count = count

    def many(
        self, bays: list[tuple[NDArray[np.float64], NDArray[np.float64]]]
    ) -> list[tuple[ComplexArray, NDArray[np.float64], NDArray[np.float64]]]:
        """``G, F, R`` of each bay as :meth:`_BayCondenser.many` gives them, for all sets."""
        out = []
        for G, F, R in self.rail.many(bays):
            G = np.tile(G, self.count)
            G[0, 0] += self.support
            out.append((G, np.tile(F, self.count), np.tile(R, self.count)))
        return out


class _Chain:
    """The chain of :func:`receptance` for one set of points: the bays that hold them, the
    loads on their rail DOFs and the pieces between consecutive interfaces."""

    def __init__(self, x: NDArray[np.float64], p: TrackParameters, node_tolerance: float) -> None:
        self.n_points = x.size
        lay = layout_positions(x, p.L, p.elements_per_bay, node_tolerance)
        standard = standard_nodes(p.elements_per_bay)
        # the points numbered along the chain: point order[c] is column c, and the points of
        # bay b are the columns bounds[b]:bounds[b + 1]
        order = np.argsort(lay.bay_of_position, kind="stable")
        bounds = [0, *accumulate(np.bincount(lay.bay_of_position).tolist())]
        # the loads E of each bay on its rail DOFs; one batch of condensations: the standard
        # bay first (it also gives the waves), then the bays that hold points inside them
        todo: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = [
            (standard, np.zeros((2 * standard.size, 0)))
        ]
        loads_on_rail = []
        source: list[int] = []  # which condensation gives each bay's piece (0: the standard)
        for b, nodes in enumerate(lay.nodes):
            E = np.zeros((2 * nodes.size, bounds[b + 1] - bounds[b]))
            for col, i in enumerate(order[bounds[b] : bounds[b + 1]]):
                dofs, wt = position_dofs(lay, int(i))
                E[dofs, col] += wt
            loads_on_rail.append(E)
            if np.array_equal(nodes, standard) and not np.any(E[2:-2]):
                # a standard bay loaded on its interfaces only: nothing new to condense
                source.append(0)
            else:
                source.append(len(todo))
                todo.append((nodes, E))
        # the chain of pieces between consecutive interfaces: the bays, and between bays that
        # are not neighbours a stretch of plain cells; bay_of_piece is -1 for a stretch
        bay_of_piece: list[int] = []
        stretches: list[int] = []
        bay_list = lay.bays.tolist()
        for b, k in enumerate(bay_list):
            if b and k > bay_list[b - 1] + 1:
                bay_of_piece.append(-1)
                stretches.append(k - bay_list[b - 1] - 1)
            bay_of_piece.append(b)
        self.order, self.bounds, self.todo = order, bounds, todo
        self.loads_on_rail, self.source = loads_on_rail, source
        self.bay_of_piece, self.stretches = bay_of_piece, stretches
        # reach[j]: the points of the bays up to piece j, the only ones that load interface j
        self.reach = list(accumulate((bounds[b + 1] if b >= 0 else 0 for b in bay_of_piece), max))

    def receptance(
        self, omega: NDArray[np.float64], condenser: _BayCondenser | _TiledCondenser, count: int
    ) -> ComplexArray:
        """Nondimensional receptance, shape (count, nf, n, n), of the ``count * nf`` entries
        of ``omega`` (set-major), from the bays that ``condenser`` condenses."""
        nf = omega.size
        x_size, order, bounds = self.n_points, self.order, self.bounds
        condensed = condenser.many(self.todo)
        G = condensed[0][0]
        chain = _ChainWaves.of_bay(G)

        # bay_pieces[b]: the condensed stiffness of bay b; loads[b]: the forces on its
        # interfaces equivalent to its point loads, shape (4, n_l, nf) or (4, n_l, 1)
        alpha = np.zeros((x_size, x_size, nf), dtype=complex)
        bay_pieces: list[ComplexArray] = []
        loads: list[NDArray[np.float64]] = []
        for b, (k, E) in enumerate(zip(self.source, self.loads_on_rail, strict=True)):
            piece, F_b, R_b = condensed[k]
            bay_pieces.append(piece)
            if k:
                loads.append(F_b)
                alpha[bounds[b] : bounds[b + 1], bounds[b] : bounds[b + 1]] += R_b
            else:
                loads.append(E[[0, 1, -2, -1], :, None])
        bay_of_piece, reach = self.bay_of_piece, self.reach
        plain = iter(chain.segments(self.stretches) if self.stretches else ())
        pieces = [bay_pieces[b] if b >= 0 else next(plain) for b in bay_of_piece]

        # block LDL^T sweep along the chain, P_beta at its left end and P_alpha at its right:
        # with Z = D^-1 [H_ab, Ft], the next pivot is H_bb - H_ba Z_1 (+ the next piece), the
        # next Ft is F - H_ba Z_2, and alpha gains Ft^T D^-1 Ft = Ft^T Z_2. Only the columns
        # of the points reached so far are nonzero in Ft: rhs = [H_ab, Ft] holds just those.
        last = len(pieces)
        D = chain.P_beta + pieces[0][:2, :2]
        rhs = np.empty((2, 2 + reach[0], nf), dtype=complex)
        rhs[:, 2:] = loads[0][:2]
        for j in range(last):
            H = pieces[j]
            n = reach[j]
            rhs[:, :2] = H[:2, 2:]
            Z = _mm(_inv2(D), rhs)
            S = _mm(H[2:, :2], Z)
            alpha[:n, :n] += _mm(rhs[:, 2:].swapaxes(0, 1), Z[:, 2:])
            D = H[2:, 2:] - S[:, :2]
            D += chain.P_alpha if j + 1 == last else pieces[j + 1][:2, :2]
            n_next = reach[j + 1] if j + 1 < last else n
            rhs = np.empty((2, 2 + n_next, nf), dtype=complex)
            b = bay_of_piece[j]
            own = 2 + bounds[b] if b >= 0 else 2 + n  # the columns of the points of piece j
            np.negative(S[:, 2:own], out=rhs[:, 2:own])
            if b >= 0:
                np.subtract(loads[b][2:], S[:, own:], out=rhs[:, own : 2 + n])
            if n_next > n:
                rhs[:, 2 + n :] = loads[bay_of_piece[j + 1]][:2]
        Ft = rhs[:, 2:]
        alpha += _mm(Ft.swapaxes(0, 1), _mm(_inv2(D), Ft))
        # back to the order of the points given, (set, frequency) first
        rank = np.empty_like(order)
        rank[order] = np.arange(order.size)
        alpha = alpha[rank[:, None], rank[None, :]]
        return alpha.reshape(x_size, x_size, count, nf // count).transpose(2, 3, 0, 1)
