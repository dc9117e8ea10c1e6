"""Receptance of the infinite track with a non-uniform zone, by the symplectic chain.

The zone's bays (each with its own sleeper support, :class:`~uqrail_track.zones.ZoneSupports`)
and the bays that hold load points are condensed onto their interfaces as in
:func:`uqrail_track.symplectic.receptance`; the zone is closed at each end by the exact
dynamic stiffness of a semi-infinite periodic track, ``P_beta`` of the track behind it
(``x -> -inf``) and ``P_alpha`` of the track ahead, from the decaying waves of that
track's cell (:func:`~uqrail_track.symplectic.wave_basis_from_blocks`); uniform stretches
of plain cells between points outside the zone are replaced by their two-interface
stiffness (:func:`~uqrail_track.symplectic.segment_stiffness`), and so are runs of zone
sleepers of one support, from that support's waves. The interfaces form a
block tridiagonal chain, solved by one block ``L D L^T`` sweep. Everything is batched over
(parameter set, frequency) entries; the loops run over the bays of the chain.

A zone whose sleepers all equal the periodic track's gives the periodic receptance back to
round-off; the sum of the sleeper forces balances the load at low frequency.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import as_frequencies, as_parameters, as_positions
from .cell import _BayCondenser, support_stiffness_of
from .mesh import DEFAULT_NODE_TOLERANCE, layout_positions, position_dofs, standard_nodes
from .parameters import TrackParameters
from .symplectic import _ChainWaves, _inv2, _mm
from .zones import SUPPORT_PARAMETERS, ZoneSupports

__all__ = ["ZONE_BUDGET", "receptance_zoned"]

ComplexArray = NDArray[np.complex128]

#: Most (set, frequency, explicit sleeper) entries of one batch (memory grows with it).
ZONE_BUDGET = 2**21
#: Fewest bays of one support in a row taken as one stretch of plain cells.
_MIN_RUN = 4


def receptance_zoned(
    frequency_hz: ArrayLike,
    positions_m: ArrayLike,
    params: TrackParameters | None,
    supports: ZoneSupports,
    rail: Mapping[str, ArrayLike] | None = None,
    *,
    node_tolerance: float = DEFAULT_NODE_TOLERANCE,
    budget: int = ZONE_BUDGET,
) -> ComplexArray:
    """Rail receptance of the infinite track with a zone, at many parameter sets at once.

    Parameters
    ----------
    frequency_hz : array_like, shape (nf,)
        Frequencies, Hz (>= 0).
    positions_m : array_like, shape (n,)
        Points along the rail, m (``x = 0`` on a sleeper), anywhere over the zone or off it.
    params : TrackParameters or None
        The geometry (``L``, ``elements_per_bay``) and the rail (``EI``, ``m_r``) unless
        ``rail`` gives them; Table 1 when ``None``.
    supports : ZoneSupports
        The support of every sleeper in each of ``n_sets`` sets
        (:func:`~uqrail_track.zones.resolve_supports`).
    rail : mapping of str to array_like, optional
        ``EI`` and/or ``m_r`` per set, shape (n_sets,); ``params``' where not given.
    node_tolerance : float
        As in :func:`uqrail_track.receptance`.
    budget : int
        Most (set, frequency, explicit sleeper) entries per batch.

    Returns
    -------
    ndarray, shape (n_sets, nf, n, n), complex
        ``alpha[s, f, i, j]``, m/N, the conventions of :func:`uqrail_track.receptance`.
    """
    p = as_parameters(params)
    f = as_frequencies(frequency_hz)
    x = as_positions(positions_m)
    n_sets = supports.left["k_p"].shape[0]
    rail = dict(rail or {})
    EI = np.broadcast_to(np.asarray(rail.get("EI", p.EI), dtype=float), (n_sets,))
    m_r = np.broadcast_to(np.asarray(rail.get("m_r", p.m_r), dtype=float), (n_sets,))
    per_frequency = supports.n_z + 1
    if f.size > 1 and f.size * per_frequency > budget:  # a long grid: in frequency chunks
        size = max(1, int(budget) // per_frequency)
        parts = [
            receptance_zoned(
                f[i : i + size], x, p, supports, rail, node_tolerance=node_tolerance, budget=budget
            )
            for i in range(0, f.size, size)
        ]
        return np.concatenate(parts, axis=1)
    omega = 2.0 * np.pi * f
    chain = _ZoneChain(x, p, supports, node_tolerance)
    ratio = (m_r / EI) / (p.m_r / p.EI)
    scale = p.L**3 / EI
    shared = bool(np.all(ratio == 1.0))
    rail_once = (
        _BayCondenser(omega, p, support=np.zeros(f.size)).many(chain.todo) if shared else None
    )
    out = np.empty((n_sets, f.size, x.size, x.size), dtype=complex)
    step = max(1, int(budget) // max(1, f.size * (supports.n_z + 1)))
    for start in range(0, n_sets, step):
        sl = slice(start, min(n_sets, start + step))
        count = sl.stop - sl.start
        if rail_once is not None:
            condensed = [tuple(np.tile(a, count) for a in parts) for parts in rail_once]
        else:
            stretch = 1.0 / np.sqrt(ratio[sl])
            w = (omega[None, :] / stretch[:, None]).ravel()
            condenser = _BayCondenser(
                w, p, support=np.zeros(w.size), stretch=np.repeat(stretch, f.size)
            )
            condensed = condenser.many(chain.todo)
        per_entry = np.repeat(scale[sl], f.size)
        alpha = chain.sweep(omega, condensed, supports, sl, per_entry)
        alpha = alpha.reshape(x.size, x.size, count, f.size).transpose(2, 3, 0, 1)
        out[sl] = alpha * scale[sl, None, None, None]
    return out


def _support(
    omega: NDArray[np.float64], values: Mapping[str, NDArray[np.float64]], per_entry: NDArray
) -> ComplexArray:
    """Nondimensional support stiffness, values of shape (count, ...) against omega (nf,):
    shape (..., count * nf)."""
    v = {k: np.moveaxis(np.asarray(values[k]), 0, -1)[..., None] for k in SUPPORT_PARAMETERS}
    s = support_stiffness_of(omega, v)  # (..., count, nf)
    return s.reshape(*s.shape[:-2], -1) * per_entry


class _ZoneChain:
    """The bays of the chain for one set of points and one zone layout."""

    def __init__(
        self, x: NDArray[np.float64], p: TrackParameters, supports: ZoneSupports, tol: float
    ) -> None:
        self.n_points = x.size
        lay = layout_positions(x, p.L, p.elements_per_bay, tol)
        self.todo: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = [
            (standard_nodes(p.elements_per_bay), np.zeros((2 * (p.elements_per_bay + 1), 0)))
        ]
        self.points: dict[int, tuple[int, NDArray[np.int64]]] = {}  # bay: (todo, columns)
        for b, k in enumerate(lay.bays.tolist()):
            members = np.flatnonzero(lay.bay_of_position == b)
            nodes = lay.nodes[b]
            E = np.zeros((2 * nodes.size, members.size))
            for col, i in enumerate(members):
                dofs, wt = position_dofs(lay, int(i))
                E[dofs, col] += wt
            self.points[k] = (len(self.todo), members)
            self.todo.append((nodes, E))
        k_a, n_z = supports.first_bay, supports.n_z
        k_b = k_a + n_z - 1
        bays = sorted({*(k for k in self.points if k < k_a or k > k_b), *range(k_a, k_b + 1)})
        # the chain: ("bay", k) and ("stretch", side, cells) in track order
        self.items: list[tuple] = []
        for i, k in enumerate(bays):
            if i and k > bays[i - 1] + 1:
                side = "left" if k - 1 < k_a else "right"
                self.items.append(("stretch", side, k - bays[i - 1] - 1))
            side = "left" if k < k_a else ("right" if k > k_b else "zone")
            self.items.append(("bay", side, k))
        self.first_bay = k_a
        self.items = self._runs(self.items, supports)

    def _runs(self, items: list[tuple], supports: ZoneSupports) -> list[tuple]:
        """``items`` with each run of at least :data:`_MIN_RUN` unloaded zone bays of one
        support (in every set) replaced by a stretch of plain cells of that support,
        ``("stretch", ("run", column), cells)``: a uniform soft zone costs one wave split."""
        if supports.n_z < _MIN_RUN:
            return items
        stack = np.stack([supports.bays[k] for k in SUPPORT_PARAMETERS])
        repeats = np.all(stack[:, :, 1:] == stack[:, :, :-1], axis=(0, 1))  # bay c+1 as c
        out: list[tuple] = []
        run: list[tuple] = []

        def flush() -> None:
            if len(run) >= _MIN_RUN:
                out.append(("stretch", ("run", run[0][2] - self.first_bay), len(run)))
            else:
                out.extend(run)
            run.clear()

        for item in items:
            plain = item[0] == "bay" and item[1] == "zone" and item[2] not in self.points
            if not plain:
                flush()
                out.append(item)
                continue
            if run and not repeats[item[2] - self.first_bay - 1]:
                flush()
            run.append(item)
        flush()
        return out

    def sweep(
        self,
        omega: NDArray[np.float64],
        condensed: list[tuple[ComplexArray, NDArray, NDArray]],
        supports: ZoneSupports,
        sl: slice,
        per_entry: NDArray[np.float64],
    ) -> ComplexArray:
        """Nondimensional receptance, shape (n, n, count * nf), of the sets ``sl``."""
        n = self.n_points
        G = condensed[0][0]
        n_e = G.shape[-1]
        # the two semi-infinite tracks: the standard bay on each side's support
        side_support = {
            s: _support(omega, {k: v[sl] for k, v in getattr(supports, s).items()}, per_entry)
            for s in ("left", "right")
        }
        same = all(
            np.array_equal(supports.left[k][sl], supports.right[k][sl]) for k in SUPPORT_PARAMETERS
        )
        waves = {}
        for s in ("left", "right"):
            if s == "right" and same:
                waves[s] = waves["left"]
                continue
            waves[s] = _ChainWaves.of_bay(G, side_support[s])
        # the support of the zone's sleepers that stand as bays, and of each run's
        zone_support = {}
        if supports.n_z:
            used = sorted(
                {it[2] - self.first_bay for it in self.items if it[0] == "bay" and it[1] == "zone"}
                | {it[1][1] for it in self.items if it[0] == "stretch" and isinstance(it[1], tuple)}
            )
            values = {k: v[sl][:, used] for k, v in supports.bays.items()}
            zone_support = dict(zip(used, _support(omega, values, per_entry), strict=True))
        for it in self.items:  # the waves of each run of one support inside the zone
            if it[0] == "stretch" and it[1] not in waves:
                waves[it[1]] = _ChainWaves.of_bay(G, zone_support[it[1][1]])
        stretches: dict = {s: [] for s in waves}
        for it in self.items:
            if it[0] == "stretch":
                stretches[it[1]].append(it[2])
        segments = {s: iter(waves[s].segments(c)) if c else iter(()) for s, c in stretches.items()}

        alpha = np.zeros((n, n, n_e), dtype=complex)
        # pieces: (aa, ab, ba, bb, loads, columns)
        pieces = []
        for item in self.items:
            if item[0] == "stretch":
                H = next(segments[item[1]])
                pieces.append((H[:2, :2], H[:2, 2:], H[2:, :2], H[2:, 2:], None, None))
                continue
            _, side, k = item
            source, cols = self.points.get(k, (0, None))
            H, F, R = condensed[source]
            aa = H[:2, :2].copy()
            aa[0, 0] += side_support[side] if side != "zone" else zone_support[k - self.first_bay]
            if cols is None:
                F = None
            else:
                alpha[cols[:, None], cols[None, :]] += R
            pieces.append((aa, H[:2, 2:], H[2:, :2], H[2:, 2:], F, cols))

        # what lies right of the last loaded piece acts on its right interface through its
        # Schur complement alone: a backward sweep of 2 x 2 pivots, no load columns
        loaded = max(j for j, piece in enumerate(pieces) if piece[4] is not None)
        right = waves["right"].P_alpha
        for aa, ab, ba, bb, _, _ in reversed(pieces[loaded + 1 :]):
            right = aa - _mm(ab, _mm(_inv2(bb + right), ba))
        pieces = pieces[: loaded + 1]
        last = len(pieces)
        D = waves["left"].P_beta + pieces[0][0]
        Ft = np.zeros((2, n, n_e), dtype=complex)
        active = pieces[0][4] is not None
        if active:
            Ft[:, pieces[0][5]] += pieces[0][4][:2]
        for j in range(last):
            _, ab, ba, bb, F, cols = pieces[j]
            D_inv = _inv2(D)
            D_next = bb - _mm(ba, _mm(D_inv, ab))
            D_next += right if j + 1 == last else pieces[j + 1][0]
            if active:
                Z = _mm(D_inv, Ft)
                alpha += _mm(Ft.swapaxes(0, 1), Z)
                Ft = -_mm(ba, Z)
            if F is not None:
                Ft[:, cols] += F[2:]
                active = True
            if j + 1 < last and pieces[j + 1][4] is not None:
                Ft[:, pieces[j + 1][5]] += pieces[j + 1][4][:2]
                active = True
            D = D_next
        alpha += _mm(Ft.swapaxes(0, 1), _mm(_inv2(D), Ft))
        return alpha
