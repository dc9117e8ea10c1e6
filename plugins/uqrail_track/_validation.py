"""Input checks shared by the receptance functions."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .parameters import TrackParameters

__all__ = ["as_frequencies", "as_parameters", "as_positions"]


def as_frequencies(frequency_hz: ArrayLike) -> NDArray[np.float64]:
    """Return the frequencies as a finite, non-negative 1-D float array, Hz.

    A scalar gives an array of length one.
    """
    f = np.asarray(frequency_hz, dtype=float)
    if f.ndim == 0:
        f = f.reshape(1)
    if f.ndim != 1:
        raise ValueError(f"frequency_hz must be a scalar or 1-D, got shape {f.shape}")
    if not np.isfinite(f).all() or (f < 0.0).any():
        raise ValueError("frequency_hz must be finite and >= 0")
    return f


def as_positions(positions_m: ArrayLike) -> NDArray[np.float64]:
    """Return the positions as a finite, non-empty 1-D float array, m."""
    x = np.asarray(positions_m, dtype=float)
    if x.ndim == 0:
        x = x.reshape(1)
    if x.ndim != 1 or x.size == 0:
        raise ValueError(f"positions_m must be a non-empty scalar or 1-D, got shape {x.shape}")
    if not np.isfinite(x).all():
        raise ValueError("positions_m must be finite")
    return x


def as_parameters(params: TrackParameters | None) -> TrackParameters:
    """Return ``params``, or the Table 1 defaults when it is ``None``."""
    if params is None:
        return TrackParameters()
    if not isinstance(params, TrackParameters):
        raise TypeError(f"params must be TrackParameters or None, got {type(params).__name__}")
    return params
