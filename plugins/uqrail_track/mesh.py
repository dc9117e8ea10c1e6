"""Beam meshes of the bays that hold load / response points.

Convention: x = 0 is on a sleeper; bay ``k`` spans ``k*L <= x < (k+1)*L`` and carries the
sleeper at its left end ``x = k*L``. Inside a bay, node coordinates are relative,
``s = (x - k*L) / L`` in ``[0, 1]``.

A bay without points has ``elements_per_bay`` equal elements. In a bay with points:

* each point gets a rail node, unless it lies within ``node_tolerance * L`` of a sleeper
  or of another point's node: a very short element would cost accuracy (its stiffness
  grows like 1/h³ and the condensation cancels it back to O(1); round-off grows roughly
  like ``eps / node_tolerance**4``). Such a point is read and loaded through the Hermite
  shape functions of the element it lies in. The error of that is at most the static
  clamped-element deflection ``d³/(3 EI)`` for a distance ``d`` (about 6e-9 of the point
  receptance at the default 1.09 mm); the round-off of the shortest element still made
  (``node_tolerance * L``) is about 2e-8: the default balances the two. (The infinite
  track condenses its bays without that cancellation next to the sleepers, see
  :func:`uqrail_track.cell.bay_condensation`, and stays below about 1e-9 at this length.)
* an equal-spacing interior node closer than a quarter element to a point's node is
  dropped, so no element gets shorter than 3/4 of the standard one because of it.

The same layout is used by the infinite (symplectic) and the finite FE track, so both
discretise the rail identically.
"""

from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "PositionLayout",
    "hermite_weights",
    "layout_positions",
    "position_dofs",
    "standard_nodes",
]

#: Default ``node_tolerance``, a fraction of L (2e-3 * 0.545 m = 1.09 mm).
DEFAULT_NODE_TOLERANCE = 2e-3
#: Relative distance under which a point counts as lying exactly on a node.
_COINCIDENT = 1e-12


def standard_nodes(elements_per_bay: int) -> NDArray[np.float64]:
    """Return the relative node coordinates of a bay with equal elements, shape (ne + 1,)."""
    return _standard_nodes(elements_per_bay).copy()


@lru_cache(maxsize=16)
def _standard_nodes(elements_per_bay: int) -> NDArray[np.float64]:
    """:func:`standard_nodes`, computed once per ``elements_per_bay`` (read-only)."""
    nodes = np.linspace(0.0, 1.0, elements_per_bay + 1)
    nodes.flags.writeable = False
    return nodes


def hermite_weights(zeta: NDArray[np.float64], h_rel: NDArray[np.float64]) -> NDArray[np.float64]:
    """Hermite cubic shape functions for the nondimensional DOFs ``(w/L, theta)``.

    Parameters
    ----------
    zeta : ndarray, shape (n,)
        Local coordinate in the element, 0 at its left node, 1 at its right node.
    h_rel : ndarray, shape (n,)
        Element length divided by L.

    Returns
    -------
    ndarray, shape (n, 4)
        ``w(x)/L = sum(weights * (w_1/L, theta_1, w_2/L, theta_2))``.
    """
    z = np.asarray(zeta, dtype=float)
    h = np.asarray(h_rel, dtype=float)
    return np.stack(
        (
            1.0 - 3.0 * z**2 + 2.0 * z**3,
            h * (z - 2.0 * z**2 + z**3),
            3.0 * z**2 - 2.0 * z**3,
            h * (z**3 - z**2),
        ),
        axis=-1,
    )


@dataclass(frozen=True)
class PositionLayout:
    """Where each point lies in the bay meshes.

    Attributes
    ----------
    bays : ndarray of int, shape (nb,)
        Sorted, distinct indices of the bays that hold at least one point.
    nodes : tuple of ndarray
        ``nodes[b]``: relative node coordinates (from 0 to 1, increasing) of bay ``bays[b]``.
    bay_of_position : ndarray of int, shape (n,)
        For each point, its bay as an index into ``bays``.
    node_of_position : ndarray of int, shape (n,)
        For each point, the node it sits on (``zeta == 0``) or the left node of the element
        it lies in; 0 is the sleeper.
    zeta_of_position : ndarray, shape (n,)
        Local coordinate of the point in that element, in ``[0, 1)``; 0 means on the node.
    """

    bays: NDArray[np.int64]
    nodes: tuple[NDArray[np.float64], ...]
    bay_of_position: NDArray[np.int64]
    node_of_position: NDArray[np.int64]
    zeta_of_position: NDArray[np.float64]


