"""What the comfort post-processors (``iso2631``, ``en12299``) share: their
settings checks, the speed-by-speed evaluation and, on an uncertain result,
one index per surrogate or Monte Carlo sample handed to
:mod:`uqrail_metrics.index_distribution`."""

from __future__ import annotations

from abc import abstractmethod
from typing import TYPE_CHECKING, Any, ClassVar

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
)
from uqrail_metrics.index_distribution import (
    IndexVariables,
    SurrogateDraws,
    apply_per_speed,
    index_statistics,
    reindex_outputs,
    select_acceleration_outputs,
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
from uqrail_metrics.weighting import linear_interpolant_weights

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["ComfortIndex"]


class ComfortIndex(PostProcessor):
    """Base of a comfort index of the vertical acceleration outputs.

    A subclass sets :attr:`variables` (the statistics of its index), implements
    :meth:`_deterministic` (its variables from PSDs ``(output, frequency)``),
    :meth:`_index_samples` (the index of each sample of an uncertain result),
    :meth:`_surrogate_index` (the index at draws on a surrogate) and
    :meth:`_uncertain_extra`, and stores the settings checked by
    :meth:`_check_common`. With ``sobol = true`` the Sobol indices of the
    index are estimated by pick-freeze on the surrogate
    (:mod:`uqrail_metrics.index_sobol`).
    """

    requires_any = (schema.VAR_PSD, schema.VAR_PCE_COEF, schema.VAR_PSD_SAMPLES)
    #: The statistics of the index on an uncertain result.
    variables: ClassVar[IndexVariables]
    #: Words for messages, e.g. "the ISO 2631-1 weighted acceleration".
    what: ClassVar[str] = "the comfort index"

    outputs: list[str] | None
    limits: Any
    percentiles: Any
    samples: int
    seed: int | None
    f_min: float
    f_max: float
    keep_samples: bool
    sobol: bool
    sobol_samples: int
    sobol_confidence: float

    @property
    def sobol_variables(self) -> SobolVariables:
        """The Sobol-index variables of the index."""
        return SobolVariables.define(self.variables.prefix, self.what.removeprefix("the "))

    def _check_common(self) -> None:
        check_names("outputs", self.outputs)
        check_numbers("limits", self.limits)
        check_numbers("percentiles", self.percentiles, 0.0, 100.0)
        check_int("samples", self.samples, 2)
        if self.seed is not None:
            check_int("seed", self.seed, 0)
        for key in ("f_min", "f_max"):
            check_positive(key, getattr(self, key))
        if not self.f_min < self.f_max:
            raise ValidationError(f"f_min ({self.f_min} Hz) must be below f_max ({self.f_max} Hz)")
        check_bool("keep_samples", self.keep_samples)
        check_sobol_settings(self.sobol, self.sobol_samples, self.sobol_confidence)

    # -- declarations ---------------------------------------------------------------
    @abstractmethod
    def _deterministic_names(self) -> frozenset[str]:
        """The variables added to a deterministic result."""

    @abstractmethod
    def _uncertain_extra_names(self) -> frozenset[str]:
        """The variables added to an uncertain result beyond the shared statistics."""

    def produces(self, contents: ResultContents) -> frozenset[str] | None:
        """The index of a deterministic result, its statistics on an uncertain one."""
        if contents.has(schema.VAR_PSD):
            return self._deterministic_names()
        if not contents.has_any((schema.VAR_PSD_SAMPLES, schema.VAR_PCE_COEF)):
            return None
        sobol = self.sobol_variables.names() if self.sobol else frozenset()
        return self.variables.names(self.keep_samples) | self._uncertain_extra_names() | sobol

    def check_plan(self, problem: Problem, contents: ResultContents) -> None:
        """What the result needs, then the outputs and the integration range."""
        super().check_plan(problem, contents)
        if self.sobol:
            check_sobol_source(self.name, contents, problem)
            check_sobol_size(self.name, problem, self.sobol_samples)
        self.selected_outputs(problem)
        try:
            linear_interpolant_weights(problem.frequency.values, self.f_min, self.f_max)
        except ValidationError as exc:
            raise ValidationError(f"post-processor {self.name!r}: {exc}") from None

    def selected_outputs(self, problem: Problem) -> list[str]:
        """The outputs evaluated: ``outputs``, or every acceleration output.

        Raises
        ------
        ValidationError
            For an unknown output, one that is not an acceleration in m s⁻²,
            or (by default) a problem without acceleration outputs.
        """
        return select_acceleration_outputs(problem, self.outputs, self.name, self.what)

    # -- evaluation -----------------------------------------------------------------
    def _apply(self, result: xr.Dataset, problem: Problem) -> xr.Dataset:
        return apply_per_speed(result, lambda one: self._apply_one(one, problem))

    def _apply_one(self, result: xr.Dataset, problem: Problem) -> xr.Dataset:
        check_result_grid(result, problem, f"post-processor {self.name!r}")
        outputs = self.selected_outputs(problem)
        frequency = problem.frequency.values
        attrs = self._attrs()
        if schema.VAR_PSD in result:
            psd = result[schema.VAR_PSD].sel({schema.DIM_OUTPUT: outputs})
            psd = psd.transpose(schema.DIM_OUTPUT, schema.DIM_FREQUENCY).values
            added = self._deterministic(psd, frequency, outputs, attrs)
        elif schema.VAR_PSD_SAMPLES in result or schema.VAR_PCE_COEF in result:
            if self.sobol:
                check_sobol_result(self.name, result, problem)
            draws, cache = None, {}
            if schema.VAR_PSD_SAMPLES in result:
                index, source, extra = self._index_samples(result, problem, outputs)
            else:
                draws = SurrogateDraws.draw(result, problem, outputs, self.samples, self.seed)
                index = self._surrogate_index(draws, problem, cache)
                source, extra = draws.source, None
            attrs["source"] = source
            limits = np.asarray(check_numbers("limits", self.limits))
            percentiles = np.asarray(check_numbers("percentiles", self.percentiles, 0.0, 100.0))
            added = index_statistics(
                index,
                outputs,
                self.variables,
                limits,
                percentiles,
                attrs,
                self.keep_samples,
                extra=self._uncertain_extra(index, extra, outputs, attrs),
            )
            if self.sobol and draws is not None:
                sobol = index_sobol(
                    draws,
                    problem,
                    self.sobol_samples,
                    lambda points: self._surrogate_index(points, problem, cache),
                    self.sobol_variables,
                    outputs,
                    self.sobol_confidence,
                    attrs,
                )
                added = added.assign(sobol)
        else:
            raise uncertain_source_error(self.name, result)
        return reindex_outputs(added, problem)

    @abstractmethod
    def _attrs(self) -> dict[str, Any]:
        """Attributes common to every variable added (method, settings, units)."""

    @abstractmethod
    def _deterministic(
        self, psd: np.ndarray, frequency: np.ndarray, outputs: list[str], attrs: dict
    ) -> xr.Dataset:
        """The index of a deterministic result's outputs."""

    @abstractmethod
    def _index_samples(
        self, result: xr.Dataset, problem: Problem, outputs: list[str]
    ) -> tuple[np.ndarray, str, Any]:
        """Samples of the index at a Monte Carlo result's kept samples, their source,
        and what the extra variables need."""

    @abstractmethod
    def _surrogate_index(
        self, draws: SurrogateDraws, problem: Problem, cache: dict[str, Any] | None = None
    ) -> np.ndarray:
        """The index ``(N, p)`` at the draws on the surrogate. ``cache``, when
        given, is one dict for every call of a run (the distribution's draws, then
        the pick-freeze design's), for what depends on the surrogate only."""

    @abstractmethod
    def _uncertain_extra(
        self, index: np.ndarray, extra: Any, outputs: list[str], attrs: dict
    ) -> dict[str, xr.DataArray]:
        """Variables added to an uncertain result beyond the shared statistics."""
