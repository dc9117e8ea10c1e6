"""What the periodic and the finite-FE track plugins share to carry zones and fields."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from uqrail.errors import ValidationError
from uqrail.interfaces import ModelParameter

from .fields import Field, parse_fields
from .parameters import CELL_PARAMETERS, TrackParameters
from .symplectic import _parameter_sets
from .zones import SUPPORT_PARAMETERS, Zone, ZoneSupports, parse_zones, resolve_supports

__all__ = ["ZonedTrack"]


class ZonedTrack:
    """Mixin of a cell track with ``zones`` (:mod:`uqrail_track.zones`) and random
    ``fields`` (:mod:`uqrail_track.fields`).

    The class using it sets ``track_parameters_`` and calls :meth:`_set_zones` in its
    constructor; :attr:`zoned` says whether any sleeper may differ from the periodic
    track's. The fields' KL variables are declared after the cell's parameters.
    """

    name: str
    track_parameters_: TrackParameters
    zones_: tuple[Zone, ...] = ()
    fields_: tuple[Field, ...] = ()

    def _set_zones(
        self,
        zones: Sequence[Mapping[str, object]] | None,
        fields: Sequence[Mapping[str, object]] | None = None,
    ) -> None:
        self.zones_ = parse_zones(zones)
        self.fields_ = parse_fields(fields, self.track_parameters_.L)
        if self.zones_ and self.fields_:
            try:  # each is checked alone; together they may span too many bays
                self.zone_supports()
            except ValueError as exc:
                raise ValidationError(f"{exc}; shorten the zones or fields") from None

    @property
    def zoned(self) -> bool:
        """Whether some sleepers may differ from the periodic track's."""
        return bool(self.zones_ or self.fields_)

    def parameter_table(self) -> Sequence[ModelParameter]:
        """The cell's parameters, then each field's KL variables (standard normal)."""
        table = tuple(super().parameter_table())  # type: ignore[misc]
        return table + tuple(p for f in self.fields_ for p in f.parameter_table())

    def _checked_sets(self, values: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The cell parameters of every set, checked (positive, finite)."""
        given = {k: values[k] for k in CELL_PARAMETERS if k in values}
        n = next((np.size(v) for v in values.values()), 1)
        try:
            sets = _parameter_sets(self.track_parameters_, given)
        except ValueError as exc:
            raise ValidationError(f"track {self.name!r}: {exc}") from exc
        return {k: np.broadcast_to(v, (n,)) for k, v in sets.items()}

    def listed_sleepers(self) -> tuple[int, ...]:
        """The sleepers in a zone or a field (rearward indices, foremost first): the coupled
        model offers the responses under each. A zone without end lists the sleeper at its
        boundary; the sleeper beside it, outside the zone, and the sleepers between a
        zone's listed ones are not listed."""
        if not self.zoned:
            return ()
        z = self.zone_supports()
        n = np.arange(-(z.first_bay + z.n_z - 1), -z.first_bay + 1)  # rearward, foremost first
        changed = np.zeros(n.shape, dtype=bool)
        for zone in self.zones_:
            changed |= zone.covers(n)
        for field in self.fields_:
            changed |= (n >= field.first) & (n <= field.last)
        return tuple(int(k) for k in n[changed])

    def _sleeper_supports(
        self, sleepers: Sequence[int], values: Mapping[str, np.ndarray] | None
    ) -> dict[str, np.ndarray]:
        """The support of each sleeper, shape (n_sets, n_s): the zone's own at its
        sleepers, the semi-infinite tracks' elsewhere."""
        if not self.zoned:
            return super()._sleeper_supports(sleepers, values)  # type: ignore[misc]
        supports = self.zone_supports(values).at_bays([-int(n) for n in sleepers])
        return {k: supports[k] for k in SUPPORT_PARAMETERS}

    def zone_supports(self, values: Mapping[str, np.ndarray] | None = None) -> ZoneSupports:
        """The support of every sleeper in each parameter set.

        Parameters
        ----------
        values : mapping of str to ndarray, optional
            Declared parameters (the cell's and the fields' KL variables), each of shape
            (n_sets,); the nominal values (one set, the fields at their median) when
            omitted.

        Returns
        -------
        ZoneSupports
        """
        values = values or {}
        sets = self._checked_sets(values)
        n = sets["k_p"].shape[0]
        fields = {f.parameter: (f.sleepers, f.factors(values, n)) for f in self.fields_}
        return resolve_supports(self.zones_, {k: sets[k] for k in SUPPORT_PARAMETERS}, fields)
