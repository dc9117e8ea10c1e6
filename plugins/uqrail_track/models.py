"""The track numerics as uqrail track plugins."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import numpy as np

from uqrail.errors import ValidationError
from uqrail.interfaces import ModelParameter, TrackModel
from uqrail.suggest import unknown_name_message

from .cell import ClampedBayResonance
from .finite_fe import bays_around, centre_bay, finite_span, receptance_finite
from .mesh import layout_positions
from .parameters import CELL_PARAMETER_INFO, CELL_PARAMETERS, GEOMETRY, TrackParameters
from .rigid import receptance_rigid
from .sleepers import (
    SLEEPER_QUANTITIES,
    SUPPORT_PARAMETERS,
    nearest_sleepers,
    sleeper_positions,
    transfer_rows,
)
from .symplectic import receptance, receptance_sets
from .zone_chain import receptance_zoned
from .zoned import ZonedTrack
from .zones import _span

__all__ = ["FiniteFETrack", "PeriodicSymplecticTrack", "RigidTrack"]


def _track_parameters(parameters: Mapping[str, float] | None) -> TrackParameters:
    fields = {f.name for f in dataclasses.fields(TrackParameters)}
    for key in parameters or {}:
        if key not in fields:
            raise ValidationError(unknown_name_message("track parameter", key, fields))
    try:
        return TrackParameters(**dict(parameters or {}))
    except (TypeError, ValueError) as exc:
        raise ValidationError(f"track parameters: {exc}") from exc


class _CellTrack(TrackModel):
    """A track built of the cell of :class:`~uqrail_track.parameters.TrackParameters`: its
    parameters (all but the geometry) are declared, and so may be uncertain."""

    track_parameters_: TrackParameters

    def parameter_table(self) -> Sequence[ModelParameter]:
        """The cell's masses, stiffnesses, dampings and rail rigidity at this track's values
        (a damping set to 0 is declared non-positive, so that it may stay 0)."""
        p = self.track_parameters_
        return tuple(
            ModelParameter(name, getattr(p, name), units, long_name, getattr(p, name) > 0)
            for name, (units, long_name) in CELL_PARAMETER_INFO.items()
        )

    def check_uncertain(self, name: str) -> None:
        """Refuse the geometry (``L``) and the mesh (``elements_per_bay``)."""
        if name in GEOMETRY:
            raise ValidationError(
                f"track parameter {name} cannot be uncertain: {GEOMETRY[name]}; give its "
                f"nominal value in [track] parameters"
            )

    def _sets(self, values: Mapping[str, np.ndarray]) -> list[TrackParameters]:
        """One :class:`TrackParameters` per set (for a track solved set by set)."""
        n = next(iter(values.values())).size
        try:
            return [
                dataclasses.replace(
                    self.track_parameters_, **{k: float(v[i]) for k, v in values.items()}
                )
                for i in range(n)
            ]
        except ValueError as exc:
            raise ValidationError(f"track {self.name!r}: {exc}") from exc

    def track_responses(self) -> frozenset[str]:
        """The rail's displacement at the contacts, and the pad force, sleeper displacement
        and ballast force under any sleeper (:mod:`uqrail_track.sleepers`)."""
        return frozenset({"rail_displacement", *SLEEPER_QUANTITIES})

    def nearest_sleepers(self, positions: np.ndarray) -> np.ndarray:
        """Sleeper ``n`` (at ``x = −n L``: counted from the foremost contact towards the
        rear) nearest each position; the one towards the rear for a position exactly
        mid-bay."""
        return nearest_sleepers(positions, self.track_parameters_.L)

    def _sleeper_supports(
        self, sleepers: Sequence[int], values: Mapping[str, np.ndarray] | None
    ) -> dict[str, np.ndarray]:
        """The support (``k_p``, ``c_p``, ``k_b``, ``c_b``, ``k_f``, ``c_f``, ``m_s``,
        ``m_b``) of each sleeper, shape (n_sets, n_s): the track's at every sleeper (a track
        whose sleepers differ gives each its own)."""
        p = self.track_parameters_
        return {
            k: (
                np.full((1, 1), float(getattr(p, k)))
                if values is None
                else np.asarray(values[k], dtype=float)[:, None]
            )
            for k in SUPPORT_PARAMETERS
        }

    def _transfer(
        self,
        frequency: np.ndarray,
        positions: np.ndarray,
        requests: tuple[tuple[str, int], ...],
        values: Mapping[str, np.ndarray] | None,
    ) -> np.ndarray:
        """The track's own receptance from the positions to the sleepers, times each
        sleeper's ratio of a quantity to the rail over it
        (:func:`~uqrail_track.sleepers.transfer_rows`)."""
        return self._receptance_and_transfer(frequency, positions, requests, values)[1]

    def _receptance_and_transfer(
        self,
        frequency: np.ndarray,
        positions: np.ndarray,
        requests: tuple[tuple[str, int], ...],
        values: Mapping[str, np.ndarray] | None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The receptance at the positions and the sleepers in one computation: its block
        between the positions, and the transfer from its rows at the sleepers."""
        n = positions.size
        sleepers = sorted({k for _, k in requests})
        points = np.concatenate((positions, sleeper_positions(sleepers, self.track_parameters_.L)))
        try:
            alpha = self._receptance_with_sleepers(frequency, points, n, values)
            out = transfer_rows(
                alpha,
                n,
                2.0 * np.pi * frequency,
                requests,
                sleepers,
                self._sleeper_supports(sleepers, values),
            )
        except ValueError as exc:  # a sleeper beyond a finite track, say
            raise ValidationError(f"track {self.name!r}: {exc}") from exc
        alpha = np.ascontiguousarray(alpha[..., :n, :n])
        return (alpha[0], out[0]) if values is None else (alpha, out)

    def _receptance_with_sleepers(
        self,
        frequency: np.ndarray,
        points: np.ndarray,
        n: int,
        values: Mapping[str, np.ndarray] | None,
    ) -> np.ndarray:
        """The receptance between ``points`` (the ``n`` contacts, then sleepers), shape
        (n_sets, n_freq, n_p, n_p); one set at the nominal values."""
        if values is None:
            return np.asarray(self._receptance(frequency, points))[None]
        return np.asarray(self._parametric_receptance(frequency, points, values))


