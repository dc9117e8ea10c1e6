"""Spectral moments of a force PSD and what the force post-processors
(``wheel-unloading``, ``fatigue``) share.

Convention. With ``G`` uqrail's one-sided PSD per Hz and ``f`` in Hz, the
spectral moments are ``m_k = ∫ f^k G(f) df`` (the exact integral of the
piecewise-linear interpolant of ``f^k G`` through the grid, over the whole
grid). Then ``σ² = m0``, the rate of zero up-crossings is ``ν0⁺ = √(m2/m0)``
and the rate of peaks ``ν_p = √(m4/m2)``, both per second; with moments
``λ_k = ∫ ω^k G df`` in rad s⁻¹ the same rates read ``√(λ2/λ0)/(2π)``.

Every moment is a linear functional of the PSD, so on a PCE surrogate it is
evaluated exactly as a quadratic form in the basis
(:func:`uqrail_metrics.index_distribution.surrogate_functional_samples`), and
per kept Monte Carlo sample as a weighted sum. With ``sobol = true`` the same
evaluation runs on a pick-freeze design on the surrogate and gives the Sobol
indices of each scalar index (:mod:`uqrail_metrics.index_sobol`).
"""

from __future__ import annotations

import math
from abc import abstractmethod
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from uqrail import schema
from uqrail.checks import check_int
from uqrail.errors import ValidationError
from uqrail.interfaces import PostProcessor
from uqrail.interfaces.postprocessor import ResultContents
from uqrail.problem import Problem
from uqrail_metrics._common import check_bool, check_names, check_numbers, check_result_grid
from uqrail_metrics.index_distribution import (
    SurrogateDraws,
    apply_per_speed,
    kept_psd_samples,
    reindex_outputs,
    select_outputs,
    surrogate_functional_samples,
    uncertain_source_error,
)
from uqrail_metrics.index_sobol import (
    SobolVariables,
    check_sobol_result,
    check_sobol_settings,
    check_sobol_size,
    check_sobol_source,
    indices_sobol,
)
from uqrail_metrics.weighting import linear_interpolant_weights

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "FORCE_UNITS",
    "MOMENT_ORDERS",
    "ForceIndex",
    "dirlik_damage_rate",
    "moment_weights",
    "narrow_band_damage_rate",
    "rice_rate",
    "select_force_outputs",
    "tovo_benasciutti_damage_rate",
]

#: The SI unit an evaluated force output must have.
FORCE_UNITS = "N"
#: The spectral moments formed, ``m0, m1, m2, m4``.
MOMENT_ORDERS: tuple[int, ...] = (0, 1, 2, 4)


def moment_weights(frequency: np.ndarray, order: int) -> np.ndarray:
    """Weights ``a`` with ``m_order = Σ_i a_i G(f_i)`` over the whole grid.

    Parameters
    ----------
    frequency : ndarray, shape (n,)
        The grid, Hz, strictly increasing.
    order : int
        ``k`` of ``m_k = ∫ f^k G df``.

    Returns
    -------
    ndarray, shape (n,)
        The interpolant weights of
        :func:`uqrail_metrics.weighting.linear_interpolant_weights` times ``f^k``.
    """
    f = np.asarray(frequency, dtype=float)
    return linear_interpolant_weights(f, float(f[0]), float(f[-1])) * f**order


