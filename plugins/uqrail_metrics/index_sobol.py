"""Sobol indices of a scalar index (GB5599's ``W``, ISO 2631-1's ``a_w``, EN 12299's
``N_MV``, the wheel-unloading ratio ``σ/P0``, a fatigue damage rate …) by pick-freeze
on the PCE surrogate, with the estimator's intervals.

The index post-processors already evaluate their index at parameter draws on
the surrogate (:class:`uqrail_metrics.index_distribution.SurrogateDraws`,
exactly as a quadratic form where the index is a functional of the PSD, from
the whole PSD otherwise). Here the same evaluation runs on the ``(n + 2) N``
points of a pick-freeze design drawn by the same generator, after the
distribution's draws (:func:`uqrail.pick_freeze.pick_freeze_points`), and the
estimators of :mod:`uqrail.pick_freeze` give first-order (Saltelli 2010) and
total (Jansen 1999) indices with their asymptotic normal intervals. Several
indices of one post-processor (the force indices' ratio and rate, or the damage
rate of each fatigue method) share one design (:func:`indices_sobol`).

Why sampling rather than a PCE of the index: the indices are non-polynomial
functions of the PSD (``W ∝ I^{3/20}``, ``a_w = √I``, a quantile of a
scaled chi-square for ``a_ZP95``), so a PCE of the index would add a second
truncation error with no interval of its own; a surrogate evaluation costs a
quadratic form of the basis (microseconds), so ``(n + 2) N`` of them are cheap,
and the interval then states the only error left beyond the surrogate's own.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from uqrail import schema
from uqrail.checks import check_int
from uqrail.dependence import dependence_attrs
from uqrail.errors import ValidationError
from uqrail.interfaces.method import FLOAT_BYTES, check_memory
from uqrail.interfaces.postprocessor import ResultContents
from uqrail.level import refuse_level
from uqrail.pick_freeze import check_confidence, pick_freeze_estimates, pick_freeze_points
from uqrail.problem import Problem
from uqrail.schema import VariableSpec
from uqrail_metrics._common import check_bool
from uqrail_metrics.index_distribution import SurrogateDraws, labelled_spec
from uqrail_metrics.surrogate import sample_parameters

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "SobolVariables",
    "check_sobol_result",
    "check_sobol_settings",
    "check_sobol_size",
    "check_sobol_source",
    "index_sobol",
    "indices_sobol",
]


@dataclass(frozen=True)
class SobolVariables:
    """The Sobol-index variables of one index: ``sobol_<prefix>_first``,
    ``_total``, ``_first_interval`` and ``_total_interval``.

    Attributes
    ----------
    specs : mapping of str to VariableSpec
        Keyed ``"first"``, ``"total"``, ``"first_interval"``, ``"total_interval"``.
    """

    specs: Mapping[str, VariableSpec]

    @classmethod
    def define(cls, prefix: str, label: str) -> SobolVariables:
        """The variables of an index ``label`` with variable prefix ``prefix``.

        A name :mod:`uqrail.schema` declares keeps its declaration.
        """
        pair = (schema.DIM_PARAMETER, schema.DIM_OUTPUT)
        specs = {}
        for role, dims, text in (
            ("first", pair, f"first-order Sobol index of the {label} (pick-freeze estimate)"),
            ("total", pair, f"total Sobol index of the {label} (pick-freeze estimate)"),
            (
                "first_interval",
                (schema.DIM_BOUND, *pair),
                f"confidence interval of the first-order Sobol index of the {label}",
            ),
            (
                "total_interval",
                (schema.DIM_BOUND, *pair),
                f"confidence interval of the total Sobol index of the {label}",
            ),
        ):
            name = f"sobol_{prefix}_{role}"
            specs[role] = schema.VARIABLES.get(name, VariableSpec(name, dims, text, "1"))
        return cls(specs)

    def names(self) -> frozenset[str]:
        """The four variable names."""
        return frozenset(spec.name for spec in self.specs.values())


def check_sobol_settings(sobol: Any, sobol_samples: Any, confidence: Any) -> None:
    """Refuse bad ``sobol``, ``sobol_samples`` and ``sobol_confidence`` settings."""
    check_bool("sobol", sobol)
    check_int("sobol_samples", sobol_samples, 2)
    check_confidence("sobol_confidence", confidence)


def check_sobol_size(who: str, problem: Problem, samples: int, values: int = 1) -> None:
    """Refuse a pick-freeze design on the surrogate too large for memory: ``(d + 2) N``
    points of ``d`` germs, ``values`` numbers per output at each (the index values and
    what their evaluation holds, e.g. a force index's spectral moments) and the draws'
    factors."""
    d, p = problem.parameters.dimension, len(problem.outputs)
    points = (d + 2) * float(samples)
    check_memory(
        f"sobol_samples = {samples}: {points:.3g} surrogate evaluations of post-processor "
        f"{who!r} would",
        FLOAT_BYTES * points * (d + values * p + 1),
    )


def check_sobol_source(who: str, contents: ResultContents, problem: Problem) -> None:
    """Refuse ``sobol = true`` on a result that will hold no PCE surrogate, or with an
    uncertain excitation level (the indices are over the structural parameters)."""
    refuse_level(
        problem, f"post-processor {who!r}: with sobol = true the indices", "set sobol = false"
    )
    if contents.has(schema.VAR_PCE_COEF) is False or contents.has_any(
        (schema.VAR_PSD, schema.VAR_PSD_SAMPLES)
    ):
        raise ValidationError(
            f"post-processor {who!r}: sobol = true needs a PCE surrogate (pce_coef) of "
            f"collocation, galerkin-pce or regression-pce; {contents.source or 'the method'} "
            f"gives {', '.join(sorted(contents.variables))}"
        )


def check_sobol_result(who: str, result: xr.Dataset, problem: Problem) -> None:
    """:func:`check_sobol_source` on a computed result (a post-processor applied
    directly, whose plan was not checked when a study was built)."""
    contents = ResultContents(frozenset(map(str, result.data_vars)), source="the result")
    check_sobol_source(who, contents, problem)


def index_sobol(
    draws: SurrogateDraws,
    problem: Problem,
    samples: int,
    index_at: Callable[[SurrogateDraws], np.ndarray],
    variables: SobolVariables,
    outputs: list[str],
    confidence: float,
    attrs: Mapping[str, Any],
) -> dict[str, xr.DataArray]:
    """Pick-freeze Sobol indices of an index on the surrogate, with their intervals.

    Parameters
    ----------
    draws : SurrogateDraws
        The distribution's draws; the pick-freeze points continue its generator.
    problem : Problem
        Gives the parameters' joint distribution.
    samples : int
        Base size ``N``: ``(n + 2) N`` surrogate evaluations.
    index_at : callable
        The index ``(M, p)`` at the draws of a :class:`SurrogateDraws` (the
        post-processor's own evaluation).
    variables : SobolVariables
        Names and labels.
    outputs : list of str
        The ``p`` outputs.
    confidence : float
        Level of the intervals.
    attrs : mapping
        Attributes of every variable.

    Returns
    -------
    dict of str to DataArray
    """
    return indices_sobol(
        draws,
        problem,
        samples,
        lambda design: {"index": index_at(design)},
        {"index": variables},
        outputs,
        confidence,
        attrs,
    )


def indices_sobol(
    draws: SurrogateDraws,
    problem: Problem,
    samples: int,
    indices_at: Callable[[SurrogateDraws], Mapping[str, np.ndarray]],
    variables: Mapping[str, SobolVariables],
    outputs: list[str],
    confidence: float,
    attrs: Mapping[str, Any],
) -> dict[str, xr.DataArray]:
    """Pick-freeze Sobol indices of several indices on one design, with their intervals.

    The indices are evaluated once at the ``(n + 2) N`` points and estimated in one
    call of :func:`uqrail.pick_freeze.pick_freeze_estimates` over them all.

    Parameters
    ----------
    draws : SurrogateDraws
        The distribution's draws; the pick-freeze points continue its generator.
    problem : Problem
        Gives the parameters' joint distribution.
    samples : int
        Base size ``N``: ``(n + 2) N`` surrogate evaluations.
    indices_at : callable
        Each index ``(M, p)`` at the draws of a :class:`SurrogateDraws`, keyed as
        ``variables``.
    variables : mapping of str to SobolVariables
        Names and labels of each index's Sobol variables.
    outputs : list of str
        The ``p`` outputs.
    confidence : float
        Level of the intervals.
    attrs : mapping
        Attributes of every variable.

    Returns
    -------
    dict of str to DataArray
    """
    space = problem.parameters
    d = space.dimension
    a = sample_parameters(space, samples, draws.rng)
    b = sample_parameters(space, samples, draws.rng)
    points = pick_freeze_points(a, b)
    design = SurrogateDraws(draws.basis, draws.coef, points, draws.rng, draws.source)
    evaluated = indices_at(design)
    keys = list(variables)
    # ((d + 2) N, k, p): every index at every point
    values = np.stack([np.asarray(evaluated[key], dtype=float) for key in keys], axis=1)
    n = samples
    est = pick_freeze_estimates(
        values[:n], values[n : 2 * n], values[2 * n :].reshape(d, n, *values.shape[1:]), confidence
    )
    coords = {schema.DIM_PARAMETER: list(space.names), schema.DIM_OUTPUT: outputs}
    bounds = {schema.DIM_BOUND: list(schema.BOUNDS), **coords}
    note = {
        **attrs,
        "method": (
            f"pick-freeze on the surrogate, N = {n} base samples ({(d + 2) * n} evaluations); "
            "first order: Saltelli et al. (2010), total: Jansen (1999)"
        ),
        **dependence_attrs(space.correlation, space.names),
    }
    interval = {
        **note,
        "confidence": float(confidence),
        "interval": "asymptotic normal interval of the estimator (delta method)",
    }
    out = {}
    for i, key in enumerate(keys):
        spec = variables[key].specs
        out[spec["first"].name] = labelled_spec(spec["first"], est.first[:, i], coords, **note)
        out[spec["total"].name] = labelled_spec(spec["total"], est.total[:, i], coords, **note)
        out[spec["first_interval"].name] = labelled_spec(
            spec["first_interval"], est.first_interval[:, :, i], bounds, **interval
        )
        out[spec["total_interval"].name] = labelled_spec(
            spec["total_interval"], est.total_interval[:, :, i], bounds, **interval
        )
    return out
