"""The ``fatigue`` post-processor: spectral fatigue damage rate of force
outputs, deterministic or as a distribution.

For a Basquin S–N curve ``N S^m = C``, ``S`` the cycle's amplitude (half its
rainflow range) in N times ``stress_factor`` (1 by default: ``S`` is the force
in N and ``C`` in N^m; a factor in Pa N⁻¹ gives ``S`` a stress in Pa and ``C``
in Pa^m), and the spectral moments ``m0, m1, m2, m4`` of the force PSD
(``m_k = ∫ f^k G df``, ``f`` in Hz, :mod:`uqrail_metrics.spectral_moments`;
a factor ``s`` scales ``m_k`` by ``s²``), the damage per second by

* narrow band (Miles): ``ν0⁺ C⁻¹ (√(2 m0))^m Γ(1 + m/2)``, exact for a
  narrow-band process and conservative for a wide-band one;
* Dirlik (1985), an empirical rainflow-range density, close to rainflow
  counting over a wide range of spectra;
* Tovo–Benasciutti (2005), a weighted mean of the narrow-band damage and its
  range-counting lower bound;

and per km as the damage per second times ``1000/v`` at the problem's speed
``v`` (m/s). Under uncertainty the distribution of each method's damage rate
is sampled from a PCE surrogate (each moment a quadratic form in the basis)
or the kept Monte Carlo samples (:mod:`uqrail_metrics.index_distribution`), and
on a surrogate ``sobol = true`` adds the Sobol indices of each method's damage
rate by pick-freeze (:mod:`uqrail_metrics.index_sobol`; those of the damage per
km are the same, a constant multiple).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from uqrail import schema
from uqrail.problem import Problem
from uqrail.schema import VariableSpec
from uqrail_metrics._common import check_numbers, check_positive
from uqrail_metrics.index_distribution import IndexVariables, index_statistics, labelled_spec
from uqrail_metrics.index_sobol import SobolVariables
from uqrail_metrics.spectral_moments import (
    ForceIndex,
    dirlik_damage_rate,
    narrow_band_damage_rate,
    tovo_benasciutti_damage_rate,
)

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["DIM_DAMAGE_LIMIT", "METHODS", "SOBOL_VARIABLES", "SPECS", "Fatigue"]

#: Each method's variable-name part and its damage rate from (m0, m1, m2, m4, m, C).
METHODS: dict[str, Callable[..., np.ndarray]] = {
    "narrow_band": lambda m0, m1, m2, m4, m, c: narrow_band_damage_rate(m0, m2, m, c),
    "dirlik": dirlik_damage_rate,
    "tovo_benasciutti": tovo_benasciutti_damage_rate,
}
_LABELS = {
    "narrow_band": "narrow-band (Miles)",
    "dirlik": "Dirlik",
    "tovo_benasciutti": "Tovo-Benasciutti",
}
_OUT = (schema.DIM_OUTPUT,)
#: The dimension of the limits of the damage rates (not ``limit``, which other
#: index post-processors of the same result may use with other values).
DIM_DAMAGE_LIMIT = "damage_limit"
SPECS = {
    spec.name: spec
    for method, label in _LABELS.items()
    for spec in (
        VariableSpec(f"fatigue_{method}", _OUT, f"{label} fatigue damage per second", "s-1"),
        VariableSpec(f"fatigue_{method}_km", _OUT, f"{label} fatigue damage per km", "km-1"),
    )
}
SPECS["fatigue_alpha2"] = VariableSpec(
    "fatigue_alpha2", _OUT, "irregularity factor alpha2 = m2/sqrt(m0 m4)", "1"
)
VARIABLES = {
    method: IndexVariables.define(f"fatigue_{method}", f"{label} fatigue damage per second", "s-1")
    for method, label in _LABELS.items()
}
#: The Sobol indices of each method's damage per second, keyed by its prefix.
SOBOL_VARIABLES = {
    f"fatigue_{method}": SobolVariables.define(
        f"fatigue_{method}", f"{label} fatigue damage per second"
    )
    for method, label in _LABELS.items()
}


class Fatigue(ForceIndex):
    """Spectral fatigue damage rate of force outputs by the narrow-band,
    Dirlik and Tovo–Benasciutti methods, deterministic or as distributions.

    Parameters
    ----------
    m : float
        Basquin exponent ``m`` of ``N S^m = C``.
    c : float
        Basquin constant ``C``, in the unit of ``S`` to the ``m`` (N^m with
        ``stress_factor = 1``).
    outputs : list of str, optional
        Force outputs (N) to evaluate; every output whose quantity is
        ``force`` by default.
    stress_factor : float
        ``S`` = amplitude of the force times this factor (1: ``S`` in N).
    limits : list of float
        Limits ``L`` of ``P(D < L)`` of each method's damage per second on
        an uncertain result (dimension ``damage_limit``).
    percentiles : list of float
        Percentiles reported, in per cent.
    samples : int
        Surrogate samples (ignored for Monte Carlo samples).
    seed : int, optional
        Seed of the surrogate samples (the result's seed when not given).
    keep_samples : bool
        Also return the samples of the damage rates.
    sobol : bool
        Also estimate first-order and total Sobol indices of each method's
        damage per second by the pick-freeze estimators on the surrogate
        (needs ``pce_coef``), with their asymptotic intervals
        (:mod:`uqrail_metrics.index_sobol`).
    sobol_samples : int
        Base sample size ``N`` of the pick-freeze estimate, ``(n + 2) N``
        surrogate evaluations.
    sobol_confidence : float
        Level of the indices' intervals, in (0, 1).

    Notes
    -----
    Deterministic result: ``fatigue_<method>`` (damage per second) and
    ``fatigue_<method>_km`` (per km, NaN without a speed) for ``<method>`` in
    ``narrow_band``, ``dirlik``, ``tovo_benasciutti``, and ``fatigue_alpha2``.
    Uncertain result: the statistics of each method's damage per second
    (prefix ``fatigue_<method>``: ``_mean``, ``_mean_sem``, ``_var``,
    ``_percentile``, ``_prob_below``, ``_prob_below_sem``, ``_prob_below_fit``,
    ``_fit_name``, ``_fit_params``, ``_fit_loglik``, ``_samples``). With
    ``sobol = true``: ``sobol_fatigue_<method>_first``, ``_total``
    ``(parameter, output)`` and ``_first_interval``, ``_total_interval``
    ``(bound, parameter, output)`` (those of the damage per km are the same).
    Outputs not evaluated hold NaN (text ``"n/a"``).
    """

    name = "fatigue"
    description = "spectral fatigue damage rate (narrow band, Dirlik, Tovo-Benasciutti)"
    sobol_variables = SOBOL_VARIABLES

    def __init__(
        self,
        m: float = 5.0,
        c: float = 1.0e30,
        outputs: list[str] | None = None,
        stress_factor: float = 1.0,
        limits: list[float] | tuple[float, ...] = (1.0e-6,),
        percentiles: list[float] | tuple[float, ...] = (5.0, 50.0, 95.0),
        samples: int = 10000,
        seed: int | None = None,
        keep_samples: bool = True,
        sobol: bool = False,
        sobol_samples: int = 4096,
        sobol_confidence: float = 0.95,
    ) -> None:
        self.m = m
        self.c = c
        self.outputs = outputs
        self.stress_factor = stress_factor
        self.limits = limits
        self.percentiles = percentiles
        self.samples = samples
        self.seed = seed
        self.keep_samples = keep_samples
        self.sobol = sobol
        self.sobol_samples = sobol_samples
        self.sobol_confidence = sobol_confidence
        self._check_common()
        check_positive("m", m)
        check_positive("c", c)
        check_positive("stress_factor", stress_factor)
        check_numbers("limits", limits)

    def _deterministic_names(self) -> frozenset[str]:
        return frozenset(SPECS)

    def _uncertain_names(self) -> frozenset[str]:
        out: frozenset[str] = frozenset()
        for variables in VARIABLES.values():
            out |= variables.names(self.keep_samples)
        return out

    def _attrs(self, problem: Problem) -> dict[str, Any]:
        return {
            "m": float(self.m),
            "C": float(self.c),
            "stress_factor": float(self.stress_factor),
            "speed": float(problem.speed) if problem.speed is not None else float("nan"),
            "sn_curve": "N S^m = C, S the cycle amplitude (half range) times stress_factor",
        }

    def _rates(self, moments: dict[int, np.ndarray]) -> dict[str, np.ndarray]:
        s2 = float(self.stress_factor) ** 2
        m0, m1, m2, m4 = (s2 * moments[k] for k in (0, 1, 2, 4))
        return {
            name: rate(m0, m1, m2, m4, float(self.m), float(self.c))
            for name, rate in METHODS.items()
        }

    def _scalars(
        self, moments: dict[int, np.ndarray], loads: np.ndarray | None
    ) -> dict[str, np.ndarray]:
        """Each method's damage per second, keyed by its prefix ``fatigue_<method>``."""
        return {f"fatigue_{name}": rate for name, rate in self._rates(moments).items()}

    def _deterministic(
        self,
        moments: dict[int, np.ndarray],
        loads: np.ndarray | None,
        outputs: list[str],
        problem: Problem,
    ) -> xr.Dataset:
        import xarray as xr

        attrs = self._attrs(problem)
        coords = {schema.DIM_OUTPUT: outputs}
        per_km = self._per_km(problem)
        values: dict[str, np.ndarray] = {}
        for name, rate in self._rates(moments).items():
            values[f"fatigue_{name}"] = rate
            values[f"fatigue_{name}_km"] = rate * per_km
        with np.errstate(divide="ignore", invalid="ignore"):
            values["fatigue_alpha2"] = moments[2] / np.sqrt(moments[0] * moments[4])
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
        limits = np.asarray(check_numbers("limits", self.limits))
        percentiles = np.asarray(check_numbers("percentiles", self.percentiles, 0.0, 100.0))
        parts = [
            index_statistics(
                rate, outputs, VARIABLES[name], limits, percentiles, attrs, self.keep_samples
            )
            for name, rate in self._rates(moments).items()
        ]
        parts = [part.rename({schema.DIM_LIMIT: DIM_DAMAGE_LIMIT}) for part in parts]
        return xr.merge(parts, combine_attrs="drop_conflicts")
