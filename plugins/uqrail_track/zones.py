"""Non-uniform zones of the periodic track: which sleepers differ, and how.

A zone is a run of sleepers whose support (pad, sleeper, ballast, subgrade) differs from
the periodic track's: a hanging or voided sleeper (ballast stiffness reduced to a fraction
or to zero), a soft or stiff stretch, a stiffness transition. The rail is the same
everywhere (``EI``, ``m_r`` and the bay length ``L`` are those of the track).

Sleeper index
-------------
Zones name sleepers by their index ``n`` counted from the foremost contact towards the
rear of the vehicle: sleeper ``n`` stands at ``x = -n L``, where ``x = 0`` is the sleeper
the foremost contact's position (``[contact] first_contact_position``) is measured from.
With that position in ``[0, L)``, the usual case, sleeper 0 is the first sleeper under or
behind the foremost wheel, sleeper 1 the next one towards the rear, and negative indices
lie ahead of the vehicle. In the track's own coordinates sleeper ``n`` is the left
sleeper of bay ``k = -n`` (see :mod:`uqrail_track.mesh`).

Syntax (each entry of the ``zones`` setting)
--------------------------------------------
* ``sleepers = [i, j, ...]``: the listed sleepers; or ``first = i`` and/or ``last = j``:
  the sleepers ``i..j`` inclusive. Without ``last`` the zone runs on to the rear without
  end, without ``first`` ahead without end: the semi-infinite track on that side is then
  the changed one (one side of a transition).
* ``factors = {k_b = 0.3, ...}``: the changed parameters as factors on the track's values
  (which may be uncertain: the factor applies on top); one number, or, for a zone of
  finitely many sleepers, a list with one factor per sleeper (in the order of
  ``sleepers``, or from ``first`` to ``last``): a ramp.
* ``values = {k_p = 5e7, ...}``: the changed parameters as values, SI, replacing the
  track's (an uncertain track value then has no effect there).

Where zones overlap, their factors multiply, and a parameter may have a value from one
zone only. The parameters a zone may change are :data:`SUPPORT_PARAMETERS`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from numbers import Integral, Real

import numpy as np
from numpy.typing import NDArray

from .parameters import CELL_PARAMETER_INFO, SUPPORT_PARAMETERS

__all__ = [
    "MAX_ZONE_BAYS",
    "SUPPORT_PARAMETERS",
    "Zone",
    "ZoneSupports",
    "parse_zones",
    "resolve_supports",
]

_MASSES = ("m_s", "m_b")
_STIFFNESSES = ("k_p", "k_b", "k_f")
#: Most bays between the first and the last sleeper a zone (or the wheels) change: the
#: cost of the receptance grows in proportion to it (5000 bays: 2.7 km at Table 1's L).
MAX_ZONE_BAYS = 5000
_KEYS = ("sleepers", "first", "last", "factors", "values")


@dataclass(frozen=True)
class Zone:
    """One checked entry of the ``zones`` setting.

    Attributes
    ----------
    sleepers : tuple of int or None
        The listed sleepers (rearward index), or ``None`` for a range.
    first, last : int or None
        The range, inclusive; ``None`` at an open end (for a list: its smallest and
        largest index).
    factors : dict of str to ndarray
        Factor per changed parameter, shape () or (number of sleepers,).
    values : dict of str to float
        Value per changed parameter, SI.
    """

    sleepers: tuple[int, ...] | None
    first: int | None
    last: int | None
    factors: dict[str, NDArray[np.float64]]
    values: dict[str, float]

    @property
    def members(self) -> tuple[int, ...] | None:
        """The sleepers in order, or ``None`` for an open range."""
        if self.sleepers is not None:
            return self.sleepers
        if self.first is None or self.last is None:
            return None
        return tuple(range(self.first, self.last + 1))

    def covers(self, n: NDArray[np.int64]) -> NDArray[np.bool_]:
        """Whether each sleeper of ``n`` is in the zone."""
        if self.sleepers is not None:
            return np.isin(n, self.sleepers)
        inside = np.ones(n.shape, dtype=bool)
        if self.first is not None:
            inside &= n >= self.first
        if self.last is not None:
            inside &= n <= self.last
        return inside

    def factor_at(self, name: str, n: NDArray[np.int64]) -> NDArray[np.float64]:
        """The zone's factor on ``name`` at sleepers ``n`` (1 outside the zone)."""
        out = np.ones(n.shape)
        inside = self.covers(n)
        f = self.factors.get(name)
        if f is None or not inside.any():
            return out
        if f.ndim == 0:
            out[inside] = f
            return out
        members = np.asarray(self.members)
        position = {int(m): i for i, m in enumerate(members)}
        out[inside] = f[[position[int(m)] for m in n[inside]]]
        return out


