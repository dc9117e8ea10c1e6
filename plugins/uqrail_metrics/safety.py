"""The ``wheel-unloading`` post-processor: the dynamic wheel-rail contact force
against the static wheel load, deterministic or as a distribution.

For each contact-force output ``contact_force_<j>`` with PSD ``G`` and the
static load ``P0`` of contact ``j`` (the vehicle's ``static_contact_loads``):

* ``σ = √m0``, ``m0 = ∫ G df``, and the ratio ``σ/P0``, with ``k σ/P0`` for a
  chosen multiple ``k`` (3 by default: a Gaussian force stays within ``3σ``
  99.73 % of the time);
* the rate at which the wheel unloads by more than ``a = limit · P0`` (the
  dynamic force falling below ``−a``), by Rice's formula for a zero-mean
  stationary Gaussian process, ``ν(a) = √(m2/m0) exp(−a²/(2 m0))`` per second
  with ``m_k = ∫ f^k G df``, ``f`` in Hz (:mod:`uqrail_metrics.spectral_moments`),
  and per km as ``ν · 1000/v`` at the problem's speed ``v`` (m/s).

The limit is the user's; the default ``limit = 0.6`` follows GB 5599-85,
which limits the rate of wheel-load reduction ``ΔP/P̄`` to 0.65 (the danger
limit) with 0.60 as the permissible value, and matches EN 14363's bound
``ΔQ/Q0 ≤ 0.6`` on the quasi-static unloading of its twisted-track test (a
quasi-static criterion, not one of a dynamic rate). Check it against the
edition of the standard in use.

The ratio is of the force's RMS over the study's frequency grid, i.e. over the
wavelengths ``v/f_max`` to ``v/f_min`` at each speed (see the user guide on
``σ/P0`` against speed with the ``xiang2016`` spectrum).

Under uncertainty the distributions of ``σ/P0`` and of the rate per second are
sampled from a PCE surrogate or the kept Monte Carlo samples
(:mod:`uqrail_metrics.index_distribution`), with ``P0`` of each sample's
parameters (the vehicle's masses may be uncertain). On a surrogate, ``sobol = true``
adds the Sobol indices of ``σ/P0`` and of the rate per second by pick-freeze
(:mod:`uqrail_metrics.index_sobol`); those of ``k σ/P0`` and of the rate per km
are the same (constant multiples).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from uqrail import schema
from uqrail.problem import Problem
from uqrail.schema import VariableSpec
from uqrail_metrics._common import check_numbers, check_positive
from uqrail_metrics.index_distribution import IndexVariables, index_statistics, labelled_spec
from uqrail_metrics.index_sobol import SobolVariables
from uqrail_metrics.spectral_moments import ForceIndex, rice_rate

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "DIM_RATE_LIMIT",
    "DIM_RATIO_LIMIT",
    "RATE_VARIABLES",
    "RATIO_VARIABLES",
    "SOBOL_VARIABLES",
    "SPECS",
    "WheelUnloading",
]

VAR_SIGMA = "wheel_unloading_sigma"
VAR_STATIC = "wheel_unloading_static_load"
VAR_RATIO = "wheel_unloading"
VAR_RATIO_K = "wheel_unloading_k"
VAR_RATE = "wheel_unloading_rate"
VAR_RATE_KM = "wheel_unloading_rate_km"
VAR_M0_MEAN = "wheel_unloading_m0_mean"
#: The dimensions of the limits of the ratio and of the rate (not ``limit``, which
#: other index post-processors of the same result may use with other values).
DIM_RATIO_LIMIT = "ratio_limit"
DIM_RATE_LIMIT = "rate_limit"
VAR_RATE_KM_MEAN = "wheel_unloading_rate_km_mean"

_OUT = (schema.DIM_OUTPUT,)
SPECS = {
    spec.name: spec
    for spec in (
        VariableSpec(VAR_SIGMA, _OUT, "standard deviation of the dynamic contact force", "N"),
        VariableSpec(VAR_STATIC, _OUT, "static wheel load P0 of the contact", "N"),
        VariableSpec(VAR_RATIO, _OUT, "wheel-unloading ratio sigma/P0", "1"),
        VariableSpec(VAR_RATIO_K, _OUT, "wheel-unloading ratio k sigma/P0", "1"),
        VariableSpec(
            VAR_RATE, _OUT, "Rice rate of the dynamic force falling below -limit P0", "s-1"
        ),
        VariableSpec(
            VAR_RATE_KM, _OUT, "rate of the dynamic force falling below -limit P0 per km", "km-1"
        ),
        VariableSpec(
            VAR_M0_MEAN, _OUT, "mean over the samples of the contact-force variance m0", "N2"
        ),
        VariableSpec(
            VAR_RATE_KM_MEAN, _OUT, "mean over the samples of the unloading rate per km", "km-1"
        ),
    )
}

#: The statistics of ``σ/P0`` on an uncertain result.
RATIO_VARIABLES = IndexVariables.define("wheel_unloading", "wheel-unloading ratio sigma/P0", "1")
#: The statistics of the unloading rate per second on an uncertain result.
RATE_VARIABLES = IndexVariables.define(
    "wheel_unloading_rate", "Rice rate of unloading beyond the limit", "s-1"
)
#: The Sobol indices of ``σ/P0`` and of the rate per second, keyed by their prefix.
SOBOL_VARIABLES = {
    RATIO_VARIABLES.prefix: SobolVariables.define(
        RATIO_VARIABLES.prefix, "wheel-unloading ratio sigma/P0"
    ),
    RATE_VARIABLES.prefix: SobolVariables.define(
        RATE_VARIABLES.prefix, "Rice rate of unloading beyond the limit"
    ),
}


class WheelUnloading(ForceIndex):
    """Dynamic contact force over the static wheel load, and Rice's rate of
    unloading beyond ``limit · P0``, deterministic or as distributions.

    Parameters
    ----------
    outputs : list of str, optional
        Contact-force outputs (``contact_force_<j>``, N) to evaluate; all of
        them by default.
    limit : float
        Unloading ratio ``a/P0`` whose exceedance rate is reported; 0.6 by
        default (GB 5599-85's permissible 0.60, EN 14363's quasi-static
        ``ΔQ/Q0 ≤ 0.6``; the limit is the user's, see the module notes).
    k : float
        Multiple ``k`` of ``k σ/P0``.
    ratio_limits : list of float
        Limits ``L`` of ``P(σ/P0 < L)`` on an uncertain result (dimension
        ``ratio_limit``); 0.2 by default (``3σ`` reaching 0.6 ``P0``).
    rate_limits : list of float
        Limits of ``P(ν < L)``, s⁻¹, on an uncertain result (dimension
        ``rate_limit``).
    percentiles : list of float
        Percentiles reported, in per cent.
    samples : int
        Surrogate samples (ignored for Monte Carlo samples).
    seed : int, optional
        Seed of the surrogate samples (the result's seed when not given).
    keep_samples : bool
        Also return the samples of ``σ/P0`` and of the rate.
    sobol : bool
        Also estimate first-order and total Sobol indices of ``σ/P0`` and of
        the rate per second by the pick-freeze estimators on the surrogate
        (needs ``pce_coef``), ``P0`` at each point's parameters, with their
        asymptotic intervals (:mod:`uqrail_metrics.index_sobol`).
    sobol_samples : int
        Base sample size ``N`` of the pick-freeze estimate, ``(n + 2) N``
        surrogate evaluations.
    sobol_confidence : float
        Level of the indices' intervals, in (0, 1).

    Notes
    -----
    Deterministic result: ``wheel_unloading_sigma`` (N),
    ``wheel_unloading_static_load`` (N), ``wheel_unloading`` (``σ/P0``),
    ``wheel_unloading_k`` (``k σ/P0``), ``wheel_unloading_rate`` (s⁻¹) and
    ``wheel_unloading_rate_km`` (km⁻¹, NaN without a speed). Uncertain result:
    the statistics of ``σ/P0`` (``wheel_unloading_mean``, ``_mean_sem``, ``_var``,
    ``_percentile``, ``_prob_below``, ``_prob_below_sem``, ``_prob_below_fit``,
    ``_fit_name``, ``_fit_params``, ``_fit_loglik``, ``_samples``), the same of
    the rate (prefix ``wheel_unloading_rate``), ``wheel_unloading_m0_mean``
    (the sample mean of ``σ²``, N²) and ``wheel_unloading_rate_km_mean``. With
    ``sobol = true``: ``sobol_wheel_unloading_first``, ``_total``
    ``(parameter, output)`` and ``_first_interval``, ``_total_interval``
    ``(bound, parameter, output)``, the same of the rate (prefix
    ``sobol_wheel_unloading_rate``); those of ``k σ/P0`` and of the rate per
    km are the same. Outputs not evaluated hold NaN (text ``"n/a"``).
    """

    name = "wheel-unloading"
    description = "dynamic contact force over the static wheel load, Rice unloading rate"
    contact_only = True
    sobol_variables = SOBOL_VARIABLES

    def __init__(
        self,
        outputs: list[str] | None = None,
        limit: float = 0.6,
        k: float = 3.0,
        ratio_limits: list[float] | tuple[float, ...] = (0.2,),
        rate_limits: list[float] | tuple[float, ...] = (1.0e-3,),
        percentiles: list[float] | tuple[float, ...] = (5.0, 50.0, 95.0),
        samples: int = 10000,
        seed: int | None = None,
        keep_samples: bool = True,
        sobol: bool = False,
        sobol_samples: int = 4096,
        sobol_confidence: float = 0.95,
    ) -> None:
        self.outputs = outputs
        self.limit = limit
        self.k = k
        self.ratio_limits = ratio_limits
        self.rate_limits = rate_limits
        self.percentiles = percentiles
        self.samples = samples
        self.seed = seed
        self.keep_samples = keep_samples
        self.sobol = sobol
        self.sobol_samples = sobol_samples
        self.sobol_confidence = sobol_confidence
        self._check_common()
        check_positive("limit", limit)
        check_positive("k", k)
        check_numbers("ratio_limits", ratio_limits)
        check_numbers("rate_limits", rate_limits)

    def _deterministic_names(self) -> frozenset[str]:
        return frozenset({VAR_SIGMA, VAR_STATIC, VAR_RATIO, VAR_RATIO_K, VAR_RATE, VAR_RATE_KM})

    def _uncertain_names(self) -> frozenset[str]:
        return (
            RATIO_VARIABLES.names(self.keep_samples)
            | RATE_VARIABLES.names(self.keep_samples)
            | {VAR_M0_MEAN, VAR_RATE_KM_MEAN}
        )

    def _attrs(self, problem: Problem) -> dict[str, Any]:
        return {
            "limit": float(self.limit),
            "k": float(self.k),
            "speed": float(problem.speed) if problem.speed is not None else float("nan"),
            "method": (
                "Rice: sqrt(m2/m0) exp(-(limit P0)^2 / (2 m0)), m_k = int f^k G df (f in Hz), "
                "piecewise-linear f^k G on the grid"
            ),
        }

    def _scalars(
        self, moments: dict[int, np.ndarray], loads: np.ndarray | None
    ) -> dict[str, np.ndarray]:
        """``σ/P0`` and the rate per second of each draw, ``loads`` broadcast to the draws."""
        assert loads is not None
        loads = np.broadcast_to(loads, moments[0].shape)
        return {
            RATIO_VARIABLES.prefix: np.sqrt(np.maximum(moments[0], 0.0)) / loads,
            RATE_VARIABLES.prefix: rice_rate(moments[0], moments[2], self.limit * loads),
        }

    def _deterministic(
        self,
        moments: dict[int, np.ndarray],
        loads: np.ndarray | None,
        outputs: list[str],
        problem: Problem,
    ) -> xr.Dataset:
        import xarray as xr

        assert loads is not None
        attrs = self._attrs(problem)
        sigma = np.sqrt(np.maximum(moments[0], 0.0))
        rate = rice_rate(moments[0], moments[2], self.limit * loads)
        coords = {schema.DIM_OUTPUT: outputs}
        values = {
            VAR_SIGMA: sigma,
            VAR_STATIC: loads,
            VAR_RATIO: sigma / loads,
            VAR_RATIO_K: self.k * sigma / loads,
            VAR_RATE: rate,
            VAR_RATE_KM: rate * self._per_km(problem),
        }
        return xr.Dataset(
            {n: labelled_spec(SPECS[n], v, coords, **attrs) for n, v in values.items()}
        )

    def _uncertain(
        self,
        moments: dict[int, np.ndarray],
        loads: np.ndarray | None,
        outputs: list[str],
        problem: Problem,
        source: str,
    ) -> xr.Dataset:
        import xarray as xr

        attrs = {**self._attrs(problem), "source": source}
        scalars = self._scalars(moments, loads)
        ratio, rate = scalars[RATIO_VARIABLES.prefix], scalars[RATE_VARIABLES.prefix]
        percentiles = np.asarray(check_numbers("percentiles", self.percentiles, 0.0, 100.0))
        coords = {schema.DIM_OUTPUT: outputs}
        first = index_statistics(
            ratio,
            outputs,
            RATIO_VARIABLES,
            np.asarray(check_numbers("ratio_limits", self.ratio_limits)),
            percentiles,
            attrs,
            self.keep_samples,
            extra={
                VAR_M0_MEAN: labelled_spec(
                    SPECS[VAR_M0_MEAN], moments[0].mean(axis=0), coords, **attrs
                ),
                VAR_RATE_KM_MEAN: labelled_spec(
                    SPECS[VAR_RATE_KM_MEAN],
                    rate.mean(axis=0) * self._per_km(problem),
                    coords,
                    **attrs,
                ),
            },
        ).rename({schema.DIM_LIMIT: DIM_RATIO_LIMIT})
        second = index_statistics(
            rate,
            outputs,
            RATE_VARIABLES,
            np.asarray(check_numbers("rate_limits", self.rate_limits)),
            percentiles,
            attrs,
            self.keep_samples,
        ).rename({schema.DIM_LIMIT: DIM_RATE_LIMIT})
        return xr.merge([first, second], combine_attrs="drop_conflicts")
