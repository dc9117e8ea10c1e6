"""Track parameters of the infinite periodic ballasted track (seed paper, Table 1)."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from numbers import Integral, Real

__all__ = [
    "CELL_PARAMETERS",
    "CELL_PARAMETER_INFO",
    "GEOMETRY",
    "SUPPORT_PARAMETERS",
    "TrackParameters",
]

_POSITIVE = ("EI", "m_r", "L", "m_s", "m_b", "k_p", "k_b", "k_f")
_NON_NEGATIVE = ("c_p", "c_b", "c_f")

#: Units and meaning of each parameter of a cell that may differ from one parameter set
#: to the next (and so be uncertain); the others are :data:`GEOMETRY`.
CELL_PARAMETER_INFO: dict[str, tuple[str, str]] = {
    "EI": ("N m2", "bending rigidity of the (lumped) rail"),
    "m_r": ("kg m-1", "rail mass per unit length"),
    "m_s": ("kg", "sleeper mass"),
    "m_b": ("kg", "ballast mass under one sleeper"),
    "k_p": ("N m-1", "rail pad stiffness"),
    "c_p": ("N s m-1", "rail pad damping"),
    "k_b": ("N m-1", "ballast stiffness"),
    "c_b": ("N s m-1", "ballast damping"),
    "k_f": ("N m-1", "subgrade (foundation) stiffness"),
    "c_f": ("N s m-1", "subgrade (foundation) damping"),
}
#: The names of :data:`CELL_PARAMETER_INFO`, in order.
CELL_PARAMETERS: tuple[str, ...] = tuple(CELL_PARAMETER_INFO)
#: The parameters of a sleeper's support (pad, sleeper, ballast, subgrade): what a
#: zone or a field may change sleeper by sleeper.
SUPPORT_PARAMETERS: tuple[str, ...] = ("k_p", "c_p", "k_b", "c_b", "k_f", "c_f", "m_s", "m_b")
#: Fields that fix the geometry and mesh of the track, with why none can be uncertain.
GEOMETRY: dict[str, str] = {
    "L": (
        "the sleeper spacing (bay length) is the track's geometry: every bay's mesh and each "
        "wheel's place in its bay rest on it"
    ),
    "elements_per_bay": "the number of rail elements per bay is a setting of the mesh",
}


@dataclass(frozen=True)
class TrackParameters:
    """Parameters of one cell of the periodic ballasted track, SI units.

    The defaults are Table 1 of Xiang et al. (2016) exactly as printed. The rail pair is
    lumped into one Euler-Bernoulli beam; the table's stiffnesses and masses look doubled
    for the two rails while the dampings do not (see ``PHYSICS.md``). They are used as
    printed, without any "correction".

    Parameters
    ----------
    EI : float
        Bending rigidity of the (lumped) rail, N·m². Default 13.25e6.
    m_r : float
        Rail mass per unit length, kg/m. Default 121.28.
    L : float
        Sleeper spacing (length of one cell), m. Default 0.545.
    m_s : float
        Sleeper mass, kg. Default 237.
    m_b : float
        Ballast mass under one sleeper, kg. Default 1365.2.
    k_p : float
        Rail pad stiffness, N/m. Default 15.6e7.
    c_p : float
        Rail pad damping, N·s/m. Default 7.5e4.
    k_b : float
        Ballast stiffness, N/m. Default 4.8e8.
    c_b : float
        Ballast damping, N·s/m. Default 5.88e4.
    k_f : float
        Subgrade (foundation) stiffness, N/m. Default 13e7.
    c_f : float
        Subgrade damping, N·s/m. Default 3.115e4.
    elements_per_bay : int
        Number of equal Hermite-cubic beam elements of the rail in one bay (nodes at the
        load points are added on top). Default 4, from the convergence study of the
        receptance over 0.5-80 Hz (largest relative change when the number doubles):
        mid-bay point receptance 1.5e-5 (1 to 2), 1.2e-6 (2 to 4), 7.6e-8 (4 to 8),
        4.4e-9 (8 to 16); 18 m transfer receptance 1.4e-5 (2 to 4), 8.7e-7 (4 to 8). The
        change falls by 2^4 per doubling; beyond ~16 elements round-off (growing like
        ``ne^4`` times machine precision) takes over.

    Raises
    ------
    ValueError
        If a physical value is not finite, a mass, stiffness, length or rigidity is not
        strictly positive, a damping is negative, or ``elements_per_bay`` is not an integer
        >= 1. The message names the field.
    """

    EI: float = 13.25e6
    m_r: float = 121.28
    L: float = 0.545
    m_s: float = 237.0
    m_b: float = 1365.2
    k_p: float = 15.6e7
    c_p: float = 7.5e4
    k_b: float = 4.8e8
    c_b: float = 5.88e4
    k_f: float = 13e7
    c_f: float = 3.115e4
    elements_per_bay: int = 4

    def __post_init__(self) -> None:
        for name in _POSITIVE + _NON_NEGATIVE:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, Real):
                raise ValueError(f"TrackParameters.{name} must be a real number, got {value!r}")
            value = float(value)
            if not math.isfinite(value):
                raise ValueError(f"TrackParameters.{name} must be finite, got {value!r}")
            if name in _POSITIVE and value <= 0.0:
                raise ValueError(f"TrackParameters.{name} must be > 0, got {value!r}")
            if name in _NON_NEGATIVE and value < 0.0:
                raise ValueError(f"TrackParameters.{name} must be >= 0, got {value!r}")
            object.__setattr__(self, name, value)
        n = self.elements_per_bay
        if isinstance(n, bool) or not isinstance(n, Integral) or n < 1:
            raise ValueError(f"TrackParameters.elements_per_bay must be an integer >= 1, got {n!r}")
        object.__setattr__(self, "elements_per_bay", int(n))

    def with_damping_scaled(self, factor: float) -> TrackParameters:
        """Return a copy with the three dampings ``c_p``, ``c_b``, ``c_f`` multiplied by ``factor``.

        Parameters
        ----------
        factor : float
            Non-negative dimensionless factor.

        Returns
        -------
        TrackParameters
            The modified copy (validated again).
        """
        return replace(self, c_p=self.c_p * factor, c_b=self.c_b * factor, c_f=self.c_f * factor)

    def as_dict(self) -> dict[str, float | int]:
        """Return the fields as a plain ``dict`` (for provenance attributes)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}
