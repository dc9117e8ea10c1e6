"""Named, validated parameters shared by every model interface."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence

import numpy as np

from uqrail.errors import ValidationError
from uqrail.interfaces.configurable import Configurable
from uqrail.interfaces.specs import ModelParameter
from uqrail.suggest import unknown_name_message

__all__ = ["ParameterValues", "Parametrised", "check_parameter_values"]

ParameterValues = Mapping[str, float | np.ndarray]


def check_parameter_values(
    table: Mapping[str, ModelParameter], values: ParameterValues, what: str = "parameter"
) -> dict[str, np.ndarray]:
    """Validate named parameter values against a parameter table.

    Parameters
    ----------
    table : mapping of str to ModelParameter
        The model's parameters by name.
    values : mapping of str to float or ndarray
        Values in SI units; arrays hold one value per sample.
    what : str
        Word used in error messages.

    Returns
    -------
    dict of str to ndarray
        Float arrays (0-d for scalars).

    Raises
    ------
    ValidationError
        For an unknown name (with a close-match suggestion), a non-finite
        value, or a non-positive value of a positive parameter.
    """
    checked: dict[str, np.ndarray] = {}
    for key, value in values.items():
        if key not in table:
            raise ValidationError(unknown_name_message(what, key, table))
        if isinstance(value, bool | np.bool_):
            raise ValidationError(f"{what} {key}: expected a number, got {value!r}")
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValidationError(f"{what} {key}: expected a number, got {value!r}") from exc
        if not np.all(np.isfinite(arr)):
            raise ValidationError(f"{what} {key}: values must be finite")
        if table[key].positive and np.any(arr <= 0):
            raise ValidationError(
                f"{what} {key}: values must be > 0 ({table[key].long_name}), "
                f"got minimum {float(np.min(arr))!r}"
            )
        checked[key] = arr
    return checked


class Parametrised(Configurable, ABC):
    """Mixin: a parameter table, nominal overrides and sample broadcasting.

    Parameters
    ----------
    parameters : mapping of str to float, optional
        Nominal values overriding the defaults, SI units.
    """

    _unreported_settings = ("parameters",)

    def __init__(self, parameters: Mapping[str, float] | None = None) -> None:
        table = self.parameters()
        overrides = check_parameter_values(table, dict(parameters or {}))
        for key, arr in overrides.items():
            if arr.ndim != 0:
                raise ValidationError(f"parameter {key}: a nominal value must be a scalar")
        self._nominal = {k: p.nominal for k, p in table.items()}
        self._nominal.update({k: float(v) for k, v in overrides.items()})

    @abstractmethod
    def parameter_table(self) -> Sequence[ModelParameter]:
        """Every parameter with its default nominal value."""

    def parameters(self) -> dict[str, ModelParameter]:
        """The parameter table keyed by name (read from :meth:`parameter_table`
        once per instance: a model is read-only after construction)."""
        table = self.__dict__.get("_cached_parameter_table")
        if table is None:
            rows = list(self.parameter_table())
            table = {p.name: p for p in rows}
            if len(table) != len(rows):
                raise ValidationError(f"{type(self).__name__}: duplicate parameter names")
            self._cached_parameter_table = table
        return dict(table)

    def nominal_values(self) -> dict[str, float]:
        """Nominal parameter values (defaults with the overrides applied), SI."""
        return dict(self._nominal)

    def merged_values(self, values: ParameterValues | None = None) -> dict[str, np.ndarray]:
        """Nominal values with ``values`` applied, broadcast to one common shape."""
        checked = check_parameter_values(self.parameters(), dict(values or {}))
        shapes = [a.shape for a in checked.values()]
        try:
            batch = np.broadcast_shapes(*shapes) if shapes else ()
        except ValueError as exc:
            raise ValidationError(f"parameter samples do not broadcast: {shapes}") from exc
        merged = {k: np.full(batch, v) for k, v in self._nominal.items()}
        for key, arr in checked.items():
            merged[key] = np.broadcast_to(arr, batch).astype(float)
        return merged

    def changed_parameters(self) -> dict[str, float]:
        """The nominal values that differ from the defaults."""
        table = self.parameters()
        return {k: v for k, v in self._nominal.items() if v != table[k].nominal}

    def __repr__(self) -> str:
        settings = [f"{k}={v!r}" for k, v in self.get_params().items()]
        changed = self.changed_parameters()
        if changed:
            settings.append(f"parameters={changed!r}")
        return f"{type(self).__name__}({', '.join(settings)})"
