"""Parameter table of the 10-DOF vertical vehicle (seed paper, Table 1).

Every parameter is addressable by its own name; each suspension element has its
own stiffness and damping so that they can be made uncertain independently:

* ``k_t[1]`` ... ``k_t[4]``, ``c_t[1]`` ... ``c_t[4]``: primary suspension at
  wheelset position 1 (front) ... 4 (rear);
* ``k_c[1]``, ``k_c[2]``, ``c_c[1]``, ``c_c[2]``: secondary suspension of the
  front (1) and rear (2) bogie;
* ``M_c``, ``J_c``, ``M_t``, ``J_t``, ``M_w``: masses and pitch inertias (both
  bogies share ``M_t``/``J_t``, all four wheelsets share ``M_w``);
* ``l_t``, ``l_c``, ``l_body``: half wheelbase, half bogie-centre spacing and
  carbody half-length.

All values are SI.  Units strings follow UDUNITS syntax (``"N m-1"``).

Notes
-----
Table 1 prints the inertias ``J_c`` and ``J_t`` in m⁴; that is a misprint, they
are mass moments of inertia in kg m².  The carbody half-length ``l_body`` (used
only for the observation locations I and V, head and stern) is *not* given in
the paper; the default 12.5 m corresponds to a typical 25 m passenger car and
is an assumption of this package, not a value from the source.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import NamedTuple

import numpy as np

__all__ = [
    "PARAMETER_NAMES",
    "VEHICLE_PARAMETERS",
    "ParameterSpec",
    "ParameterValue",
    "broadcast_parameters",
    "nominal_values",
    "resolve_parameters",
    "validate_overrides",
]

#: A parameter value: a scalar or an array of samples (typically ``(n_samples,)``).
ParameterValue = float | np.ndarray


class ParameterSpec(NamedTuple):
    """Nominal value, units and description of one vehicle parameter.

    Attributes
    ----------
    nominal : float
        Nominal value in SI units.
    units : str
        UDUNITS-style units string, e.g. ``"N m-1"``.
    description : str
        Long, human-readable description.
    """

    nominal: float
    units: str
    description: str


def _build_table() -> dict[str, ParameterSpec]:
    table: dict[str, ParameterSpec] = {}
    position = {
        1: "front bogie, front",
        2: "front bogie, rear",
        3: "rear bogie, front",
        4: "rear bogie, rear",
    }
    for i in range(1, 5):
        table[f"k_t[{i}]"] = ParameterSpec(
            1.1e6,
            "N m-1",
            f"primary suspension vertical stiffness at wheelset position {i} "
            f"({position[i]}), joining wheelset {i} to its bogie (Table 1: 1100e3 N/m)",
        )
    for i in range(1, 5):
        table[f"c_t[{i}]"] = ParameterSpec(
            12e3,
            "N s m-1",
            f"primary suspension vertical damping at wheelset position {i} "
            f"({position[i]}) (Table 1: 12e3 N s/m)",
        )
    bogie = {1: "front", 2: "rear"}
    for j in (1, 2):
        table[f"k_c[{j}]"] = ParameterSpec(
            0.8e6,
            "N m-1",
            f"secondary suspension vertical stiffness of bogie {j} ({bogie[j]}), "
            "joining the bogie centre to the carbody (Table 1: 800e3 N/m)",
        )
    for j in (1, 2):
        table[f"c_c[{j}]"] = ParameterSpec(
            160e3,
            "N s m-1",
            f"secondary suspension vertical damping of bogie {j} ({bogie[j]}) "
            "(Table 1: 160e3 N s/m)",
        )
    table["M_c"] = ParameterSpec(34e3, "kg", "carbody (carriage) mass (Table 1)")
    table["J_c"] = ParameterSpec(
        2.277e6,
        "kg m2",
        "carbody pitch mass moment of inertia about its centre "
        "(Table 1 prints m4, a misprint for kg m2)",
    )
    table["M_t"] = ParameterSpec(3000.0, "kg", "mass of one bogie frame (both bogies)")
    table["J_t"] = ParameterSpec(
        2710.0,
        "kg m2",
        "pitch mass moment of inertia of one bogie frame (both bogies; "
        "Table 1 prints m4, a misprint for kg m2)",
    )
    table["M_w"] = ParameterSpec(1400.0, "kg", "mass of one wheelset (all four)")
    table["l_t"] = ParameterSpec(
        1.2, "m", "half wheelbase of a bogie (Table 1: wheel spacing 2 l_t = 2.4 m)"
    )
    table["l_c"] = ParameterSpec(
        9.0, "m", "half distance between bogie centres (Table 1: bogie spacing 2 l_c = 18 m)"
    )
    table["l_body"] = ParameterSpec(
        12.5,
        "m",
        "carbody half-length, distance from carbody centre to locations I (head) "
        "and V (stern); NOT given in the paper, 12.5 m (a typical 25 m car) is an "
        "assumption",
    )
    return table


#: Read-only mapping ``name -> ParameterSpec(nominal, units, description)``.
VEHICLE_PARAMETERS: Mapping[str, ParameterSpec] = MappingProxyType(_build_table())

#: Parameter names in canonical order.
PARAMETER_NAMES: tuple[str, ...] = tuple(VEHICLE_PARAMETERS)


def nominal_values() -> dict[str, float]:
    """Return the nominal value of every parameter.

    Returns
    -------
    dict of str to float
        ``name -> nominal value`` (SI units, see :data:`VEHICLE_PARAMETERS`).
    """
    return {name: spec.nominal for name, spec in VEHICLE_PARAMETERS.items()}


def _unknown_name_message(name: object) -> str:
    text = str(name)
    # Compare case-insensitively (``"M_C"`` -> ``"M_c"``); the lowered names are unique.
    lowered = {n.lower(): n for n in PARAMETER_NAMES}
    close = difflib.get_close_matches(text.lower(), list(lowered), n=1, cutoff=0.5)
    if close:
        return f"unknown vehicle parameter {text!r}; did you mean {lowered[close[0]]!r}?"
    return f"unknown vehicle parameter {text!r}; valid names are: " + ", ".join(PARAMETER_NAMES)


def validate_overrides(overrides: Mapping[str, object]) -> dict[str, ParameterValue]:
    """Check a mapping of parameter overrides and convert the values to float64.

    Parameters
    ----------
    overrides : mapping of str to float or array_like
        ``name -> value`` in SI units (see :data:`VEHICLE_PARAMETERS`).  A value
        may be a scalar or an array of samples (typically of shape
        ``(n_samples,)``); every element must be finite and strictly positive.

    Returns
    -------
    dict of str to float or numpy.ndarray
        The same names; scalars become Python floats, arrays become float64
        copies.

    Raises
    ------
    ValueError
        If a name is unknown (the message suggests the closest valid name), or a
        value (any element) is non-finite or not strictly positive, or is empty.
    TypeError
        If a value is not real-numeric (strings, complex, booleans, objects).
    """
    cleaned: dict[str, ParameterValue] = {}
    for name, value in overrides.items():
        if name not in VEHICLE_PARAMETERS:
            raise ValueError(_unknown_name_message(name))
        raw = np.asarray(value)
        if raw.ndim == 0 and raw.dtype.kind in "iuf":
            # a valid scalar (every nominal value) is accepted without array checks
            number = float(raw)
            if math.isfinite(number) and number > 0.0:
                cleaned[name] = number
                continue
        if raw.dtype.kind not in "iuf":
            raise TypeError(
                f"vehicle parameter {name!r} must be real-valued, got dtype {raw.dtype}"
            )
        arr = raw.astype(np.float64, copy=True)
        if arr.size == 0:
            raise ValueError(f"vehicle parameter {name!r} is an empty array")
        if arr.min() > 0.0 and arr.max() < math.inf:  # a NaN fails the first test
            cleaned[name] = float(arr) if arr.ndim == 0 else arr
            continue
        units = VEHICLE_PARAMETERS[name].units
        finite = np.isfinite(arr)
        if not np.all(finite):
            bad = float(arr[~finite].flat[0])
            raise ValueError(
                f"vehicle parameter {name!r} must be finite, got {bad!r} "
                f"({np.count_nonzero(~finite)} non-finite of {arr.size})"
            )
        if not np.all(arr > 0.0):
            raise ValueError(
                f"vehicle parameter {name!r} must be strictly positive, got "
                f"{float(arr.min())!r} {units} ({np.count_nonzero(arr <= 0.0)} "
                f"non-positive of {arr.size})"
            )
        cleaned[name] = float(arr) if arr.ndim == 0 else arr
    return cleaned


def resolve_parameters(values: Mapping[str, object] | None = None) -> dict[str, ParameterValue]:
    """Merge validated overrides onto the nominal table.

    Parameters
    ----------
    values : mapping of str to float or array_like, optional
        Overrides (all or some parameters).  Missing names take their nominal
        value.  ``None`` means all nominal.

    Returns
    -------
    dict of str to float or numpy.ndarray
        A value for every name of :data:`PARAMETER_NAMES`, SI units.

    Raises
    ------
    ValueError, TypeError
        As :func:`validate_overrides`.
    """
    resolved: dict[str, ParameterValue] = dict(nominal_values())
    if values:
        resolved.update(validate_overrides(values))
    return resolved


def broadcast_parameters(
    values: Mapping[str, object] | None = None,
) -> tuple[dict[str, np.ndarray], tuple[int, ...]]:
    """Resolve the parameters and broadcast all of them to one batch shape.

    Parameters
    ----------
    values : mapping of str to float or array_like, optional
        As :func:`resolve_parameters`.

    Returns
    -------
    arrays : dict of str to numpy.ndarray
        Every parameter as a float64 array of shape ``batch_shape`` (read-only
        broadcast views).
    batch_shape : tuple of int
        The common broadcast shape, ``()`` if all values are scalars, typically
        ``(n_samples,)``.

    Raises
    ------
    ValueError
        If the value shapes cannot be broadcast together, or as
        :func:`validate_overrides`.
    """
    resolved = resolve_parameters(values)
    names = list(resolved)
    try:
        arrays = np.broadcast_arrays(*(np.asarray(resolved[n], dtype=np.float64) for n in names))
    except ValueError as exc:
        shapes = {n: np.shape(resolved[n]) for n in names if np.ndim(resolved[n])}
        raise ValueError(f"vehicle parameter shapes do not broadcast together: {shapes}") from exc
    batch_shape = tuple(arrays[0].shape) if arrays else ()
    return dict(zip(names, arrays, strict=True)), batch_shape