def rice_rate(m0: np.ndarray, m2: np.ndarray, level: np.ndarray) -> np.ndarray:
    """Rice's rate of up-crossings of ``level`` by a zero-mean stationary
    Gaussian process, per second: ``√(m2/m0) exp(−a²/(2 m0))`` (moments in Hz,
    see the module notes). By symmetry it is also the rate of down-crossings
    of ``−level``."""
    m0 = np.asarray(m0, dtype=float)
    m2 = np.asarray(m2, dtype=float)
    level = np.asarray(level, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.sqrt(m2 / m0) * np.exp(-(level**2) / (2.0 * m0))


def narrow_band_damage_rate(m0: np.ndarray, m2: np.ndarray, m: float, c: float) -> np.ndarray:
    """Miles' narrow-band damage per second, ``ν0⁺ C⁻¹ (√(2 m0))^m Γ(1 + m/2)``.

    Amplitudes are Rayleigh with one cycle per zero up-crossing; the S–N
    curve is ``N S^m = C`` with ``S`` the cycle's amplitude (half its range).
    """
    from scipy.special import gamma

    m0 = np.asarray(m0, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        nu0 = np.sqrt(np.asarray(m2, dtype=float) / m0)
    return nu0 / c * np.sqrt(2.0 * m0) ** m * gamma(1.0 + m / 2.0)


def _bandwidth(m0: np.ndarray, m1: np.ndarray, m2: np.ndarray, m4: np.ndarray) -> tuple:
    with np.errstate(divide="ignore", invalid="ignore"):
        alpha1 = np.asarray(m1) / np.sqrt(np.asarray(m0) * np.asarray(m2))
        alpha2 = np.asarray(m2) / np.sqrt(np.asarray(m0) * np.asarray(m4))
    return np.clip(alpha1, 0.0, 1.0), np.clip(alpha2, 0.0, 1.0)


def dirlik_damage_rate(
    m0: np.ndarray, m1: np.ndarray, m2: np.ndarray, m4: np.ndarray, m: float, c: float
) -> np.ndarray:
    """Dirlik's (1985) damage per second for ``N S^m = C``, ``S`` the amplitude.

    With ``x_m = (m1/m0)√(m2/m4)``, ``γ = m2/√(m0 m4)``,
    ``D1 = 2(x_m − γ²)/(1 + γ²)``, ``R = (γ − x_m − D1²)/(1 − γ − D1 + D1²)``,
    ``D2 = (1 − γ − D1 + D1²)/(1 − R)``, ``D3 = 1 − D1 − D2`` and
    ``Q = 1.25 (γ − D3 − D2 R)/D1``, the range density in ``Z = S_range/(2√m0)``
    is ``D1/Q e^{−Z/Q} + D2 Z/R² e^{−Z²/(2R²)} + D3 Z e^{−Z²/2}``; with peaks at
    ``ν_p = √(m4/m2)`` the damage rate is
    ``ν_p C⁻¹ m0^{m/2} [D1 Q^m Γ(1 + m) + 2^{m/2} Γ(1 + m/2)(D2 |R|^m + D3)]``.
    """
    from scipy.special import gamma

    m0, m1, m2, m4 = (np.asarray(v, dtype=float) for v in (m0, m1, m2, m4))
    with np.errstate(divide="ignore", invalid="ignore"):
        xm = m1 / m0 * np.sqrt(m2 / m4)
        g = m2 / np.sqrt(m0 * m4)
        d1 = 2.0 * (xm - g**2) / (1.0 + g**2)
        r = (g - xm - d1**2) / (1.0 - g - d1 + d1**2)
        d2 = (1.0 - g - d1 + d1**2) / (1.0 - r)
        d3 = 1.0 - d1 - d2
        q = 1.25 * (g - d3 - d2 * r) / d1
        nu_p = np.sqrt(m4 / m2)
        moment = d1 * q**m * gamma(1.0 + m) + 2.0 ** (m / 2.0) * gamma(1.0 + m / 2.0) * (
            d2 * np.abs(r) ** m + d3
        )
    return nu_p / c * m0 ** (m / 2.0) * moment


def tovo_benasciutti_damage_rate(
    m0: np.ndarray, m1: np.ndarray, m2: np.ndarray, m4: np.ndarray, m: float, c: float
) -> np.ndarray:
    """Tovo–Benasciutti damage per second (Benasciutti & Tovo 2005, eqs 11, 13).

    ``D = [w + (1 − w) α2^{m−1}] D_NB`` with ``D_NB`` of
    :func:`narrow_band_damage_rate`, ``α1 = m1/√(m0 m2)``, ``α2 = m2/√(m0 m4)`` and
    ``w = (α1 − α2)[1.112 (1 + α1 α2 − α1 − α2) e^{2.11 α2} + (α1 − α2)]/(1 − α2)²``
    (``1 + α1α2 − α1 − α2`` evaluated as ``(1 − α1)(1 − α2)``); a spectral line
    (``α2 = 1``) gives ``D_NB``.
    """
    a1, a2 = _bandwidth(m0, m1, m2, m4)
    with np.errstate(divide="ignore", invalid="ignore"):
        w = (a1 - a2) * (1.112 * (1 - a1) * (1 - a2) * np.exp(2.11 * a2) + (a1 - a2))
        w = w / (1.0 - a2) ** 2
    factor = np.where(a2 >= 1.0, 1.0, w + (1.0 - w) * a2 ** (m - 1.0))
    return factor * narrow_band_damage_rate(m0, m2, m, c)


def select_force_outputs(
    problem: Problem, outputs: list[str] | tuple[str, ...] | None, who: str, contact: bool
) -> list[str]:
    """The force outputs evaluated: ``outputs`` or, by default, every force output.

    Parameters
    ----------
    problem : Problem
        Whose outputs are chosen from.
    outputs : list of str or None
        The setting; ``None``: every output of quantity ``force`` (with
        ``contact``: every ``contact_force_*`` output).
    who : str
        The post-processor's name, for messages.
    contact : bool
        Only contact forces (``contact_force_<j>``) are allowed.

    Raises
    ------
    ValidationError
        For an unknown output, one that is not a force in N (or not a contact
        force), or no such output at all.
    """
    what = "contact-force" if contact else "force"

    def allowed(spec: Any) -> bool:
        return spec.quantity == "force" and (not contact or _contact_index(spec.name) is not None)

    return select_outputs(
        problem,
        outputs,
        who,
        FORCE_UNITS,
        allowed=allowed,
        none=(
            f"is a {what} output (contact_force_<j> of a vehicle on a track)"
            if contact
            else "is a force"
        ),
        refused=lambda spec: f"is not a {what} output",
    )


def _contact_index(name: str) -> int | None:
    prefix = "contact_force_"
    if not name.startswith(prefix) or not name[len(prefix) :].isdigit():
        return None
    return int(name[len(prefix) :]) - 1


class ForceIndex(PostProcessor):
    """Base of an index of force outputs computed from their spectral moments.

    A subclass sets :attr:`contact_only` and :attr:`sobol_variables`, implements
    :meth:`_scalars` (its scalar indices from the moments and, for contact
    forces, the static loads), :meth:`_deterministic`, :meth:`_uncertain` and
    :meth:`_attrs`, and declares its variables; the settings ``outputs``,
    ``percentiles``, ``samples``, ``seed``, ``keep_samples``, ``sobol``,
    ``sobol_samples`` and ``sobol_confidence`` are checked by
    :meth:`_check_common`. With ``sobol = true`` the Sobol indices of every
    scalar index are estimated on one pick-freeze design on the surrogate
    (:func:`uqrail_metrics.index_sobol.indices_sobol`), the static loads taken
    at each point's parameters.
    """

    requires_any = (schema.VAR_PSD, schema.VAR_PCE_COEF, schema.VAR_PSD_SAMPLES)
    #: Only ``contact_force_<j>`` outputs.
    contact_only: ClassVar[bool] = False
    #: The Sobol-index variables of each scalar index, keyed as :meth:`_scalars`.
    sobol_variables: ClassVar[Mapping[str, SobolVariables]]

    outputs: list[str] | None
    percentiles: Any
    samples: int
    seed: int | None
    keep_samples: bool
    sobol: bool
    sobol_samples: int
    sobol_confidence: float

    def _check_common(self) -> None:
        check_names("outputs", self.outputs)
        check_numbers("percentiles", self.percentiles, 0.0, 100.0)
        check_int("samples", self.samples, 2)
        if self.seed is not None:
            check_int("seed", self.seed, 0)
        check_bool("keep_samples", self.keep_samples)
        check_sobol_settings(self.sobol, self.sobol_samples, self.sobol_confidence)

    # -- declarations ---------------------------------------------------------------
    @abstractmethod
    def _deterministic_names(self) -> frozenset[str]:
        """The variables added to a deterministic result."""

    @abstractmethod
    def _uncertain_names(self) -> frozenset[str]:
        """The variables added to an uncertain result (besides the Sobol indices)."""

    def _sobol_names(self) -> frozenset[str]:
        out: frozenset[str] = frozenset()
        for variables in self.sobol_variables.values():
            out |= variables.names()
        return out

    def produces(self, contents: ResultContents) -> frozenset[str] | None:
        """The index of a deterministic result, its statistics (and with ``sobol``
        its Sobol indices) on an uncertain one."""
        if contents.has(schema.VAR_PSD):
            return self._deterministic_names()
        if not contents.has_any((schema.VAR_PSD_SAMPLES, schema.VAR_PCE_COEF)):
            return None
        sobol = self._sobol_names() if self.sobol else frozenset()
        return self._uncertain_names() | sobol

    def check_plan(self, problem: Problem, contents: ResultContents) -> None:
        """What the result needs, the pick-freeze design with ``sobol``, then the
        outputs (and the static loads)."""
        super().check_plan(problem, contents)
        if self.sobol:
            check_sobol_source(self.name, contents, problem)
            # per output and point: the moments, the static load and every index
            held = len(MOMENT_ORDERS) + 1 + len(self.sobol_variables)
            check_sobol_size(self.name, problem, self.sobol_samples, held)
        outputs = self.selected_outputs(problem)
        if self.contact_only:
            self.static_loads(problem, outputs, None)

    def selected_outputs(self, problem: Problem) -> list[str]:
        """The outputs evaluated (:func:`select_force_outputs`)."""
        return select_force_outputs(problem, self.outputs, self.name, self.contact_only)

    def static_loads(
        self, problem: Problem, outputs: list[str], values: dict[str, np.ndarray] | None
    ) -> np.ndarray:
        """The static load ``P0`` of the contact of each output, N.

        Parameters
        ----------
        problem : Problem
            A vehicle on a track (its model has a ``vehicle``).
        outputs : list of str
            ``contact_force_<j>`` outputs.
        values : dict of str to ndarray, optional
            Parameter values, each of shape ``(N,)`` (the vehicle's are used);
            ``None``: the nominal values.

        Returns
        -------
        ndarray, shape ``(p,)`` or ``(N, p)``
        """
        vehicle = getattr(problem.model, "vehicle", None)
        if vehicle is None or not hasattr(vehicle, "static_contact_loads"):
            raise ValidationError(
                f"post-processor {self.name!r}: the model {problem.model.name!r} has no "
                "vehicle with static contact loads"
            )
        own = set(vehicle.parameters())
        given = {k: v for k, v in (values or {}).items() if k in own}
        loads = np.asarray(vehicle.static_contact_loads(vehicle.merged_values(given)), float)
        index = [_contact_index(name) for name in outputs]
        if any(j is None or j >= loads.shape[-1] for j in index):
            raise ValidationError(
                f"post-processor {self.name!r}: outputs {outputs} do not all name one of the "
                f"{loads.shape[-1]} contacts"
            )
        return loads[..., index]

    # -- evaluation -----------------------------------------------------------------
    def _apply(self, result: xr.Dataset, problem: Problem) -> xr.Dataset:
        return apply_per_speed(result, lambda one: self._apply_one(one, problem))

    def _apply_one(self, result: xr.Dataset, problem: Problem) -> xr.Dataset:
        check_result_grid(result, problem, f"post-processor {self.name!r}")
        outputs = self.selected_outputs(problem)
        frequency = problem.frequency.values
        weights = np.stack([moment_weights(frequency, k) for k in MOMENT_ORDERS], axis=-1)
        if self.sobol:
            check_sobol_result(self.name, result, problem)
        if schema.VAR_PSD in result:
            psd = result[schema.VAR_PSD].sel({schema.DIM_OUTPUT: outputs})
            psd = psd.transpose(schema.DIM_OUTPUT, schema.DIM_FREQUENCY).values
            moments = dict(zip(MOMENT_ORDERS, np.moveaxis(psd @ weights, -1, 0), strict=True))
            loads = self.static_loads(problem, outputs, None) if self.contact_only else None
            added = self._deterministic(moments, loads, outputs, problem)
        elif schema.VAR_PSD_SAMPLES in result:
            psd, source = kept_psd_samples(result, outputs)
            moments = dict(
                zip(MOMENT_ORDERS, np.moveaxis(psd @ weights, -1, 0), strict=True)
            )  # each (N, p)
            loads = None
            if self.contact_only:
                values = None
                if schema.VAR_PARAMETER_SAMPLES in result:
                    par = result[schema.VAR_PARAMETER_SAMPLES]
                    par = par.transpose(schema.DIM_SAMPLE, schema.DIM_PARAMETER)
                    names = [str(n) for n in par[schema.DIM_PARAMETER].values]
                    values = {n: par.values[:, i] for i, n in enumerate(names)}
                loads = self.static_loads(problem, outputs, values)
            added = self._uncertain(moments, loads, outputs, problem, source)
        elif schema.VAR_PCE_COEF in result:
            draws = SurrogateDraws.draw(result, problem, outputs, self.samples, self.seed)
            moments, loads, factors = self._surrogate_moments(draws, weights, problem, outputs)
            added = self._uncertain(moments, loads, outputs, problem, draws.source)
            if self.sobol:

                def scalars_at(design: SurrogateDraws) -> dict[str, np.ndarray]:
                    at = self._surrogate_moments(design, weights, problem, outputs, factors)
                    return self._scalars(at[0], at[1])

                sobol = indices_sobol(
                    draws,
                    problem,
                    self.sobol_samples,
                    scalars_at,
                    self.sobol_variables,
                    outputs,
                    self.sobol_confidence,
                    {**self._attrs(problem), "source": draws.source},
                )
                added = added.assign(sobol)
        else:
            raise uncertain_source_error(self.name, result)
        return reindex_outputs(added, problem)

    def _surrogate_moments(
        self,
        draws: SurrogateDraws,
        weights: np.ndarray,
        problem: Problem,
        outputs: list[str],
        factors: list[np.ndarray] | None = None,
    ) -> tuple[dict[int, np.ndarray], np.ndarray | None, list[np.ndarray]]:
        """The moments ``(N, p)`` at the draws on the surrogate, for contact forces the
        static loads ``(N, p)`` at each draw's parameters, and the quadratic factors
        of the moments (``factors``, when given, are those of an earlier call)."""
        values, factors = surrogate_functional_samples(draws, weights, factors)
        moments = {k: values[..., i] for i, k in enumerate(MOMENT_ORDERS)}  # each (N, p)
        loads = None
        if self.contact_only:
            parameters = problem.parameters.as_values(draws.draws)  # germs → parameters
            loads = self.static_loads(problem, outputs, parameters)
        return moments, loads, factors

    @abstractmethod
    def _scalars(
        self, moments: dict[int, np.ndarray], loads: np.ndarray | None
    ) -> dict[str, np.ndarray]:
        """Each scalar index ``(N, p)`` from the moments (and static loads) of ``N``
        draws, keyed as :attr:`sobol_variables`."""

    @abstractmethod
    def _attrs(self, problem: Problem) -> dict[str, Any]:
        """Attributes common to every variable added (method, settings, speed)."""

    @abstractmethod
    def _deterministic(
        self,
        moments: dict[int, np.ndarray],
        loads: np.ndarray | None,
        outputs: list[str],
        problem: Problem,
    ) -> xr.Dataset:
        """The index of a deterministic result's outputs."""

    @abstractmethod
    def _uncertain(
        self,
        moments: dict[int, np.ndarray],
        loads: np.ndarray | None,
        outputs: list[str],
        problem: Problem,
        source: str,
    ) -> xr.Dataset:
        """The statistics of the index over the uncertain parameters."""

    def _per_km(self, problem: Problem) -> float:
        """Seconds per km at the problem's speed (NaN without a speed)."""
        speed = problem.speed
        if speed is None or not speed > 0:
            return math.nan
        return 1000.0 / float(speed)
