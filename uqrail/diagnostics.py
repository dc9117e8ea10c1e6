"""Numerical warnings on a UQ method's result, where they matter.

Checked on every result by :meth:`UQMethod.run`, on the frequencies where an
output's mean PSD is at least :data:`RELEVANT_FRACTION` of its peak (relative
errors at the PSD's near-zeros mean little):

- a surrogate whose coefficients have not decayed (the order is too low).
  From order 2 on, by the variance of the pseudo response that the terms
  beyond the order would add, extrapolated variable by variable: with
  ``E_i(k)`` the energy ``Σ |c|²`` of the terms of degree ``k`` in variable
  ``i`` and ``ρ_i = E_i(p_i) / E_i(p_i − 1)`` at its highest degree ``p_i``,
  a geometric tail adds ``E_i(p_i) ρ_i / (1 − ρ_i)`` (``ρ_i`` capped at
  :data:`RATIO_CAP`); reported where the sum exceeds :data:`TAIL_FRACTION` of
  the response's variance ``Σ_{j≠0} |c_j|²``. A law with a heavy tail (a
  normal stiffness of 20 % CV on the vehicle, k_t at order 2: 3 %, its SD
  about 5-15 % off) is caught where the order's own mean-square share is
  small; the shipped examples at their settings stay below 1.4 %. At order 1
  (nothing to extrapolate from), by the share of the coefficient energy in
  the highest-degree terms, above :data:`DECAY_FRACTION`;
- a Monte Carlo mean PSD whose standard error exceeds :data:`SEM_FRACTION`
  of the mean (too few samples);

and, at every frequency, a mean PSD estimate below zero
(:class:`NegativeEstimateWarning`, naming the outputs and frequencies): a PSD
is never negative, but a quadrature rule with negative weights (Smolyak
sparse grids) can give a negative estimate where the integrand is poorly
resolved; use a tensor rule or ``moments = "surrogate"`` there.
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING

import numpy as np

from uqrail import schema
from uqrail.errors import UqrailWarning

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "ATTR_ACCURACY_WARNINGS",
    "DECAY_FRACTION",
    "RATIO_CAP",
    "RELEVANT_FRACTION",
    "SEM_FRACTION",
    "TAIL_FRACTION",
    "AccuracyWarning",
    "CostWarning",
    "NegativeEstimateWarning",
    "check_result",
]

RELEVANT_FRACTION = 1e-2
DECAY_FRACTION = 0.05
TAIL_FRACTION = 0.02
RATIO_CAP = 0.9
SEM_FRACTION = 0.1
#: Result attribute: the messages of the accuracy warnings of the run, a JSON list.
ATTR_ACCURACY_WARNINGS = "accuracy_warnings"


class AccuracyWarning(UqrailWarning):
    """A result is likely less accurate than it looks (order or samples too low)."""


class CostWarning(UqrailWarning):
    """A run's settings will make it take far longer than the same study needs
    (given when the study is built, with the settings that cost less)."""


class NegativeEstimateWarning(AccuracyWarning):
    """A PSD mean estimate is below zero (a rule with negative weights, say)."""


def _frequency_list(freq: np.ndarray, limit: int = 6) -> str:
    shown = ", ".join(f"{f:.4g}" for f in freq[:limit])
    return shown + (f" and {freq.size - limit} more" if freq.size > limit else "") + " Hz"


def _warn(messages: list[str], message: str, category: type[Warning], depth: int = 5) -> None:
    """Warn at the caller of :meth:`UQMethod.run` (``depth`` frames up from here,
    through a helper of :func:`check_result`) and keep the message."""
    messages.append(message)
    warnings.warn(message, category, stacklevel=depth)


def _check_negative(mean: np.ndarray, variables: dict, method: str, messages: list[str]) -> None:
    negative = mean < 0
    if not negative.any():
        return
    outputs = variables[schema.DIM_OUTPUT].values
    freq = variables[schema.DIM_FREQUENCY].values
    where = "; ".join(
        f"{outputs[k]} at {_frequency_list(freq[negative[k]])}"
        for k in range(mean.shape[0])
        if negative[k].any()
    )
    _warn(
        messages,
        f"{method}: {int(negative.sum())} negative psd_mean estimates (down to "
        f"{mean.min():.4g}): {where}; the quadrature rule has negative weights or does not "
        "resolve the integrand there (use a tensor rule, a higher level, or moments = "
        "'surrogate')",
        NegativeEstimateWarning,
    )


def _relevant(mean: np.ndarray) -> np.ndarray:
    """Where an output's mean PSD (output, frequency) is at least a fraction of its peak."""
    return mean >= RELEVANT_FRACTION * mean.max(axis=-1, keepdims=True)


