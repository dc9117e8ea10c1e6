"""The ``en12299`` post-processor: EN 12299:2009 continuous comfort from the
vertical acceleration, deterministic or as a distribution over the uncertain
parameters.

EN 12299 weights the vertical acceleration by ``W_b``
(:data:`uqrail_metrics.comfort_weighting.WB`), forms its RMS over successive
5-s windows, takes ``a_ZP95``, the 95th percentile of those RMS values, and
the continuous comfort ``C_Cz = 2 a_ZP95`` (m s⁻²).

From a PSD. The weighted acceleration of a linear model under stationary
Gaussian excitation is a stationary Gaussian process of PSD ``|W_b|² S``.
The mean square ``X`` of a window of ``T = window`` seconds then has
``E X = σ² = ∫ |W_b|² S df`` and
``Var X = (2/T) ∫_{−T}^{T} (1 − |τ|/T) R(τ)² dτ`` with ``R`` the weighted
autocovariance, the inverse cosine transform of ``|W_b|² S``
(:mod:`uqrail_metrics.comfort_weighting`). ``X`` is taken as the scaled
chi-square ``g χ²_ν`` of that mean and variance (Satterthwaite–Welch), and
``a_ZP95`` as the 95 % quantile of ``√X``: the percentile a measurement of
infinitely many windows gives; a record of ``m`` windows (60 in 5 minutes)
estimates it with its own scatter. Against the exact law of ``X`` (a
weighted sum of χ²₁ over the eigenvalues of the sampled window covariance)
the approximation puts ``a_ZP95`` low by 0.3 % (ν ≈ 80) to 0.8 % (ν ≈ 13)
on the test spectra; time-domain realisations confirm the exact law within
their sampling error (``tests/metrics/test_metrics_en12299.py``).

Under uncertainty ``a_ZP95`` is a nonlinear function of the whole PSD: each
surrogate draw or kept Monte Carlo sample gives its PSD, hence ``E X`` and
``Var X`` (one quadratic form each), hence ``C_Cz``
(:mod:`uqrail_metrics.index_distribution`).

What the vertical-only model cannot give: the mean comfort
``N_MV = 6 √((a_XP95^{W_d})² + (a_YP95^{W_d})² + (a_ZP95^{W_b})²)`` needs the
longitudinal and lateral floor accelerations, which a vertical model does not
have; only its vertical term ``a_ZP95`` and ``C_Cz`` are formed.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from uqrail import schema
from uqrail.problem import Problem
from uqrail.schema import VariableSpec
from uqrail_metrics._common import check_positive
from uqrail_metrics.comfort import ComfortIndex
from uqrail_metrics.comfort_weighting import WB, ShortTimeMeanSquare, rms_quantile
from uqrail_metrics.index_distribution import (
    IndexVariables,
    SurrogateDraws,
    kept_psd_samples,
    labelled_spec,
    surrogate_psd_samples,
)

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["EN12299"]

VAR_EN12299 = "en12299"
VAR_EN12299_AZP95 = "en12299_azp95"
VAR_EN12299_RMS = "en12299_rms"
VAR_EN12299_DOF = "en12299_dof"
#: The percentile of the window RMS values that EN 12299 takes.
PERCENTILE = 95.0

SPECS = {
    spec.name: spec
    for spec in (
        VariableSpec(
            VAR_EN12299,
            (schema.DIM_OUTPUT,),
            "EN 12299 continuous comfort C_Cz = 2 a_ZP95 (vertical)",
            "m s-2",
        ),
        VariableSpec(
            VAR_EN12299_AZP95,
            (schema.DIM_OUTPUT,),
            "95th percentile of the window RMS of the Wb-weighted vertical acceleration",
            "m s-2",
        ),
        VariableSpec(
            VAR_EN12299_RMS,
            (schema.DIM_OUTPUT,),
            "RMS of the Wb-weighted vertical acceleration (long-time)",
            "m s-2",
        ),
        VariableSpec(
            VAR_EN12299_DOF,
            (schema.DIM_OUTPUT,),
            "degrees of freedom 2 (E X)^2 / Var X of the scaled chi-square law of the "
            "window mean square X",
            "1",
        ),
    )
}


class EN12299(ComfortIndex):
    """EN 12299:2009 continuous comfort ``C_Cz = 2 a_ZP95`` of the vertical
    acceleration, deterministic or as a distribution.

    ``a_ZP95`` is the 95 % quantile of the RMS over ``window``-second windows
    of the ``W_b``-weighted acceleration, from the law of the window mean
    square of a stationary Gaussian process (scaled chi-square of its exact
    mean and variance, see :mod:`uqrail_metrics.en12299`). On an uncertain
    result the distribution of ``C_Cz`` is sampled from the PCE surrogate
    (``pce_coef``) or from the kept Monte Carlo samples (``psd_samples``).
    The mean comfort ``N_MV`` needs lateral and longitudinal accelerations
    and is not formed.

    Parameters
    ----------
    outputs : list of str, optional
        Outputs to evaluate; every output whose quantity is ``acceleration``
        by default. Each must be an acceleration in m s⁻².
    window : float
        Length of the RMS windows, s (EN 12299: 5 s).
    limits : list of float
        Limits ``L`` of ``P(C_Cz < L)``, m s⁻².
    percentiles : list of float
        Percentiles of ``C_Cz`` reported, in per cent.
    samples : int
        Surrogate samples (ignored for Monte Carlo samples).
    seed : int, optional
        Seed of the surrogate samples (the result's seed when not given).
    f_min, f_max : float
        Range of the weighted PSD, Hz (zero outside).
    sobol : bool
        Also estimate first-order and total Sobol indices of ``C_Cz`` by
        pick-freeze on the surrogate (needs ``pce_coef``), with their
        asymptotic intervals (:mod:`uqrail_metrics.index_sobol`).
    sobol_samples : int
        Base sample size ``N`` of the pick-freeze estimate, ``(n + 2) N``
        surrogate evaluations.
    sobol_confidence : float
        Level of the indices' intervals, in (0, 1).
    keep_samples : bool
        Also return the samples of ``C_Cz`` (``en12299_samples``).

    Notes
    -----
    Deterministic result: ``en12299`` (``C_Cz``), ``en12299_azp95``,
    ``en12299_rms`` (the weighted RMS ``σ``) and ``en12299_dof`` (``ν``).
    Uncertain result: the statistics of ``C_Cz`` (``en12299_mean``,
    ``_mean_sem``, ``_var``, ``_percentile``, ``_prob_below``,
    ``_prob_below_sem``, ``_prob_below_fit``, ``_fit_name``, ``_fit_params``,
    ``_fit_loglik``, ``_samples``). Outputs not evaluated hold NaN (text
    ``"n/a"``).
    """

    name = "en12299"
    description = "EN 12299 continuous comfort C_Cz = 2 a_ZP95 (Wb, 5-s RMS windows)"
    variables = IndexVariables.define("en12299", "EN 12299 continuous comfort C_Cz", "m s-2")
    what = "the EN 12299 comfort index"

    def __init__(
        self,
        outputs: list[str] | None = None,
        window: float = 5.0,
        limits: list[float] | tuple[float, ...] = (0.3,),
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
        self.window = window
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
        check_positive("window", window, "s", high=3600.0)

    def _deterministic_names(self) -> frozenset[str]:
        return frozenset(SPECS)

    def _uncertain_extra_names(self) -> frozenset[str]:
        return frozenset()

    def _attrs(self) -> dict[str, Any]:
        return {
            "weighting": (
                "EN 12299 Wb: f1 0.4, f2 100, f3 = f4 16 (Q4 0.55), f5 2.5 (Q5 0.9), "
                "f6 4 Hz (Q6 0.95), K 1.024"
            ),
            "window": float(self.window),
            "window_law": (
                "scaled chi-square of the exact mean and variance of the window mean square "
                "of a stationary Gaussian process (Satterthwaite-Welch)"
            ),
            "integration_range": f"{self.f_min:g} to {self.f_max:g} Hz, piecewise-linear PSD",
        }

    def _short_time(self, frequency: np.ndarray) -> ShortTimeMeanSquare:
        return ShortTimeMeanSquare(frequency, WB, float(self.window), self.f_min, self.f_max)

    def _deterministic(
        self, psd: np.ndarray, frequency: np.ndarray, outputs: list[str], attrs: dict
    ) -> xr.Dataset:
        import xarray as xr

        mean, var = self._short_time(frequency).moments(psd)
        a95 = rms_quantile(mean, var, PERCENTILE / 100)
        dof = np.divide(2 * mean**2, var, out=np.full(mean.shape, np.inf), where=var > 0)
        coords = {schema.DIM_OUTPUT: outputs}
        values = {
            VAR_EN12299: 2 * a95,
            VAR_EN12299_AZP95: a95,
            VAR_EN12299_RMS: np.sqrt(np.maximum(mean, 0.0)),
            VAR_EN12299_DOF: dof,
        }
        return xr.Dataset(
            {name: labelled_spec(SPECS[name], v, coords, **attrs) for name, v in values.items()}
        )

    def _index_samples(
        self, result: xr.Dataset, problem: Problem, outputs: list[str]
    ) -> tuple[np.ndarray, str, Any]:
        short = self._short_time(problem.frequency.values)
        psd, source = kept_psd_samples(result, outputs)
        mean, var = short.moments(psd)
        return 2 * rms_quantile(mean, var, PERCENTILE / 100), source, None

    def _surrogate_index(
        self, draws: SurrogateDraws, problem: Problem, cache: dict[str, Any] | None = None
    ) -> np.ndarray:
        short = self._short_time(problem.frequency.values)
        count = draws.draws.shape[1]
        mean = np.empty((count, draws.coef.shape[0]))
        var = np.empty_like(mean)
        for sl, psd in surrogate_psd_samples(draws):
            mean[sl], var[sl] = short.moments(psd)
        return 2 * rms_quantile(mean, var, PERCENTILE / 100)

    def _uncertain_extra(
        self, index: np.ndarray, extra: Any, outputs: list[str], attrs: dict
    ) -> dict[str, xr.DataArray]:
        return {}
