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

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from ._validation import as_frequencies, as_parameters
from .mesh import standard_nodes
from .parameters import TrackParameters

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
    powers = np.stack((np.ones_like(h), h, h * h), axis=-1)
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
    """Assemble a chain of element matrices, shape (ne, 4, 4), into (2 ne + 2, 2 ne + 2)."""
    n = 2 * ke.shape[0] + 2
    K = np.zeros((n, n))
    M = np.zeros((n, n))
    for e in range(ke.shape[0]):
        K[2 * e : 2 * e + 4, 2 * e : 2 * e + 4] += ke[e]
        M[2 * e : 2 * e + 4, 2 * e : 2 * e + 4] += me[e]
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
    w = np.asarray(omega, dtype=float)
    z_p = params.k_p + 1j * w * params.c_p
    z_b = params.k_b + 1j * w * params.c_b
    z_f = params.k_f + 1j * w * params.c_f
    d_b = z_b + z_f - w * w * params.m_b  # ballast mass diagonal
    d_s = z_p + z_b - w * w * params.m_s - z_b * z_b / d_b  # sleeper, ballast condensed
    return z_p - z_p * z_p / d_s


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
    is ``d(w/L)/ds``). Returns shape (2 len(s), 4), rows ``(w_0/L, theta_0, w_1/L, ...)``.
    """
    ss = s * s
    sss = ss * s
    out = np.empty((s.size, 2, 4))
    out[:, 0, 0] = 1.0 - 3.0 * ss + 2.0 * sss  # the Hermite functions (mesh.hermite_weights)
    out[:, 0, 1] = s - 2.0 * ss + sss
    out[:, 0, 2] = 3.0 * ss - 2.0 * sss
    out[:, 0, 3] = sss - ss
    out[:, 1, 0] = 6.0 * ss - 6.0 * s
    out[:, 1, 1] = 1.0 - 4.0 * s + 3.0 * ss
    out[:, 1, 2] = 6.0 * s - 6.0 * ss
    out[:, 1, 3] = 3.0 * ss - 2.0 * s
    return out.reshape(-1, 4)


class _BayCondenser:
    """:func:`bay_condensation` for one frequency grid and parameter set, frequency last.

    Holds what all bays share: ``omega²``, the nondimensional one-element matrices of
    length ``L`` and the support stiffness.
    """

    def __init__(self, omega: FloatArray, params: TrackParameters) -> None:
        self.params = params
        self.w2 = omega * omega
        #: nondimensional mass per length: element matrices with EI = L = 1
        self.mass = params.m_r * params.L**4 / params.EI
        K1, M1 = _beam_elements(1.0, self.mass, np.ones(1))
        self.K1, self.M1 = K1[0], M1[0]
        self.support = support_stiffness(omega, params) * (params.L**3 / params.EI)

    def __call__(
        self, nodes_rel: ArrayLike | None, loads: ArrayLike | None = None
    ) -> tuple[ComplexArray, FloatArray, FloatArray]:
        """``G, F, R`` of one bay, shapes (4, 4, nf), (4, n_l, nf), (n_l, n_l, nf)."""
        s = _check_nodes(self.params, nodes_rel)
        n = 2 * s.size
        E = np.zeros((n, 0)) if loads is None else np.asarray(loads, dtype=float)
        if E.ndim != 2 or E.shape[0] != n:
            raise ValueError(f"loads must have shape ({n}, n_l), got {E.shape}")
        w2 = self.w2
        n_l = E.shape[1]
        m = 4 + n_l
        n_c = n - 4
        r = [0, 1, n - 2, n - 1]
        mats = np.zeros((2 + 3 * n_c, m, m))
        coef = np.empty((2 + 3 * n_c, w2.size))
        Psi = _static_modes(s[1:-1])
        mats[0, :4, :4] = self.K1
        mats[0, :4, 4:] = E[r] + Psi.T @ E[2:-2]
        mats[0, 4:, :4] = mats[0, :4, 4:].T
        mats[1, :4, :4] = -self.M1
        coef[0] = 1.0
        coef[1] = w2
        if n_c:
            K, M = _assemble_rail(*_beam_elements(1.0, self.mass, np.diff(s)))
            M_cc = M[2:-2, 2:-2]
            # flexibility form: accurate low modes beside the large stiffness of short elements
            sigma, psi = scipy.linalg.eigh(M_cc, K[2:-2, 2:-2], check_finite=False)
            B = np.concatenate((M[2:-2, r] + M_cc @ Psi, E[2:-2]), axis=1)
            v = psi.T @ B
            vv = v[:, :, None] * v[:, None, :]
            mats[2 : 2 + n_c, :4, :4] = vv[:, :4, :4]
            mats[2 + n_c : 2 + 2 * n_c, :4, 4:] = vv[:, :4, 4:]
            mats[2 + n_c : 2 + 2 * n_c, 4:, :4] = vv[:, 4:, :4]
            mats[2 + 2 * n_c :, 4:, 4:] = vv[:, 4:, 4:]
            den = 1.0 - sigma[:, None] * w2
            hit = np.abs(den) < _RESONANCE_RTOL
            if hit.any():
                k, j = np.argwhere(hit)[0]
                raise ClampedBayResonance(
                    f"frequency {np.sqrt(w2[j]) / (2 * np.pi):.6g} Hz is an eigenfrequency of "
                    f"a rail bay clamped at its ends ({np.sqrt(1 / sigma[k]) / (2 * np.pi):.6g} "
                    "Hz) or within 1e-5 of it, where the condensation onto the sleepers is "
                    "singular or loses digits; move that frequency away by 0.01 %"
                )
            g = 1.0 / den
            coef[2 : 2 + n_c] = -(w2 * w2) * g
            coef[2 + n_c : 2 + 2 * n_c] = w2 * g
            coef[2 + 2 * n_c :] = -g
        Q = (mats.reshape(-1, m * m).T @ coef).reshape(m, m, w2.size)
        G = Q[:4, :4].astype(complex)
        G[0, 0] += self.support
        return G, Q[:4, 4:], -Q[4:, 4:]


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
