"""Random fields along the track: a support parameter that varies from sleeper to sleeper.

Each entry of a track's ``fields`` setting makes one support parameter (``k_p``, ``k_b``,
... :data:`~uqrail_track.zones.SUPPORT_PARAMETERS`) of the sleepers ``first..last``
(counted from the foremost contact towards the rear, as for zones) the product of the
track's value (uncertain or not, times any zone's factor) and a random factor field
``g(x) = F⁻¹(Φ(G(x)))``: ``G`` a unit Gaussian field with the given correlation and
correlation length, ``F`` the factor's marginal law (mean 1 unless stated). ``G`` is
discretised on the sleepers by Karhunen–Loève (:func:`uqrail.random_field.karhunen_loeve`)
to the stated captured variance and scaled back to unit variance at each sleeper (so the
factor's law is ``F`` exactly there, :meth:`uqrail.random_field.KarhunenLoeve.gaussian`);
its ``m`` standard normal variables are the track's
parameters ``field_<parameter>[0]`` .. ``field_<parameter>[m-1]`` (declared standard
normal: a study makes them uncertain by itself).

Settings of an entry: ``parameter``; ``first``, ``last`` (inclusive); ``marginal``, a
table like an ``[[uncertain]]`` entry's law (``{distribution = "lognormal", std = 0.2}``;
``mean`` defaults to 1); ``correlation`` (``"exponential"``, default, or
``"squared-exponential"``); ``length``, the correlation length, m; ``captured_variance``
(default 0.95).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from numbers import Real
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from uqrail.errors import UqrailError
from uqrail.interfaces import ModelParameter
from uqrail.random_field import (
    CORRELATIONS,
    DEFAULT_CAPTURED_VARIANCE,
    KarhunenLoeve,
    karhunen_loeve,
)

from .parameters import CELL_PARAMETER_INFO
from .zones import MAX_ZONE_BAYS, SUPPORT_PARAMETERS, _index

if TYPE_CHECKING:
    import chaospy

__all__ = ["Field", "parse_fields"]

_KEYS = ("parameter", "first", "last", "marginal", "correlation", "length", "captured_variance")


@dataclass(frozen=True)
class Field:
    """One checked random field of a track.

    Attributes
    ----------
    parameter : str
        The support parameter it multiplies.
    first, last : int
        Its sleepers (rearward index), inclusive.
    marginal : chaospy.Distribution
        Law of the factor at each sleeper.
    kl : KarhunenLoeve
        The discretised Gaussian field on the sleepers (positions ``n L``).
    """

    parameter: str
    first: int
    last: int
    marginal: chaospy.Distribution
    kl: KarhunenLoeve

    @property
    def sleepers(self) -> NDArray[np.int64]:
        """The sleepers it covers, rearward index."""
        return np.arange(self.first, self.last + 1)

    @property
    def germs(self) -> tuple[str, ...]:
        """The names of its KL variables as track parameters."""
        return tuple(f"field_{self.parameter}[{j}]" for j in range(self.kl.terms))

    def parameter_table(self) -> tuple[ModelParameter, ...]:
        """Its KL variables as declared, standard normal parameters (nominal 0)."""
        return tuple(
            ModelParameter(
                name,
                0.0,
                "1",
                f"KL variable {j} of the random field on {self.parameter} (standard normal)",
                False,
                standard_normal=True,
            )
            for j, name in enumerate(self.germs)
        )

    def factors(self, values: Mapping[str, NDArray[np.float64]], n_sets: int) -> NDArray:
        """The factor at each sleeper in each set, shape (n_sets, n sleepers), from the
        KL variables in ``values`` (0 where not given)."""
        xi = np.zeros((n_sets, self.kl.terms))
        for j, name in enumerate(self.germs):
            if name in values:
                xi[:, j] = values[name]
        return self.kl.translate(xi, self.marginal.inv)


def _parse_one(entry: object, i: int, bay_length: float) -> Field:
    where = f"fields[{i}]"
    if not isinstance(entry, Mapping):
        raise ValueError(f"{where}: each field is a table, got {entry!r}")
    unknown = [k for k in entry if k not in _KEYS]
    if unknown:
        raise ValueError(f"{where}.{unknown[0]}: unknown key; a field takes {', '.join(_KEYS)}")
    for key in ("parameter", "first", "last", "marginal", "length"):
        if key not in entry:
            raise ValueError(f"{where}.{key}: is required")
    name = entry["parameter"]
    if name not in SUPPORT_PARAMETERS:
        what = (
            "is the rail's, the same in every bay, not a parameter of each sleeper"
            if name in CELL_PARAMETER_INFO
            else "is not a parameter of each sleeper"
        )
        raise ValueError(
            f"{where}.parameter: {name!r} {what}; a field varies one of "
            f"{', '.join(SUPPORT_PARAMETERS)}"
        )
    first, last = _index(entry["first"], f"{where}.first"), _index(entry["last"], f"{where}.last")
    if last <= first:
        raise ValueError(f"{where}.last: a field covers two sleepers or more (last > first)")
    if last - first + 1 > MAX_ZONE_BAYS:
        raise ValueError(f"{where}.last: a field covers at most {MAX_ZONE_BAYS} sleepers")
    length = entry["length"]
    if (
        isinstance(length, bool)
        or not isinstance(length, Real)
        or not math.isfinite(length)
        or not length > 0
    ):
        raise ValueError(f"{where}.length: the correlation length must be > 0 m, got {length!r}")
    kind = entry.get("correlation", "exponential")
    if kind not in CORRELATIONS:
        raise ValueError(
            f"{where}.correlation: must be one of {', '.join(CORRELATIONS)}, got {kind!r}"
        )
    captured = entry.get("captured_variance", DEFAULT_CAPTURED_VARIANCE)
    if isinstance(captured, bool) or not isinstance(captured, Real) or not 0 < captured <= 1:
        raise ValueError(
            f"{where}.captured_variance: must be a fraction in (0, 1], got {captured!r}"
        )
    law = entry["marginal"]
    if not isinstance(law, Mapping) or "distribution" not in law:
        raise ValueError(
            f"{where}.marginal: give the factor's law as a table, e.g. "
            '{distribution = "lognormal", std = 0.2} (mean 1 by default)'
        )
    try:
        from uqrail.study.distributions import build_distribution

        marginal = build_distribution(dict(law), f"{where}.marginal", 1.0)
    except UqrailError as exc:
        raise ValueError(str(exc)) from None
    eps = np.finfo(float).eps
    low = float(np.ravel(marginal.inv(eps))[0])
    if low < 0 or (name in ("m_s", "m_b") and not low > 0):
        raise ValueError(
            f"{where}.marginal: the factor's law reaches {low:.3g}, but a factor on "
            f"{name} must be {'> 0' if name in ('m_s', 'm_b') else '>= 0'}; use a "
            "lognormal or a narrower law"
        )
    kl = karhunen_loeve(
        np.arange(first, last + 1) * bay_length, kind, float(length), captured_variance=captured
    )
    return Field(name, first, last, marginal, kl)


def parse_fields(fields: Sequence[Mapping[str, object]] | None, bay_length: float) -> tuple:
    """Check the ``fields`` setting of a track and discretise each field.

    Parameters
    ----------
    fields : sequence of mapping, optional
        The entries, as in the module docstring.
    bay_length : float
        The sleeper spacing ``L``, m (the grid of the KL).

    Returns
    -------
    tuple of Field

    Raises
    ------
    ValueError
        Naming the entry and key at fault (``fields[0].length: ...``).
    """
    if fields is None:
        return ()
    if isinstance(fields, Mapping) or not isinstance(fields, Sequence):
        raise ValueError("fields: give a list of tables ([[track.fields]] in a study file)")
    parsed = tuple(_parse_one(f, i, bay_length) for i, f in enumerate(fields))
    seen: dict[str, int] = {}
    for i, f in enumerate(parsed):
        if f.parameter in seen:
            raise ValueError(
                f"fields[{i}].parameter: fields[{seen[f.parameter]}] is a field on "
                f"{f.parameter} already; give one field per parameter"
            )
        seen[f.parameter] = i
    return parsed
