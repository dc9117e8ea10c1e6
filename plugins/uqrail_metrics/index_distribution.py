"""A scalar ride or comfort index as a distribution over the uncertain parameters:
its samples from a PCE surrogate or from Monte Carlo's kept samples, and the
statistics every index post-processor reports (``gb5599``, ``iso2631``,
``en12299``).

Samples. An index ``X_k(α) = h(S_k(·; α))`` of output ``k`` is a function of
that output's PSD at the parameters ``α``. It is sampled

* from the kept samples of a ``monte-carlo`` result (``psd_samples``, run with
  ``keep_samples = true``): one PSD, hence one index, per sample
  (:func:`kept_psd_samples`); or
* from the PCE surrogate of a ``collocation`` / ``galerkin-pce`` result
  (``pce_coef``): parameter draws from the joint distribution with a generator
  seeded by the post-processor's ``seed`` (the result's ``seed`` attribute when
  not given, else 0; the draws are those of ``monte-carlo`` with
  ``rule = "random"`` and the same seed and count). A linear functional
  ``Σ_f a_f S_kf(α)`` of the PSD (the weighted integrals of the GB5599-85
  index and of ISO 2631-1's ``a_w²``) is evaluated exactly on the surrogate as
  a quadratic form in the basis (:func:`surrogate_functional_samples`,
  :mod:`uqrail_metrics.surrogate`); an index that needs the whole PSD
  (EN 12299's ``a_ZP95``) gets the surrogate's PSD of every draw
  (:func:`surrogate_psd_samples`, evaluated in chunks).

Uncertain excitation level (``problem.level``, :mod:`uqrail.level`). The PSD
is ``λ S(α)`` with ``λ`` independent of ``α``: kept Monte Carlo samples
already hold their ``λ_i``; a surrogate draw takes ``λ_i`` after its
parameter draws from the same generator (:func:`uqrail.level.draw_level_factors`,
the draws of ``monte-carlo`` with the same seed) and multiplies its PSD, and
so every linear functional of it, by ``λ_i`` exactly.

Statistics (:func:`index_statistics`), per output, from the ``N`` samples:
the mean and its standard error ``√(s²/N)``, the unbiased variance ``s²``,
percentiles (numpy's linear interpolation), ``P(X < L)`` as the sample
fraction with standard error ``√(p(1 − p)/N)`` and from the fitted
distribution (:func:`uqrail_metrics.stability.fit_distribution`: inverse
Gaussian, lognormal, gamma and normal by maximum likelihood, the largest
log-likelihood kept), and optionally the samples themselves.

Variable names. Every index has a prefix ``P`` and reports ``P_mean``,
``P_mean_sem``, ``P_var``, ``P_percentile``, ``P_prob_below``,
``P_prob_below_sem``, ``P_prob_below_fit``, ``P_fit_name``, ``P_fit_params``,
``P_fit_loglik`` and ``P_samples`` (:class:`IndexVariables`), which
``uqrail show`` reads by these suffixes.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from uqrail import schema
from uqrail.errors import ValidationError
from uqrail.level import draw_level_factors
from uqrail.pce import OrthonormalBasis
from uqrail.problem import Problem
from uqrail.results import stack_velocity
from uqrail.schema import VariableSpec
from uqrail.suggest import unknown_name_message
from uqrail_metrics._common import BUDGET, seed_of
from uqrail_metrics.stability import FAMILIES, fit_distribution
from uqrail_metrics.surrogate import (
    basis_from_result,
    coefficients,
    evaluate_quadratic_forms,
    quadratic_factor,
    sample_parameters,
)

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "ACCELERATION_UNITS",
    "NOT_EVALUATED",
    "ROLES",
    "IndexVariables",
    "SurrogateDraws",
    "apply_per_speed",
    "index_statistics",
    "kept_psd_samples",
    "labelled_spec",
    "reindex_outputs",
    "select_acceleration_outputs",
    "select_outputs",
    "surrogate_functional_samples",
    "surrogate_psd_samples",
    "uncertain_source_error",
]

#: The SI unit an evaluated output must have.
ACCELERATION_UNITS = "m s-2"
#: Text variables' value at an output that is not evaluated.
NOT_EVALUATED = "n/a"

#: The statistics of an index, in the order they are reported.
ROLES: tuple[str, ...] = (
    "mean",
    "mean_sem",
    "var",
    "percentile",
    "prob_below",
    "prob_below_sem",
    "prob_below_fit",
    "fit_name",
    "fit_params",
    "fit_loglik",
    "samples",
)

_DIMS: dict[str, tuple[str, ...]] = {
    "mean": (schema.DIM_OUTPUT,),
    "mean_sem": (schema.DIM_OUTPUT,),
    "var": (schema.DIM_OUTPUT,),
    "percentile": (schema.DIM_PERCENTILE, schema.DIM_OUTPUT),
    "prob_below": (schema.DIM_LIMIT, schema.DIM_OUTPUT),
    "prob_below_sem": (schema.DIM_LIMIT, schema.DIM_OUTPUT),
    "prob_below_fit": (schema.DIM_LIMIT, schema.DIM_OUTPUT),
    "fit_name": (schema.DIM_OUTPUT,),
    "fit_params": (schema.DIM_OUTPUT, schema.DIM_FIT_PARAMETER),
    "fit_loglik": (schema.DIM_FIT_FAMILY, schema.DIM_OUTPUT),
    "samples": (schema.DIM_SAMPLE, schema.DIM_OUTPUT),
}


def _square(units: str) -> str:
    return "1" if units == "1" else schema.square_units(units)


@dataclass(frozen=True)
class IndexVariables:
    """The names and specifications of the statistics of one index.

    Attributes
    ----------
    prefix : str
        The index's name, e.g. ``"gb5599"``; the statistics are ``prefix_role``.
    specs : mapping of str to VariableSpec
        One per :data:`ROLES` entry.
    """

    prefix: str
    specs: Mapping[str, VariableSpec]

    @classmethod
    def from_schema(cls, prefix: str) -> IndexVariables:
        """The statistics of an index whose variables :mod:`uqrail.schema` declares."""
        return cls(prefix, {role: schema.VARIABLES[f"{prefix}_{role}"] for role in ROLES})

    @classmethod
    def define(cls, prefix: str, label: str, units: str) -> IndexVariables:
        """The statistics of an index ``label`` in ``units`` (dimensionless: ``"1"``).

        Parameters
        ----------
        prefix : str
            Variable-name prefix.
        label : str
            What the index is, e.g. ``"ISO 2631-1 weighted RMS acceleration"``.
        units : str
            UDUNITS unit of the index.
        """
        text = {
            "mean": (f"mean of the {label}", units),
            "mean_sem": (f"standard error of the sample mean of the {label}", units),
            "var": (f"variance of the {label}", _square(units)),
            "percentile": (f"percentile of the {label}", units),
            "prob_below": (
                f"probability that the {label} is below the limit (fraction of the samples)",
                "1",
            ),
            "prob_below_sem": (
                "standard error sqrt(p (1 - p) / N) of the sampled probability below the limit",
                "1",
            ),
            "prob_below_fit": (
                f"probability that the {label} is below the limit (fitted distribution)",
                "1",
            ),
            "fit_name": (f"distribution family of the {label} chosen by log-likelihood", "1"),
            "fit_params": (
                "scipy.stats arguments (shape, loc, scale) of the fitted distribution",
                "1",
            ),
            "fit_loglik": (
                f"maximised log-likelihood of each candidate distribution of the {label}",
                "1",
            ),
            "samples": (f"{label} of each parameter sample", units),
        }
        specs = {role: VariableSpec(f"{prefix}_{role}", _DIMS[role], *text[role]) for role in ROLES}
        return cls(prefix, specs)

    def name(self, role: str) -> str:
        """The variable name of ``role``."""
        return self.specs[role].name

    def names(self, keep_samples: bool) -> frozenset[str]:
        """The variables :func:`index_statistics` adds."""
        return frozenset(
            spec.name for role, spec in self.specs.items() if keep_samples or role != "samples"
        )


def labelled_spec(
    spec: VariableSpec, data: Any, coords: Mapping[str, Any] | None = None, **attrs: Any
) -> xr.DataArray:
    """A variable of ``spec`` with its ``units`` and ``long_name`` and ``attrs``."""
    import xarray as xr

    attributes = {"units": spec.units, "long_name": spec.long_name}
    attributes.update(attrs)
    return xr.DataArray(np.asarray(data), dims=spec.dims, coords=coords, attrs=attributes)


# -- output selection ---------------------------------------------------------------
def select_acceleration_outputs(
    problem: Problem, outputs: list[str] | tuple[str, ...] | None, who: str, what: str
) -> list[str]:
    """The outputs an index evaluates: ``outputs``, or every acceleration.

    Parameters
    ----------
    problem : Problem
        Whose outputs are chosen from.
    outputs : list of str or None
        The setting; ``None``: every output whose quantity is ``acceleration``.
    who : str
        The post-processor's name, for messages.
    what : str
        The index, for messages (``"the stability index"``).

    Raises
    ------
    ValidationError
        For an unknown output, one that is not an acceleration in m s⁻², or
        (by default) a problem without acceleration outputs.
    """
    return select_outputs(
        problem,
        outputs,
        who,
        ACCELERATION_UNITS,
        allowed=lambda spec: spec.quantity == "acceleration",
        none=f"is an acceleration; {what} needs acceleration outputs",
        refused=lambda spec: (
            f"is a {spec.quantity}, not an acceleration; {what} is defined for accelerations only"
        ),
    )


def select_outputs(
    problem: Problem,
    outputs: list[str] | tuple[str, ...] | None,
    who: str,
    units: str,
    allowed: Callable[[Any], bool],
    none: str,
    refused: Callable[[Any], str],
) -> list[str]:
    """The outputs a post-processor evaluates: ``outputs``, or every allowed one.

    Parameters
    ----------
    problem : Problem
        Whose outputs are chosen from.
    outputs : list of str or None
        The setting; ``None``: every output whose spec is ``allowed``.
    who : str
        The post-processor's name, for messages.
    units : str
        The SI unit every chosen output must have.
    allowed : callable
        Whether an output's :class:`~uqrail.interfaces.OutputSpec` may be evaluated.
    none : str
        The message's end when no output is allowed (after "none of the outputs [...]").
    refused : callable
        The message's end for an output that is not allowed (after "output 'x'").

    Raises
    ------
    ValidationError
        For an unknown or refused output, one in another unit, or no allowed output.
    """
    specs = {s.name: s for s in problem.output_specs}
    if outputs is None:
        chosen = [n for n, spec in specs.items() if allowed(spec)]
        if not chosen:
            raise ValidationError(
                f"post-processor {who!r}: none of the outputs {list(specs)} {none}"
            )
    else:
        chosen = list(outputs)
        for name in chosen:
            if name not in specs:
                raise ValidationError(
                    f"post-processor {who!r}: "
                    + unknown_name_message("output of the result", name, specs)
                )
            if not allowed(specs[name]):
                raise ValidationError(
                    f"post-processor {who!r}: output {name!r} {refused(specs[name])}"
                )
    for name in chosen:
        if specs[name].units != units:
            raise ValidationError(
                f"post-processor {who!r}: output {name!r} is in {specs[name].units!r}, "
                f"expected {units!r}"
            )
    return chosen


def apply_per_speed(
    result: xr.Dataset, apply_one: Callable[[xr.Dataset], xr.Dataset]
) -> xr.Dataset:
    """``apply_one`` on each speed of a result with a ``velocity`` dimension, stacked
    again along it; on the result itself without one."""
    if schema.DIM_VELOCITY not in result.dims:
        return apply_one(result)
    parts = [
        apply_one(result.isel({schema.DIM_VELOCITY: i}, drop=False))
        for i in range(result.sizes[schema.DIM_VELOCITY])
    ]
    return stack_velocity(parts, result[schema.DIM_VELOCITY].values)


def reindex_outputs(added: xr.Dataset, problem: Problem) -> xr.Dataset:
    """``added`` over every output of the problem: NaN (text ``"n/a"``) where not evaluated."""
    fill = {
        name: NOT_EVALUATED if var.dtype.kind in "OUS" else np.nan
        for name, var in added.data_vars.items()
    }
    return added.reindex({schema.DIM_OUTPUT: list(problem.outputs)}, fill_value=fill)


def uncertain_source_error(who: str, result: xr.Dataset) -> ValidationError:
    """The error for an uncertain result with neither a surrogate nor kept samples."""
    return ValidationError(
        f"post-processor {who!r}: an uncertain result needs 'pce_coef' (collocation, "
        "galerkin-pce) or 'psd_samples' (monte-carlo with keep_samples = true); "
        f"the result has {sorted(result.data_vars)}"
    )


# -- samples ------------------------------------------------------------------------
def kept_psd_samples(result: xr.Dataset, outputs: list[str]) -> tuple[np.ndarray, str]:
    """The kept Monte Carlo PSDs of ``outputs``, ``(sample, output, frequency)``,
    and a description of the source."""
    psd = result[schema.VAR_PSD_SAMPLES].sel({schema.DIM_OUTPUT: outputs})
    psd = psd.transpose(schema.DIM_SAMPLE, schema.DIM_OUTPUT, schema.DIM_FREQUENCY).values
    return psd, f"the {psd.shape[0]} kept Monte Carlo samples (psd_samples)"


@dataclass
class SurrogateDraws:
    """Parameter draws on a result's PCE surrogate.

    Attributes
    ----------
    basis : OrthonormalBasis
        The surrogate's basis.
    coef : ndarray, shape (p, n_freq, n_terms, q)
        Its coefficients for the evaluated outputs.
    draws : ndarray, shape (dimension, N)
        The parameter samples.
    rng : numpy.random.Generator
        The generator after the draws (further draws continue its stream).
    source : str
        A description for the ``source`` attribute.
    level : ndarray, shape (N,), or None
        The excitation level factor ``λ_i`` of each draw (``None``: the level
        is not uncertain); the PSD of draw ``i`` is ``λ_i`` times the surrogate's.
    """

    basis: OrthonormalBasis
    coef: np.ndarray
    draws: np.ndarray
    rng: np.random.Generator
    source: str
    level: np.ndarray | None = None

    @classmethod
    def draw(
        cls,
        result: xr.Dataset,
        problem: Problem,
        outputs: list[str],
        samples: int,
        seed: int | None,
    ) -> SurrogateDraws:
        """``samples`` draws with the post-processor's ``seed`` (see the module notes)."""
        basis = basis_from_result(result, problem)
        coef = coefficients(result, outputs)
        used = seed_of(result, seed)
        rng = np.random.default_rng(used)
        draws = sample_parameters(problem.parameters, samples, rng)
        level = draw_level_factors(problem, samples, rng)
        source = (
            f"{samples} samples of the PCE surrogate (order {basis.order}, "
            f"{basis.truncation}), parameters drawn with seed {used}"
        )
        if level is None:
            return cls(basis, coef, draws, rng, source)
        source += f", times the {problem.level.name} factor of each draw"
        return cls(basis, coef, draws, rng, source, level[0])