class PeriodicSymplecticTrack(ZonedTrack, _CellTrack):
    """Infinite periodic ballasted track by the symplectic method (section 3.2).

    Rail pair as one Euler–Bernoulli beam on pads, sleepers, ballast masses
    and subgrade springs, one cell per sleeper bay (Table 1 defaults, as
    printed); a beam node at every load point.

    Parameters
    ----------
    parameters : mapping of str to float, optional
        Overrides of :class:`~uqrail_track.parameters.TrackParameters`
        (``EI``, ``m_r``, ``L``, ``m_s``, ``m_b``, ``k_p``, ``c_p``, ``k_b``,
        ``c_b``, ``k_f``, ``c_f``, ``elements_per_bay``), SI units. All but ``L`` and
        ``elements_per_bay`` may be uncertain (``track.k_p`` in a study); the receptance at
        many parameter sets is one batched computation
        (:func:`~uqrail_track.symplectic.receptance_sets`).
    zones : list of dict, optional
        Non-uniform zones (``[[track.zones]]`` in a study): sleepers whose support differs
        from the periodic track's, each entry ``sleepers = [i, ...]`` or ``first = i``
        and/or ``last = j`` (sleeper indices counted from the foremost contact towards
        the rear, sleeper ``n`` at ``x = -n L``; a missing ``first`` or ``last`` leaves
        the zone without end on that side), with ``factors = {k_b = 0.3, ...}`` (on the
        track's values, uncertain or not; one per sleeper for a ramp) and/or
        ``values = {k_p = 5e7, ...}`` (SI) for any of ``k_p``, ``c_p``, ``k_b``, ``c_b``,
        ``k_f``, ``c_f``, ``m_s``, ``m_b``. Overlapping zones multiply their factors. The
        zone's bays are embedded exactly between the two semi-infinite periodic tracks
        (:func:`~uqrail_track.zone_chain.receptance_zoned`).
    fields : list of dict, optional
        Random fields (``[[track.fields]]``): a support parameter of the sleepers
        ``first..last`` times a random factor field of the given ``marginal`` law (a table
        like an ``[[uncertain]]`` law, mean 1 by default), ``correlation``
        (``"exponential"``, default, or ``"squared-exponential"``) and correlation
        ``length`` (m), discretised by Karhunen-Loeve to ``captured_variance`` (default
        0.95) and scaled to unit variance at each sleeper, so that the factor has the
        ``marginal`` law exactly there. Its KL variables are the parameters
        ``field_<parameter>[j]``, standard normal, uncertain by themselves under any
        method that propagates uncertainty.
        See :mod:`uqrail_track.fields`.
    """

    name = "periodic-symplectic"
    description = "Infinite periodic ballasted track, symplectic transfer-matrix method"

    def __init__(
        self,
        parameters: dict[str, float] | None = None,
        zones: list[dict] | None = None,
        fields: list[dict] | None = None,
    ) -> None:
        self.parameters = parameters
        self.zones = zones
        self.fields = fields
        self.track_parameters_ = _track_parameters(parameters)
        self._set_zones(zones, fields)

    def _receptance(self, frequency: np.ndarray, positions: np.ndarray) -> np.ndarray:
        if self.zoned:
            return self._zoned_receptance(frequency, positions, {})[0]
        try:
            return receptance(frequency, positions, self.track_parameters_)
        except ClampedBayResonance as exc:
            raise ValidationError(f"track {self.name!r}: {exc}") from exc

    def _parametric_receptance(
        self, frequency: np.ndarray, positions: np.ndarray, values: Mapping[str, np.ndarray]
    ) -> np.ndarray:
        if self.zoned:
            return self._zoned_receptance(frequency, positions, values)
        try:
            return receptance_sets(frequency, positions, self.track_parameters_, values)
        except ValueError as exc:  # a clamped-bay resonance or a damping below 0
            raise ValidationError(f"track {self.name!r}: {exc}") from exc

    def _zoned_receptance(
        self, frequency: np.ndarray, positions: np.ndarray, values: Mapping[str, np.ndarray]
    ) -> np.ndarray:
        """The receptance with the zones, shape (n_sets, nf, n, n)."""
        supports = self.zone_supports(values)
        rail = {k: values[k] for k in ("EI", "m_r") if k in values}
        try:
            return receptance_zoned(frequency, positions, self.track_parameters_, supports, rail)
        except ValueError as exc:  # a clamped-bay resonance
            raise ValidationError(f"track {self.name!r}: {exc}") from exc


