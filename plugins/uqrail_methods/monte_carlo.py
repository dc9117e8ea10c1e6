"""Plain and quasi-Monte Carlo sampling of the uncertain parameters, with
streaming (chunked, numerically stable) moment accumulation."""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Literal

import numpy as np

from uqrail import schema
from uqrail.checks import check_int
from uqrail.errors import ValidationError
from uqrail.interfaces import SampledMethod
from uqrail.interfaces.method import COMPLEX_BYTES, FLOAT_BYTES, check_memory, check_solves
from uqrail.level import refuse_level
from uqrail.problem import Problem
from uqrail.sampling import block_uniforms, stream_root
from uqrail_methods._common import (
    labelled,
    progress_bar,
    statistics_dataset,
)
from uqrail_methods.block_tree import BlockTree, reduce_nodes
from uqrail_methods.pick_freeze import (
    PICK_FREEZE_VARIABLES,
    REPLICATE_VARIABLES,
    SamplePSD,
    check_pick_freeze_size,
    check_sobol_settings,
    combine_pick_freeze,
    pick_freeze_blocks,
    pick_freeze_draws,
)

if TYPE_CHECKING:
    import xarray as xr
    from scipy.stats import qmc

__all__ = ["MonteCarlo", "StreamingMoments"]

SamplingRule = Literal["random", "sobol", "halton", "latin_hypercube"]


@dataclass
class StreamingMoments:
    """Count, mean and central sums ``M2, M3, M4`` of a stream of arrays.

    Chunks are merged with the pairwise formulas of Chan, Golub & LeVeque
    (1979) for ``M2`` and Pébay (2008) for ``M3`` and ``M4``; each chunk's own
    moments are formed two-pass about its mean, so no large sums of squares
    are ever differenced.
    """

    count: int = 0
    mean: np.ndarray | float = 0.0
    m2: np.ndarray | float = 0.0
    m3: np.ndarray | float = 0.0
    m4: np.ndarray | float = 0.0

    @classmethod
    def of(cls, chunk: np.ndarray) -> StreamingMoments:
        """The moments of the samples ``chunk`` (first axis: samples, at least one),
        formed two-pass about their mean."""
        mean = chunk.mean(axis=0)
        dev = chunk - mean
        dev2 = dev * dev
        m2, m3, m4 = dev2.sum(axis=0), (dev2 * dev).sum(axis=0), (dev2 * dev2).sum(axis=0)
        return cls(chunk.shape[0], mean, m2, m3, m4)

    def update(self, chunk: np.ndarray) -> None:
        """Add the samples ``chunk`` (first axis: samples)."""
        if chunk.shape[0]:
            self.merge(StreamingMoments.of(chunk))

    def merge(self, other: StreamingMoments) -> StreamingMoments:
        """Add the samples that ``other`` summarises (after these); returns ``self``.

        The same operations on the same two operands give the same result bit for
        bit, which :mod:`uqrail_methods.block_tree` relies on.
        """
        na, nb = self.count, other.count
        if nb == 0:
            return self
        if na == 0:
            self.count, self.mean, self.m2 = nb, other.mean, other.m2
            self.m3, self.m4 = other.m3, other.m4
            return self
        mean_b, m2b, m3b, m4b = other.mean, other.m2, other.m3, other.m4
        n = na + nb
        delta = mean_b - self.mean
        m2a, m3a, m4a = self.m2, self.m3, self.m4
        self.m4 = (
            m4a
            + m4b
            + delta**4 * na * nb * (na * na - na * nb + nb * nb) / n**3
            + 6.0 * delta**2 * (na * na * m2b + nb * nb * m2a) / n**2
            + 4.0 * delta * (na * m3b - nb * m3a) / n
        )
        self.m3 = (
            m3a
            + m3b
            + delta**3 * na * nb * (na - nb) / n**2
            + 3.0 * delta * (na * m2b - nb * m2a) / n
        )
        self.m2 = m2a + m2b + delta**2 * na * nb / n
        self.mean = self.mean + delta * nb / n
        self.count = n
        return self

    @property
    def variance(self) -> np.ndarray:
        """Unbiased sample variance ``M2 / (N − 1)``."""
        return np.asarray(self.m2) / max(self.count - 1, 1)

    def std_sem(self) -> np.ndarray:
        """Standard error of the sample standard deviation ``s``.

        From the fourth moment (delta method): ``Var(s²) ≈ (m4 − (N−3)/(N−1) s⁴)/N``
        with ``m4 = M4/N``, and ``SE(s) = √Var(s²) / (2 s)`` (0 where ``s = 0``).
        Unlike the normal-theory ``s/√(2(N−1))`` it holds for the skewed,
        heavy-tailed PSD distributions near a resonance.
        """
        n = self.count
        s2 = self.variance
        m4 = np.asarray(self.m4) / n
        var_s2 = np.maximum(m4 - (n - 3.0) / max(n - 1.0, 1.0) * s2 * s2, 0.0) / n
        s = np.sqrt(s2)
        out = np.zeros_like(s)
        np.divide(np.sqrt(var_s2), 2.0 * s, out=out, where=s > 0)
        return out


