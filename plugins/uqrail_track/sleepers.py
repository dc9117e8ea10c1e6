"""Responses under the sleepers of the periodic track: pad force, sleeper displacement and
ballast force per unit force on the rail.

Sleepers are counted from the foremost contact towards the rear: sleeper ``n`` stands at
``x = −n L`` (``x = 0`` the sleeper from which ``[contact] first_contact_position`` is
measured), as the zones of a track count them.

With loads on the rail only, a sleeper and the ballast mass under it move with the rail
over the sleeper: their equations (sleeper ``w_s``, ballast mass ``w_b``, rail over the
sleeper ``w_r``, ``z = k + iωc``)

``(z_p + z_b − ω² m_s) w_s − z_b w_b = z_p w_r``,  ``(z_b + z_f − ω² m_b) w_b = z_b w_s``

give ``w_s = z_p w_r / d_s`` with ``d_s = z_p + z_b − ω² m_s − z_b² / d_b``,
``d_b = z_b + z_f − ω² m_b`` (the Schur complements of
:func:`~uqrail_track.cell.support_stiffness_of`), ``w_b = z_b w_s / d_b``, the pad force
(compression +) ``z_p (w_s − w_r)`` and the ballast force ``z_b (w_b − w_s)``. So each
quantity is a ratio of the sleeper's support times the rail's displacement over the
sleeper, which the receptance gives at the sleeper's position: the transfer is the
receptance between the sleepers and the load points, row by row times that ratio
(:func:`transfer_rows`). The pad force is ``−k_s(ω) w_r``, ``k_s`` the support stiffness.
A track whose sleepers differ (a zone) gives each sleeper's own support.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import as_frequencies, as_parameters, as_positions
from .cell import support_impedances
from .mesh import DEFAULT_NODE_TOLERANCE
from .parameters import SUPPORT_PARAMETERS, TrackParameters
from .symplectic import _parameter_sets, receptance, receptance_sets

__all__ = [
    "SLEEPER_QUANTITIES",
    "SUPPORT_PARAMETERS",
    "nearest_sleepers",
    "sleeper_positions",
    "sleeper_transfer",
    "support_transfer_of",
    "transfer_rows",
]

ComplexArray = NDArray[np.complex128]

#: The quantities under a sleeper, in the order :func:`support_transfer_of` gives them.
SLEEPER_QUANTITIES: tuple[str, ...] = ("pad_force", "sleeper_displacement", "ballast_force")


def nearest_sleepers(positions_m: ArrayLike, L: float) -> NDArray[np.int64]:
    """Sleeper ``n`` (at ``x = −n L``) nearest each point; the one towards the rear (larger
    ``n``) for a point exactly mid-bay.

    Parameters
    ----------
    positions_m : array_like, shape (n,)
        Points along the rail, m.
    L : float
        Sleeper spacing, m.

    Returns
    -------
    ndarray of int, shape (n,)
    """
    x = as_positions(positions_m)
    return np.floor(-x / L + 0.5).astype(np.int64)


def support_transfer_of(
    omega: ArrayLike, values: Mapping[str, ArrayLike]
) -> dict[str, ComplexArray]:
    """Each quantity under a sleeper per unit displacement of the rail over it.

    Parameters
    ----------
    omega : array_like
        Circular frequencies, rad/s.
    values : mapping of str to array_like
        ``k_p``, ``c_p``, ``k_b``, ``c_b``, ``k_f``, ``c_f``, ``m_s``, ``m_b`` (SI), each
        broadcasting against ``omega``.

    Returns
    -------
    dict of str to ndarray
        ``pad_force`` (N/m, compression +), ``sleeper_displacement`` (m/m, upward +) and
        ``ballast_force`` (N/m, compression +), of the broadcast shape.
    """
    z_p, z_b, d_b, d_s = support_impedances(np.asarray(omega, dtype=float), values)
    w_s = z_p / d_s
    w_b = z_b * w_s / d_b
    return {
        "pad_force": z_p * (w_s - 1.0),
        "sleeper_displacement": w_s,
        "ballast_force": z_b * (w_b - w_s),
    }


def sleeper_positions(sleepers: ArrayLike, L: float) -> NDArray[np.float64]:
    """Position of each sleeper ``n``, ``x = −n L``, m."""
    return -L * np.asarray(sleepers, dtype=float)


def transfer_rows(
    alpha: ComplexArray,
    n_points: int,
    omega: ArrayLike,
    requests: Sequence[tuple[str, int]],
    sleepers: Sequence[int],
    supports: Mapping[str, ArrayLike],
) -> ComplexArray:
    """The transfer to the quantities under sleepers from the receptance that reaches them.

    Parameters
    ----------
    alpha : ndarray, shape (n_sets, nf, n_points + n_s, n_points + n_s)
        Receptance between the load points, then the sleepers (in the order of
        ``sleepers``), m/N.
    n_points : int
        Number of load points.
    omega : array_like, shape (nf,)
        Circular frequencies, rad/s.
    requests : sequence of (str, int)
        A quantity of :data:`SLEEPER_QUANTITIES` and a sleeper of ``sleepers`` per row.
    sleepers : sequence of int
        The sleepers ``alpha`` reaches, distinct.
    supports : mapping of str to array_like
        ``k_p``, ``c_p``, ``k_b``, ``c_b``, ``k_f``, ``c_f``, ``m_s``, ``m_b`` of each
        sleeper (SI), shape (n_sets, n_s) or broadcasting to it.

    Returns
    -------
    ndarray, shape (n_sets, nf, n_r, n_points), complex
        Row ``r``: quantity ``requests[r][0]`` under sleeper ``requests[r][1]`` per unit
        upward force at each point; a displacement upward positive (m/N), a force
        compression positive (N/N).
    """
    for quantity, _ in requests:
        if quantity not in SLEEPER_QUANTITIES:
            raise ValueError(
                f"{quantity!r} is not a quantity under a sleeper; those are "
                f"{', '.join(SLEEPER_QUANTITIES)}"
            )
    row = {int(k): i for i, k in enumerate(sleepers)}
    w = np.asarray(omega, dtype=float)[None, :, None]
    # (n_sets, nf, n_s): each sleeper's ratios at each frequency
    ratio = support_transfer_of(
        w, {k: np.asarray(supports[k], dtype=float)[..., None, :] for k in SUPPORT_PARAMETERS}
    )
    rail = alpha[..., n_points:, :n_points]  # (n_sets, nf, n_s, n): the rail over the sleepers
    out = np.empty((alpha.shape[0], w.shape[1], len(requests), n_points), dtype=complex)
    for r, (quantity, k) in enumerate(requests):
        i = row[int(k)]
        ratio_q = np.broadcast_to(ratio[quantity], (alpha.shape[0], w.shape[1], len(row)))
        out[:, :, r] = ratio_q[:, :, i, None] * rail[:, :, i]
    return out


def sleeper_transfer(
    frequency_hz: ArrayLike,
    positions_m: ArrayLike,
    requests: Sequence[tuple[str, int]],
    params: TrackParameters | None = None,
    values: Mapping[str, ArrayLike] | None = None,
    *,
    node_tolerance: float = DEFAULT_NODE_TOLERANCE,
) -> ComplexArray:
    """Quantities under sleepers of the infinite periodic track per unit force on the rail.

    Parameters
    ----------
    frequency_hz : array_like, shape (nf,)
        Frequencies, Hz (>= 0).
    positions_m : array_like, shape (n,)
        Points of the forces along the rail, m (x = 0 on a sleeper).
    requests : sequence of (str, int)
        A quantity of :data:`SLEEPER_QUANTITIES` and a sleeper ``n`` (at ``x = −n L``) per
        row.
    params : TrackParameters, optional
        Track parameters; Table 1 when omitted.
    values : mapping of str to array_like, optional
        Parameter sets, as for :func:`~uqrail_track.symplectic.receptance_sets`.
    node_tolerance : float
        As in :func:`~uqrail_track.symplectic.receptance`.

    Returns
    -------
    ndarray, shape (nf, n_r, n) or, with ``values``, (n_sets, nf, n_r, n), complex
        As :func:`transfer_rows` gives it.

    Raises
    ------
    ValueError
        For an unknown quantity, and as :func:`~uqrail_track.symplectic.receptance_sets`.
    """
    p = as_parameters(params)
    f = as_frequencies(frequency_hz)
    x = as_positions(positions_m)
    sleepers = sorted({int(k) for _, k in requests})
    points = np.concatenate((x, sleeper_positions(sleepers, p.L)))
    if values is None:
        alpha = receptance(f, points, p, node_tolerance=node_tolerance)[None]
        sets = {k: np.array([float(getattr(p, k))]) for k in SUPPORT_PARAMETERS}
    else:
        alpha = receptance_sets(f, points, p, values, node_tolerance=node_tolerance)
        sets = _parameter_sets(p, values)
    supports = {k: sets[k][:, None] for k in SUPPORT_PARAMETERS}
    out = transfer_rows(alpha, x.size, 2.0 * np.pi * f, requests, sleepers, supports)
    return out[0] if values is None else out