class FiniteFETrack(ZonedTrack, _CellTrack):
    """A finite track of ``n_bays`` identical cells, solved with scipy.sparse.

    Parameters
    ----------
    parameters : mapping of str to float, optional
        Overrides of the cell parameters, as for ``periodic-symplectic`` (the same may be
        uncertain; the receptance is then solved set by set).
    n_bays : int
        Number of sleeper bays (the loads sit near the middle).
    ends : {"free", "clamped"}
        Boundary condition at both ends of the rail.
    zones : list of dict, optional
        Non-uniform zones, as for ``periodic-symplectic`` (sleeper ``n`` at ``x = -n L``);
        every sleeper a zone lists must lie on the finite track, and a zone without end
        runs to the track's end.
    fields : list of dict, optional
        Random fields, as for ``periodic-symplectic``; on the finite track too, every
        sleeper of a field on it. A zone or field off the track is refused naming its
        entry (``track.zones[i]``, ``track.fields[i]``).
    """

    name = "finite-fe"
    description = "Finite FE track of N bays with the periodic track's cell (scipy.sparse)"

    def __init__(
        self,
        parameters: dict[str, float] | None = None,
        n_bays: int = 200,
        ends: str = "free",
        zones: list[dict] | None = None,
        fields: list[dict] | None = None,
    ) -> None:
        self.parameters = parameters
        self.n_bays = n_bays
        self.ends = ends
        self.zones = zones
        self.fields = fields
        self.track_parameters_ = _track_parameters(parameters)
        self._set_zones(zones, fields)
        if int(n_bays) != n_bays or n_bays < 2:
            raise ValidationError(f"n_bays must be an integer >= 2, got {n_bays!r}")
        if ends not in ("free", "clamped"):
            raise ValidationError(f"ends must be 'free' or 'clamped', got {ends!r}")

    def check_positions(self, positions: np.ndarray) -> None:
        """Refuse zones with sleepers off the finite track that holds ``positions``."""
        p = self.track_parameters_
        first, last = finite_span(positions, p, int(self.n_bays))
        bays = layout_positions(np.asarray(positions, dtype=float), p.L, p.elements_per_bay).bays
        if int(np.min(bays)) < first or int(np.max(bays)) > last:
            raise ValidationError(
                f"n_bays = {self.n_bays}: a finite track of {self.n_bays} bays "
                f"({self.n_bays * p.L:g} m) cannot hold the contacts, which span "
                f"{float(np.ptp(positions)):g} m; lengthen n_bays"
            )
        if self.zoned:
            self._check_zone_within(first, last)

    def _check_zone_within(self, first: int, last: int) -> None:
        """Refuse a zone or field with sleepers off the finite track of bays
        ``first..last``, naming its entry (``zones[i]`` or ``fields[i]``)."""
        held = f"the finite track of n_bays = {self.n_bays} around the wheels holds sleepers"
        entries = [
            ("zones", i, "zone", "changes", _span([z])) for i, z in enumerate(self.zones_)
        ] + [
            ("fields", i, "field", "covers", (f.first, f.last))
            for i, f in enumerate(self.fields_)
        ]
        for key, i, what, verb, (lo, hi) in entries:
            if -hi < first or -lo > last:
                raise ValidationError(
                    f"{key}[{i}] {verb} sleepers {lo}..{hi} (counted from the "
                    f"foremost contact), but {held} {-last}..{-first} only; lengthen n_bays "
                    f"or move the {what}"
                )

    def _receptance_with_sleepers(
        self,
        frequency: np.ndarray,
        points: np.ndarray,
        n: int,
        values: Mapping[str, np.ndarray] | None,
    ) -> np.ndarray:
        """As the periodic track's, on the finite track centred on the contacts alone, so
        that the block between the contacts is the receptance without sleepers."""
        centre = centre_bay(points[:n], self.track_parameters_)
        if values is None:
            return self._receptance(frequency, points, centre=centre)[None]
        return self._parametric_receptance(frequency, points, values, centre=centre)

    def _receptance(
        self, frequency: np.ndarray, positions: np.ndarray, centre: int | None = None
    ) -> np.ndarray:
        if self.zoned:
            return self._parametric_receptance(frequency, positions, {}, centre=centre)[0]
        return receptance_finite(
            frequency,
            positions,
            self.track_parameters_,
            self.n_bays,
            ends=self.ends,
            centre=centre,
        )

    def _parametric_receptance(
        self,
        frequency: np.ndarray,
        positions: np.ndarray,
        values: Mapping[str, np.ndarray],
        centre: int | None = None,
    ) -> np.ndarray:
        if self.zoned:
            if centre is None:
                centre = centre_bay(positions, self.track_parameters_)
            self._check_zone_within(*bays_around(centre, self.n_bays))
            supports = self.zone_supports(values)
            cells = {k: v for k, v in values.items() if k in CELL_PARAMETERS}
            n_sets = supports.left["k_p"].shape[0]
            sets = self._sets(cells) if cells else [self.track_parameters_] * n_sets
            return np.array(
                [
                    receptance_finite(
                        frequency,
                        positions,
                        p,
                        self.n_bays,
                        ends=self.ends,
                        supports=lambda k, s=s: supports.bay_values(k, s),
                        centre=centre,
                    )
                    for s, p in enumerate(sets)
                ]
            )
        return np.array(
            [
                receptance_finite(
                    frequency, positions, p, self.n_bays, ends=self.ends, centre=centre
                )
                for p in self._sets(values)
            ]
        )


class RigidTrack(TrackModel):
    """A rigid track: zero receptance (the wheels ride on the contact springs only)."""

    name = "rigid"
    description = "Rigid track (zero receptance)"

    def _receptance(self, frequency: np.ndarray, positions: np.ndarray) -> np.ndarray:
        return receptance_rigid(frequency, positions)

    def track_responses(self) -> frozenset[str]:
        """None: a rigid rail does not move, and there are no pads or sleepers."""
        return frozenset()