def _index(value: object, key: str) -> int:
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise ValueError(f"{key}: a sleeper index is an integer, got {value!r}")
    return int(value)


def _number(value: object, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise ValueError(f"{key}: must be a finite number, got {value!r}")
    return float(value)


def _parameter_name(name: object, key: str) -> str:
    if name in SUPPORT_PARAMETERS:
        return str(name)
    if name in CELL_PARAMETER_INFO or name in ("L", "elements_per_bay"):
        reason = (
            "is the rail's, the same in every bay"
            if name in CELL_PARAMETER_INFO
            else "is the track's geometry"
        )
        raise ValueError(
            f"{key}.{name}: {reason}; a zone changes the support under its sleepers: "
            f"{', '.join(SUPPORT_PARAMETERS)}"
        )
    raise ValueError(
        f"{key}: {name!r} is not a support parameter; a zone may change "
        f"{', '.join(SUPPORT_PARAMETERS)}"
    )


def _check_change(name: str, value: float, key: str, kind: str, open_end: bool) -> None:
    """A factor or value must keep masses > 0, the rest >= 0 (> 0 for the stiffnesses of
    a semi-infinite track, which must stay supported)."""
    if name in _MASSES and not value > 0:
        raise ValueError(f"{key}: a mass {kind} must be > 0, got {value:g}")
    if open_end and name in _STIFFNESSES and not value > 0:
        raise ValueError(
            f"{key}: the {kind} of a zone without end must be > 0 (a semi-infinite track must "
            f"stay supported), got {value:g}"
        )
    if not value >= 0:
        raise ValueError(f"{key}: a {kind} must be >= 0, got {value:g}")


def _parse_one(entry: object, i: int) -> Zone:
    where = f"zones[{i}]"
    if not isinstance(entry, Mapping):
        raise ValueError(f"{where}: each zone is a table, got {entry!r}")
    unknown = [k for k in entry if k not in _KEYS]
    if unknown:
        raise ValueError(f"{where}.{unknown[0]}: unknown key; a zone takes {', '.join(_KEYS)}")
    sleepers: tuple[int, ...] | None = None
    if "sleepers" in entry:
        if "first" in entry or "last" in entry:
            raise ValueError(f"{where}.sleepers: give either sleepers or first/last, not both")
        raw = entry["sleepers"]
        if not isinstance(raw, Sequence) or isinstance(raw, str) or not raw:
            raise ValueError(f"{where}.sleepers: give a non-empty list of sleeper indices")
        sleepers = tuple(_index(v, f"{where}.sleepers") for v in raw)
        if len(set(sleepers)) != len(sleepers):
            raise ValueError(f"{where}.sleepers: lists a sleeper twice")
        first, last = min(sleepers), max(sleepers)
    else:
        if "first" not in entry and "last" not in entry:
            raise ValueError(
                f"{where}.sleepers: give the zone's sleepers, or first and/or last (inclusive)"
            )
        first = _index(entry["first"], f"{where}.first") if "first" in entry else None
        last = _index(entry["last"], f"{where}.last") if "last" in entry else None
        if first is not None and last is not None and last < first:
            raise ValueError(f"{where}.last: must be >= first ({first}), got {last}")
    open_end = sleepers is None and (first is None or last is None)
    count = None if open_end else (len(sleepers) if sleepers else last - first + 1)
    factors: dict[str, NDArray[np.float64]] = {}
    values: dict[str, float] = {}
    for kind, table in (("factor", entry.get("factors", {})), ("value", entry.get("values", {}))):
        key = f"{where}.{kind}s"
        if not isinstance(table, Mapping):
            raise ValueError(f"{key}: give a table of parameter = {kind}")
        for name, raw in table.items():
            name = _parameter_name(name, key)
            k = f"{key}.{name}"
            if kind == "value":
                if isinstance(raw, list):
                    raise ValueError(f"{k}: give one value (SI); per-sleeper changes are factors")
                v = _number(raw, k)
                _check_change(name, v, k, kind, open_end)
                values[name] = v
                continue
            if isinstance(raw, list):
                if count is None:
                    raise ValueError(f"{k}: a zone without end takes one factor, not a list")
                if len(raw) != count:
                    raise ValueError(
                        f"{k}: give one factor, or one per sleeper of the zone ({count}), "
                        f"got {len(raw)}"
                    )
                arr = np.array([_number(v, k) for v in raw])
            else:
                arr = np.array(_number(raw, k))
            for v in np.ravel(arr):
                _check_change(name, float(v), k, kind, open_end)
            factors[name] = arr
    both = sorted(set(factors) & set(values))
    if both:
        raise ValueError(f"{where}.values.{both[0]}: is given as a factor too; give one")
    if not factors and not values:
        raise ValueError(f"{where}.factors: a zone changes at least one parameter")
    return Zone(sleepers, first, last, factors, values)


def parse_zones(zones: Sequence[Mapping[str, object]] | None) -> tuple[Zone, ...]:
    """Check the ``zones`` setting of a track.

    Parameters
    ----------
    zones : sequence of mapping, optional
        The entries, as in the module docstring.

    Returns
    -------
    tuple of Zone

    Raises
    ------
    ValueError
        Naming the entry and key at fault (``zones[1].factors.k_b: ...``).
    """
    if zones is None:
        return ()
    if isinstance(zones, Mapping) or not isinstance(zones, Sequence):
        raise ValueError("zones: give a list of tables ([[track.zones]] in a study file)")
    parsed = tuple(_parse_one(z, i) for i, z in enumerate(zones))
    for name in SUPPORT_PARAMETERS:
        setting = [i for i, z in enumerate(parsed) if name in z.values]
        for a, i in enumerate(setting):
            for j in setting[a + 1 :]:
                if _overlap(parsed[i], parsed[j]):
                    raise ValueError(
                        f"zones[{j}].values.{name}: zones[{i}], which overlaps it, sets "
                        f"{name} too; a sleeper takes a value from one zone only"
                    )
    span = _span(parsed)
    if span is not None and span[1] - span[0] + 1 > MAX_ZONE_BAYS:
        raise ValueError(
            f"zones: the zones span sleepers {span[0]}..{span[1]}, more than "
            f"{MAX_ZONE_BAYS} bays; a longer uniform stretch is a zone without end"
        )
    return parsed


def _overlap(a: Zone, b: Zone) -> bool:
    """Whether two zones share a sleeper."""
    lo = max(
        a.first if a.first is not None else -math.inf,
        b.first if b.first is not None else -math.inf,
    )
    hi = min(a.last if a.last is not None else math.inf, b.last if b.last is not None else math.inf)
    if lo > hi:
        return False
    for z, other in ((a, b), (b, a)):
        if z.sleepers is not None:
            return bool(np.any(other.covers(np.asarray(z.sleepers))))
    return True


def _span(zones: Sequence[Zone]) -> tuple[int, int] | None:
    """Smallest and largest sleeper index the zones make explicit (rearward): every finite
    zone's sleepers, and on either side of each open zone's boundary."""
    marks: list[int] = []
    for z in zones:
        if z.first is not None:
            marks += [z.first] if z.last is not None else [z.first - 1, z.first]
        if z.last is not None:
            marks += [z.last] if z.first is not None else [z.last, z.last + 1]
    return (min(marks), max(marks)) if marks else None


@dataclass(frozen=True)
class ZoneSupports:
    """The support of every sleeper of a zoned track, per parameter set.

    Bays ``first_bay .. first_bay + n_z - 1`` (track coordinates: bay ``k`` carries the
    sleeper at ``x = k L``, rearward index ``-k``) have their own support; every bay
    before them is the ``left`` semi-infinite track's, every bay after them the
    ``right``'s.

    Attributes
    ----------
    first_bay : int
        Track bay of the first explicit sleeper.
    bays : dict of str to ndarray, shape (n_sets, n_z)
        :data:`SUPPORT_PARAMETERS` of each explicit sleeper, SI.
    left, right : dict of str to ndarray, shape (n_sets,)
        The support parameters of the two semi-infinite tracks (``x -> -inf``, the rear,
        and ``x -> +inf``, ahead).
    """

    first_bay: int
    bays: dict[str, NDArray[np.float64]]
    left: dict[str, NDArray[np.float64]]
    right: dict[str, NDArray[np.float64]]

    @property
    def n_z(self) -> int:
        """Number of explicit sleepers."""
        return next(iter(self.bays.values())).shape[-1]

    def bay_values(self, k: int, s: int) -> dict[str, float]:
        """The support parameters of track bay ``k`` in set ``s`` (one bay of one set, as
        the finite track's assembly asks for them; :meth:`at_bays` for many)."""
        if k < self.first_bay:
            side = self.left
        elif k >= self.first_bay + self.n_z:
            side = self.right
        else:
            return {n: float(v[s, k - self.first_bay]) for n, v in self.bays.items()}
        return {n: float(v[s]) for n, v in side.items()}

    def at_bays(self, bays: Sequence[int]) -> dict[str, NDArray[np.float64]]:
        """The support parameters of track bays ``bays`` in every set, each of shape
        (n_sets, len(bays)): the zone's own inside it, the semi-infinite tracks' before
        and after it."""
        k = np.asarray(bays, dtype=np.int64)
        inside = (k >= self.first_bay) & (k < self.first_bay + self.n_z)
        column = np.clip(k - self.first_bay, 0, max(self.n_z - 1, 0))
        out = {}
        for name in self.left:
            side = np.where(
                k < self.first_bay, self.left[name][:, None], self.right[name][:, None]
            )
            own = self.bays[name][:, column] if self.n_z else side
            out[name] = np.where(inside, own, side).astype(float)
        return out


def resolve_supports(
    zones: Sequence[Zone],
    nominal: Mapping[str, NDArray[np.float64]],
    fields: Mapping[str, tuple[NDArray[np.int64], NDArray[np.float64]]] | None = None,
) -> ZoneSupports:
    """The support of every sleeper from the track's values, the zones and the fields.

    Parameters
    ----------
    zones : sequence of Zone
        Checked zones.
    nominal : mapping of str to ndarray, shape (n_sets,)
        The track's values of (at least) :data:`SUPPORT_PARAMETERS` in each set, SI.
    fields : mapping of str to (ndarray, ndarray), optional
        Per parameter: the sleepers (rearward index, shape (n_f,)) a random field covers
        and its factor at each, shape (n_sets, n_f); applied on top of the zones.

    Returns
    -------
    ZoneSupports
        With ``n_z = 0`` neither zones nor fields change anything.
    """
    n_sets = next(iter(nominal.values())).shape[0]
    marks = list(_span(zones) or ())
    for sleepers, _ in (fields or {}).values():
        marks += [int(np.min(sleepers)), int(np.max(sleepers))]
    base = {k: np.asarray(nominal[k], dtype=float) for k in SUPPORT_PARAMETERS}
    if not marks:
        empty = {k: np.empty((n_sets, 0)) for k in SUPPORT_PARAMETERS}
        return ZoneSupports(0, empty, base, base)
    lo, hi = min(marks), max(marks)
    if hi - lo + 1 > MAX_ZONE_BAYS:
        raise ValueError(
            f"zones and fields span sleepers {lo}..{hi}, more than {MAX_ZONE_BAYS} bays"
        )
    n = np.arange(hi, lo - 1, -1)  # rearward indices of bays -hi .. -lo, in track order
    # the semi-infinite ends: behind the rearmost explicit sleeper (x -> -inf) and ahead
    rear, ahead = np.array([hi + 1]), np.array([lo - 1])
    bays, left, right = {}, {}, {}
    for name in SUPPORT_PARAMETERS:
        for target, at in ((bays, n), (left, rear), (right, ahead)):
            value = np.broadcast_to(base[name][:, None], (n_sets, at.size)).copy()
            for z in zones:
                if name in z.values:
                    value[:, z.covers(at)] = z.values[name]
            for z in zones:
                value *= z.factor_at(name, at)[None, :]
            target[name] = value
        left[name], right[name] = left[name][:, 0], right[name][:, 0]
        if fields and name in fields:
            sleepers, factor = fields[name]
            bays[name][:, hi - np.asarray(sleepers)] *= factor
    return ZoneSupports(-hi, bays, left, right)
