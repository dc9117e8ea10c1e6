"""Non-intrusive polynomial chaos by regression: least squares (ordinary, or
sparse by LARS or OMP) of the complex pseudo response on an experimental design,
the basis chosen by the corrected leave-one-out error."""

from __future__ import annotations

import math
import warnings
from typing import TYPE_CHECKING, Literal

import numpy as np

from uqrail import schema
from uqrail.checks import check_int
from uqrail.diagnostics import AccuracyWarning
from uqrail.errors import ValidationError
from uqrail.interfaces import UQMethod
from uqrail.interfaces.method import (
    COMPLEX_BYTES,
    FLOAT_BYTES,
    as_size,
    check_memory,
    check_solves,
)
from uqrail.interfaces.parametrised import check_parameter_values
from uqrail.level import refuse_level
from uqrail.pce import OrthonormalBasis, hyperbolic_indices
from uqrail.pce.products import multi_index_positions
from uqrail.pick_freeze import check_replicates
from uqrail.problem import Problem
from uqrail_methods._common import chunk_slices, labelled, progress_bar, statistics_dataset
from uqrail_methods.affine import AffineSolver
from uqrail_methods.regression_bootstrap import bootstrap_indices
from uqrail_methods.regression_fit import Fit, FitMethod, fit_design
from uqrail_methods.surrogate import pce_variables, surrogate_moments

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "BOOTSTRAP_VARIABLES",
    "SPARSE_FIT_WARN_SECONDS",
    "SPARSE_PATH_SECONDS",
    "VAR_LOO_ERROR",
    "VAR_SELECTED_TERMS",
    "RegressionPCE",
]

Design = Literal["latin_hypercube", "sobol", "halton", "random"]

#: Seconds of a sparse path per candidate term and squared step: a path of 1 021
#: LARS steps on 4 494 candidates (the 28 KL variables of the rail-pad field at
#: degree 3, 8 990 points) took 16 s on one core of a 2-core Xeon at 2.0 GHz.
SPARSE_PATH_SECONDS = 16.0 / (4494 * 1021**2)
#: A sparse fit estimated to take longer than this warns when the study is built.
SPARSE_FIT_WARN_SECONDS = 120.0
#: Corrected leave-one-out error of the surrogate, ``(output, frequency)``.
VAR_LOO_ERROR = "pce_loo_error"
#: Terms of the stored basis a frequency's surrogate uses, ``(frequency, term)``.
VAR_SELECTED_TERMS = "pce_selected_terms"
#: What ``bootstrap = B`` adds.
BOOTSTRAP_VARIABLES = (
    schema.VAR_SOBOL_FIRST_REPLICATES,
    schema.VAR_SOBOL_TOTAL_REPLICATES,
    schema.VAR_PSD_STD_REPLICATES,
)


