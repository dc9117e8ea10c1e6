"""The uncertainty-quantification method interface."""

from __future__ import annotations

import json
import numbers
from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, ClassVar

import numpy as np
import xarray as xr

from uqrail import schema
from uqrail.diagnostics import check_result
from uqrail.errors import ValidationError
from uqrail.interfaces.configurable import Configurable

if TYPE_CHECKING:
    from uqrail.problem import Problem

__all__ = ["UQMethod"]

_REQUIRED = {
    False: (schema.VAR_PSD,),
    True: (schema.VAR_PSD_MEAN, schema.VAR_PSD_STD, schema.VAR_PSD_CV),
}


class UQMethod(Configurable, ABC):
    """Propagates parameter uncertainty through a :class:`~uqrail.problem.Problem`.

    ``__init__`` only stores its keyword arguments (see
    :class:`~uqrail.interfaces.configurable.Configurable`); :meth:`run`
    validates, calls :meth:`_run` and checks that the result follows the
    schema of :mod:`uqrail.schema`.
    """

    #: Name under which the method is found in study files.
    name: ClassVar[str] = ""
    #: One-line description shown by ``uqrail plugins``.
    description: ClassVar[str] = ""
    #: ``False`` for a method that ignores uncertainty (reports ``psd``).
    propagates_uncertainty: ClassVar[bool] = True

    def run(
        self,
        problem: Problem,
        *,
        rng: int | np.random.Generator | None = None,
        progress: bool = False,
    ) -> xr.Dataset:
        """Solve ``problem`` and return a labelled result.

        Parameters
        ----------
        problem : Problem
            Model, excitation, uncertain parameters and frequency grid.
        rng : int or numpy.random.Generator, optional
            Seed or generator for every random draw (never a global seed).
        progress : bool
            Show a progress bar on long work.

        Returns
        -------
        xarray.Dataset
            ``psd`` for a deterministic method, ``psd_mean``, ``psd_std`` and
            ``psd_cv`` for an uncertain one, each ``(output, frequency)``.
        """
        from uqrail.problem import Problem

        if not isinstance(problem, Problem):
            raise ValidationError(f"expected a Problem, got {type(problem).__name__}")
        if self.propagates_uncertainty and not problem.parameters:
            raise ValidationError(
                f"method {self.name!r} needs at least one uncertain parameter; "
                "use 'deterministic' for the nominal system"
            )
        seed = int(rng) if isinstance(rng, numbers.Integral) else None
        result = self._run(problem, np.random.default_rng(rng), progress)
        self._check_result(result)
        check_result(result, self.name)
        result.attrs[schema.ATTR_UQ_METHOD] = self.name
        result.attrs[schema.ATTR_UQ_SETTINGS] = json.dumps(self.get_params(), default=str)
        result.attrs[schema.ATTR_SEED] = "none" if seed is None else int(seed)
        return result

    def _check_result(self, result: xr.Dataset) -> None:
        if not isinstance(result, xr.Dataset):
            raise TypeError(f"method {self.name!r} returned {type(result).__name__}, not Dataset")
        for var in _REQUIRED[self.propagates_uncertainty]:
            if var not in result:
                raise TypeError(f"method {self.name!r} did not return variable {var!r}")
        for name in result.data_vars:
            missing = {"units", "long_name"} - set(result.variables[name].attrs)
            if missing:
                raise TypeError(f"method {self.name!r}: variable {name!r} lacks {sorted(missing)}")

    @abstractmethod
    def _run(self, problem: Problem, rng: np.random.Generator, progress: bool) -> xr.Dataset:
        """Solve a validated problem; build the result with :mod:`uqrail.results`."""
