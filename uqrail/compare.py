"""Comparative studies: several UQ methods on one problem, stacked along ``uq_method``."""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Sequence

import numpy as np
import xarray as xr

from uqrail import pem, schema
from uqrail.errors import StudyError, ValidationError
from uqrail.grid import FrequencyGrid
from uqrail.interfaces import UQMethod
from uqrail.registry import PluginRegistry, get_registry
from uqrail.results import result_dataset, stack_velocity
from uqrail.runner import run_built
from uqrail.study.build import BuiltStudy, dependent_methods
from uqrail.study.options import construct
from uqrail.study.preflight import check_method, check_postprocessors

__all__ = ["compare_methods", "peak_normalised_error", "summary_lines"]

_COMPARED = (schema.VAR_PSD_MEAN, schema.VAR_PSD_STD)

#: Name of the scalar variable holding the shared set-up time, s.
VAR_SETUP_TIME = "setup_time"

#: Frequencies of the nominal solve that runs the shared code once before any
#: method is timed (a few: what it warms does not depend on the grid's size).
_WARM_UP_FREQUENCIES = 2


def peak_normalised_error(value: xr.DataArray, reference: xr.DataArray) -> xr.DataArray:
    """``max_f |x − x_ref| / max_f |x_ref|`` over frequency (0 where the reference is 0)."""
    dim = schema.DIM_FREQUENCY
    peak = abs(reference).max(dim)
    return (abs(value - reference).max(dim) / peak.where(peak > 0)).fillna(0.0)


def _shared_setup(built: BuiltStudy) -> float:
    """Run once, before any method is timed, what every method's run shares; its seconds.

    A nominal pseudo-excitation solve of every sweep member on its first few
    frequencies, labelled as a result and stacked over the speeds: it imports
    what the run needs on first use (xarray's first ``Variable`` build imports
    ``dask.array`` when dask is installed), assembles the coupled system and
    the track's receptance, forms the pseudo excitation and builds the result
    dataset; and a first (hidden) progress bar starts tqdm's monitor thread
    and lock. Nothing a method computes is cached by it: the methods still
    assemble their systems, the track's condensation and their results on
    the whole grid in their own timed runs.
    """
    from tqdm.auto import tqdm

    start = time.perf_counter()
    tqdm((), disable=True).close()
    results = []
    for problem in built.problems:
        f = problem.frequency.values[:_WARM_UP_FREQUENCIES]
        small = dataclasses.replace(problem, frequency=FrequencyGrid(f))
        y = small.system().pseudo_response(small.pseudo_inputs())
        results.append(result_dataset(small, {schema.VAR_PSD: pem.auto_psd(y).T}))
    if built.speeds_kmh is not None:
        stack_velocity(results, built.speeds_kmh)
    return time.perf_counter() - start


def _method_plugins(built: BuiltStudy, name: str, registry: PluginRegistry) -> dict[str, str]:
    """The study's plugins with ``name`` as its UQ method (``{kind/name: version}``)."""
    entry = registry.entry("uq_method", name)
    plugins = {k: v for k, v in built.plugins.items() if not k.startswith("uq_method/")}
    plugins[f"uq_method/{entry.name}"] = f"{entry.distribution} {entry.version}".strip()
    return plugins


def _configured(
    built: BuiltStudy, name: str, settings: dict[str, dict], registry: PluginRegistry
) -> UQMethod:
    """The method ``name`` with its settings, checked against the study as
    :func:`~uqrail.study.build_study` checks the study's own method."""
    try:
        cls = registry.get("uq_method", name)
    except LookupError as exc:
        raise StudyError("compare.methods", str(exc)) from None
    where = f"compare.settings.{name}"
    if name == built.method.name and name not in settings:
        method, where = built.method, "method"  # the study's own [method] settings
    else:
        method = construct(cls, dict(settings.get(name, {})), where, ())
    if not method.propagates_uncertainty:
        raise StudyError(
            "compare.methods", f"{name!r} propagates no uncertainty; run it on its own"
        )
    try:
        correlated = built.problems[0].parameters.correlation is not None
        if correlated and not method.accepts_dependent_inputs:
            method.check_dependence(built.problems[0], dependent_methods(registry))
    except ValidationError as exc:
        raise StudyError("compare.methods", str(exc)) from None
    check_method(method, built.problems[0], where)
    check_postprocessors(method, built.postprocessors, built.problems[0], where)
    return method


