"""One cell (bay) of the periodic track: matrices, dynamic stiffness and its condensation.

Cell and DOF convention
-----------------------
A cell is the rail between two neighbouring sleepers, ``0 <= x <= L``, together with the
sleeper at its *left* end and the ballast mass under that sleeper:

* rail: Euler-Bernoulli beam elements with Hermite cubic shape functions, two DOFs per node,
  ``(w_j, theta_j)``, ``w`` vertical displacement **upward positive** (m) and
  ``theta = dw/dx`` (rad), x pointing along the track; nodal forces are upward forces (N)
  and moments conjugate to ``theta`` (N·m). No rail damping (none in Table 1).
* sleeper ``w_s`` (mass ``m_s``) under the left rail node, joined to it by the pad
  (``k_p``, ``c_p``); ballast mass ``w_b`` (``m_b``) under the sleeper, joined by
  (``k_b``, ``c_b``); subgrade (``k_f``, ``c_f``) from the ballast mass to fixed ground.

DOF order of a bay with ``nn`` rail nodes: ``(w_0, theta_0, ..., w_{nn-1}, theta_{nn-1},
w_s, w_b)``. The left interface ``a`` is rail node 0, the right interface ``b`` is the last
rail node, which is the left node of the next cell; every other DOF (interior rail nodes,
sleeper, ballast) is internal. So each sleeper belongs to exactly one cell and chaining cells
gives the periodic track, one sleeper every ``L``.

Nondimensional form
-------------------
The symplectic algebra is done on scaled quantities so that all matrix entries are O(1):
translations ``w/L``, rotations ``theta``; forces ``F L²/EI``, moments ``M L/EI``; a dynamic
stiffness ``D`` becomes ``(L/EI) T D T`` with ``T = diag(L for translations, 1 for
rotations)``. This is a congruence, so symmetry and the symplectic property are kept.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from itertools import accumulate

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import as_frequencies, as_parameters
from .mesh import standard_nodes
from .parameters import SUPPORT_PARAMETERS, TrackParameters

__all__ = [
    "BayMatrices",
    "InterfaceBlocks",
    "bay_condensation",
    "bay_dynamic_stiffness",
    "bay_matrices",
    "beam_element",
    "condense",
    "dynamic_stiffness",
    "interface_blocks",
    "rail_matrices",
    "support_stiffness",
    "support_stiffness_of",
]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]


#: Element matrices of :func:`beam_element` as ``sum_p h^p * pattern[p]``, ``p = 0, 1, 2``;
#: stiffness times ``EI / h³``, mass times ``m h / 420``.
_K_PATTERN = np.array(
    [
        [
            [12.0, 0.0, -12.0, 0.0],
            [0.0, 0.0, 0.0, 0.0],
            [-12.0, 0.0, 12.0, 0.0],
            [0.0, 0.0, 0.0, 0.0],
        ],
        [
            [0.0, 6.0, 0.0, 6.0],
            [6.0, 0.0, -6.0, 0.0],
            [0.0, -6.0, 0.0, -6.0],
            [6.0, 0.0, -6.0, 0.0],
        ],
        [[0.0, 0.0, 0.0, 0.0], [0.0, 4.0, 0.0, 2.0], [0.0, 0.0, 0.0, 0.0], [0.0, 2.0, 0.0, 4.0]],
    ]
)
_M_PATTERN = np.array(
    [
        [
            [156.0, 0.0, 54.0, 0.0],
            [0.0, 0.0, 0.0, 0.0],
            [54.0, 0.0, 156.0, 0.0],
            [0.0, 0.0, 0.0, 0.0],
        ],
        [
            [0.0, 22.0, 0.0, -13.0],
            [22.0, 0.0, 13.0, 0.0],
            [0.0, 13.0, 0.0, -22.0],
            [-13.0, 0.0, -22.0, 0.0],
        ],
        [[0.0, 0.0, 0.0, 0.0], [0.0, 4.0, 0.0, -3.0], [0.0, 0.0, 0.0, 0.0], [0.0, -3.0, 0.0, 4.0]],
    ]
)


def _beam_elements(EI: float, m: float, h: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Matrices of :func:`beam_element` for several element lengths, shape (ne, 4, 4) each."""
    h = np.asarray(h, dtype=float)
    powers = np.empty((*h.shape, 3))
    powers[..., 0] = 1.0
    powers[..., 1] = h
    powers[..., 2] = h * h
    k = (powers @ _K_PATTERN.reshape(3, 16)).reshape(*h.shape, 4, 4)
    mm = (powers @ _M_PATTERN.reshape(3, 16)).reshape(*h.shape, 4, 4)
    return (EI / h**3)[..., None, None] * k, (m * h / 420.0)[..., None, None] * mm


