"""The ``iso2631`` post-processor: ISO 2631-1:1997 seated comfort from the
vertical (z-axis) acceleration, deterministic or as a distribution over the
uncertain parameters.

* ``a_w = √(∫_{f_min}^{f_max} |W_k(f)|² S(f) df)``, the frequency-weighted RMS
  acceleration (ISO 2631-1 eq 1 in the frequency domain), ``W_k`` the filter
  of :data:`uqrail_metrics.comfort_weighting.WK` and ``S`` the one-sided PSD
  per Hz; the integral is the exact integral of the piecewise-linear
  interpolant of ``|W_k|² S`` (:mod:`uqrail_metrics.weighting`);
* the estimated vibration dose value ``eVDV = 1.4 a_w T^{1/4}`` (ISO 2631-1
  §6.3.2) for the exposure ``duration`` ``T``, in m s⁻¹·⁷⁵;
* the comfort reaction of ISO 2631-1 Annex C (C.2.3), whose bands overlap and
  are reported as the standard gives them: every band holding ``a_w``,
  e.g. ``"a little uncomfortable; fairly uncomfortable"`` at 0.55 m s⁻².

Under uncertainty ``a_w²`` is a linear functional of the PSD, evaluated
exactly on a PCE surrogate or per kept Monte Carlo sample
(:mod:`uqrail_metrics.index_distribution`); its mean is the integral against
the mean PSD. Only the z-axis term is formed: the vertical model gives no
x- and y-axis accelerations, so the vibration total value of ISO 2631-1
eq 5 is not available.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from uqrail import schema
from uqrail.problem import Problem
from uqrail.schema import VariableSpec
from uqrail_metrics._common import check_positive
from uqrail_metrics.comfort import ComfortIndex
from uqrail_metrics.comfort_weighting import WK
from uqrail_metrics.index_distribution import (
    IndexVariables,
    SurrogateDraws,
    kept_psd_samples,
    labelled_spec,
    surrogate_functional_samples,
)
from uqrail_metrics.weighting import linear_interpolant_weights

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["COMFORT_REACTIONS", "ISO2631", "comfort_reaction", "weighted_rms_weights"]

#: ISO 2631-1:1997 Annex C.2.3: (lower, upper, reaction), m s-2; overlapping.
COMFORT_REACTIONS: tuple[tuple[float, float, str], ...] = (
    (0.0, 0.315, "not uncomfortable"),
    (0.315, 0.63, "a little uncomfortable"),
    (0.5, 1.0, "fairly uncomfortable"),
    (0.8, 1.6, "uncomfortable"),
    (1.25, 2.5, "very uncomfortable"),
    (2.0, float("inf"), "extremely uncomfortable"),
)

VAR_ISO2631 = "iso2631"
VAR_ISO2631_EVDV = "iso2631_evdv"
VAR_ISO2631_GRADE = "iso2631_grade"
VAR_ISO2631_EVDV_MEAN = "iso2631_evdv_mean"
VAR_ISO2631_EVDV_VAR = "iso2631_evdv_var"
EVDV_UNITS = "m s-1.75"

SPECS = {
    spec.name: spec
    for spec in (
        VariableSpec(
            VAR_ISO2631,
            (schema.DIM_OUTPUT,),
            "ISO 2631-1 frequency-weighted (Wk) RMS acceleration a_w",
            "m s-2",
        ),
        VariableSpec(
            VAR_ISO2631_EVDV,
            (schema.DIM_OUTPUT,),
            "ISO 2631-1 estimated vibration dose value 1.4 a_w T^(1/4)",
            EVDV_UNITS,
        ),
        VariableSpec(
            VAR_ISO2631_GRADE,
            (schema.DIM_OUTPUT,),
            "ISO 2631-1 Annex C comfort reaction of the (mean) weighted RMS acceleration",
            "1",
        ),
        VariableSpec(
            VAR_ISO2631_EVDV_MEAN,
            (schema.DIM_OUTPUT,),
            "mean of the ISO 2631-1 estimated vibration dose value",
            EVDV_UNITS,
        ),
        VariableSpec(
            VAR_ISO2631_EVDV_VAR,
            (schema.DIM_OUTPUT,),
            "variance of the ISO 2631-1 estimated vibration dose value",
            "m2 s-3.5",
        ),
    )
}


def comfort_reaction(a_w: float) -> str:
    """Every ISO 2631-1 Annex C reaction whose band holds ``a_w`` (m s⁻²), joined by
    ``"; "``: below 0.315 the first, above 2 the last, the others with both
    limits included (0.55 is "a little uncomfortable; fairly uncomfortable")."""
    if not np.isfinite(a_w):
        return "undefined"
    first, last = COMFORT_REACTIONS[0], COMFORT_REACTIONS[-1]
    names = [first[2]] if a_w < first[1] else []
    names += [name for low, high, name in COMFORT_REACTIONS[1:-1] if low <= a_w <= high]
    if a_w > last[0]:
        names.append(last[2])
    return "; ".join(names)


def weighted_rms_weights(frequency: np.ndarray, f_min: float, f_max: float) -> np.ndarray:
    """Weights ``a`` with ``a_w² = Σ a_i S(f_i)``: ``|W_k(f_i)|²`` times the
    interpolant weights of :func:`uqrail_metrics.weighting.linear_interpolant_weights`."""
    f = np.asarray(frequency, dtype=float)
    return linear_interpolant_weights(f, f_min, f_max) * WK.magnitude(f) ** 2


class ISO2631(ComfortIndex):
    """ISO 2631-1:1997 seated comfort, vertical axis: ``a_w``, eVDV and the
    comfort reaction, deterministic or as a distribution.

    ``a_w = √(∫ |W_k|² S df)`` over ``[f_min, f_max]`` with the ``W_k`` filter
    of ISO 2631-1 Annex A, ``eVDV = 1.4 a_w T^{1/4}`` with ``T = duration``,
    and the Annex C reaction bands (overlapping, reported together). On an
    uncertain result the distribution of ``a_w`` is sampled from the PCE
    surrogate (``pce_coef``) or from the kept Monte Carlo samples
    (``psd_samples``), as ``gb5599`` samples ``W``.

    Parameters
    ----------
    outputs : list of str, optional
        Outputs to evaluate; every output whose quantity is ``acceleration``
        by default. Each must be an acceleration in m s⁻².
    duration : float
        Exposure duration ``T`` of the eVDV, s.
    limits : list of float
        Limits ``L`` of ``P(a_w < L)``, m s⁻².
    percentiles : list of float
        Percentiles of ``a_w`` reported, in per cent.
    samples : int
        Surrogate samples (ignored for Monte Carlo samples).
    seed : int, optional
        Seed of the surrogate samples (the result's seed when not given).
    f_min, f_max : float
        Integration range, Hz (ISO 2631-1 comfort: 0.5 to 80 Hz).
    sobol : bool
        Also estimate first-order and total Sobol indices of ``a_w`` by
        pick-freeze on the surrogate (needs ``pce_coef``), with their
        asymptotic intervals (:mod:`uqrail_metrics.index_sobol`).
    sobol_samples : int
        Base sample size ``N`` of the pick-freeze estimate, ``(n + 2) N``
        surrogate evaluations.
    sobol_confidence : float
        Level of the indices' intervals, in (0, 1).
    keep_samples : bool
        Also return the samples of ``a_w`` (``iso2631_samples``).

    Notes
    -----
    Deterministic result: ``iso2631`` (``a_w``, m s⁻²), ``iso2631_evdv``
    (m s⁻¹·⁷⁵) and ``iso2631_grade`` (the reaction). Uncertain result: the
    statistics of ``a_w`` (``iso2631_mean``, ``_mean_sem``, ``_var``,
    ``_percentile``, ``_prob_below``, ``_prob_below_sem``,
    ``_prob_below_fit``, ``_fit_name``, ``_fit_params``, ``_fit_loglik``,
    ``_samples``), ``iso2631_grade`` of the mean, and ``iso2631_evdv_mean``,
    ``iso2631_evdv_var``. Outputs not evaluated hold NaN (text ``"n/a"``).
    """

    name = "iso2631"
    description = "ISO 2631-1 seated comfort (Wk-weighted RMS, eVDV, comfort reaction)"
    variables = IndexVariables.define(
        "iso2631", "ISO 2631-1 weighted RMS acceleration a_w", "m s-2"
    )
    what = "the ISO 2631-1 weighted acceleration"

    def __init__(
        self,
        outputs: list[str] | None = None,
        duration: float = 3600.0,
        limits: list[float] | tuple[float, ...] = (0.315,),
        percentiles: list[float] | tuple[float, ...] = (5.0, 50.0, 95.0),
        samples: int = 10000,
        seed: int | None = None,
        f_min: float = 0.5,
        f_max: float = 80.0,
        keep_samples: bool = True,
        sobol: bool = False,
        sobol_samples: int = 4096,
        sobol_confidence: float = 0.95,
    ) -> None:
        self.outputs = outputs
        self.duration = duration
        self.limits = limits
        self.percentiles = percentiles
        self.samples = samples
        self.seed = seed
        self.f_min = f_min
        self.f_max = f_max
        self.keep_samples = keep_samples
        self.sobol = sobol
        self.sobol_samples = sobol_samples
        self.sobol_confidence = sobol_confidence
        self._check_common()
        check_positive("duration", duration, "s")

    def _deterministic_names(self) -> frozenset[str]:
        return frozenset({VAR_ISO2631, VAR_ISO2631_EVDV, VAR_ISO2631_GRADE})

    def _uncertain_extra_names(self) -> frozenset[str]:
        return frozenset({VAR_ISO2631_GRADE, VAR_ISO2631_EVDV_MEAN, VAR_ISO2631_EVDV_VAR})

    def _evdv_factor(self) -> float:
        return 1.4 * float(self.duration) ** 0.25

    def _attrs(self) -> dict[str, Any]:
        return {
            "weighting": (
                "ISO 2631-1 Wk: f1 0.4, f2 100, f3 = f4 12.5 (Q4 0.63), f5 2.37 (Q5 0.91), "
                "f6 3.35 Hz (Q6 0.91)"
            ),
            "integration_range": (
                f"{self.f_min:g} to {self.f_max:g} Hz, piecewise-linear |Wk|^2 S on the grid"
            ),
            "duration": float(self.duration),
        }

    def _grades(self, a_w: np.ndarray, outputs: list[str]) -> xr.DataArray:
        bands = ", ".join(
            f"{name} {low:g} to {high:g}" if np.isfinite(high) else f"{name} above {low:g}"
            for low, high, name in COMFORT_REACTIONS
        )
        return labelled_spec(
            SPECS[VAR_ISO2631_GRADE],
            np.array([comfort_reaction(float(a)) for a in a_w]),
            {schema.DIM_OUTPUT: outputs},
            bands=f"ISO 2631-1 Annex C, m s-2 (overlapping): {bands}",
        )

    def _deterministic(
        self, psd: np.ndarray, frequency: np.ndarray, outputs: list[str], attrs: dict
    ) -> xr.Dataset:
        import xarray as xr

        a_w = np.sqrt(np.maximum(psd @ weighted_rms_weights(frequency, self.f_min, self.f_max), 0))
        coords = {schema.DIM_OUTPUT: outputs}
        return xr.Dataset(
            {
                VAR_ISO2631: labelled_spec(SPECS[VAR_ISO2631], a_w, coords, **attrs),
                VAR_ISO2631_EVDV: labelled_spec(
                    SPECS[VAR_ISO2631_EVDV], self._evdv_factor() * a_w, coords, **attrs
                ),
                VAR_ISO2631_GRADE: self._grades(a_w, outputs),
            }
        )

    def _index_samples(
        self, result: xr.Dataset, problem: Problem, outputs: list[str]
    ) -> tuple[np.ndarray, str, Any]:
        weights = weighted_rms_weights(problem.frequency.values, self.f_min, self.f_max)
        psd, source = kept_psd_samples(result, outputs)
        square = np.einsum("sof,f->so", psd, weights)
        return np.sqrt(np.maximum(square, 0.0)), source, None

    def _surrogate_index(
        self, draws: SurrogateDraws, problem: Problem, cache: dict[str, Any] | None = None
    ) -> np.ndarray:
        weights = weighted_rms_weights(problem.frequency.values, self.f_min, self.f_max)
        # the quadratic factors depend on the surrogate only: formed once per run
        cache = {} if cache is None else cache
        square, cache["factors"] = surrogate_functional_samples(
            draws, weights, cache.get("factors")
        )
        return np.sqrt(np.maximum(square, 0.0))

    def _uncertain_extra(
        self, index: np.ndarray, extra: Any, outputs: list[str], attrs: dict
    ) -> dict[str, xr.DataArray]:
        coords = {schema.DIM_OUTPUT: outputs}
        evdv = self._evdv_factor() * index
        return {
            VAR_ISO2631_GRADE: self._grades(index.mean(axis=0), outputs),
            VAR_ISO2631_EVDV_MEAN: labelled_spec(
                SPECS[VAR_ISO2631_EVDV_MEAN], evdv.mean(axis=0), coords, **attrs
            ),
            VAR_ISO2631_EVDV_VAR: labelled_spec(
                SPECS[VAR_ISO2631_EVDV_VAR], evdv.var(axis=0, ddof=1), coords, **attrs
            ),
        }