class RegressionPCE(UQMethod):
    """Polynomial chaos of the pseudo response fitted by least squares on a design.

    The model is solved at ``N`` points ``α_n`` of an experimental design of
    the joint distribution (Latin hypercube, Sobol', Halton or independent
    random points in the unit cube, drawn with the run's generator, mapped by
    each parameter's inverse cdf), and the real and imaginary parts of every
    pseudo output ``ỹ_kd(α_n)`` (output ``k``, frequency, load case ``d``) are
    fitted on the orthonormal basis ``ψ_j`` of the distributions
    (:class:`uqrail.pce.OrthonormalBasis`) with the terms of the hyperbolic
    set ``(Σ_i j_i^q)^(1/q) <= p`` (:func:`uqrail.pce.hyperbolic_indices`):

    * ``fit = "ols"``: ordinary least squares on every term (``N`` must exceed
      the number of terms);
    * ``fit = "lars"`` / ``"omp"``: hybrid sparse fits (Blatman and Sudret
      2011): scikit-learn's least-angle regression or orthogonal matching
      pursuit orders the terms, least squares on each prefix of that order
      gives coefficients, and the prefix of least corrected leave-one-out
      error is kept (:func:`uqrail_methods.regression_fit.fit_design`).

    The columns of ``band`` consecutive frequencies (every output, load case,
    real and imaginary part) share one set of terms, the union of those each
    of them selects, and one degree ``p = 1 … max_degree``, the one of least
    corrected leave-one-out error (Chapelle's correction). The coefficients are
    stored on the total-degree set of the highest degree chosen (zero for the
    terms a frequency does not use), so that ``gb5599``, ``sobol`` and
    ``sensitivity`` read the surrogate as any other; mean and standard
    deviation of the PSD come exactly from it
    (:func:`uqrail_methods.surrogate.surrogate_moments`).

    The model is only evaluated (by
    :class:`~uqrail_methods.affine.AffineSolver` when every uncertain
    parameter enters affinely, by the model's ``system`` otherwise), so any
    parameter may be uncertain. Dependent parameters (a study's
    ``[correlation]``) are taken through the Nataf transform: the design and
    the basis are those of the independent germs, the model is evaluated at
    their image (:meth:`~uqrail.parameters.ParameterSpace.physical`).

    Parameters
    ----------
    max_degree : int
        Highest total degree tried (>= 1).
    q_norm : float
        Exponent ``q`` of the hyperbolic truncation, in (0, 1]; 1 gives the
        total-degree basis, smaller values drop high-order interactions.
    fit : {"lars", "omp", "ols"}
        Least-angle regression, orthogonal matching pursuit, or ordinary least
        squares on the whole basis.
    design : {"latin_hypercube", "sobol", "halton", "random"}
        Experimental design: scipy's ``qmc.LatinHypercube``, scrambled
        ``qmc.Sobol`` or ``qmc.Halton``, or independent uniforms, each drawn
        with the run's generator, mapped onto the joint distribution by
        chaospy's inverse cdf.
    samples : int, optional
        Design size ``N`` (model evaluations); by default
        ``ceil(oversampling · P)`` with ``P`` the terms of degree
        ``max_degree``.
    oversampling : float
        Design size per basis term when ``samples`` is not given (> 0;
        2–3 is usual for ``fit = "ols"``).
    band : int
        Consecutive frequencies that share one set of terms and one degree
        (>= 1); the whole grid when at least its size.
    loo_threshold : float
        Corrected leave-one-out error above which an
        :class:`~uqrail.diagnostics.AccuracyWarning` names the frequencies
        (> 0, dimensionless).
    chunk_size : int
        Design points solved per batched call.
    bootstrap : int
        Bootstrap replicates ``B`` of the fit (0: none, else >= 2): each
        refits the selected terms on the design with the responses perturbed
        by sign-flipped leave-one-out residuals (wild bootstrap) and keeps the
        Sobol indices and SD of its PSD
        (:mod:`uqrail_methods.regression_bootstrap`), from which the
        ``sobol`` post-processor forms percentile intervals of the estimation
        error on the chosen basis. Costs one QR per band, ``B`` products and
        PSD projections, and ``B (2n + 1) p n_freq`` stored numbers.

    Notes
    -----
    Result: ``psd_mean`` (eq 4.22), ``psd_std`` (exact over the surrogate),
    ``psd_cv``, ``pce_coef`` ``(output, frequency, term, load_case)`` with
    attributes ``n_nodes`` (the design size) and ``truncation``,
    ``pce_multi_index`` ``(term, parameter)``, ``pce_loo_error``
    ``(output, frequency)`` (corrected leave-one-out error of the complex
    pseudo output, relative to its variance over the design: ``Σ`` over load
    cases and parts of the squared LOO residuals over ``Σ`` of the squared
    deviations) and ``pce_selected_terms`` ``(frequency, term)`` (1 where the
    term is fitted). The global attribute ``design_size`` is ``N``. With
    ``bootstrap = B``: ``sobol_first_replicates``, ``sobol_total_replicates``
    ``(replicate, parameter, output, frequency)`` and ``psd_std_replicates``
    ``(replicate, output, frequency)``.
    """

    name = "regression-pce"
    accepts_dependent_inputs = True
    description = (
        "Non-intrusive polynomial chaos by least squares (OLS, LARS or OMP) on an "
        "experimental design"
    )
    extra_variables = (
        schema.VAR_PCE_COEF,
        schema.VAR_PCE_MULTI_INDEX,
        VAR_LOO_ERROR,
        VAR_SELECTED_TERMS,
    )

    def __init__(
        self,
        max_degree: int = 3,
        q_norm: float = 1.0,
        fit: FitMethod = "lars",
        design: Design = "latin_hypercube",
        samples: int | None = None,
        oversampling: float = 2.0,
        band: int = 1,
        loo_threshold: float = 0.01,
        chunk_size: int = 256,
        bootstrap: int = 0,
    ) -> None:
        self.max_degree = max_degree
        self.q_norm = q_norm
        self.fit = fit
        self.design = design
        self.samples = samples
        self.oversampling = oversampling
        self.band = band
        self.loo_threshold = loo_threshold
        self.chunk_size = chunk_size
        self.bootstrap = bootstrap
        check_replicates("bootstrap", bootstrap)
        check_int("max_degree", max_degree, 1)
        check_int("band", band, 1)
        check_int("chunk_size", chunk_size, 1)
        if samples is not None:
            check_int("samples", samples, 3)
        _check_positive("oversampling", oversampling)
        _check_positive("loo_threshold", loo_threshold)
        if not _number(q_norm) or not 0.0 < q_norm <= 1.0:
            raise ValidationError(
                f"q_norm = {q_norm!r} is outside (0, 1]: the hyperbolic truncation needs "
                "0 < q_norm <= 1 (1 keeps the total-degree basis)"
            )
        if fit not in ("ols", "lars", "omp"):
            raise ValidationError(f"fit must be 'ols', 'lars' or 'omp', got {fit!r}")
        if design not in ("latin_hypercube", "sobol", "halton", "random"):
            raise ValidationError(
                f"design must be 'latin_hypercube', 'sobol', 'halton' or 'random', got {design!r}"
            )

    def produces(self) -> frozenset[str]:
        """The surrogate and its diagnostics; the bootstrap replicates with ``bootstrap``."""
        replicates = BOOTSTRAP_VARIABLES if self.bootstrap else ()
        return super().produces() | set(replicates)

    # -- sizes -------------------------------------------------------------------
    def n_terms(self, dimension: int) -> int:
        """Terms of the largest candidate basis (degree ``max_degree``, this ``q_norm``)."""
        return int(hyperbolic_indices(dimension, self.max_degree, self.q_norm).shape[0])

    def design_size(self, dimension: int) -> int:
        """``samples``, or ``ceil(oversampling · P)`` with ``P`` of :meth:`n_terms`."""
        if self.samples is not None:
            return int(self.samples)
        return max(3, math.ceil(self.oversampling * self.n_terms(dimension)))

    def estimate_memory(self, problem: Problem) -> float:
        """Bytes of the design's pseudo responses (complex, and their real
        columns), the candidate basis at the design points, the coefficients
        (on the total-degree set) and one chunk of solves."""
        s = problem.sizes
        n = as_size(self.design_size(s.n_parameters))
        terms = as_size(math.comb(self.max_degree + s.n_parameters, s.n_parameters))
        columns = as_size(s.n_outputs * s.n_frequencies * s.n_load_cases)
        responses = n * columns * (COMPLEX_BYTES + 2 * FLOAT_BYTES)
        coef = columns * terms * (COMPLEX_BYTES + 2 * FLOAT_BYTES)
        table = n * as_size(self.n_terms(s.n_parameters)) * FLOAT_BYTES * 3  # candidates
        chunk = min(self.chunk_size, n) * columns * COMPLEX_BYTES
        replicates = as_size(self.bootstrap) * (2 * s.n_parameters + 1) * s.n_outputs
        boot = replicates * s.n_frequencies * FLOAT_BYTES + (coef if self.bootstrap else 0.0)
        if self.bootstrap:
            # the doubled basis (its multi-indices) and one replicate's PSD coefficients
            # on it, per output and frequency
            doubled = as_size(math.comb(2 * self.max_degree + s.n_parameters, s.n_parameters))
            boot += doubled * (s.n_parameters + s.n_outputs * s.n_frequencies) * FLOAT_BYTES
        return responses + coef + table + chunk + boot

    def check_problem(self, problem: Problem) -> None:
        """Refuse an OLS design no larger than its basis, ``bootstrap`` with an uncertain
        excitation level (its replicates are of the structural parameters alone), then
        the sizes."""
        if self.bootstrap:
            refuse_level(
                problem, f"bootstrap = {self.bootstrap}: the replicates", "set bootstrap = 0"
            )
        d = problem.sizes.n_parameters
        n, terms = self.design_size(d), self.n_terms(d)
        if self.fit == "ols" and n <= terms:
            setting = (
                f"samples = {n}"
                if self.samples is not None
                else f"oversampling = {self.oversampling} ({n} points)"
            )
            raise ValidationError(
                f"{setting} is not larger than the {terms} basis terms of max_degree = "
                f"{self.max_degree} for {d} variables: ordinary least squares needs more design "
                "points than terms (raise samples, or use fit = 'lars' or 'omp')"
            )
        super().check_problem(problem)

    def check_size(self, problem: Problem) -> None:
        """Refuse a design whose solves or memory cannot be met; warn
        (:class:`~uqrail.diagnostics.CostWarning`) of a sparse fit that would take
        more than :data:`SPARSE_FIT_WARN_SECONDS`."""
        s = problem.sizes
        n = self.design_size(s.n_parameters)
        key = "samples" if self.samples is not None else "oversampling"
        value = self.samples if self.samples is not None else self.oversampling
        what = (
            f"{key} = {value}: {n} design points and {self.n_terms(s.n_parameters)} basis terms "
            f"for {s.n_parameters} variables on {s.n_frequencies} frequencies"
        )
        check_solves(what, as_size(n) * s.n_frequencies)
        check_memory(f"{what} would", self.estimate_memory(problem))
        seconds = self.sparse_fit_seconds(problem)
        if seconds > SPARSE_FIT_WARN_SECONDS:
            from uqrail.diagnostics import CostWarning

            bands = -(-s.n_frequencies // self.band)
            warnings.warn(
                f"regression-pce: fit = {self.fit!r} on {self.n_terms(s.n_parameters)} "
                f"candidate terms (max_degree = {self.max_degree}, q_norm = {self.q_norm:g}, "
                f"{s.n_parameters} variables) with {n} design points runs a path of up to "
                f"{min(self.n_terms(s.n_parameters), n - 2) - 1} steps per target in each of "
                f"{bands} frequency bands: at least about {seconds / 60:.0f} min on one core. "
                "Fewer candidates (q_norm < 1, a lower max_degree) or fit = 'ols' cost far less",
                CostWarning,
                stacklevel=2,
            )

    def sparse_fit_seconds(self, problem: Problem) -> float:
        """A lower estimate of the seconds of a sparse fit (0 for ``fit = "ols"``).

        One target per frequency band (a band's principal components may be more),
        every degree tried, each a path of ``min(P, N − 2) − 1`` steps on its ``P``
        candidates, at :data:`SPARSE_PATH_SECONDS` per candidate and squared step
        (a path costs about ``P k²`` for ``k`` steps).
        """
        if self.fit == "ols":
            return 0.0
        s = problem.sizes
        n = self.design_size(s.n_parameters)
        per_band = 0.0
        for degree in range(1, self.max_degree + 1):
            p = float(hyperbolic_indices(s.n_parameters, degree, self.q_norm).shape[0])
            steps = max(min(p, n - 2.0) - 1.0, 0.0)
            per_band += SPARSE_PATH_SECONDS * p * steps * steps
        return per_band * -(-s.n_frequencies // self.band)

    # -- the run -------------------------------------------------------------------
    def design_points(self, problem: Problem, rng: np.random.Generator) -> np.ndarray:
        """The experimental design ``(n, N)`` of the germs (the parameter values, SI,
        when they are independent)."""
        from scipy.stats import qmc

        space = problem.parameters
        n, d = self.design_size(space.dimension), space.dimension
        if self.design == "random":
            u = rng.random((n, d))
        elif self.design == "sobol":
            with warnings.catch_warnings():  # a size not a power of 2 is fine here
                warnings.simplefilter("ignore", UserWarning)
                u = qmc.Sobol(d, scramble=True, rng=rng).random(n)
        elif self.design == "halton":
            u = qmc.Halton(d, scramble=True, rng=rng).random(n)
        else:
            u = qmc.LatinHypercube(d, rng=rng).random(n)
        return space.from_uniform(u)

    def _responses(self, problem: Problem, points: np.ndarray, progress: bool) -> np.ndarray:
        """Pseudo outputs ``(N, nf, p, q)`` at the design points."""
        space = problem.parameters
        solver = AffineSolver.from_problem(problem)
        phi = problem.pseudo_inputs() if solver is None else None
        table = problem.model.parameters()
        parts = []
        slices = chunk_slices(points.shape[1], self.chunk_size)
        for sl in progress_bar(slices, total=len(slices), desc=self.name, enabled=progress):
            x = space.physical(points[:, sl])  # the design points when independent
            values = space.as_values(x, germs=False)
            try:
                check_parameter_values(table, values)
            except ValidationError as exc:
                raise ValidationError(
                    f"regression-pce: a design point lies outside the model's admissible "
                    f"parameter values ({exc}); narrow the distribution"
                ) from exc
            if solver is None:
                parts.append(problem.system(values).pseudo_response(phi))
            else:
                parts.append(solver.outputs(x.T - solver.nominal))
        return np.concatenate(parts)

    def _run(self, problem: Problem, rng: np.random.Generator, progress: bool) -> xr.Dataset:
        points = self.design_points(problem, rng)
        y = self._responses(problem, points, progress)  # (N, nf, p, q)
        n, nf, p, q = y.shape
        total = OrthonormalBasis.from_parameters(problem.parameters, self.max_degree, "total")
        # the candidates of every degree tried are subsets of the q-norm set of max_degree
        full = OrthonormalBasis(
            total.names,
            total.order,
            total.truncation,
            hyperbolic_indices(total.dimension, self.max_degree, self.q_norm),
            total.alpha,
            total.beta,
        )
        psi = full.evaluate(points)  # (N, P_candidates)
        columns = np.stack([y.real, y.imag], axis=-1).reshape(n, -1)  # (N, nf·p·q·2)
        groups = np.repeat(np.arange(nf) // self.band, p * q * 2)
        degree, fits, sets = _choose_degrees(psi, full, columns, groups, self)
        order = int(degree.max())
        basis = OrthonormalBasis.from_parameters(problem.parameters, order, "total")
        coef = np.zeros((basis.n_terms, columns.shape[1]))
        selected = np.zeros((nf, basis.n_terms), dtype=np.int8)
        press = np.empty(columns.shape[1])
        total = np.empty(columns.shape[1])
        band_of = np.arange(nf) // self.band
        supports = []
        for g, d in enumerate(degree):
            fit = fits[d]
            rows = multi_index_positions(basis.indices, sets[d])
            cols = np.flatnonzero(groups == g)
            coef[np.ix_(rows, cols)] = fit.coef[:, cols]
            press[cols], total[cols] = fit.press[cols], fit.total[cols]
            selected[np.ix_(band_of == g, rows[fit.support[g]])] = 1
            supports.append((rows[fit.support[g]], cols))
        c = coef.reshape(-1, nf, p, q, 2)
        c = (c[..., 0] + 1j * c[..., 1]).transpose(2, 1, 0, 3)  # (p, nf, T, q)
        shape = (nf, p, q * 2)
        with np.errstate(invalid="ignore", divide="ignore"):
            sums = press.reshape(shape).sum(-1), total.reshape(shape).sum(-1)
            loo = np.where(sums[1] > 0, sums[0] / sums[1], 0.0).T  # (p, nf)
        self._warn(problem, loo)
        result = self._result(problem, basis, np.ascontiguousarray(c), loo, selected, n)
        if self.bootstrap:
            # on the terms some group uses, as the moments (_used_moments): the others'
            # coefficients are zero in every replicate
            part, part_supports = _used_part(basis, supports)
            replicates = bootstrap_indices(
                part.evaluate(points), columns, part_supports, part, (nf, p, q), self.bootstrap, rng
            )
            note = (
                f"{self.bootstrap} wild-bootstrap replicates on the {n} design points "
                "(Rademacher signs on the leave-one-out residuals), the selected terms refitted"
            )
            for name, data in zip(BOOTSTRAP_VARIABLES, replicates, strict=True):
                result[name] = labelled(problem, name, data)
                result[name].attrs["method"] = note
        return result

    def _warn(self, problem: Problem, loo: np.ndarray) -> None:
        high = np.max(loo, axis=0) > self.loo_threshold
        if not high.any():
            return
        freq = np.asarray(problem.frequency.values)[high]
        shown = ", ".join(f"{f:.4g}" for f in freq[:8])
        more = f" and {freq.size - 8} more" if freq.size > 8 else ""
        warnings.warn(
            f"{self.name}: the corrected leave-one-out error exceeds loo_threshold = "
            f"{self.loo_threshold:g} (up to {loo.max():.3g}) at {freq.size} frequencies: "
            f"{shown}{more} Hz; use more samples or another max_degree",
            AccuracyWarning,
            stacklevel=4,
        )

    def _result(
        self,
        problem: Problem,
        basis: OrthonormalBasis,
        coef: np.ndarray,
        loo: np.ndarray,
        selected: np.ndarray,
        n: int,
    ) -> xr.Dataset:
        import xarray as xr

        mean, std = _used_moments(coef, basis, selected)
        extra: dict[str, xr.Variable] = dict(pce_variables(problem, basis, coef))
        extra[schema.VAR_PCE_COEF].attrs.update(
            {
                "n_nodes": int(n),
                "truncation": basis.truncation,
                "basis": "orthonormal polynomials of each parameter's distribution",
                "fit": self.fit,
            }
        )
        extra[VAR_LOO_ERROR] = xr.Variable(
            (schema.DIM_OUTPUT, schema.DIM_FREQUENCY),
            loo,
            {
                "units": "1",
                "long_name": "corrected leave-one-out error of the pseudo-response surrogate "
                "relative to its variance over the design",
            },
        )
        extra[VAR_SELECTED_TERMS] = xr.Variable(
            (schema.DIM_FREQUENCY, schema.DIM_TERM),
            selected,
            {
                "units": "1",
                "long_name": "1 where the surrogate at this frequency uses the chaos term",
            },
        )
        result = statistics_dataset(problem, mean, std, extra=extra)
        result.attrs["design_size"] = int(n)
        return result


def _used_part(
    basis: OrthonormalBasis, supports: list[tuple[np.ndarray, np.ndarray]]
) -> tuple[OrthonormalBasis, list[tuple[np.ndarray, np.ndarray]]]:
    """The partial basis of the terms the groups' ``supports`` use (the constant first)
    and the supports renumbered on it."""
    used = np.union1d([0], np.concatenate([rows for rows, _ in supports]))
    part = OrthonormalBasis(
        basis.names, basis.order, basis.truncation, basis.indices[used], basis.alpha, basis.beta
    )
    position = np.full(basis.n_terms, -1, dtype=np.int64)
    position[used] = np.arange(used.size)
    return part, [(position[rows], cols) for rows, cols in supports]


def _used_moments(
    coef: np.ndarray, basis: OrthonormalBasis, selected: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Exact mean and SD of the surrogate PSD on the terms some frequency uses.

    The coefficients are stored on the whole total-degree set, but a sparse or
    hyperbolic fit uses a fraction of it (eight variables at degree 6, q_norm
    0.5: 133 of 3003 terms); the moments are those of the same surrogate on
    that subset (:func:`uqrail_methods.surrogate.surrogate_moments` on a
    partial basis), whose pairs of terms are a fraction of the whole set's."""
    used = np.flatnonzero(selected.any(axis=0))
    if used.size == basis.n_terms:
        return surrogate_moments(coef, basis)
    used = np.union1d([0], used)  # the constant first, as every basis has it
    part = OrthonormalBasis(
        basis.names, basis.order, basis.truncation, basis.indices[used], basis.alpha, basis.beta
    )
    return surrogate_moments(np.ascontiguousarray(coef[:, :, used]), part)


def _number(value: object) -> bool:
    return not isinstance(value, bool) and isinstance(value, int | float | np.floating)


def _check_positive(name: str, value: object) -> None:
    if not _number(value) or not math.isfinite(value) or value <= 0:  # type: ignore[arg-type]
        raise ValidationError(f"{name} must be a number > 0, got {value!r}")


def _choose_degrees(
    psi: np.ndarray,
    basis: OrthonormalBasis,
    columns: np.ndarray,
    groups: np.ndarray,
    method: RegressionPCE,
) -> tuple[np.ndarray, dict[int, Fit], dict[int, np.ndarray]]:
    """Fit every degree ``1 … max_degree``; per group the degree of least
    corrected LOO error (summed over the group's columns, relative to their
    sums of squares). Returns the degree per group, the fit and the
    multi-indices of each degree tried."""
    n = psi.shape[0]
    d = basis.dimension
    n_groups = int(groups.max()) + 1
    fits: dict[int, Fit] = {}
    sets: dict[int, np.ndarray] = {}
    best = np.full(n_groups, np.inf)
    degree = np.ones(n_groups, dtype=np.int64)
    for p in range(1, method.max_degree + 1):
        indices = hyperbolic_indices(d, p, method.q_norm)
        if method.fit == "ols" and n <= indices.shape[0]:
            break
        rows = multi_index_positions(basis.indices, indices)
        fit = fit_design(psi[:, rows], columns, groups, method.fit)
        press = np.bincount(groups, fit.press, minlength=n_groups)
        total = np.bincount(groups, fit.total, minlength=n_groups)
        with np.errstate(invalid="ignore", divide="ignore"):
            error = np.where(total > 0, press / total, 0.0)
        better = error < best
        best[better] = error[better]
        degree[better] = p
        fits[p], sets[p] = fit, indices
    if not fits:  # the build-time check refuses this; kept for direct use
        raise ValidationError(f"no degree can be fitted by OLS on {n} design points")
    return degree, fits, sets
