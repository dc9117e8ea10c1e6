"""Cases, converged references and error measures shared by the cost-to-accuracy benchmarks
(``regression_cost.py``, ``order_vs_level.py``).

A :class:`Case` is a problem factory and a reference: the mean and SD of the
PSD computed once, converged well below the 1 % target, with a line stating
that convergence. Case iv (the eight variables of
``examples/xiang2016/all.toml``: ``k_t[1..4]``, ``c_c[1..2]``, ``M_c``,
``J_c``, semicircle laws of Table 2's SDs, 240 km/h) is here on a reduced grid
of log-spaced frequencies over the study's band, with its reference by Gauss
tensor quadrature of ``S`` and ``S²`` (exact node solves,
``benchmarks/run.py``'s ``reference_moments``) and that rule's own
convergence against one point fewer per variable. The field case
(:func:`case_field`: rail-pad stiffness as a random field, 28 KL variables,
not affine) has a randomised quasi-Monte Carlo reference, checked by the
spread of its independent scrambles.

Two error measures are given, both per output and then the worst output:

* ``peak``: ``max_f |x − x_ref| / max_f |x_ref|``, the project's measure (as in
  ``benchmarks/results.md``): what a plot of the PSD shows, insensitive to
  the PSD's near-zeros between resonances;
* ``rms``: ``√(mean_f ((x − x_ref) / x_ref)²)``, relative at every frequency,
  which weighs those near-zeros (where the relative SD error of any surrogate
  is largest) as much as the peaks.

"Reaches 1 %" is judged on the peak measure unless a script says otherwise.
"""

from __future__ import annotations

import os
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from run import CC, KT, make_problem, reference_moments  # benchmarks/, the script's folder

import uqrail

TARGET = 0.01


def peak_error(x: np.ndarray, ref: np.ndarray) -> float:
    """``max_k max_f |x − ref| / max_f |ref|`` over the outputs ``k``."""
    scale = np.max(np.abs(ref), axis=1)
    return float(np.max(np.max(np.abs(x - ref), axis=1) / np.where(scale > 0, scale, 1.0)))


def rms_error(x: np.ndarray, ref: np.ndarray) -> float:
    """``max_k √(mean_f ((x − ref) / ref)²)`` over the outputs ``k``."""
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(ref != 0, (x - ref) / ref, 0.0)
    return float(np.max(np.sqrt(np.mean(rel**2, axis=1))))


MEASURES: dict[str, Callable[[np.ndarray, np.ndarray], float]] = {
    "peak": peak_error,
    "rms": rms_error,
}


@dataclass
class Case:
    """A problem and its converged reference, computed on first use.

    ``make`` gives a fresh problem (fresh model: the track is condensed again);
    ``converged`` computes the reference ``(mean, SD)``, each ``(p, nf)``, and a
    line stating its own convergence check."""

    label: str
    make: Callable[[], uqrail.Problem]
    converged: Callable[[], tuple[tuple[np.ndarray, np.ndarray], str]]
    _reference: tuple[np.ndarray, np.ndarray] | None = field(default=None, repr=False)
    reference_note: str = ""

    def problem(self) -> uqrail.Problem:
        """A problem of the case."""
        return self.make()

    def reference(self) -> tuple[np.ndarray, np.ndarray]:
        """Mean and SD ``(p, nf)``; the first call computes them and their convergence."""
        if self._reference is None:
            self._reference, self.reference_note = self.converged()
        return self._reference


def agreement(x: tuple[np.ndarray, np.ndarray], ref: tuple[np.ndarray, np.ndarray]) -> str:
    """The errors of the mean and SD ``x`` against ``ref`` in both measures, as text."""
    return (
        f"mean {peak_error(x[0], ref[0]):.1e}, SD {peak_error(x[1], ref[1]):.1e} (peak), "
        f"mean {rms_error(x[0], ref[0]):.1e}, SD {rms_error(x[1], ref[1]):.1e} (rms)"
    )


def case_iv(points: int = 80) -> Case:
    """Case iv on ``points`` log-spaced frequencies over 0.5–80 Hz, reference 5^8 nodes."""
    names = [*KT, *CC, "M_c", "J_c"]
    frequency = uqrail.FrequencyGrid.logspace(0.5, 80.0, points)
    nodes = 5

    def make() -> uqrail.Problem:
        return make_problem(names, frequency)

    def converged() -> tuple[tuple[np.ndarray, np.ndarray], str]:
        start = time.process_time()
        ref = reference_moments(make(), nodes)
        seconds = time.process_time() - start
        low = reference_moments(make(), nodes - 1)
        d = len(names)
        return ref, (
            f"{nodes}^{d} Gauss nodes ({seconds:.0f} s CPU); against {nodes - 1}^{d}: "
            f"{agreement(low, ref)}"
        )

    return Case(f"case iv (8 var., {points} frequencies)", make, converged)


