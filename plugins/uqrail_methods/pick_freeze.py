"""Sobol indices of the PSD by pick-freeze Monte Carlo (``monte-carlo`` with
``sobol = true``).

Two independent samples ``A`` and ``B`` of ``N`` points (the method's rule on
``2n`` uniform coordinates: the first ``n`` give ``A``, the others ``B``) and
the ``n`` matrices ``AB_i`` make ``(n + 2) N`` model runs
(:func:`uqrail.pick_freeze.pick_freeze_points`). The PSD of every run is kept
(``(n + 2) N · p · n_freq`` numbers, checked when the study is built), and the
estimators of :mod:`uqrail.pick_freeze` give, per output and frequency, the
first-order (Saltelli 2010) and total (Jansen 1999) indices with the
estimator's asymptotic normal interval. The mean and SD of the PSD come from
the ``2N`` independent runs of ``A`` and ``B``. ``replicates`` bootstrap
resamplings of the ``N`` rows (multinomial counts from a stream seeded by the
run's generator) give replicate indices and SDs, from which the ``sobol``
post-processor forms the intervals of indices aggregated over a band.

The base rows fall into blocks of ``chunk_size``, as the samples of a plain run
do: block ``k`` makes the ``n + 2`` runs of its rows, from the rows of the whole
QMC design or from the random streams of :mod:`uqrail.sampling` on ``2n``
coordinates, so ``[compute] sample_chunks`` splits a pick-freeze run too
(:func:`pick_freeze_blocks`, :func:`combine_pick_freeze`). A range of blocks
returns the PSD of each of its runs, not moments (every estimator needs the
rows), and the rows of all ranges in block order are those of the unsplit run:
the result is the same bit for bit.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from uqrail import pem, schema
from uqrail.dependence import dependence_attrs
from uqrail.errors import ValidationError
from uqrail.interfaces.method import FLOAT_BYTES, check_memory, check_solves
from uqrail.interfaces.parametrised import check_parameter_values
from uqrail.pick_freeze import (
    check_confidence,
    check_replicates,
    pick_freeze_estimates,
    pick_freeze_points,
)
from uqrail.problem import Problem
from uqrail.sampling import block_uniforms, stream_root
from uqrail_methods._common import chunk_slices, labelled, progress_bar, statistics_dataset
from uqrail_methods.affine import AffineSolver

if TYPE_CHECKING:
    import xarray as xr

    from uqrail_methods.monte_carlo import MonteCarlo

__all__ = [
    "PICK_FREEZE_VARIABLES",
    "REPLICATE_VARIABLES",
    "check_pick_freeze_size",
    "check_sobol_settings",
    "combine_pick_freeze",
    "pick_freeze_blocks",
    "pick_freeze_draws",
]

#: Variables a pick-freeze run adds (the replicates only with ``sobol_replicates > 0``).
PICK_FREEZE_VARIABLES = (
    schema.VAR_SOBOL_FIRST,
    schema.VAR_SOBOL_TOTAL,
    schema.VAR_SOBOL_FIRST_INTERVAL,
    schema.VAR_SOBOL_TOTAL_INTERVAL,
)
REPLICATE_VARIABLES = (
    schema.VAR_SOBOL_FIRST_REPLICATES,
    schema.VAR_SOBOL_TOTAL_REPLICATES,
    schema.VAR_PSD_STD_REPLICATES,
)


def _runs(method: MonteCarlo, problem: Problem) -> int:
    return (problem.sizes.n_parameters + 2) * method.samples


def check_pick_freeze_size(method: MonteCarlo, problem: Problem) -> None:
    """Refuse a pick-freeze run whose solves or kept PSDs cannot be met."""
    s = problem.sizes
    runs = _runs(method, problem)
    what = (
        f"samples = {method.samples} with sobol = true: {runs} model runs "
        f"((n + 2) N for n = {s.n_parameters}) on {s.n_frequencies} frequencies"
    )
    check_solves(what, float(runs) * s.n_frequencies)
    kept = runs * s.n_outputs * s.n_frequencies
    terms = 4 * kept  # the estimators' row terms u, t and their reshaped copies, at once
    replicates = 3 * method.sobol_replicates * (s.n_parameters + 1) * s.n_outputs * s.n_frequencies
    check_memory(f"{what} would", FLOAT_BYTES * (kept + terms + replicates))


class SamplePSD:
    """The PSD ``(M, p, n_freq)`` of a problem at parameter values ``(n, M)`` (SI).

    Parameters entering affinely are solved by Sherman–Morrison updates of one
    factorisation per frequency (:class:`~uqrail_methods.affine.AffineSolver`), built
    once here; others through the model's system.
    """

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        self.solver = AffineSolver.from_problem(problem)
        self.phi = problem.pseudo_inputs() if self.solver is None else None
        self.table = problem.model.parameters()

    def __call__(self, values: np.ndarray) -> np.ndarray:
        space = self.problem.parameters
        if self.solver is None:
            system = self.problem.system(space.as_values(values, germs=False))
            y = system.pseudo_response(self.phi)
        else:
            check_parameter_values(self.table, space.as_values(values, germs=False))
            y = self.solver.outputs(values.T - self.solver.nominal)
        return pem.auto_psd(y).transpose(0, 2, 1)


def _psd(evaluate: SamplePSD, values: np.ndarray, method: MonteCarlo) -> np.ndarray:
    """The PSD ``(M, p, n_freq)`` at the germ samples ``(n, M)`` (the parameter values
    when they are independent; their Nataf transform when not: the indices are the
    germs'), chunk by chunk."""
    space = evaluate.problem.parameters
    parts = [
        evaluate(space.physical(values[:, sl]))  # the germs when independent
        for sl in chunk_slices(values.shape[1], method.chunk_size)
    ]
    return np.concatenate(parts)


#: Variables and attributes of a partial pick-freeze result (sample blocks of the base rows).
_FA, _FB, _FAB = "pick_freeze_a", "pick_freeze_b", "pick_freeze_ab"
_ROW, _COLUMN = "pick_freeze_row", "pick_freeze_parameter"
_FIRST_BLOCK, _STOP_BLOCK = "first_block", "stop_block"
_BOOTSTRAP = "bootstrap_entropy"


def pick_freeze_draws(
    method: MonteCarlo, problem: Problem, rng: np.random.Generator
) -> tuple[np.ndarray | None, np.random.SeedSequence | None, np.random.SeedSequence | None]:
    """What every block range of a pick-freeze run draws from the run's generator: the
    QMC design of ``A | B`` (``(N, 2n)``, whole) or the root of the random streams, then
    the root of the bootstrap's counts (``None`` without replicates)."""
    points = method._uniforms(2 * problem.parameters.dimension, rng)
    root = stream_root(rng) if points is None else None
    boot = stream_root(rng) if method.sobol_replicates else None
    return points, root, boot


def pick_freeze_blocks(
    method: MonteCarlo,
    problem: Problem,
    rng: np.random.Generator,
    blocks: tuple[int, int],
    progress: bool,
) -> xr.Dataset:
    """The partial result of base-row blocks ``[start, stop)`` of a pick-freeze run.

    Block ``k`` holds the base rows ``k·chunk_size … (k + 1)·chunk_size − 1`` and their
    ``n + 2`` model runs (``A``, ``B`` and every ``AB_i`` of those rows); its uniforms are
    rows of the whole QMC design, or of the random streams of :mod:`uqrail.sampling` on
    ``2n`` coordinates, so a block's runs are the same in whatever range it is computed.
    The partial result keeps the PSD of each run: the estimators need every row.
    """
    import xarray as xr

    space = problem.parameters
    d, n, size = space.dimension, method.samples, method.chunk_size
    points, root, boot = pick_freeze_draws(method, problem, rng)
    evaluate = SamplePSD(problem)
    fa, fb, fab = [], [], []
    first, stop = blocks
    for block in progress_bar(
        range(first, stop), total=stop - first, desc="pick-freeze", enabled=progress
    ):
        sl = slice(block * size, min((block + 1) * size, n))
        u = block_uniforms(root, sl.start, sl.stop, 2 * d) if points is None else points[sl]
        a, b = space.from_uniform(u[:, :d]), space.from_uniform(u[:, d:])
        psd = _psd(evaluate, pick_freeze_points(a, b), method)  # ((d+2)m, p, nf)
        m = sl.stop - sl.start
        fa.append(psd[:m])
        fb.append(psd[m : 2 * m])
        fab.append(psd[2 * m :].reshape(d, m, *psd.shape[1:]))
    rows = (_ROW, schema.DIM_OUTPUT, schema.DIM_FREQUENCY)
    attrs: dict[str, object] = {_FIRST_BLOCK: int(first), _STOP_BLOCK: int(stop)}
    if boot is not None:
        attrs[_BOOTSTRAP] = np.array(boot.entropy, dtype=np.int64)
    return xr.Dataset(
        {
            _FA: (rows, np.concatenate(fa)),
            _FB: (rows, np.concatenate(fb)),
            _FAB: ((_COLUMN, *rows), np.concatenate(fab, axis=1)),
        },
        coords={schema.DIM_FREQUENCY: problem.frequency.values},
        attrs=attrs,
    )


def combine_pick_freeze(
    method: MonteCarlo, problem: Problem, parts: list[xr.Dataset], n_blocks: int
) -> xr.Dataset:
    """The result of a pick-freeze run from the partial results of block ranges that
    cover its ``n_blocks`` blocks once (in any order): their rows in block order, so
    the estimators see the rows of the whole run, the same bit for bit."""
    parts = sorted(parts, key=lambda part: int(part.attrs[_FIRST_BLOCK]))
    ranges = [(int(p.attrs[_FIRST_BLOCK]), int(p.attrs[_STOP_BLOCK])) for p in parts]
    starts = [0] + [b for _, b in ranges]
    if [a for a, _ in ranges] != starts[:-1] or starts[-1] != n_blocks:
        raise ValueError(f"the partial results do not cover the {n_blocks} sample blocks once")
    fa = np.concatenate([p[_FA].values for p in parts])
    fb = np.concatenate([p[_FB].values for p in parts])
    fab = np.concatenate([p[_FAB].values for p in parts], axis=1)
    if fa.shape[0] != method.samples:
        raise ValueError(f"the partial results hold {fa.shape[0]} rows, not {method.samples}")
    boot = None
    if method.sobol_replicates:
        entropies = {tuple(int(e) for e in np.ravel(p.attrs[_BOOTSTRAP])) for p in parts}
        if len(entropies) != 1:
            raise ValueError("the partial results were drawn from different seeds")
        boot = np.random.default_rng(np.random.SeedSequence(list(entropies.pop())))
    return _pick_freeze_result(method, problem, fa, fb, fab, boot)


def _pick_freeze_result(
    method: MonteCarlo,
    problem: Problem,
    fa: np.ndarray,
    fb: np.ndarray,
    fab: np.ndarray,
    boot: np.random.Generator | None,
) -> xr.Dataset:
    """The result of ``monte-carlo`` with ``sobol = true`` from the PSD of every run (see
    the module notes); ``boot`` draws the bootstrap's counts."""
    d, n = problem.parameters.dimension, method.samples
    est = pick_freeze_estimates(fa, fb, fab, method.sobol_confidence)
    both = np.concatenate([fa, fb])
    mean = both.mean(axis=0)
    std = both.std(axis=0, ddof=1)
    m = 2 * n
    m4 = np.mean((both - mean) ** 4, axis=0)
    var_s2 = np.maximum(m4 - (m - 3.0) / (m - 1.0) * std**4, 0.0) / m
    std_sem = np.zeros_like(std)
    np.divide(np.sqrt(var_s2), 2.0 * std, out=std_sem, where=std > 0)
    bounds = {schema.DIM_BOUND: list(schema.BOUNDS)}
    note = (
        f"pick-freeze Monte Carlo, N = {n} base samples, {(d + 2) * n} model runs "
        f"({method.rule}); first order: Saltelli et al. (2010), total: Jansen (1999)"
    )
    interval_note = (
        f"{method.sobol_confidence:g} asymptotic normal interval of the estimator "
        "(delta method, Janon et al. 2014)"
    )
    extra: dict[str, xr.DataArray] = {
        schema.VAR_PSD_MEAN_SEM: labelled(problem, schema.VAR_PSD_MEAN_SEM, std / np.sqrt(m)),
        schema.VAR_PSD_STD_SEM: labelled(problem, schema.VAR_PSD_STD_SEM, std_sem),
        schema.VAR_SOBOL_FIRST: labelled(problem, schema.VAR_SOBOL_FIRST, est.first),
        schema.VAR_SOBOL_TOTAL: labelled(problem, schema.VAR_SOBOL_TOTAL, est.total),
        schema.VAR_SOBOL_FIRST_INTERVAL: labelled(
            problem, schema.VAR_SOBOL_FIRST_INTERVAL, est.first_interval, bounds
        ),
        schema.VAR_SOBOL_TOTAL_INTERVAL: labelled(
            problem, schema.VAR_SOBOL_TOTAL_INTERVAL, est.total_interval, bounds
        ),
    }
    dependence = dependence_attrs(problem.parameters.correlation, problem.parameters.names)
    for name in PICK_FREEZE_VARIABLES:
        extra[name].attrs["method"] = note
        extra[name].attrs.update(dependence)
    for name in (schema.VAR_SOBOL_FIRST_INTERVAL, schema.VAR_SOBOL_TOTAL_INTERVAL):
        extra[name].attrs["interval"] = interval_note
        extra[name].attrs["confidence"] = float(method.sobol_confidence)
    if boot is not None:
        counts = boot.multinomial(n, np.full(n, 1.0 / n), size=method.sobol_replicates)
        rep = pick_freeze_estimates(fa, fb, fab, method.sobol_confidence, weights=counts)
        for name, data in (
            (schema.VAR_SOBOL_FIRST_REPLICATES, rep.first),
            (schema.VAR_SOBOL_TOTAL_REPLICATES, rep.total),
            (schema.VAR_PSD_STD_REPLICATES, np.sqrt(rep.variance)),
        ):
            extra[name] = labelled(problem, name, data)
            extra[name].attrs["method"] = (
                f"{method.sobol_replicates} bootstrap resamplings of the {n} pick-freeze rows"
            )
    result = statistics_dataset(problem, mean, std, extra=extra)
    result.attrs["samples"] = n
    result.attrs["model_runs"] = (d + 2) * n
    result.attrs["sampling_rule"] = method.rule
    return result


def check_sobol_settings(
    sobol: object, replicates: object, confidence: object, keep_samples: bool
) -> None:
    """Refuse bad ``sobol``, ``sobol_replicates`` and ``confidence`` settings."""
    if not isinstance(sobol, bool):
        raise ValidationError(f"sobol must be true or false, got {sobol!r}")
    check_replicates("sobol_replicates", replicates)
    check_confidence("sobol_confidence", confidence)
    if sobol and keep_samples:
        raise ValidationError(
            "sobol = true with keep_samples = true: a pick-freeze run keeps its own samples; "
            "set keep_samples = false (or run without sobol for the kept samples)"
        )