def surrogate_functional_samples(
    draws: SurrogateDraws, weights: np.ndarray, factors: list[np.ndarray] | None = None
) -> tuple[np.ndarray, list[np.ndarray]]:
    """``Σ_f a_f S_kf(α_s)`` for every draw and output, exactly on the surrogate.

    Parameters
    ----------
    draws : SurrogateDraws
        The draws and the surrogate.
    weights : ndarray, shape (n_freq,) or (n_freq, m)
        Non-negative ``a_f`` of one functional, or of ``m`` functionals evaluated
        with one evaluation of the basis at the draws (a force index's moments).
    factors : list of ndarray, optional
        The factors an earlier call returned for the same surrogate and weights
        (other draws of it: a pick-freeze design), not formed again.

    Returns
    -------
    values : ndarray, shape (N, p), or (N, p, m) for ``m`` functionals
    factors : list of ndarray
        The quadratic factors (:func:`uqrail_metrics.surrogate.quadratic_factor`),
        for further evaluations, output by output (and functional by functional
        within an output).
    """
    weights = np.asarray(weights, dtype=float)
    columns = weights.reshape(weights.shape[0], -1)
    if factors is None:
        factors = [
            quadratic_factor(draws.coef[k], columns[:, j])
            for k in range(draws.coef.shape[0])
            for j in range(columns.shape[1])
        ]
    values = evaluate_quadratic_forms(factors, draws.basis, draws.draws)
    if draws.level is not None:
        values = values * draws.level[:, None]
    if weights.ndim == 2:
        values = values.reshape(values.shape[0], draws.coef.shape[0], columns.shape[1])
    return values, factors


