"""Reference: a finite track of ``n_bays`` cells assembled with scipy.sparse.

Independent of the wave machinery: the bays (same cell and the same meshes as
:mod:`uqrail_track.symplectic`, with a node at each point) are assembled into one sparse
model and solved by sparse LU at each frequency.

Layout: the model spans bays ``k0 .. k0 + n_bays - 1`` with ``k0`` chosen so that the
points sit in the middle. Each bay carries its sleeper at its left node; with
``end_sleeper`` (default) one more sleeper/ballast unit stands under the last rail node, so
both ends look alike. End conditions of the rail: ``"free"`` (default; the rail just stops)
or ``"clamped"`` (``w = theta = 0`` at both end nodes).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import as_frequencies, as_parameters, as_positions
from .cell import BayMatrices, bay_matrices
from .mesh import DEFAULT_NODE_TOLERANCE, layout_positions, position_dofs, standard_nodes
from .parameters import TrackParameters

__all__ = ["bays_around", "centre_bay", "finite_span", "receptance_finite"]


def finite_span(
    positions_m: ArrayLike,
    params: TrackParameters | None = None,
    n_bays: int = 200,
    *,
    node_tolerance: float = DEFAULT_NODE_TOLERANCE,
) -> tuple[int, int]:
    """The first and last track bay of the finite track of :func:`receptance_finite` that
    holds ``positions_m`` (the last bay's right-hand sleeper, bay ``last + 1``'s, is the
    end sleeper).

    Returns
    -------
    first, last : int
        Track bays (bay ``k`` carries the sleeper at ``x = k L``).
    """
    return bays_around(centre_bay(positions_m, params, node_tolerance=node_tolerance), n_bays)


def bays_around(centre: int, n_bays: int) -> tuple[int, int]:
    """The first and last bay of the finite track of ``n_bays`` bays centred on bay
    ``centre`` (as :func:`receptance_finite` lays it out)."""
    first = int(centre) - int(n_bays) // 2
    return first, first + int(n_bays) - 1


def centre_bay(
    positions_m: ArrayLike,
    params: TrackParameters | None = None,
    *,
    node_tolerance: float = DEFAULT_NODE_TOLERANCE,
) -> int:
    """The track bay at the middle of the bays holding ``positions_m``: the finite track of
    :func:`receptance_finite` is centred on it (bay ``k`` carries the sleeper at
    ``x = k L``)."""
    p = as_parameters(params)
    lay = layout_positions(as_positions(positions_m), p.L, p.elements_per_bay, node_tolerance)
    return (int(lay.bays[0]) + int(lay.bays[-1])) // 2


def receptance_finite(
    frequency_hz: ArrayLike,
    positions_m: ArrayLike,
    params: TrackParameters | None = None,
    n_bays: int = 200,
    *,
    ends: str = "free",
    end_sleeper: bool = True,
    node_tolerance: float = DEFAULT_NODE_TOLERANCE,
    supports: Callable[[int], Mapping[str, float] | None] | None = None,
    centre: int | None = None,
) -> NDArray[np.complex128]:
    """Rail receptance of a finite FE track, one sparse solve per frequency.

    Parameters
    ----------
    frequency_hz : array_like, shape (nf,)
        Frequencies, Hz (>= 0).
    positions_m : array_like, shape (n,)
        Points along the rail, m (x = 0 on a sleeper).
    params : TrackParameters, optional
        Track parameters; Table 1 when omitted.
    n_bays : int
        Number of bays of the model; must leave the points inside it.
    ends : {"free", "clamped"}
        Boundary condition of the rail at both ends.
    end_sleeper : bool
        Put a sleeper/ballast unit under the last rail node too.
    node_tolerance : float
        As in :func:`uqrail_track.mesh.layout_positions`.
    supports : callable, optional
        ``supports(k)``: the support of the sleeper of track bay ``k`` (at ``x = k L``), a
        mapping of ``k_p``, ``c_p``, ``k_b``, ``c_b``, ``k_f``, ``c_f``, ``m_s``, ``m_b``
        (SI; a stiffness or damping may be 0), or ``None`` for ``params``'; a non-uniform
        track (:mod:`uqrail_track.zones`). ``params``' in every bay when omitted.
    centre : int, optional
        The track bay the finite track is centred on; :func:`centre_bay` of the points
        when omitted (give that of some of them, the contacts say, so that adding
        points elsewhere does not move the track).

    Returns
    -------
    ndarray, shape (nf, n, n), complex
        ``alpha[f, i, j]``, m/N, same conventions as :func:`uqrail_track.receptance`.
    """
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    if ends not in ("free", "clamped"):
        raise ValueError(f"ends must be 'free' or 'clamped', got {ends!r}")
    p = as_parameters(params)
    f = as_frequencies(frequency_hz)
    x = as_positions(positions_m)
    if isinstance(n_bays, bool) or int(n_bays) != n_bays or n_bays < 1:
        raise ValueError(f"n_bays must be an integer >= 1, got {n_bays!r}")
    n_bays = int(n_bays)
    lay = layout_positions(x, p.L, p.elements_per_bay, node_tolerance)
    if centre is None:
        centre = (int(lay.bays[0]) + int(lay.bays[-1])) // 2
    k0, last = bays_around(centre, n_bays)
    if lay.bays[0] < k0 or lay.bays[-1] > last:
        raise ValueError(f"n_bays={n_bays} is too short to hold the points")

    special = {int(k): b for b, k in enumerate(lay.bays)}
    standard = bay_matrices(p, standard_nodes(p.elements_per_bay))
    own = supports if supports is not None else (lambda k: None)
    rows: list[NDArray[np.int64]] = []
    cols: list[NDArray[np.int64]] = []
    vals: dict[str, list[NDArray[np.float64]]] = {"K": [], "C": [], "M": []}
    node_base = 0  # global index of the left rail node of the current bay
    n_nodes_total = 1 + sum(
        (lay.nodes[special[k]].size - 1) if k in special else p.elements_per_bay
        for k in range(k0, k0 + n_bays)
    )
    extra = 2 * n_nodes_total  # sleeper/ballast DOFs follow the rail DOFs
    E_rows: list[int] = []
    E_cols: list[int] = []
    E_vals: list[float] = []

    def add(mats_dofs: NDArray[np.int64], K: NDArray, C: NDArray, M: NDArray) -> None:
        rows.append(np.repeat(mats_dofs, mats_dofs.size))
        cols.append(np.tile(mats_dofs, mats_dofs.size))
        vals["K"].append(K.ravel())
        vals["C"].append(C.ravel())
        vals["M"].append(M.ravel())

    for k in range(k0, k0 + n_bays):
        if k in special:
            b = special[k]
            mats = bay_matrices(p, lay.nodes[b])
            for i in np.flatnonzero(lay.bay_of_position == b):
                ld, wt = position_dofs(lay, int(i))
                wt = np.where(ld % 2 == 1, wt * p.L, wt)  # theta weights in physical units
                E_rows.extend((2 * node_base + ld).tolist())
                E_cols.extend([int(i)] * ld.size)
                E_vals.extend(wt.tolist())
        else:
            mats = standard
        mats = _supported(mats, p, own(k))
        nn = mats.n_nodes
        dofs = np.concatenate((2 * node_base + np.arange(2 * nn), [extra, extra + 1]))
        add(dofs, mats.K, mats.C, mats.M)
        extra += 2
        node_base += nn - 1
    if end_sleeper:
        unit = _supported(bay_matrices(p, standard_nodes(1)), p, own(k0 + n_bays))
        sub = np.array([0, 4, 5])  # rail w of node 0, sleeper, ballast
        dofs = np.array([2 * node_base, extra, extra + 1])
        Ku = unit.K[np.ix_(sub, sub)].copy()
        Ku[0, 0] = -Ku[0, 1]  # drop the beam element, keep the pad (k_p of that sleeper)
        Cu = unit.C[np.ix_(sub, sub)]
        Mu = unit.M[np.ix_(sub, sub)].copy()
        Mu[0, 0] = 0.0
        add(dofs, Ku, Cu, Mu)
        extra += 2
    n = extra
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    K, C, M = (sp.csc_matrix((np.concatenate(vals[m]), (r, c)), shape=(n, n)) for m in "KCM")

    free = np.ones(n, dtype=bool)
    if ends == "clamped":
        free[[0, 1, 2 * node_base, 2 * node_base + 1]] = False
    keep = np.flatnonzero(free)
    where = -np.ones(n, dtype=np.int64)
    where[keep] = np.arange(keep.size)
    K, C, M = (mat[keep][:, keep] for mat in (K, C, M))
    E_at = where[np.array(E_rows)]
    if np.any(E_at < 0):
        raise ValueError("a point lies on a clamped end of the finite track")
    E = sp.csc_matrix((E_vals, (E_at, E_cols)), shape=(keep.size, x.size))
    rhs = E.toarray().astype(complex)

    out = np.empty((f.size, x.size, x.size), dtype=complex)
    for i, w in enumerate(2.0 * np.pi * f):
        A = (K + 1j * w * C - w * w * M).tocsc()
        u = spla.splu(A).solve(rhs)
        out[i] = E.T @ u
    return out


def _supported(
    mats: BayMatrices, p: TrackParameters, values: Mapping[str, float] | None
) -> BayMatrices:
    """``mats`` (built with ``p``) with its sleeper's support changed to ``values``."""
    if values is None:
        return mats
    K, C, M = mats.K.copy(), mats.C.copy(), mats.M.copy()
    ws, wb = 2 * mats.n_nodes, 2 * mats.n_nodes + 1
    for i, j, k_name, c_name in ((0, ws, "k_p", "c_p"), (ws, wb, "k_b", "c_b")):
        for mat, name in ((K, k_name), (C, c_name)):
            d = float(values[name]) - getattr(p, name)
            mat[i, i] += d
            mat[j, j] += d
            mat[i, j] -= d
            mat[j, i] -= d
    K[wb, wb] += float(values["k_f"]) - p.k_f
    C[wb, wb] += float(values["c_f"]) - p.c_f
    M[ws, ws] += float(values["m_s"]) - p.m_s
    M[wb, wb] += float(values["m_b"]) - p.m_b
    return BayMatrices(K, C, M, mats.n_nodes, mats.scale)