def _tail_fraction(energy: np.ndarray, index: np.ndarray) -> np.ndarray:
    """Extrapolated variance beyond the order over the response's, ``(output, frequency)``.

    ``energy (output, frequency, term)`` is ``Σ_d |c|²``, ``index (term, n)``
    the multi-indices; variables of highest degree below 2 add nothing.
    """
    variance = energy[..., index.sum(axis=1) > 0].sum(axis=-1)
    tail = np.zeros(energy.shape[:2])
    for i in range(index.shape[1]):
        top = int(index[:, i].max())
        if top < 2:
            continue
        last = energy[..., index[:, i] == top].sum(axis=-1)
        before = energy[..., index[:, i] == top - 1].sum(axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = np.where(before > 0, last / before, np.where(last > 0, RATIO_CAP, 0.0))
        ratio = np.minimum(ratio, RATIO_CAP)
        tail += last * ratio / (1.0 - ratio)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(variance > 0, tail / variance, 0.0)


def check_result(result: xr.Dataset, method: str) -> list[str]:
    """Warn (:class:`AccuracyWarning`) about a poorly converged result.

    Parameters
    ----------
    result : xarray.Dataset
        A UQ method's result.
    method : str
        The method's name, for the messages.

    Returns
    -------
    list of str
        The messages of the warnings given (empty when none).
    """
    messages: list[str] = []
    if schema.VAR_PSD_MEAN not in result:
        return messages
    # the Variables, not DataArrays: no coordinates are built for the check
    variables = result.variables
    dims = (schema.DIM_OUTPUT, schema.DIM_FREQUENCY)
    mean = variables[schema.VAR_PSD_MEAN].transpose(*dims).values
    _check_negative(mean, variables, method, messages)
    relevant = _relevant(mean)
    if schema.VAR_PCE_COEF in result and schema.VAR_PCE_MULTI_INDEX in result:
        _check_decay(variables, relevant, method, messages)
    if schema.VAR_PSD_MEAN_SEM in result:
        sem = variables[schema.VAR_PSD_MEAN_SEM].transpose(*dims).values
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = np.where(relevant & (mean > 0), sem / mean, 0.0)
        if ratio.max() > SEM_FRACTION:
            _warn(
                messages,
                f"{method}: the standard error of the mean PSD reaches {ratio.max():.1%} of the "
                "mean; use more samples",
                AccuracyWarning,
                depth=4,
            )
    return messages


def _check_decay(variables, relevant: np.ndarray, method: str, messages: list[str]) -> None:
    """The decay of a surrogate's coefficients (module notes)."""
    dims = (schema.DIM_OUTPUT, schema.DIM_FREQUENCY)
    index = variables[schema.VAR_PCE_MULTI_INDEX].transpose(schema.DIM_TERM, ...).values
    degree = index.sum(-1)
    top = int(degree.max())
    if top == 0:
        return
    coef = variables[schema.VAR_PCE_COEF].transpose(*dims, schema.DIM_TERM, schema.DIM_LOAD_CASE)
    coef = np.asarray(coef.values)
    energy = (coef.real.astype(float) ** 2).sum(axis=-1)  # (output, frequency, term)
    if np.iscomplexobj(coef):
        energy += (coef.imag.astype(float) ** 2).sum(axis=-1)
    outputs = variables[schema.DIM_OUTPUT].values
    freq = variables[schema.DIM_FREQUENCY].values
    if int(index.max()) >= 2:
        fraction = np.where(relevant, _tail_fraction(energy, index), 0.0)
        if fraction.max() > TAIL_FRACTION:
            k, f = np.unravel_index(np.argmax(fraction), fraction.shape)
            _warn(
                messages,
                f"{method}: the coefficients decay too slowly: the terms beyond the order would "
                f"add about {fraction.max():.1%} to the variance of the response "
                f"({outputs[k]} at {float(freq[f]):.3g} Hz; extrapolated from the last two "
                "degrees of each variable); raise the order",
                AccuracyWarning,
            )
        return
    total = energy.sum(axis=-1)
    last = energy[..., degree == top].sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        share = np.where(relevant & (total > 0), last / total, 0.0)
    if share.max() > DECAY_FRACTION:
        k, f = np.unravel_index(np.argmax(share), share.shape)
        _warn(
            messages,
            f"{method}: the degree-{top} terms still carry {share.max():.1%} of the "
            f"expansion's energy ({outputs[k]} at {float(freq[f]):.3g} Hz); the coefficients "
            "have not decayed, raise the order",
            AccuracyWarning,
        )