def compare_methods(
    built: BuiltStudy,
    methods: Sequence[str],
    reference: str | None = None,
    settings: dict[str, dict] | None = None,
    registry: PluginRegistry | None = None,
    progress: bool = False,
) -> xr.Dataset:
    """Run several UQ methods on one study and stack their results.

    Parameters
    ----------
    built : BuiltStudy
        The study (its ``[method]`` settings apply to that method when listed).
    methods : sequence of str
        UQ method names, at least two, each propagating uncertainty.
    reference : str, optional
        The method the others are measured against (the first by default).
    settings : dict, optional
        ``{method name: settings}`` overriding the defaults.
    registry : PluginRegistry, optional
        Plugin registry; the process-wide one by default.
    progress : bool
        Show progress bars.

    Returns
    -------
    xarray.Dataset
        The variables every method produced, stacked along ``uq_method``;
        ``wall_time`` (s) of each method, ``setup_time`` (s, scalar), and
        ``psd_mean_error`` / ``psd_std_error``, the peak-normalised difference
        of each to the reference. The attribute ``plugin_versions`` lists
        every plugin used, each method's included. Method-specific variables
        (PCE coefficients, samples) are not stacked; their names are listed in
        the attribute ``dropped_variables``.

    Notes
    -----
    What every method's run shares and pays only on first use in a process
    (imports, xarray's first dataset, the coupled system's code paths) runs
    once before any method is timed, in a nominal solve on a few frequencies
    (see ``setup_time``); so a method's ``wall_time`` does not depend on its
    place in ``methods``. Each method's own work (its systems, the track's
    condensation on the grid, its solves, statistics and post-processors) is
    in its ``wall_time``.
    """
    registry = registry or get_registry()
    settings = dict(settings or {})
    for name, table in settings.items():
        if not isinstance(table, dict):
            raise StudyError(
                f"compare.settings.{name}", f"must be a table of settings, got {table!r}"
            )
    if len(methods) < 2 or len(set(methods)) != len(methods):
        raise StudyError("compare.methods", "name at least two different methods")
    reference = reference or methods[0]
    if reference not in methods:
        raise StudyError("compare.reference", f"{reference!r} is not among {list(methods)}")
    # every method is built and checked (settings, sizes, post-processors) before any runs
    configured = [_configured(built, name, settings, registry) for name in methods]
    plugins = [_method_plugins(built, name, registry) for name in methods]
    setup = _shared_setup(built)
    results, times = [], []
    for method, used in zip(configured, plugins, strict=True):
        run = dataclasses.replace(built, method=method, plugins=used)
        start = time.perf_counter()
        results.append(run_built(run, progress=progress))
        times.append(time.perf_counter() - start)
    common = {
        v
        for v in set.intersection(*(set(r.data_vars) for r in results))
        if len({(r[v].dims, r[v].shape) for r in results}) == 1
    }
    dropped = sorted(set().union(*(set(r.data_vars) for r in results)) - common)
    stacked = xr.concat(
        [r[sorted(common)] for r in results],
        dim=xr.DataArray(list(methods), dims=schema.DIM_UQ_METHOD, name=schema.DIM_UQ_METHOD),
        coords="minimal",
        compat="override",
        combine_attrs="drop_conflicts",
    )
    stacked[schema.DIM_UQ_METHOD].attrs["long_name"] = "uncertainty quantification method"
    stacked["wall_time"] = xr.DataArray(
        np.array(times),
        dims=schema.DIM_UQ_METHOD,
        attrs={
            "units": "s",
            "long_name": "wall time of the method's run, post-processors included",
        },
    )
    stacked[VAR_SETUP_TIME] = xr.DataArray(
        setup,
        attrs={
            "units": "s",
            "long_name": "wall time of the set-up shared by the methods, run once before "
            "any is timed (imports, first dataset, nominal system); in no wall_time",
        },
    )
    for var in _COMPARED:
        if var in stacked:
            error = peak_normalised_error(stacked[var], stacked[var].sel(uq_method=reference))
            error.attrs = {
                "units": "1",
                "long_name": f"peak-normalised difference of {var} to {reference}",
            }
            stacked[f"{var}_error"] = error
    stacked.attrs.update(
        {
            **results[0].attrs,
            schema.ATTR_UQ_METHOD: ", ".join(methods),
            schema.ATTR_UQ_SETTINGS: json.dumps(
                {
                    m: json.loads(r.attrs[schema.ATTR_UQ_SETTINGS])
                    for m, r in zip(methods, results, strict=True)
                }
            ),
            schema.ATTR_PLUGIN_VERSIONS: json.dumps(
                {k: v for used in plugins for k, v in used.items()}, sort_keys=True
            ),
            "reference_method": reference,
            "dropped_variables": ", ".join(dropped),
        }
    )
    return stacked


def summary_lines(result: xr.Dataset) -> list[str]:
    """Lines reporting a comparison: the shared set-up, then each method's time and errors.

    Each method's error is the largest over outputs (and speeds) of its
    ``psd_mean_error`` and ``psd_std_error``: ``max_f |x − x_ref| / max_f |x_ref|``.

    Parameters
    ----------
    result : xarray.Dataset
        From :func:`compare_methods`.

    Returns
    -------
    list of str
    """
    lines = []
    if VAR_SETUP_TIME in result:
        lines.append(
            f"shared set-up: {float(result[VAR_SETUP_TIME]):.3g} s (once, in no method's time)"
        )
    reference = result.attrs.get("reference_method")
    method_dim = schema.DIM_UQ_METHOD
    for i, method in enumerate(result[method_dim].values):
        line = f"{method}: {float(result['wall_time'][i]):.3g} s"
        if method == reference:
            lines.append(f"{line} (reference)")
            continue
        errors = [
            f"{var} error {float(result[f'{var}_error'].isel({method_dim: i}).max()):.2g}"
            for var in _COMPARED
            if f"{var}_error" in result
        ]
        lines.append(", ".join([line, *errors]))
    if reference is not None and any(f"{v}_error" in result for v in _COMPARED):
        lines.append(
            f"errors: max_f |x - x_ref| / max_f |x_ref| against {reference}, "
            "the largest over outputs and speeds"
        )
    return lines
