"""The ``gb5599`` post-processor: the GB5599-85 ride stability index of eq 5.3,
deterministic or as a distribution over the uncertain parameters."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np

from uqrail import schema
from uqrail.checks import check_int
from uqrail.errors import ValidationError
from uqrail.interfaces import PostProcessor
from uqrail.interfaces.postprocessor import ResultContents
from uqrail.problem import Problem
from uqrail_metrics._common import (
    check_bool,
    check_names,
    check_numbers,
    check_positive,
    check_result_grid,
    labelled,
)
from uqrail_metrics.index_distribution import (
    ACCELERATION_UNITS,
    NOT_EVALUATED,
    IndexVariables,
    SurrogateDraws,
    apply_per_speed,
    index_statistics,
    kept_psd_samples,
    reindex_outputs,
    select_acceleration_outputs,
    surrogate_functional_samples,
    uncertain_source_error,
)
from uqrail_metrics.index_sobol import (
    SobolVariables,
    check_sobol_result,
    check_sobol_settings,
    check_sobol_size,
    check_sobol_source,
    index_sobol,
)
from uqrail_metrics.stability import GRADE_LIMITS, ride_grade
from uqrail_metrics.weighting import (
    CONVENTIONS,
    STANDARD_GRAVITY,
    Convention,
    integrand_weights,
    stability_index,
)

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["ACCELERATION_UNITS", "GB5599", "NOT_EVALUATED"]

#: The statistics of ``W`` (declared in :mod:`uqrail.schema`).
VARIABLES = IndexVariables.from_schema(schema.VAR_GB5599)
#: Its Sobol indices and their intervals.
SOBOL_VARIABLES = SobolVariables.define(schema.VAR_GB5599, "GB5599-85 stability index")


class GB5599(PostProcessor):
    """GB5599-85 vertical ride stability index ``W`` (Xiang et al. 2016, eq 5.3).

    ``W = 7.08 [∫_{f_min}^{f_max} (F(f)/f)^{2/3} G(f) df]^{3/20}`` with the
    vertical weighting ``F`` of eq 5.4 (``400/f²`` in the middle branch) and
    ``G`` the acceleration PSD in g² (``g = 9.81 m s⁻²``, the value implied by
    ``7.08 = 0.896 × 981^0.3``), taken from uqrail's one-sided per-Hz PSD by
    the factor of ``convention`` (:mod:`uqrail_metrics.weighting`). The
    integral is the trapezoid rule on the result's grid, which must cover
    ``[f_min, f_max]``.

    A deterministic result (``psd``) gives ``gb5599`` and its ``gb5599_grade``.
    An uncertain result gives the distribution of ``W``, sampled

    * from the PCE surrogate of a ``collocation`` / ``galerkin-pce`` result
      (``pce_coef``): ``samples`` parameter draws from the joint distribution
      with a generator seeded by ``seed`` (the result's ``seed`` attribute
      when not given, else 0; the draws are those of ``monte-carlo`` with
      ``rule = "random"`` and the same seed and count), the weighted integral
      evaluated exactly on the surrogate as a quadratic form in the basis
      (:mod:`uqrail_metrics.surrogate`); or
    * from the kept samples of a ``monte-carlo`` result (``psd_samples``, run
      with ``keep_samples = true``), one ``W`` per sample.

    Parameters
    ----------
    outputs : list of str, optional
        Outputs to evaluate; every output whose quantity is ``acceleration``
        by default. Each must be an acceleration in m s⁻².
    convention : {"one-sided-hz", "two-sided-hz", "one-sided-rad", "two-sided-rad"}
        Which PSD ``G`` eq 5.3 is fed: uqrail's one-sided per-Hz PSD times 1,
        1/2, 1/(2π) or 1/(4π). ``W`` scales as that factor to the 3/20.
    limits : list of float
        Limits ``L`` of ``P(W < L)``.
    percentiles : list of float
        Percentiles of ``W`` reported, in per cent.
    samples : int
        Surrogate samples (ignored for Monte Carlo samples).
    seed : int, optional
        Seed of the surrogate samples.
    f_min, f_max : float
        Integration range, Hz.
    gravity : float
        g in m s⁻² dividing the accelerations.
    vehicle : {"passenger", "freight"}
        Grade thresholds (:mod:`uqrail_metrics.stability`).
    keep_samples : bool
        Also return the samples of ``W`` (``gb5599_samples``).
    sobol : bool
        Also estimate first-order and total Sobol indices of ``W`` by the
        pick-freeze estimators on the surrogate (needs ``pce_coef``), with
        their asymptotic intervals (:mod:`uqrail_metrics.index_sobol`).
    sobol_samples : int
        Base sample size ``N`` of the pick-freeze estimate, ``(n + 2) N``
        surrogate evaluations.
    sobol_confidence : float
        Level of the indices' intervals, in (0, 1).

    Notes
    -----
    Uncertain result: ``gb5599_mean``, ``gb5599_mean_sem``, ``gb5599_var``
    (unbiased), ``gb5599_percentile`` ``(percentile, output)``,
    ``gb5599_prob_below`` (sample fraction) with ``gb5599_prob_below_sem``
    ``= √(p(1 − p)/N)`` and ``gb5599_prob_below_fit`` (fitted cdf), each
    ``(limit, output)``, ``gb5599_grade`` of the mean, the chosen family
    ``gb5599_fit_name``, its scipy arguments ``gb5599_fit_params``
    ``(output, fit_parameter)`` and the log-likelihood of every candidate
    ``gb5599_fit_loglik`` ``(fit_family, output)``
    (:func:`uqrail_metrics.stability.fit_distribution`). Every variable
    spans all the result's outputs: NaN (text: ``"n/a"``) at those not
    evaluated. A result with a ``velocity`` dimension is evaluated speed by
    speed.
    """

    name = "gb5599"
    description = "GB5599-85 ride stability index (eq 5.3), deterministic or its distribution"
    requires_any = (schema.VAR_PSD, schema.VAR_PCE_COEF, schema.VAR_PSD_SAMPLES)

    def __init__(
        self,
        outputs: list[str] | None = None,
        convention: Convention = "one-sided-hz",
        limits: list[float] | tuple[float, ...] = (2.5,),
        percentiles: list[float] | tuple[float, ...] = (5.0, 50.0, 95.0),
        samples: int = 10000,
        seed: int | None = None,
        f_min: float = 0.5,
        f_max: float = 80.0,
        gravity: float = STANDARD_GRAVITY,
        vehicle: Literal["passenger", "freight"] = "passenger",
        keep_samples: bool = True,
        sobol: bool = False,
        sobol_samples: int = 4096,
        sobol_confidence: float = 0.95,
    ) -> None:
        self.outputs = outputs
        self.convention = convention
        self.limits = limits
        self.percentiles = percentiles
        self.samples = samples
        self.seed = seed
        self.f_min = f_min
        self.f_max = f_max
        self.gravity = gravity
        self.vehicle = vehicle
        self.keep_samples = keep_samples
        self.sobol = sobol
        self.sobol_samples = sobol_samples
        self.sobol_confidence = sobol_confidence
        check_names("outputs", outputs)
        if convention not in CONVENTIONS:
            choices = ", ".join(map(repr, CONVENTIONS))
            raise ValidationError(f"convention must be one of {choices}, got {convention!r}")
        check_numbers("limits", limits)
        check_numbers("percentiles", percentiles, 0.0, 100.0)
        check_int("samples", samples, 2)
        if seed is not None:
            check_int("seed", seed, 0)
        for key, value in (("f_min", f_min), ("f_max", f_max), ("gravity", gravity)):
            check_positive(key, value)
        if not f_min < f_max:
            raise ValidationError(f"f_min ({f_min} Hz) must be below f_max ({f_max} Hz)")
        if vehicle not in GRADE_LIMITS:
            raise ValidationError(f"vehicle must be one of {sorted(GRADE_LIMITS)}, got {vehicle!r}")
        check_bool("keep_samples", keep_samples)
        check_sobol_settings(sobol, sobol_samples, sobol_confidence)

    # -- declarations ---------------------------------------------------------
    def produces(self, contents: ResultContents) -> frozenset[str] | None:
        """The index and grade of a deterministic result, the statistics of ``W``
        of an uncertain one (as :meth:`_evaluate` chooses)."""
        if contents.has(schema.VAR_PSD):
            return frozenset({schema.VAR_GB5599, schema.VAR_GB5599_GRADE})
        if not contents.has_any((schema.VAR_PSD_SAMPLES, schema.VAR_PCE_COEF)):
            return None
        added = set(VARIABLES.names(self.keep_samples)) | {schema.VAR_GB5599_GRADE}
        if self.sobol:
            added |= SOBOL_VARIABLES.names()
        return frozenset(added)

    def check_plan(self, problem: Problem, contents: ResultContents) -> None:
        """What the result needs, then the outputs and the integration range
        against the problem (see :meth:`selected_outputs`)."""
        super().check_plan(problem, contents)
        if self.sobol:
            check_sobol_source(self.name, contents, problem)
            check_sobol_size(self.name, problem, self.sobol_samples)
        self.selected_outputs(problem)
        try:
            integrand_weights(
                problem.frequency.values, self.f_min, self.f_max, self.convention, self.gravity
            )
        except ValidationError as exc:
            raise ValidationError(f"post-processor 'gb5599': {exc}") from None

    # -- selection ------------------------------------------------------------
    def selected_outputs(self, problem: Problem) -> list[str]:
        """The outputs evaluated for ``problem``.

        Raises
        ------
        ValidationError
            For an unknown output, one that is not an acceleration in m s⁻²,
            or (by default) a problem without acceleration outputs.
        """
        return select_acceleration_outputs(problem, self.outputs, self.name, "the stability index")

    def _common_attrs(self) -> dict:
        factor = CONVENTIONS[self.convention]
        return {
            "psd_convention_of_G": (
                f"{self.convention}: G = {factor:.10g} x (one-sided PSD per Hz) / g^2"
            ),
            "gravity": float(self.gravity),
            "integration_range": f"{self.f_min:g} to {self.f_max:g} Hz, trapezoid rule on the grid",
            "weighting": "GB5599-85 vertical: 0.325 f^2 (f <= 5.9), 400/f^2 (< 20), 1 (>= 20 Hz)",
        }

    # -- evaluation -----------------------------------------------------------
    def _apply(self, result: xr.Dataset, problem: Problem) -> xr.Dataset:
        return apply_per_speed(result, lambda one: self._apply_one(one, problem))

    def _apply_one(self, result: xr.Dataset, problem: Problem) -> xr.Dataset:
        # every output of the result, NaN ("n/a") where the index is not defined
        return reindex_outputs(self._evaluate(result, problem), problem)

    def _evaluate(self, result: xr.Dataset, problem: Problem) -> xr.Dataset:
        import xarray as xr

        if self.sobol:
            check_sobol_result(self.name, result, problem)

        check_result_grid(result, problem, "post-processor 'gb5599'")
        outputs = self.selected_outputs(problem)
        weights = integrand_weights(
            problem.frequency.values, self.f_min, self.f_max, self.convention, self.gravity
        )
        coords = {schema.DIM_OUTPUT: outputs}
        attrs = self._common_attrs()
        if schema.VAR_PSD in result:
            if self.sobol:
                raise ValidationError(
                    "post-processor 'gb5599': sobol = true needs a PCE surrogate (pce_coef); "
                    "the result is deterministic"
                )
            psd = result[schema.VAR_PSD].sel({schema.DIM_OUTPUT: outputs})
            psd = psd.transpose(schema.DIM_OUTPUT, schema.DIM_FREQUENCY).values
            index = stability_index(psd @ weights)
            variables = {
                schema.VAR_GB5599: labelled(schema.VAR_GB5599, index, coords, **attrs),
                schema.VAR_GB5599_GRADE: self._grades(index, coords),
            }
            return xr.Dataset(variables)

        sobol = None
        if schema.VAR_PSD_SAMPLES in result:
            psd, source = kept_psd_samples(result, outputs)
            index = stability_index(np.einsum("sof,f->so", psd, weights))
        elif schema.VAR_PCE_COEF in result:
            draws = SurrogateDraws.draw(result, problem, outputs, self.samples, self.seed)
            integrals, factors = surrogate_functional_samples(draws, weights)
            index = stability_index(integrals)
            source = draws.source
            if self.sobol:

                def index_at(points: SurrogateDraws) -> np.ndarray:
                    return stability_index(
                        surrogate_functional_samples(points, weights, factors)[0]
                    )

                sobol = (draws, index_at)
        else:
            raise uncertain_source_error(self.name, result)
        attrs["source"] = source
        out = self._statistics(index, outputs, attrs)
        if sobol is not None:
            out.update(
                index_sobol(
                    sobol[0],
                    problem,
                    self.sobol_samples,
                    sobol[1],
                    SOBOL_VARIABLES,
                    outputs,
                    self.sobol_confidence,
                    attrs,
                )
            )
        return out

    def _grades(self, index: np.ndarray, coords: dict) -> xr.DataArray:
        limits = GRADE_LIMITS[self.vehicle]
        return labelled(
            schema.VAR_GB5599_GRADE,
            np.array([ride_grade(float(w), self.vehicle) for w in index]),
            coords,
            thresholds=(
                f"{self.vehicle} vehicles: excellent < {limits[0]}, good < {limits[1]}, "
                f"qualified < {limits[2]}, else unqualified (GB5599-85)"
            ),
        )

    def _statistics(self, index: np.ndarray, outputs: list[str], attrs: dict) -> xr.Dataset:
        coords = {schema.DIM_OUTPUT: outputs}
        limits = np.asarray(check_numbers("limits", self.limits))
        percentiles = np.asarray(check_numbers("percentiles", self.percentiles, 0.0, 100.0))
        return index_statistics(
            index,
            outputs,
            VARIABLES,
            limits,
            percentiles,
            attrs,
            self.keep_samples,
            extra={schema.VAR_GB5599_GRADE: self._grades(index.mean(axis=0), coords)},
        )