def surrogate_psd_samples(draws: SurrogateDraws) -> Iterator[tuple[slice, np.ndarray]]:
    """The surrogate's PSD at the draws, in chunks ``(samples, (N_c, p, n_freq))``.

    ``S_kf(α) = Σ_d |Σ_j c_kfjd ψ_j(α)|²``, each chunk holding about
    :data:`uqrail_metrics._common.BUDGET` complex numbers.
    """
    p, nf, t, q = draws.coef.shape
    n = draws.draws.shape[1]
    chunk = max(1, BUDGET // max(p * nf * q + t, 1))
    for start in range(0, n, chunk):
        sl = slice(start, min(start + chunk, n))
        psi = draws.basis.evaluate(draws.draws[:, sl])  # (N_c, T)
        y = np.einsum("nt,pftq->npfq", psi, draws.coef)
        psd = np.sum(y.real**2 + y.imag**2, axis=-1)
        yield sl, psd if draws.level is None else psd * draws.level[sl, None, None]


# -- statistics ---------------------------------------------------------------------
def index_statistics(
    index: np.ndarray,
    outputs: list[str],
    variables: IndexVariables,
    limits: np.ndarray,
    percentiles: np.ndarray,
    attrs: Mapping[str, Any],
    keep_samples: bool,
    extra: Mapping[str, xr.DataArray] | None = None,
) -> xr.Dataset:
    """The statistics of an index from its samples (see the module notes).

    Parameters
    ----------
    index : ndarray, shape (N, p)
        Samples of the index of each output.
    outputs : list of str
        The ``p`` outputs.
    variables : IndexVariables
        The names and specifications of the statistics.
    limits : ndarray
        Limits ``L`` of ``P(X < L)``.
    percentiles : ndarray
        Percentiles reported, in per cent.
    attrs : mapping
        Attributes of every variable (the fits' add their own).
    keep_samples : bool
        Also return the samples.
    extra : mapping of str to DataArray, optional
        Further variables, placed after ``prob_below_fit``.

    Returns
    -------
    xarray.Dataset
    """
    import xarray as xr

    n = index.shape[0]
    spec = variables.specs
    coords = {schema.DIM_OUTPUT: outputs}
    mean = index.mean(axis=0)
    var = index.var(axis=0, ddof=1)
    below = (index[None, :, :] < limits[:, None, None]).mean(axis=1)  # (limit, output)
    fits = [fit_distribution(index[:, k]) for k in range(len(outputs))]
    lcoords = {schema.DIM_LIMIT: limits, schema.DIM_OUTPUT: outputs}
    pcoords = {schema.DIM_PERCENTILE: percentiles, schema.DIM_OUTPUT: outputs}
    fit_attrs = {
        **attrs,
        "candidates": json.dumps(list(FAMILIES)),
        "fit": "maximum likelihood (scipy.stats fit), loc fixed at 0 except for norm",
        "fit_parameters": (
            "scipy.stats (shape, loc, scale): invgauss(mu=shape, scale) is IG with mean "
            "shape*scale and shape parameter lambda = scale; lognorm(s=shape, "
            "scale=exp(mean of log)); gamma(a=shape, scale); norm(loc, scale), shape NaN"
        ),
    }
    out = {
        spec["mean"].name: labelled_spec(spec["mean"], mean, coords, **attrs),
        spec["mean_sem"].name: labelled_spec(spec["mean_sem"], np.sqrt(var / n), coords, **attrs),
        spec["var"].name: labelled_spec(spec["var"], var, coords, **attrs),
        spec["percentile"].name: labelled_spec(
            spec["percentile"], np.percentile(index, percentiles, axis=0), pcoords, **attrs
        ),
        spec["prob_below"].name: labelled_spec(spec["prob_below"], below, lcoords, **attrs),
        spec["prob_below_sem"].name: labelled_spec(
            spec["prob_below_sem"], np.sqrt(below * (1 - below) / n), lcoords, **attrs
        ),
        spec["prob_below_fit"].name: labelled_spec(
            spec["prob_below_fit"],
            np.stack([f.cdf(limits) for f in fits], axis=-1),
            lcoords,
            **fit_attrs,
        ),
    }
    out.update(extra or {})
    out[spec["fit_name"].name] = labelled_spec(
        spec["fit_name"], np.array([f.name for f in fits]), coords, **fit_attrs
    )
    out[spec["fit_params"].name] = labelled_spec(
        spec["fit_params"],
        np.array([f.args for f in fits]),
        {schema.DIM_OUTPUT: outputs, schema.DIM_FIT_PARAMETER: ["shape", "loc", "scale"]},
        **fit_attrs,
    )
    out[spec["fit_loglik"].name] = labelled_spec(
        spec["fit_loglik"],
        np.array([[f.loglik[name] for f in fits] for name in FAMILIES]),
        {schema.DIM_FIT_FAMILY: list(FAMILIES), schema.DIM_OUTPUT: outputs},
        **fit_attrs,
    )
    if keep_samples:
        out[spec["samples"].name] = labelled_spec(spec["samples"], index, coords, **attrs)
    return xr.Dataset(out)
