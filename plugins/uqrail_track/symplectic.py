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

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import as_frequencies, as_parameters, as_positions
from .cell import InterfaceBlocks, _BayCondenser
from .mesh import DEFAULT_NODE_TOLERANCE, layout_positions, position_dofs, standard_nodes
from .parameters import TrackParameters

__all__ = [
    "WaveBasis",
    "interface_stiffness",
    "receptance",
    "segment_stiffness",
    "symplectic_unit",
    "transfer_matrix",
    "wave_basis",
    "wave_basis_from_blocks",
]

ComplexArray = NDArray[np.complex128]

#: |log|mu|| below which a wave counts as propagating and its direction is set by power flow.
UNIT_CIRCLE_TOLERANCE = 1e-9


def _mm(A: ComplexArray, B: ComplexArray) -> ComplexArray:
    """Products of small matrices with inner size 2, frequency last.

    ``A``: shape (..., p, 2, nf), ``B``: shape (..., 2, q, nf); returns (..., p, q, nf).
    Elementwise over frequency, which beats stacked ``matmul`` for such small matrices.
    """
    return (
        A[..., :, 0, None, :] * B[..., None, 0, :, :]
        + A[..., :, 1, None, :] * B[..., None, 1, :, :]
    )


def _inv2(A: ComplexArray) -> ComplexArray:
    """Inverses of 2 x 2 matrices, shape (..., 2, 2, nf), by the adjugate."""
    a, b, c, d = A[..., 0, 0, :], A[..., 0, 1, :], A[..., 1, 0, :], A[..., 1, 1, :]
    det = a * d - b * c
    out = np.empty(A.shape, dtype=np.result_type(A, 1.0))
    out[..., 0, 0, :] = d
    out[..., 0, 1, :] = -b
    out[..., 1, 0, :] = -c
    out[..., 1, 1, :] = a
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
    s = np.where(np.real(np.conj(c) * s) >= 0.0, s, -s)
    return c + s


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
    major = -0.5 * _sqrt_major(c3, c3 * c3 - 4.0 * c4 * (c2 - 2.0 * c4))
    z = np.stack((major / c4, (c2 - 2.0 * c4) / major))  # (2, nf)
    big = 0.5 * _sqrt_major(z, z * z - 4.0)
    small = 1.0 / big

    # both members of each pair at once, waves (small_1, small_2, big_1, big_2): X is the
    # null vector of Q(mu) = A0 / mu + A1 + mu A2 from its larger row
    mu = np.concatenate((small, big))  # (4, nf)
    inv = 1.0 / mu
    Q = A0[:, :, None] * inv + A1[:, :, None] + A2[:, :, None] * mu  # (2, 2, 4, nf)
    first = (
        np.abs(Q[0, 1]) ** 2 + np.abs(Q[0, 0]) ** 2 >= np.abs(Q[1, 1]) ** 2 + np.abs(Q[1, 0]) ** 2
    )
    X = np.stack((np.where(first, Q[0, 1], Q[1, 1]), -np.where(first, Q[0, 0], Q[1, 0])))
    # N = (G_aa + mu G_ab) X: the force on the cell at its left interface
    Gm = G_aa[:, :, None] + G_ab[:, :, None] * mu  # (2, 2, 4, nf)
    N = Gm[:, 0] * X[0] + Gm[:, 1] * X[1]  # (2 DOFs, 4 waves, nf)
    flux = np.imag(np.conj(X[0]) * N[0] + np.conj(X[1]) * N[1])
    swap = (np.abs(np.log(np.abs(small))) <= unit_tolerance) & (flux[2:] > flux[:2])
    Xs, Xg, Ns, Ng = X[:, :2], X[:, 2:], N[:, :2], N[:, 2:]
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
        X_a_inv, X_b_inv = _inv2(X_a), _inv2(X_b)
        P_alpha = _mm(N_a, X_a_inv)
        P_beta = -_mm(N_b, X_b_inv)
        mu_a, mu_b = mu_right, 1.0 / mu_left
        P = P_alpha + P_beta
        return cls(
            mu_a, mu_b, P_alpha, P_beta, _mm(X_a_inv, X_b), _mm(P, X_a), _mm(P, X_b), X_a_inv
        )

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
        inner = np.stack(
            (
                lb[:, :, None] * W * la[:, None],
                -lb[:, :, None] * W,
                -W * la[:, None],
                _mm(LCL, W),
            ),
            axis=1,
        )  # (ns, 4, 2, 2, nf)
        left = np.stack((self.PX_b, self.PX_b, self.PX_b, self.PX_a))
        blocks = _mm(left, _mm(inner, self.X_a_inv))
        ns = m.shape[0]
        out = np.empty((ns, 4, 4, self.mu_a.shape[-1]), dtype=complex)
        out[:, :2, :2] = self.P_alpha + blocks[:, 0]
        out[:, :2, 2:] = blocks[:, 1]
        out[:, 2:, :2] = blocks[:, 2]
        out[:, 2:, 2:] = self.P_beta + blocks[:, 3]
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
    lay = layout_positions(x, p.L, p.elements_per_bay, node_tolerance)

    condenser = _BayCondenser(omega, p)
    standard = standard_nodes(p.elements_per_bay)
    G = condenser(standard)[0]
    chain = _ChainWaves.from_split(*_wave_split(G[:2, :2], G[:2, 2:], G[2:, :2], G[2:, 2:]))

    bays = lay.bays
    interfaces = np.unique(np.concatenate((bays, bays + 1)))
    index = {int(k): j for j, k in enumerate(interfaces)}
    # pieces[j]: stiffness between interfaces j and j + 1, shape (4, 4, nf)
    pieces: list[ComplexArray | None] = [None] * (interfaces.size - 1)
    loads = np.zeros((interfaces.size, 2, x.size, f.size))
    alpha = np.zeros((x.size, x.size, f.size), dtype=complex)
    for b, k in enumerate(bays):
        mine = np.flatnonzero(lay.bay_of_position == b)
        nodes = lay.nodes[b]
        E = np.zeros((2 * nodes.size, mine.size))
        for col, i in enumerate(mine):
            dofs, wt = position_dofs(lay, int(i))
            E[dofs, col] += wt
        if np.array_equal(nodes, standard) and not np.any(E[2:-2]):
            # a standard bay loaded on its interfaces only: nothing new to condense
            E_r = E[[0, 1, -2, -1]]
            piece, F_b = G, np.broadcast_to(E_r[:, :, None], (*E_r.shape, f.size))
        else:
            piece, F_b, R_b = condenser(nodes, E)
            alpha[mine[:, None], mine[None, :]] += R_b
        j = index[int(k)]
        pieces[j] = piece
        loads[j : j + 2, :, mine] += F_b.reshape(2, 2, mine.size, f.size)
    gaps = [j for j, piece in enumerate(pieces) if piece is None]
    if gaps:
        for j, seg in zip(gaps, chain.segments(np.diff(interfaces)[gaps]), strict=True):
            pieces[j] = seg

    # block LDL^T sweep along the chain, P_beta at its left end and P_alpha at its right:
    # with Z = D^-1 [H_ab, Ft], the next pivot is H_bb - H_ba Z_1 (+ the next piece), the
    # next Ft is F - H_ba Z_2, and alpha gains Ft^T D^-1 Ft = Ft^T Z_2.
    last = interfaces.size - 1
    D = chain.P_beta + pieces[0][:2, :2]
    Ft = loads[0]
    for j in range(last):
        H = pieces[j]
        Z = _mm(_inv2(D), np.concatenate((H[:2, 2:], Ft), axis=1))
        S = _mm(H[2:, :2], Z)
        alpha += _mm(np.swapaxes(Ft, 0, 1), Z[:, 2:])
        D = H[2:, 2:] - S[:, :2] + (chain.P_alpha if j + 1 == last else pieces[j + 1][:2, :2])
        Ft = loads[j + 1] - S[:, 2:]
    alpha += _mm(np.swapaxes(Ft, 0, 1), _mm(_inv2(D), Ft))
    return (p.L**3 / p.EI) * _freq_first(alpha)
