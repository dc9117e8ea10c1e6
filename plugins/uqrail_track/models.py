"""The track numerics as uqrail track plugins."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np

from uqrail.errors import ValidationError
from uqrail.interfaces import TrackModel
from uqrail.suggest import unknown_name_message

from .cell import ClampedBayResonance
from .finite_fe import receptance_finite
from .parameters import TrackParameters
from .rigid import receptance_rigid
from .symplectic import receptance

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


class PeriodicSymplecticTrack(TrackModel):
    """Infinite periodic ballasted track by the symplectic method (section 3.2).

    Rail pair as one Euler–Bernoulli beam on pads, sleepers, ballast masses
    and subgrade springs, one cell per sleeper bay (Table 1 defaults, as
    printed); a beam node at every load point.

    Parameters
    ----------
    parameters : mapping of str to float, optional
        Overrides of :class:`~uqrail_track.parameters.TrackParameters`
        (``EI``, ``m_r``, ``L``, ``m_s``, ``m_b``, ``k_p``, ``c_p``, ``k_b``,
        ``c_b``, ``k_f``, ``c_f``, ``elements_per_bay``), SI units.
    """

    name = "periodic-symplectic"
    description = "Infinite periodic ballasted track, symplectic transfer-matrix method"

    def __init__(self, parameters: dict[str, float] | None = None) -> None:
        self.parameters = parameters
        self.track_parameters_ = _track_parameters(parameters)

    def _receptance(self, frequency: np.ndarray, positions: np.ndarray) -> np.ndarray:
        try:
            return receptance(frequency, positions, self.track_parameters_)
        except ClampedBayResonance as exc:
            raise ValidationError(f"track {self.name!r}: {exc}") from exc


class FiniteFETrack(TrackModel):
    """A finite track of ``n_bays`` identical cells, solved with scipy.sparse.

    Parameters
    ----------
    parameters : mapping of str to float, optional
        Overrides of the cell parameters, as for ``periodic-symplectic``.
    n_bays : int
        Number of sleeper bays (the loads sit near the middle).
    ends : {"free", "clamped"}
        Boundary condition at both ends of the rail.
    """

    name = "finite-fe"
    description = "Finite FE track of N bays with the periodic track's cell (scipy.sparse)"

    def __init__(
        self, parameters: dict[str, float] | None = None, n_bays: int = 200, ends: str = "free"
    ) -> None:
        self.parameters = parameters
        self.n_bays = n_bays
        self.ends = ends
        self.track_parameters_ = _track_parameters(parameters)
        if int(n_bays) != n_bays or n_bays < 2:
            raise ValidationError(f"n_bays must be an integer >= 2, got {n_bays!r}")
        if ends not in ("free", "clamped"):
            raise ValidationError(f"ends must be 'free' or 'clamped', got {ends!r}")

    def _receptance(self, frequency: np.ndarray, positions: np.ndarray) -> np.ndarray:
        return receptance_finite(
            frequency, positions, self.track_parameters_, self.n_bays, ends=self.ends
        )


class RigidTrack(TrackModel):
    """A rigid track: zero receptance (the wheels ride on the contact springs only)."""

    name = "rigid"
    description = "Rigid track (zero receptance)"

    def _receptance(self, frequency: np.ndarray, positions: np.ndarray) -> np.ndarray:
        return receptance_rigid(frequency, positions)