def beam_element(EI: float, m: float, h: float) -> tuple[FloatArray, FloatArray]:
    """Stiffness and consistent mass matrices of one Hermite-cubic Euler-Bernoulli element.

    Parameters
    ----------
    EI : float
        Bending rigidity, N·m².
    m : float
        Mass per unit length, kg/m.
    h : float
        Element length, m.

    Returns
    -------
    K, M : ndarray, shape (4, 4)
        DOF order ``(w1, theta1, w2, theta2)``; K in N/m, N, N·m blocks, M in kg, kg·m, kg·m².
    """
    k, mm = _beam_elements(EI, m, np.asarray(float(h)))
    return k, mm


@dataclass(frozen=True)
class BayMatrices:
    """Stiffness, damping and mass matrices of one bay (physical units).

    Attributes
    ----------
    K, C, M : ndarray, shape (n, n)
        Real symmetric matrices, ``n = 2 * n_nodes + 2``, DOF order as in the module docstring.
    n_nodes : int
        Number of rail nodes.
    scale : ndarray, shape (n,)
        ``T`` of the nondimensional form: ``L`` for translations, 1 for rotations (m or 1).
    """

    K: FloatArray
    C: FloatArray
    M: FloatArray
    n_nodes: int
    scale: FloatArray


def _check_nodes(params: TrackParameters, nodes_rel: ArrayLike | None) -> FloatArray:
    if nodes_rel is None:
        return standard_nodes(params.elements_per_bay)
    s = np.asarray(nodes_rel, dtype=float)
    if s.ndim != 1 or s.size < 2 or s[0] != 0.0 or s[-1] != 1.0 or np.any(np.diff(s) <= 0.0):
        raise ValueError("nodes_rel must increase strictly from 0 to 1")
    return s


def rail_matrices(
    params: TrackParameters, nodes_rel: ArrayLike | None = None
) -> tuple[FloatArray, FloatArray]:
    """Stiffness and mass matrices of the rail of one bay (no support).

    Parameters
    ----------
    params : TrackParameters
        Track parameters.
    nodes_rel : array_like, optional
        Relative rail node coordinates ``x/L``, increasing from 0 to 1. Default: equal
        elements, ``params.elements_per_bay`` of them.

    Returns
    -------
    K, M : ndarray, shape (2 nn, 2 nn)
        DOF order ``(w_0, theta_0, ..., w_{nn-1}, theta_{nn-1})``, physical units.
    """
    s = _check_nodes(params, nodes_rel)
    return _assemble_rail(*_beam_elements(params.EI, params.m_r, np.diff(s) * params.L))