#: The random field of :func:`case_field`: ``examples/track/random_pads.toml`` with a
#: correlation length of 4 m (2 m there), so that 95 % of the variance takes 28 KL
#: variables; its outputs are the contact forces (the carbody's PSD moves by 0.05 %).
FIELD_STUDY = """
[study]
title = "Random field of rail-pad stiffness, cost benchmark"
seed = 2016
[vehicle]
name = "vehicle10"
[track]
name = "periodic-symplectic"
[[track.fields]]
parameter = "k_p"
first = -10
last = 50
marginal = {{ distribution = "lognormal", std = 0.25 }}
correlation = "exponential"
length = 4.0
captured_variance = 0.95
[excitation]
name = "xiang2016"
[operating]
speed = 240
[frequency]
min = 0.5
max = 80.0
points = {points}
spacing = "log"
[method]
name = "monte-carlo"
[output]
responses = ["contact_force_1", "contact_force_3"]
"""


def case_field(points: int = 30, scrambles: int = 8, size: int = 4096) -> Case:
    """Rail-pad stiffness as a random field (28 KL variables) on ``points`` frequencies.

    The KL variables enter through the track's receptance, not affinely, so the
    reference is randomised quasi-Monte Carlo: ``scrambles`` independent scrambled
    Sobol' designs of ``size`` points each (``monte-carlo``, ``rule = "sobol"``),
    the mean of their means and the root of the mean of their variances. Its
    convergence: the first half of the scrambles against the whole, and the
    standard error of the whole from the spread of the scrambles (peak measure)."""
    from uqrail_methods.monte_carlo import MonteCarlo

    study = uqrail.Study.from_text(FIELD_STUDY.format(points=points))
    problem = uqrail.build_study(study).problems[0]
    d = problem.parameters.dimension

    def converged() -> tuple[tuple[np.ndarray, np.ndarray], str]:
        start = time.process_time()
        means, variances = [], []
        for seed in range(scrambles):
            result = MonteCarlo(samples=size, rule="sobol").run(problem, rng=10_000 + seed)
            means.append(result["psd_mean"].values)
            variances.append(result["psd_std"].values ** 2)
        seconds = time.process_time() - start
        m, v = np.array(means), np.array(variances)
        ref = (m.mean(axis=0), np.sqrt(v.mean(axis=0)))
        half = (m[: scrambles // 2].mean(axis=0), np.sqrt(v[: scrambles // 2].mean(axis=0)))
        se_mean = m.std(axis=0, ddof=1) / np.sqrt(scrambles)
        se_sd = np.sqrt(v).std(axis=0, ddof=1) / np.sqrt(scrambles)
        se = (
            float(np.max(np.max(se_mean, axis=1) / np.max(ref[0], axis=1))),
            float(np.max(np.max(se_sd, axis=1) / np.max(ref[1], axis=1))),
        )
        return ref, (
            f"randomised QMC, {scrambles} scrambled Sobol' designs of {size} points "
            f"({scrambles * size} solves, {seconds:.0f} s CPU); the first {scrambles // 2} "
            f"against all: {agreement(half, ref)}; standard error from the scrambles' spread "
            f"(peak measure): mean {se[0]:.1e}, SD {se[1]:.1e}"
        )

    return Case(
        f"random field of k_p ({d} KL var., {points} frequencies)", lambda: problem, converged
    )


#: the cases of the cost benchmarks, by key
CASES: dict[str, Callable[[int], Case]] = {"iv": case_iv, "field": case_field}


@dataclass
class Run:
    """One method run: its model evaluations, times and errors."""

    evaluations: int
    cpu: float
    wall: float
    errors: dict[str, tuple[float, float]]  # measure: (mean, SD)

    def reaches(self, measure: str = "peak", target: float = TARGET) -> bool:
        mean, sd = self.errors[measure]
        return mean <= target and sd <= target

    def worst(self, measure: str = "peak") -> float:
        return max(self.errors[measure])


def run_method(case: Case, method, seed: int, evaluations: int | None = None) -> Run:
    """Run ``method`` on a fresh problem of ``case``; errors against the reference.

    ``evaluations`` (model solves per frequency) is read from the result where the
    method records it (``design_size``, ``pce_coef``'s ``n_nodes``) unless given."""
    ref = case.reference()
    problem = case.problem()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # accuracy warnings: the errors are measured here
        cpu, wall = time.process_time(), time.perf_counter()
        result = method.run(problem, rng=seed)
        cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    mean, std = result["psd_mean"].values, result["psd_std"].values
    if evaluations is None:
        evaluations = int(result.attrs.get("design_size", 0)) or int(
            result["pce_coef"].attrs["n_nodes"]
        )
    errors = {k: (f(mean, ref[0]), f(std, ref[1])) for k, f in MEASURES.items()}
    return Run(evaluations, cpu, wall, errors)


def load() -> str:
    """The load average (1, 5, 15 min), rounded."""
    return str(tuple(round(x, 2) for x in os.getloadavg()))
