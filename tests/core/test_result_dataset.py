"""``uqrail.results.result_dataset``: labels, standard coordinates and conflicts."""

import numpy as np
import pytest
import xarray as xr

from uqrail import results, schema
from uqrail.testing import reference_problem


def _arrays(problem):
    shape = (len(problem.output_specs), len(problem.frequency.values))
    return {schema.VAR_PSD_MEAN: np.ones(shape), schema.VAR_PSD_STD: np.zeros(shape)}


def test_variables_get_the_problems_coordinates_and_units():
    problem = reference_problem()
    ds = results.result_dataset(problem, _arrays(problem))
    np.testing.assert_array_equal(ds[schema.DIM_FREQUENCY].values, problem.frequency.values)
    assert list(ds[schema.DIM_OUTPUT].values) == [s.name for s in problem.output_specs]
    assert ds.indexes[schema.DIM_FREQUENCY].size == len(problem.frequency.values)
    for var in ds.data_vars.values():
        assert {"units", "long_name"} <= set(var.attrs)


def test_parameter_and_load_case_dimensions_get_standard_coordinates():
    problem = reference_problem()
    n = problem.parameters.dimension
    extra = {
        schema.VAR_PCE_MULTI_INDEX: xr.Variable(
            (schema.DIM_TERM, schema.DIM_PARAMETER), np.zeros((3, n), dtype=int), {}
        ),
        schema.VAR_KRYLOV_ITERATIONS: xr.Variable(
            (schema.DIM_FREQUENCY, schema.DIM_LOAD_CASE),
            np.zeros((len(problem.frequency.values), 2)),
            {},
        ),
    }
    ds = results.result_dataset(problem, _arrays(problem), extra=extra)
    assert list(ds[schema.DIM_PARAMETER].values) == list(problem.parameters.names)
    assert list(ds[schema.DIM_LOAD_CASE].values) == [0, 1]


def test_a_wrong_parameter_count_is_refused():
    problem = reference_problem()
    n = problem.parameters.dimension
    extra = {"x": xr.Variable((schema.DIM_PARAMETER,), np.zeros(n + 1), {})}
    with pytest.raises(ValueError, match="parameters"):
        results.result_dataset(problem, _arrays(problem), extra=extra)


def test_conflicting_coordinates_are_refused():
    problem = reference_problem()
    wrong = xr.DataArray(
        np.zeros(len(problem.frequency.values)),
        dims=schema.DIM_FREQUENCY,
        coords={schema.DIM_FREQUENCY: problem.frequency.values * 2},
    )
    with pytest.raises(ValueError, match="coordinate 'frequency' differs"):
        results.result_dataset(problem, _arrays(problem), extra={"x": wrong})


def test_a_dataarray_extra_brings_its_own_coordinates():
    problem = reference_problem()
    samples = xr.DataArray(np.arange(4.0), dims="sample", coords={"sample": np.arange(4) + 10})
    ds = results.result_dataset(problem, _arrays(problem), extra={"x": samples})
    assert list(ds["sample"].values) == [10, 11, 12, 13]