def _assemble_rail(ke: FloatArray, me: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Assemble chains of element matrices, shape (..., ne, 4, 4), into (..., n, n).

    ``n = 2 ne + 2``; leading axes are a batch of rails with the same number of elements.
    """
    ne = ke.shape[-3]
    n = 2 * ne + 2
    K = np.zeros((*ke.shape[:-3], n, n))
    M = np.zeros((*me.shape[:-3], n, n))
    for e in range(ne):
        K[..., 2 * e : 2 * e + 4, 2 * e : 2 * e + 4] += ke[..., e, :, :]
        M[..., 2 * e : 2 * e + 4, 2 * e : 2 * e + 4] += me[..., e, :, :]
    return K, M


def bay_matrices(params: TrackParameters, nodes_rel: ArrayLike | None = None) -> BayMatrices:
    """Assemble the matrices of one bay: rail, pad, sleeper, ballast, subgrade.

    Parameters
    ----------
    params : TrackParameters
        Track parameters.
    nodes_rel : array_like, optional
        Relative rail node coordinates ``x/L``, increasing from 0 to 1. Default: equal
        elements, ``params.elements_per_bay`` of them.

    Returns
    -------
    BayMatrices
    """
    Kr, Mr = rail_matrices(params, nodes_rel)
    nn = Kr.shape[0] // 2
    n = 2 * nn + 2
    K = np.zeros((n, n))
    C = np.zeros((n, n))
    M = np.zeros((n, n))
    K[: 2 * nn, : 2 * nn] = Kr
    M[: 2 * nn, : 2 * nn] = Mr
    ws, wb = 2 * nn, 2 * nn + 1
    for i, j, k, c in ((0, ws, params.k_p, params.c_p), (ws, wb, params.k_b, params.c_b)):
        for mat, v in ((K, k), (C, c)):
            mat[i, i] += v
            mat[j, j] += v
            mat[i, j] -= v
            mat[j, i] -= v
    K[wb, wb] += params.k_f
    C[wb, wb] += params.c_f
    M[ws, ws] += params.m_s
    M[wb, wb] += params.m_b
    scale = np.ones(n)
    scale[0 : 2 * nn : 2] = params.L
    scale[ws:] = params.L
    return BayMatrices(K, C, M, nn, scale)


def support_stiffness(omega: FloatArray, params: TrackParameters) -> ComplexArray:
    """Dynamic stiffness of one sleeper support seen from the rail, batched.

    The pad, sleeper, ballast and subgrade of one cell condensed onto the rail displacement
    at the sleeper (scalar Schur complements, eliminating the ballast mass, then the sleeper).

    Parameters
    ----------
    omega : ndarray, shape (nf,)
        Circular frequencies, rad/s.
    params : TrackParameters
        Track parameters.

    Returns
    -------
    ndarray, shape (nf,), complex
        N/m; ``k_p k_b k_f / (k_p k_b + k_b k_f + k_f k_p)`` at ``omega = 0``.
    """
    return support_stiffness_of(np.asarray(omega, dtype=float), vars(params))


def support_stiffness_of(omega: FloatArray, values: Mapping[str, ArrayLike]) -> ComplexArray:
    """:func:`support_stiffness` with the support's parameters given by name.

    Parameters
    ----------
    omega : ndarray
        Circular frequencies, rad/s.
    values : mapping of str to array_like
        ``k_p``, ``c_p``, ``k_b``, ``c_b``, ``k_f``, ``c_f``, ``m_s``, ``m_b`` (SI), each
        broadcasting against ``omega`` (e.g. shape (n_sets, 1) against (nf,)).

    Returns
    -------
    ndarray, complex
        N/m, of the broadcast shape.
    """
    z_p, _, _, d_s = support_impedances(omega, values)
    return z_p - z_p * z_p / d_s


def support_impedances(
    omega: FloatArray | float, values: Mapping[str, ArrayLike]
) -> tuple[NDArray[np.complex128], ...]:
    """``z_p``, ``z_b``, ``d_b`` and ``d_s`` of a support (:data:`SUPPORT_PARAMETERS`):
    the pad's and the ballast's impedances, the ballast mass's diagonal, and the
    sleeper's with the ballast condensed (N/m), broadcast against ``omega``."""
    w = omega
    k_p, c_p, k_b, c_b, k_f, c_f, m_s, m_b = (np.asarray(values[k]) for k in SUPPORT_PARAMETERS)
    z_p = k_p + 1j * w * c_p
    z_b = k_b + 1j * w * c_b
    z_f = k_f + 1j * w * c_f
    d_b = z_b + z_f - w * w * m_b  # ballast mass diagonal
    d_s = z_p + z_b - w * w * m_s - z_b * z_b / d_b  # sleeper, ballast condensed
    return z_p, z_b, d_b, d_s


def dynamic_stiffness(
    omega: FloatArray, mats: BayMatrices, params: TrackParameters, *, nondimensional: bool = False
) -> ComplexArray:
    """Frequency-batched dynamic stiffness ``D(omega) = K + i omega C - omega² M``.

    Parameters
    ----------
    omega : ndarray, shape (nf,)
        Circular frequencies, rad/s.
    mats : BayMatrices
        Bay matrices.
    params : TrackParameters
        Track parameters (for the nondimensional scaling).
    nondimensional : bool
        Return ``(L/EI) T D T`` instead of ``D``.

    Returns
    -------
    ndarray, shape (nf, n, n), complex
        Physical units (N/m, N, N·m blocks) or dimensionless.
    """
    w = np.asarray(omega, dtype=float)[:, None, None]
    K, C, M = mats.K, mats.C, mats.M
    if nondimensional:
        t = mats.scale
        tt = np.outer(t, t) * (params.L / params.EI)
        K, C, M = K * tt, C * tt, M * tt
    return K[None] + 1j * w * C[None] - w * w * M[None]


def condense(D: NDArray, retained: ArrayLike) -> NDArray:
    """Condense a batch of dynamic stiffness matrices onto some of their DOFs (eq 3.5).

    ``G = D_rr - D_rc D_cc^{-1} D_cr``, with ``c`` the DOFs not retained, by a batched solve.

    Parameters
    ----------
    D : ndarray, shape (nf, n, n)
        Dynamic stiffness matrices (real or complex).
    retained : array_like of int, shape (r,)
        Retained DOFs, in the order wanted in the result.

    Returns
    -------
    ndarray, shape (nf, r, r)
    """
    r = np.asarray(retained, dtype=np.int64)
    c = np.setdiff1d(np.arange(D.shape[-1]), r)
    D_rr = D[:, r[:, None], r[None, :]]
    if c.size == 0:
        return D_rr
    D_rc = D[:, r[:, None], c[None, :]]
    D_cr = D[:, c[:, None], r[None, :]]
    D_cc = D[:, c[:, None], c[None, :]]
    return D_rr - D_rc @ np.linalg.solve(D_cc, D_cr)


def _static_modes(s: FloatArray) -> FloatArray:
    """Rail DOFs ``(w/L, theta)`` at relative positions ``s`` for unit interface DOFs.

    The static field of an unloaded bay is the cubic of one element of length ``L``: the
    Hermite functions of ``(w_a/L, theta_a, w_b/L, theta_b)`` and their slopes (``theta``
    is ``d(w/L)/ds``). ``s`` has shape (..., k), leading axes a batch; returns shape
    (..., 2 k, 4), rows ``(w_0/L, theta_0, w_1/L, ...)``.
    """
    ss = s * s
    sss = ss * s
    ss3, sss2, s6, ss6 = 3.0 * ss, 2.0 * sss, 6.0 * s, 6.0 * ss
    out = np.empty((*s.shape, 2, 4))
    # the Hermite functions (mesh.hermite_weights): 1 - 3 s² + 2 s³, s - 2 s² + s³,
    # 3 s² - 2 s³, s³ - s²
    np.subtract(1.0, ss3, out=out[..., 0, 0])
    out[..., 0, 0] += sss2
    np.subtract(s, 2.0 * ss, out=out[..., 0, 1])
    out[..., 0, 1] += sss
    np.subtract(ss3, sss2, out=out[..., 0, 2])
    np.subtract(sss, ss, out=out[..., 0, 3])
    # their slopes: 6 s² - 6 s, 1 - 4 s + 3 s², 6 s - 6 s², 3 s² - 2 s
    np.subtract(ss6, s6, out=out[..., 1, 0])
    np.subtract(1.0, 4.0 * s, out=out[..., 1, 1])
    out[..., 1, 1] += ss3
    np.subtract(s6, ss6, out=out[..., 1, 2])
    np.subtract(ss3, 2.0 * s, out=out[..., 1, 3])
    return out.reshape(*s.shape[:-1], -1, 4)


def _clamped_modes(M_cc: FloatArray, K_cc: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``sigma``, ``psi^T`` of ``M_cc psi = sigma K_cc psi``, ``psi^T K_cc psi = I``, batched.

    ``M_cc``, ``K_cc``: shape (nb, n_c, n_c); returns shapes (nb, n_c) and (nb, n_c, n_c).
    The Cholesky reduction that LAPACK's ``dsygvd`` (behind :func:`scipy.linalg.eigh`)
    makes, batched in numpy over the bays: ``K_cc = L Lᵀ``, the standard problem
    ``L⁻¹ M_cc L⁻ᵀ v = sigma v`` by :func:`numpy.linalg.eigh`, ``psi = L⁻ᵀ v``. ``K_cc``
    is positive definite (the clamped bay's stiffness) and small; scipy.linalg is not
    imported for it, which a deterministic run would otherwise wait for.
    """
    nb, n_c = M_cc.shape[:2]
    if not (nb and n_c):
        return np.empty((nb, n_c)), np.empty((nb, n_c, n_c))
    try:
        lower = np.linalg.cholesky(K_cc)
    except np.linalg.LinAlgError:
        raise np.linalg.LinAlgError(
            "a clamped bay's stiffness is not positive definite (Cholesky failed)"
        ) from None
    inverse = np.linalg.solve(lower, np.broadcast_to(np.eye(n_c), lower.shape))
    reduced = inverse @ M_cc @ np.swapaxes(inverse, -1, -2)
    reduced = 0.5 * (reduced + np.swapaxes(reduced, -1, -2))
    sigma, v = np.linalg.eigh(reduced)
    psi_t = np.swapaxes(v, -1, -2) @ inverse  # (L⁻ᵀ v)ᵀ = vᵀ L⁻¹
    return sigma, psi_t


class _BayCondenser:
    """:func:`bay_condensation` for one frequency grid and parameter set, frequency last.

    Holds what all bays share: ``omega²``, the nondimensional one-element matrices of
    length ``L`` and the support stiffness. :meth:`many` condenses several bays at once,
    batching those with the same numbers of nodes and loads.

    The nondimensional rail depends on ``omega² m_r L⁴ / EI`` alone, so several parameter
    sets go into one batch along the last axis: ``omega`` then holds, per entry, the
    frequency at which the rail of ``params`` behaves as that set's rail at its own
    frequency, ``support`` that set's nondimensional support stiffness, and ``stretch``
    the ratio of the entry's own frequency to ``omega`` (for messages).
    """

    def __init__(
        self,
        omega: FloatArray,
        params: TrackParameters,
        *,
        support: ArrayLike | None = None,
        stretch: ArrayLike | float = 1.0,
    ) -> None:
        self.params = params
        self.w2 = omega * omega
        self.w4 = self.w2 * self.w2
        #: nondimensional mass per length: element matrices with EI = L = 1
        self.mass = params.m_r * params.L**4 / params.EI
        # the element of length 1 (EI = 1): _beam_elements with h = 1, sums of integers
        self.K1 = _K_PATTERN.sum(axis=0)
        self.M1 = (self.mass / 420.0) * _M_PATTERN.sum(axis=0)
        self.minus_M1 = -self.M1
        if support is None:
            support = support_stiffness(omega, params) * (params.L**3 / params.EI)
        self.support = np.asarray(support)
        self.stretch = np.broadcast_to(np.asarray(stretch, dtype=float), omega.shape)

    def __call__(
        self, nodes_rel: ArrayLike | None, loads: ArrayLike | None = None
    ) -> tuple[ComplexArray, FloatArray, FloatArray]:
        """``G, F, R`` of one bay, shapes (4, 4, nf), (4, n_l, nf), (n_l, n_l, nf)."""
        s = _check_nodes(self.params, nodes_rel)
        n = 2 * s.size
        E = np.zeros((n, 0)) if loads is None else np.asarray(loads, dtype=float)
        if E.ndim != 2 or E.shape[0] != n:
            raise ValueError(f"loads must have shape ({n}, n_l), got {E.shape}")
        return self.many([(s, E)])[0]

    def many(
        self, bays: Sequence[tuple[FloatArray, FloatArray]]
    ) -> list[tuple[ComplexArray, FloatArray, FloatArray]]:
        """``G, F, R`` of several bays, as :meth:`__call__` gives them for each.

        Parameters
        ----------
        bays : sequence of (nodes_rel, loads)
            Relative node coordinates, shape (nn,), already checked (increasing strictly
            from 0 to 1), and loads ``E``, shape (2 nn, n_l), of each bay.

        Returns
        -------
        list of (G, F, R)
            In the order of ``bays``. A clamped-bay resonance is reported for the first
            bay, in that order, that has one.
        """
        if not bays:
            return []
        groups: dict[tuple[int, int], list[int]] = {}
        for i, (s, E) in enumerate(bays):
            groups.setdefault((s.size, E.shape[1]), []).append(i)
        # the element matrices of all bays at once, the rails of each group as one batch, then
        # the clamped modes of each bay and the resonance check of all of them
        steps = [s[1:] - s[:-1] for s, _ in bays]
        ke, me = _beam_elements(1.0, self.mass, np.concatenate(steps))
        start = np.array([0, *accumulate(h.size for h in steps)])
        resonant: list[tuple[int, FloatArray, NDArray[np.bool_]]] = []
        parts: dict[tuple[int, int], tuple[FloatArray, ...]] = {}
        for key, members in groups.items():
            elements = start[members][:, None] + np.arange(key[0] - 1)
            K, M = _assemble_rail(ke[elements], me[elements])
            # flexibility form: accurate low modes beside the large stiffness of short elements
            sigma, psi_t = _clamped_modes(M[:, 2:-2, 2:-2], K[:, 2:-2, 2:-2])
            den = 1.0 - sigma[..., None] * self.w2  # (nb, n_c, nf)
            hit = np.abs(den) < _RESONANCE_RTOL
            if hit.any():
                bad = np.flatnonzero(hit.any(axis=(1, 2)))
                resonant += [(members[k], sigma[k], hit[k]) for k in bad]
            parts[key] = (M, psi_t, den)
        if resonant:
            # the first resonant bay in order, its lowest such mode, then its first frequency
            _, sigma, hit = min(resonant, key=lambda bay: bay[0])
            k, j = np.argwhere(hit)[0]
            own = self.stretch[j] / (2 * np.pi)
            raise ClampedBayResonance(
                f"frequency {np.sqrt(self.w2[j]) * own:.6g} Hz is an eigenfrequency of "
                f"a rail bay clamped at its ends ({np.sqrt(1 / sigma[k]) * own:.6g} "
                "Hz) or within 1e-5 of it, where the condensation onto the sleepers is "
                "singular or loses digits; move that frequency away by 0.01 %"
            )
        done: dict[int, tuple[ComplexArray, FloatArray, FloatArray]] = {}
        for key, members in groups.items():
            G, F, R = self._condense(
                np.array([bays[i][0] for i in members]),
                np.array([bays[i][1] for i in members]),
                *parts[key],
            )
            done.update((i, (G[k], F[k], R[k])) for k, i in enumerate(members))
        return [done[i] for i in range(len(bays))]

    def _condense(
        self, s: FloatArray, E: FloatArray, M: FloatArray, psi_t: FloatArray, den: FloatArray
    ) -> tuple[ComplexArray, FloatArray, FloatArray]:
        """``G, F, R`` of a batch of bays with the same numbers of nodes and loads.

        ``s``: nodes, shape (nb, nn); ``E``: loads, shape (nb, 2 nn, n_l); ``M``: rail mass
        matrices, shape (nb, 2 nn, 2 nn); ``psi_t``: the clamped modes ``psi^T``, shape
        (nb, n_c, n_c); ``den``: ``1 - sigma_k omega²``, shape (nb, n_c, nf). Returns shapes
        (nb, 4, 4, nf), (nb, 4, n_l, nf) and (nb, n_l, n_l, nf).
        """
        w2 = self.w2
        nb, n = E.shape[0], E.shape[1]
        n_l = E.shape[2]
        m = 4 + n_l
        n_c = n - 4
        r = [0, 1, n - 2, n - 1]
        mats = np.zeros((nb, 2 + 3 * n_c, m, m))
        coef = np.empty((nb, 2 + 3 * n_c, w2.size))
        Psi = _static_modes(s[:, 1:-1])
        mats[:, 0, :4, :4] = self.K1
        if n_l:
            mats[:, 0, :4, 4:] = E[:, r] + Psi.swapaxes(-1, -2) @ E[:, 2:-2]
            mats[:, 0, 4:, :4] = mats[:, 0, :4, 4:].swapaxes(-1, -2)
        mats[:, 1, :4, :4] = self.minus_M1
        coef[:, 0] = 1.0
        coef[:, 1] = w2
        if n_c:
            g = 1.0 / den
            M_cc = M[:, 2:-2, 2:-2]
            B = M[:, 2:-2, r] + M_cc @ Psi
            if n_l:
                B = np.concatenate((B, E[:, 2:-2]), axis=-1)
            v = psi_t @ B
            vv = v[..., :, None] * v[..., None, :]
            # the minus signs of G and R go onto the (small) matrices: (-a) b = a (-b)
            np.negative(vv[..., :4, :4], out=mats[:, 2 : 2 + n_c, :4, :4])
            if n_l:
                mats[:, 2 + n_c : 2 + 2 * n_c, :4, 4:] = vv[..., :4, 4:]
                mats[:, 2 + n_c : 2 + 2 * n_c, 4:, :4] = vv[..., 4:, :4]
                np.negative(vv[..., 4:, 4:], out=mats[:, 2 + 2 * n_c :, 4:, 4:])
            np.multiply(self.w4, g, out=coef[:, 2 : 2 + n_c])
            np.multiply(w2, g, out=coef[:, 2 + n_c : 2 + 2 * n_c])
            coef[:, 2 + 2 * n_c :] = g
        Q = (mats.reshape(nb, -1, m * m).swapaxes(-1, -2) @ coef).reshape(nb, m, m, w2.size)
        G = Q[:, :4, :4].astype(complex)
        G[:, 0, 0] += self.support
        # copies, so that Q is freed
        return G, Q[:, :4, 4:].copy(), -Q[:, 4:, 4:]


#: ``|1 - sigma_k omega²|`` below which a frequency counts as a clamped-bay eigenfrequency:
#: within a relative 1e-5 of it the condensation's cancellation costs more than 1e-8.
_RESONANCE_RTOL = 2e-5


class ClampedBayResonance(ValueError):
    """A frequency coincides with an eigenfrequency of a bay clamped at its sleepers."""


def bay_condensation(
    omega: FloatArray,
    params: TrackParameters,
    nodes_rel: ArrayLike | None,
    loads: ArrayLike | None = None,
) -> tuple[ComplexArray, FloatArray, FloatArray]:
    """Condensed dynamic stiffness of one bay on its interfaces, and loads moved onto them.

    Nondimensional form throughout. With ``D`` the dynamic stiffness of the bay's rail,
    ``r`` its interface DOFs ``(w_a, theta_a, w_b, theta_b)``, ``c`` the other rail DOFs and
    ``E`` the loads (generalised force vectors on the rail DOFs):

    * ``G = D_rr - D_rc D_cc^{-1} D_cr``, plus the support (:func:`support_stiffness`) on
      ``w_a``;
    * ``F = E_r - D_rc D_cc^{-1} E_c``: the forces on the interfaces equivalent to the
      loads;
    * ``R = E_c^T D_cc^{-1} E_c``: the response to the loads with both interfaces held
      fixed, read through the same vectors.

    So for the bay inside any structure that acts on its interfaces only, with ``U`` the
    solution of the condensed problem under ``F``, the response is ``E^T u = R + F^T U``.

    Notes
    -----
    The rail is undamped, so this is done in real arithmetic, in the basis of the static
    modes ``Psi = -K_cc^{-1} K_cr`` and the interior modes (Craig-Bampton, exact with all
    modes kept), taken in flexibility form ``M_cc psi_k = sigma_k K_cc psi_k``,
    ``psi^T K_cc psi = I`` (``sigma_k = 1 / lambda_k``), which keeps the low modes
    accurate beside the large stiffness of short elements. Hermite elements are exact for
    the static beam, so ``Psi`` is the cubic of one element of length ``L``,
    ``K_rr + K_rc Psi`` and ``[I; Psi]^T M [I; Psi]`` are the stiffness ``K_1`` and
    consistent mass ``M_1`` of that element, and ``E_r + Psi^T E_c`` the loads carried by
    its shape functions: nothing cancels. With ``m_k = psi_k^T (M_cr + M_cc Psi)``,
    ``e_k = psi_k^T E_c`` and ``g_k = 1 / (1 - sigma_k omega²)``:

    ``G = K_1 - omega² M_1 - omega⁴ sum_k g_k m_k m_k^T + support``,
    ``F = E_r + Psi^T E_c + omega² sum_k g_k m_k e_k^T``,
    ``R = sum_k g_k e_k e_k^T``,

    one matrix product for all frequencies.

    Parameters
    ----------
    omega : ndarray, shape (nf,)
        Circular frequencies, rad/s.
    params : TrackParameters
        Track parameters.
    nodes_rel : array_like or None
        Relative rail node coordinates (see :func:`bay_matrices`).
    loads : array_like, shape (2 nn, n_l), optional
        ``E`` on the rail DOFs of the ``nn`` nodes, as weights of ``(w/L, theta)``; none
        when omitted.

    Returns
    -------
    G : ndarray, shape (nf, 4, 4), complex
    F : ndarray, shape (nf, 4, n_l)
    R : ndarray, shape (nf, n_l, n_l)
    """
    parts = _BayCondenser(np.asarray(omega, dtype=float), params)(nodes_rel, loads)
    return tuple(np.ascontiguousarray(np.moveaxis(a, -1, 0)) for a in parts)


def bay_dynamic_stiffness(
    omega: FloatArray,
    params: TrackParameters,
    nodes_rel: ArrayLike | None,
    extra_dofs: ArrayLike = (),
    *,
    nondimensional: bool = True,
) -> ComplexArray:
    """Condensed dynamic stiffness of one bay on its interfaces and some rail DOFs.

    Exactly the condensation of :func:`bay_matrices` with :func:`condense`, done faster:
    the undamped rail's interior DOFs are eliminated in real arithmetic and the support
    enters through :func:`support_stiffness` at the left rail node. Without
    ``extra_dofs`` this is :func:`bay_condensation` (for all frequencies at once); with
    them, a batched solve per frequency.

    Parameters
    ----------
    omega : ndarray, shape (nf,)
        Circular frequencies, rad/s.
    params : TrackParameters
        Track parameters.
    nodes_rel : array_like or None
        Relative rail node coordinates (see :func:`bay_matrices`).
    extra_dofs : array_like of int
        Further rail DOFs to keep (local indices: ``2 j`` is ``w_j``, ``2 j + 1`` is
        ``theta_j``), none of them on the interface nodes.
    nondimensional : bool
        Work and return in nondimensional form (default).

    Returns
    -------
    ndarray, shape (nf, 4 + len(extra_dofs), 4 + len(extra_dofs))
        Retained DOF order ``(w_a, theta_a, w_b, theta_b, extra...)``.
    """
    w = np.asarray(omega, dtype=float)
    extra = [int(j) for j in extra_dofs]
    if not extra:
        G = bay_condensation(w, params, nodes_rel)[0]
        if nondimensional:
            return G
        t = np.array([params.L, 1.0, params.L, 1.0])
        return G / (np.outer(t, t) * (params.L / params.EI))
    Kr, Mr = rail_matrices(params, nodes_rel)
    last = Kr.shape[0] // 2 - 1
    retained = [0, 1, 2 * last, 2 * last + 1, *extra]
    ks = support_stiffness(w, params)
    if nondimensional:
        t = np.ones(Kr.shape[0])
        t[0::2] = params.L
        tt = np.outer(t, t) * (params.L / params.EI)
        Kr, Mr = Kr * tt, Mr * tt
        ks = ks * (params.L**3 / params.EI)
    G = condense(Kr[None] - (w * w)[:, None, None] * Mr[None], retained).astype(complex)
    G[:, 0, 0] += ks
    return G


@dataclass(frozen=True)
class InterfaceBlocks:
    """Interface blocks of the condensed cell dynamic stiffness (eq 3.5), batched.

    ``[[G_aa, G_ab], [G_ba, G_bb]] [u_a; u_b] = [f_a; f_b]`` with ``f`` the forces applied
    *on* the cell at its left (a) and right (b) interfaces.

    Attributes
    ----------
    G_aa, G_ab, G_ba, G_bb : ndarray, shape (nf, 2, 2), complex
        Blocks on ``(w, theta)`` of each interface; physical units (N/m, N, N·m) unless
        ``nondimensional``.
    nondimensional : bool
        Whether the blocks are in the nondimensional form of the module docstring.
    """

    G_aa: ComplexArray
    G_ab: ComplexArray
    G_ba: ComplexArray
    G_bb: ComplexArray
    nondimensional: bool

    def full(self) -> ComplexArray:
        """Return the whole condensed matrix, shape (nf, 4, 4)."""
        top = np.concatenate((self.G_aa, self.G_ab), axis=-1)
        bottom = np.concatenate((self.G_ba, self.G_bb), axis=-1)
        return np.concatenate((top, bottom), axis=-2)


def interface_blocks(
    frequency_hz: ArrayLike, params: TrackParameters | None = None, *, nondimensional: bool = False
) -> InterfaceBlocks:
    """Condensed interface blocks of the standard cell, batched over frequency.

    Parameters
    ----------
    frequency_hz : array_like, shape (nf,)
        Frequencies, Hz (>= 0).
    params : TrackParameters, optional
        Track parameters; Table 1 when omitted.
    nondimensional : bool
        Return the nondimensional blocks.

    Returns
    -------
    InterfaceBlocks
    """
    p = as_parameters(params)
    omega = 2.0 * np.pi * as_frequencies(frequency_hz)
    G = bay_dynamic_stiffness(omega, p, None, nondimensional=nondimensional)
    return InterfaceBlocks(G[:, :2, :2], G[:, :2, 2:], G[:, 2:, :2], G[:, 2:, 2:], nondimensional)