class MonteCarlo(SampledMethod):
    """Monte Carlo or quasi-Monte Carlo over the uncertain parameters.

    Uniform points in the unit cube, drawn with the ``rng`` given to
    :meth:`run` (never a global seed), are mapped to parameter values by the
    inverse cdf of each independent distribution (``joint.inv``), and, for
    dependent parameters, by the Nataf transform of the study's correlation
    (:meth:`~uqrail.parameters.ParameterSpace.physical`). The
    pseudo-excitation PSD ``S_k = Σ_d |ỹ_kd|²`` of every sample is solved a
    block of ``chunk_size`` samples at a time in one batched call and reduced to
    its moments (:class:`StreamingMoments`), which are merged along a tree fixed
    by the block numbers (:mod:`uqrail_methods.block_tree`), so memory stays
    bounded whatever ``samples`` and a run split over samples (on Dask, say)
    gives the unsplit result bit for bit.
    When every uncertain parameter enters the model affinely, the samples are
    solved by :class:`~uqrail_methods.affine.AffineSolver` (one factorisation
    per frequency, then low-rank Sherman–Morrison updates per sample, or one
    batched dense solve of ``D(α) = D0 + Σ δ_i D_i`` without re-assembling
    the model); otherwise by the model's own ``system``.

    Parameters
    ----------
    samples : int
        Number of parameter samples ``N`` (>= 2).
    rule : {"random", "sobol", "halton", "latin_hypercube"}
        ``"random"``: independent uniforms, each fixed block of
        :data:`~uqrail.sampling.STREAM_BLOCK` samples from its own stream (a
        :class:`numpy.random.SeedSequence` spawned per block from a root drawn
        from ``rng``, :mod:`uqrail.sampling`), so the samples depend on the
        seed only, never on ``chunk_size`` or how a run is split; the others
        are scrambled / randomised ``scipy.stats.qmc`` designs seeded from
        ``rng``, all ``N × n_par`` points drawn at once (Sobol' is best with
        ``N`` a power of two; scipy warns otherwise).
    chunk_size : int
        Samples per block: solved and reduced to moments in one step, the
        unit of a split over samples (``[compute] sample_chunks``); the moments
        of another ``chunk_size`` differ in round-off only. The
        model's ``system`` path holds ``chunk_size · n_freq · n_dof²`` complex
        numbers, the affine path cuts each step to
        :data:`~uqrail_methods.affine.PAIR_BUDGET` (sample, frequency) pairs.
    keep_samples : bool
        Also return ``psd_samples`` ``(sample, output, frequency)`` and
        ``parameter_samples`` ``(sample, parameter)``.
    sobol : bool
        Estimate first-order and total Sobol indices of the PSD by pick-freeze
        (:mod:`uqrail_methods.pick_freeze`): ``samples`` is then the base
        size ``N`` and the run costs ``(n + 2) N`` model evaluations for ``n``
        uncertain parameters; the mean and SD come from the ``2N``
        independent ones. The base rows fall into blocks of ``chunk_size``
        (each with its ``n + 2`` runs), split over ``[compute] sample_chunks``
        as a plain run is, with the same result bit for bit. Not with
        ``keep_samples``.
    sobol_replicates : int
        Bootstrap resamplings of the pick-freeze rows kept
        (``sobol_first_replicates``, ``sobol_total_replicates``,
        ``psd_std_replicates``) for the intervals of the ``sobol``
        post-processor's aggregated indices; 0 keeps none, else >= 2.
    sobol_confidence : float
        Level of the Sobol indices' intervals, in (0, 1).

    Notes
    -----
    Result: ``psd_mean``, ``psd_std`` (unbiased, ``N − 1``), ``psd_cv``,
    ``psd_mean_sem = psd_std/√N`` and ``psd_std_sem`` from the fourth moment
    (:meth:`StreamingMoments.std_sem`). For the QMC rules the standard errors
    are those of independent sampling: an upper estimate of a QMC error.
    With ``sobol = true`` also ``sobol_first``, ``sobol_total`` and their
    asymptotic normal intervals ``sobol_first_interval``,
    ``sobol_total_interval`` ``(bound, parameter, output, frequency)``.
    """

    name = "monte-carlo"
    description = "Plain or quasi-Monte Carlo sampling of the uncertain parameters"
    accepts_dependent_inputs = True
    extra_variables = (schema.VAR_PSD_MEAN_SEM, schema.VAR_PSD_STD_SEM)
    optional_variables = MappingProxyType(
        {
            schema.VAR_PSD_SAMPLES: "keep_samples = true",
            schema.VAR_PARAMETER_SAMPLES: "keep_samples = true",
            schema.VAR_SOBOL_FIRST: "sobol = true",
        }
    )

    def produces(self) -> frozenset[str]:
        """The statistics and their standard errors; the samples with ``keep_samples``."""
        kept = set()
        if self.keep_samples:
            kept = {schema.VAR_PSD_SAMPLES, schema.VAR_PARAMETER_SAMPLES}
        if self.sobol:
            kept |= set(PICK_FREEZE_VARIABLES)
            kept |= set(REPLICATE_VARIABLES) if self.sobol_replicates else set()
        return super().produces() | kept

    def estimate_memory(self, problem: Problem) -> float:
        """Bytes of a QMC design (drawn at once), the kept samples, one chunk's
        pseudo responses and the list of chunks."""
        s, n = problem.sizes, float(self.samples)
        nf, d = s.n_frequencies, s.n_parameters
        design = 0.0 if self.rule == "random" else 2 * n * d
        kept = n * (s.n_outputs * nf + d) if self.keep_samples else 0.0
        chunk = min(self.chunk_size, self.samples) * nf * s.n_outputs * (s.n_load_cases + 1)
        return FLOAT_BYTES * (design + kept) + COMPLEX_BYTES * chunk + 120 * n / self.chunk_size

    def check_problem(self, problem: Problem) -> None:
        """As every method's, and ``sobol`` refused with an uncertain excitation level
        (the pick-freeze indices are over the structural parameters alone)."""
        super().check_problem(problem)
        if self.sobol:
            refuse_level(problem, "sobol = true: the indices", "set sobol = false")

    def check_size(self, problem: Problem) -> None:
        """Refuse a sample count whose solves or memory cannot be met."""
        if self.sobol:
            check_pick_freeze_size(self, problem)
            return
        nf = len(problem.frequency)
        what = f"samples = {self.samples} on {nf} frequencies"
        check_solves(what, float(self.samples) * nf)
        check_memory(f"{what} would", self.estimate_memory(problem))

    def __init__(
        self,
        samples: int = 1000,
        rule: SamplingRule = "random",
        chunk_size: int = 256,
        keep_samples: bool = False,
        sobol: bool = False,
        sobol_replicates: int = 100,
        sobol_confidence: float = 0.95,
    ) -> None:
        self.samples = samples
        self.rule = rule
        self.chunk_size = chunk_size
        self.keep_samples = keep_samples
        self.sobol = sobol
        self.sobol_replicates = sobol_replicates
        self.sobol_confidence = sobol_confidence
        check_int("samples", samples, 2)
        check_int("chunk_size", chunk_size, 1)
        if rule not in ("random", "sobol", "halton", "latin_hypercube"):
            raise ValidationError(
                f"rule must be 'random', 'sobol', 'halton' or 'latin_hypercube', got {rule!r}"
            )
        if not isinstance(keep_samples, bool):
            raise ValidationError(f"keep_samples must be true or false, got {keep_samples!r}")
        check_sobol_settings(sobol, sobol_replicates, sobol_confidence, keep_samples)

    def _uniforms(self, dimension: int, rng: np.random.Generator) -> np.ndarray | None:
        """All ``(N, dimension)`` QMC points, or ``None`` for chunk-wise random draws."""
        from scipy.stats import qmc

        if self.rule == "random":
            return None
        if self.rule == "sobol":
            engine: qmc.QMCEngine = qmc.Sobol(dimension, scramble=True, rng=rng)
        elif self.rule == "halton":
            engine = qmc.Halton(dimension, scramble=True, rng=rng)
        else:
            engine = qmc.LatinHypercube(dimension, rng=rng)
        return engine.random(self.samples)

    def sample_blocks(self, problem: Problem) -> int:
        """``ceil(samples / chunk_size)``: the blocks of ``chunk_size`` samples (with
        ``sobol``, of ``chunk_size`` base rows and their ``n + 2`` runs each)."""
        return -(-self.samples // self.chunk_size)

    def _run_blocks(
        self,
        problem: Problem,
        rng: np.random.Generator,
        blocks: tuple[int, int],
        progress: bool,
    ) -> xr.Dataset:
        if self.sobol:
            return pick_freeze_blocks(self, problem, rng, blocks, progress)
        space = problem.parameters
        dim = space.dimension
        n, size = self.samples, self.chunk_size
        evaluate = SamplePSD(problem)
        # QMC: the whole design from the run's generator, every task alike; random:
        # streams of fixed blocks of samples from one root drawn from it (uqrail.sampling)
        points, root = self._run_draws(problem, rng)
        tree: BlockTree[StreamingMoments] = BlockTree(StreamingMoments.merge)
        kept_psd, kept_par = [], []
        first, stop = blocks
        for block in progress_bar(
            range(first, stop), total=stop - first, desc="monte-carlo", enabled=progress
        ):
            sl = slice(block * size, min((block + 1) * size, n))
            if points is None:
                u = block_uniforms(root, sl.start, sl.stop, dim)
            else:
                u = points[sl]
            values = space.physical(space.from_uniform(u))  # the germs when independent
            psd = evaluate(values)  # (c, p, nf)
            tree.push(block, StreamingMoments.of(psd))
            if self.keep_samples:
                kept_psd.append(psd)
                kept_par.append(values.T)
        return _partial(problem, blocks, tree.nodes(), kept_psd, kept_par)

    def _run_draws(self, problem: Problem, rng: np.random.Generator) -> tuple:
        """The QMC design (every block range draws it whole), or the root of the random
        streams (:mod:`uqrail.sampling`); with ``sobol``, those of the pick-freeze design
        and the bootstrap's root (:func:`~uqrail_methods.pick_freeze.pick_freeze_draws`)."""
        if self.sobol:
            return pick_freeze_draws(self, problem, rng)
        points = self._uniforms(problem.parameters.dimension, rng)
        return points, (stream_root(rng) if points is None else None)

    def _combine_blocks(self, problem: Problem, parts: list[xr.Dataset]) -> xr.Dataset:
        if self.sobol:
            return combine_pick_freeze(self, problem, parts, self.sample_blocks(problem))
        parts = sorted(parts, key=lambda part: int(part.attrs[_FIRST_BLOCK]))
        nodes = [node for part in parts for node in _nodes_of(part)]
        moments = reduce_nodes(nodes, self.sample_blocks(problem), StreamingMoments.merge)
        n = self.samples
        if moments.count != n:
            raise ValueError(f"the partial results hold {moments.count} samples, not {n}")
        mean = np.asarray(moments.mean)
        std = np.sqrt(moments.variance)
        extra = {
            schema.VAR_PSD_MEAN_SEM: labelled(problem, schema.VAR_PSD_MEAN_SEM, std / np.sqrt(n)),
            schema.VAR_PSD_STD_SEM: labelled(problem, schema.VAR_PSD_STD_SEM, moments.std_sem()),
        }
        extra[schema.VAR_PSD_MEAN_SEM].attrs["method"] = "psd_std / sqrt(samples)"
        extra[schema.VAR_PSD_STD_SEM].attrs["method"] = (
            "delta method from the sample fourth central moment: "
            "sqrt((m4 - (N-3)/(N-1) s^4) / N) / (2 s)"
        )
        if self.keep_samples:
            extra[schema.VAR_PSD_SAMPLES] = labelled(
                problem,
                schema.VAR_PSD_SAMPLES,
                np.concatenate([part[_KEPT_PSD].values for part in parts]),
            )
            extra[schema.VAR_PARAMETER_SAMPLES] = labelled(
                problem,
                schema.VAR_PARAMETER_SAMPLES,
                np.concatenate([part[_KEPT_PARAMETERS].values for part in parts]),
                coords={schema.DIM_PARAMETER: list(problem.parameters.names)},
            )
        result = statistics_dataset(problem, mean, std, extra=extra)
        result.attrs["samples"] = n
        result.attrs["sampling_rule"] = self.rule
        return result


#: Variables and attributes of a partial result (:meth:`MonteCarlo.run_blocks`).
_FIRST_BLOCK, _STOP_BLOCK = "first_block", "stop_block"
_NODE, _MOMENTS = "node", ("mean", "m2", "m3", "m4")
_KEPT_PSD, _KEPT_PARAMETERS = "kept_psd", "kept_parameters"


def _partial(
    problem: Problem,
    blocks: tuple[int, int],
    nodes: list[tuple[int, int, StreamingMoments]],
    kept_psd: list[np.ndarray],
    kept_par: list[np.ndarray],
) -> xr.Dataset:
    """The tree nodes of a block range (and its kept samples) as a dataset."""
    import xarray as xr

    dims = (_NODE, schema.DIM_OUTPUT, schema.DIM_FREQUENCY)
    variables = {
        "node_level": (_NODE, np.array([lv for lv, _, _ in nodes], dtype=np.int64)),
        "node_index": (_NODE, np.array([ix for _, ix, _ in nodes], dtype=np.int64)),
        "node_count": (_NODE, np.array([m.count for _, _, m in nodes], dtype=np.int64)),
    }
    for name in _MOMENTS:
        variables[f"node_{name}"] = (dims, np.stack([getattr(m, name) for _, _, m in nodes]))
    if kept_psd:
        variables[_KEPT_PSD] = (
            (schema.DIM_SAMPLE, *dims[1:]),
            np.concatenate(kept_psd),
        )
        variables[_KEPT_PARAMETERS] = (
            (schema.DIM_SAMPLE, schema.DIM_PARAMETER),
            np.concatenate(kept_par),
        )
    return xr.Dataset(
        variables,
        coords={schema.DIM_FREQUENCY: problem.frequency.values},
        attrs={_FIRST_BLOCK: int(blocks[0]), _STOP_BLOCK: int(blocks[1])},
    )


def _nodes_of(part: xr.Dataset) -> list[tuple[int, int, StreamingMoments]]:
    """The tree nodes of a partial result."""
    arrays = [part[f"node_{name}"].values for name in _MOMENTS]
    return [
        (int(level), int(index), StreamingMoments(int(count), *(a[k] for a in arrays)))
        for k, (level, index, count) in enumerate(
            zip(
                part["node_level"].values,
                part["node_index"].values,
                part["node_count"].values,
                strict=True,
            )
        )
    ]
