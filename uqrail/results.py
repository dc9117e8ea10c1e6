"""Builders of labelled result datasets following :mod:`uqrail.schema`."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import xarray as xr

from uqrail import schema
from uqrail.interfaces.specs import OutputSpec
from uqrail.problem import Problem

__all__ = ["output_coords", "psd_units_attr", "result_dataset", "stack_velocity"]


def output_coords(specs: Sequence[OutputSpec]) -> dict[str, xr.DataArray]:
    """Coordinates of the ``output`` dimension: names, units and quantities."""
    names = [s.name for s in specs]
    return {
        schema.DIM_OUTPUT: xr.DataArray(names, dims=schema.DIM_OUTPUT, attrs=schema.OUTPUT_ATTRS),
        schema.COORD_OUTPUT_UNITS: xr.DataArray(
            [s.units for s in specs],
            dims=schema.DIM_OUTPUT,
            attrs={"long_name": "SI unit of each output"},
        ),
        schema.COORD_OUTPUT_QUANTITY: xr.DataArray(
            [s.quantity for s in specs],
            dims=schema.DIM_OUTPUT,
            attrs={"long_name": "physical quantity of each output"},
        ),
    }


def psd_units_attr(specs: Sequence[OutputSpec]) -> str:
    """The ``units`` of a PSD over outputs: one UDUNITS string when the outputs
    share a unit, otherwise the per-output units joined by ``"; "``."""
    units = [schema.psd_units(s.units) for s in specs]
    return units[0] if len(set(units)) == 1 else "; ".join(units)


def result_dataset(
    problem: Problem,
    variables: Mapping[str, np.ndarray],
    extra: Mapping[str, xr.DataArray] | None = None,
) -> xr.Dataset:
    """A result dataset for ``problem`` with schema variables labelled.

    Parameters
    ----------
    problem : Problem
        The solved problem (gives the outputs and frequencies).
    variables : mapping of str to ndarray
        Arrays of schema variables (:data:`uqrail.schema.VARIABLES`), each of
        the shape of its ``dims``.
    extra : mapping of str to xarray.DataArray, optional
        Further variables, already labelled with ``units`` and ``long_name``.

    Returns
    -------
    xarray.Dataset
    """
    specs = problem.output_specs
    coords = output_coords(specs)
    coords[schema.DIM_FREQUENCY] = xr.DataArray(
        np.asarray(problem.frequency.values),
        dims=schema.DIM_FREQUENCY,
        attrs=schema.FREQUENCY_ATTRS,
    )
    data = {}
    for name, array in variables.items():
        spec = schema.VARIABLES[name]
        units = psd_units_attr(specs) if spec.units == "psd" else spec.units
        attrs = {"units": units, "long_name": spec.long_name}
        if spec.units == "psd":
            attrs["psd_convention"] = schema.PSD_CONVENTION
        data[name] = xr.DataArray(np.asarray(array), dims=spec.dims, attrs=attrs)
    # one constructor call: one alignment and merge for all variables
    dataset = xr.Dataset({**data, **(extra or {})}, coords=coords)
    dataset.attrs[schema.ATTR_PSD_CONVENTION] = schema.PSD_CONVENTION
    dataset.attrs[schema.ATTR_CONVENTIONS] = schema.CONVENTIONS
    return dataset


def stack_velocity(results: Sequence[xr.Dataset], speeds_kmh: Sequence[float]) -> xr.Dataset:
    """Stack one result per speed along a ``velocity`` dimension (km/h).

    Parameters
    ----------
    results : sequence of xarray.Dataset
        One per speed, without a ``velocity`` dimension (a scalar ``velocity``
        coordinate, as left by ``isel``, is replaced).
    speeds_kmh : sequence of float
        The speeds, km/h.

    Returns
    -------
    xarray.Dataset
        Attributes of the first result.
    """
    stacked = xr.concat(
        [
            r.drop_vars(schema.DIM_VELOCITY, errors="ignore").expand_dims(
                {schema.DIM_VELOCITY: [v]}
            )
            for r, v in zip(results, speeds_kmh, strict=True)
        ],
        dim=schema.DIM_VELOCITY,
        data_vars="all",
        coords="minimal",
        compat="override",
        combine_attrs="override",
    )
    stacked[schema.DIM_VELOCITY].attrs.update(schema.VELOCITY_ATTRS)
    return stacked