def layout_positions(
    positions_m: NDArray[np.float64],
    L: float,
    elements_per_bay: int,
    node_tolerance: float = DEFAULT_NODE_TOLERANCE,
) -> PositionLayout:
    """Place points on the rail mesh.

    Parameters
    ----------
    positions_m : ndarray, shape (n,)
        Positions along the rail, m (x = 0 on a sleeper).
    L : float
        Sleeper spacing, m.
    elements_per_bay : int
        Number of equal elements in a bay without points.
    node_tolerance : float
        Fraction of ``L``: a point closer than this to a sleeper or to another point's node
        gets no node of its own (see the module docstring).

    Returns
    -------
    PositionLayout
    """
    if not 0.0 <= node_tolerance <= 0.05:
        raise ValueError(f"node_tolerance must be in [0, 0.05], got {node_tolerance!r}")
    q = np.asarray(positions_m, dtype=float) / L
    bay = np.floor(q).astype(np.int64)
    s = q - bay
    up = s >= 1.0 - _COINCIDENT
    bay[up] += 1
    s[up] = 0.0
    s[s <= _COINCIDENT] = 0.0

    # a handful of points as a rule: plain Python on floats, the same IEEE operations
    bay_list = bay.tolist()
    s_list = s.tolist()
    distinct = sorted(set(bay_list))
    index = {k: b for b, k in enumerate(distinct)}
    bay_of_position = [index[k] for k in bay_list]
    members: list[list[int]] = [[] for _ in distinct]
    for i, b in enumerate(bay_of_position):
        members[b].append(i)
    standard = _standard_nodes(elements_per_bay)
    interior = standard[1:-1].tolist()
    min_gap = 0.25 / elements_per_bay
    nodes: list[NDArray[np.float64]] = []
    node_of_position = [0] * q.size
    zeta_of_position = [0.0] * q.size
    for mine in members:
        own: list[float] = []
        for v in sorted(s_list[i] for i in mine):
            if v < node_tolerance or v > 1.0 - node_tolerance:
                continue
            if own and v - own[-1] < max(node_tolerance, _COINCIDENT):
                continue
            own.append(v)
        if own:
            kept = [c for c in interior if min(abs(c - v) for v in own) >= min_gap]
            grid = [0.0, *sorted(kept + own), 1.0]
            nodes.append(np.array(grid))
        else:
            grid = standard.tolist()
            nodes.append(standard.copy())
        for i in mine:
            v = s_list[i]
            left = min(max(bisect_right(grid, v) - 1, 0), len(grid) - 2)
            zeta = (v - grid[left]) / (grid[left + 1] - grid[left])
            if zeta >= 1.0 - _COINCIDENT:
                left += 1
                zeta = 0.0
            elif zeta <= _COINCIDENT:
                zeta = 0.0
            node_of_position[i] = left
            zeta_of_position[i] = zeta
    return PositionLayout(
        np.array(distinct, dtype=np.int64),
        tuple(nodes),
        np.array(bay_of_position, dtype=np.int64),
        np.array(node_of_position, dtype=np.int64),
        np.array(zeta_of_position, dtype=float),
    )


def position_dofs(layout: PositionLayout, i: int) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Rail DOFs of its bay that point ``i`` is read and loaded through, and their weights.

    Parameters
    ----------
    layout : PositionLayout
        The layout.
    i : int
        Index of the point.

    Returns
    -------
    dofs : ndarray of int
        Local rail DOF indices of the bay (``2 j`` is ``w_j``, ``2 j + 1`` is ``theta_j``).
    weights : ndarray
        Weights for the nondimensional DOFs ``(w/L, theta)``; multiply the ``theta`` weights
        by ``L`` for physical DOFs ``(w, theta)``.
    """
    b = layout.bay_of_position[i]
    n = int(layout.node_of_position[i])
    zeta = float(layout.zeta_of_position[i])
    if zeta == 0.0:
        return np.array([2 * n]), np.array([1.0])
    nodes = layout.nodes[b]
    h = nodes[n + 1] - nodes[n]
    return np.arange(2 * n, 2 * n + 4), hermite_weights(np.array(zeta), np.array(h))
