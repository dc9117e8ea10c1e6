"""Model evaluations to 1 % in the mean and SD of the PSD: regression-pce against Monte Carlo
and Smolyak collocation, in one run.

Cases (:data:`cost_cases.CASES`), each against a converged reference computed
once and checked against a coarser one (:mod:`cost_cases`):

* ``iv``: the eight variables of ``examples/xiang2016/all.toml`` (240 km/h) on 80
  log-spaced frequencies over 0.5–80 Hz, reference 5^8 Gauss nodes;
* ``field``: the rail-pad stiffness as a lognormal random field (25 %, exponential
  correlation, 4 m) on 61 sleepers, 28 KL variables, contact forces on 30
  log-spaced frequencies over the same band, reference randomised QMC
  (8 scrambled Sobol' designs of 4 096 points).

For each case:

* **Monte Carlo** (``monte-carlo``) at a few sample counts, several seeds
  each. Its error falls as ``N^-1/2``; the samples to 1 % are
  ``N · (e / 1 %)²`` from the largest ``N``, with ``e`` the median over the
  seeds of the worse of the two errors (mean, SD). A single seed's error is
  itself random: the PSD near the carbody resonances is heavy-tailed in the
  damping and the masses, and the sample SD converges slowly there.
* **Smolyak collocation** (``collocation``, ``sparse = true``) at levels 1–4
  (1–3 on the field), with quadrature moments and with surrogate moments;
  deterministic: the nodes of the first level that reaches 1 %.
* **regression-pce** by least squares on a ladder of design sizes, several
  seeds (designs) each: total-degree and hyperbolic (``q_norm`` < 1) sets,
  Latin hypercube and scrambled Sobol' designs; the first size whose median
  error over the seeds reaches 1 %, and the number of seeds that reach it
  there. Hybrid LARS is on the field's ladder (degree 2, 300 points: about a
  minute of CPU per run, against seconds for least squares); on case iv the
  sparse fits are not (OMP on the 497 candidates of degree 6, q 0.75, 600
  points: not done after 2.5 CPU minutes).

Both error measures of :mod:`cost_cases` are printed; "reaches 1 %" and the
ratios are judged on the peak-normalised one (the project's measure), and the
evaluations to 1 % in the relative RMS over the band are given beside them.
Model evaluations are solves of the coupled system per frequency; times are
CPU seconds of this process (wall in brackets), indicative only on a shared
machine. The machine, its BLAS and the load average before, during and after
are written with the tables to ``benchmarks/regression_results.md``
(``regression_results-<case>.md`` for one case).

Figures of one run (``regression_results.md``, load 1.2–4.2 on 2 shared cores):
case iv, peak measure: Monte Carlo ≈16 400 samples to 1 %, Smolyak level 3 894
nodes (18×), regression-pce OLS degree 5, ``q_norm`` 0.8 on 800 Sobol' points
(2 of 3 designs at 1 %; 20.5×), total degree 4 on 1 500 (11×); RMS measure:
degree 3 on 500 points (34×). The field: Monte Carlo ≈6 500 samples; no
surrogate on the ladder reaches 1 % (regression-pce 5–8 % in the mean, Smolyak
about 20 %): the variance sits at the wheel–track resonance, which the pads
under the wheels shift together.

Run::

    python benchmarks/regression_cost.py [--case all|iv|field] [--frequencies N] [--seeds 3]

To add a case, add a :class:`cost_cases.Case` factory to :data:`cost_cases.CASES`
and its ladder to :data:`LADDERS`.
"""

from __future__ import annotations

import argparse
import statistics
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from cost_cases import CASES, TARGET, Case, Run, load, run_method  # benchmarks/
from run import LoadMonitor, machine
from uqrail_methods.collocation import Collocation
from uqrail_methods.monte_carlo import MonteCarlo
from uqrail_methods.regression import RegressionPCE

HERE = Path(__file__).resolve().parent


def _ols(degree: int, q: float = 1.0, design: str = "latin_hypercube"):
    return lambda n: RegressionPCE(fit="ols", max_degree=degree, q_norm=q, design=design, samples=n)


def _sparse(fit: str, degree: int, q: float = 1.0, design: str = "sobol"):
    return lambda n: RegressionPCE(fit=fit, max_degree=degree, q_norm=q, design=design, samples=n)


@dataclass
class Ladder:
    """Settings of one case: Monte Carlo sample counts, Smolyak levels, regression designs."""

    frequencies: int
    mc_samples: tuple[int, ...]
    #: (moments, levels) of Smolyak collocation
    smolyak: tuple[tuple[str, tuple[int, ...]], ...]
    #: (label, factory of a method for a design size, design sizes in increasing order)
    regression: tuple[tuple[str, Callable[[int], RegressionPCE], tuple[int, ...]], ...]


LADDERS: dict[str, Ladder] = {
    "iv": Ladder(
        frequencies=80,
        mc_samples=(2000, 16000),
        smolyak=(("quadrature", (1, 2, 3, 4)), ("surrogate", (1, 2, 3, 4))),
        regression=(
            ("OLS, degree 3 (165 terms), LHS", _ols(3), (330, 500)),
            ("OLS, degree 4 (495 terms), LHS", _ols(4), (750, 990, 1500)),
            ("OLS, degree 4 (495 terms), Sobol'", _ols(4, design="sobol"), (800, 990, 1500)),
            ("OLS, degree 5, q 0.8 (265 terms), Sobol'", _ols(5, 0.8, "sobol"), (600, 800)),
            ("OLS, degree 6, q 0.75 (497 terms), LHS", _ols(6, 0.75), (800, 990)),
            ("OLS, degree 6, q 0.75 (497 terms), Sobol'", _ols(6, 0.75, "sobol"), (600, 800, 990)),
            ("OLS, degree 6, q 0.8 (623 terms), Sobol'", _ols(6, 0.8, "sobol"), (800, 990)),
        ),
    ),
    "field": Ladder(
        frequencies=30,
        mc_samples=(1000, 4000),
        smolyak=(("quadrature", (1, 2, 3)), ("surrogate", (1, 2))),
        regression=(
            ("OLS, degree 1 (29 terms), LHS", _ols(1), (120, 500)),
            ("OLS, degree 3, q 0.5 (85 terms), Sobol'", _ols(3, 0.5, "sobol"), (250,)),
            ("LARS, degree 2 (435 candidates), Sobol'", _sparse("lars", 2), (300,)),
            ("OLS, degree 2 (435 terms), Sobol'", _ols(2, design="sobol"), (900, 1800)),
            ("OLS, degree 3, q 0.75 (463 terms), Sobol'", _ols(3, 0.75, "sobol"), (1400,)),
        ),
    ),
}


def worst(runs: list[Run], measure: str) -> float:
    """Median over seeds of the worse of the mean and SD errors."""
    return statistics.median(r.worst(measure) for r in runs)


def row(label: str, runs: list[Run]) -> str:
    p = [r.errors["peak"] for r in runs]
    q = [r.errors["rms"] for r in runs]
    cpu = statistics.median(r.cpu for r in runs)
    wall = statistics.median(r.wall for r in runs)
    return (
        f"| {label} | {runs[0].evaluations} | {len(runs)} | {cpu:.2f} s ({wall:.2f} s) "
        f"| {statistics.median(e[0] for e in p):.2e} | {statistics.median(e[1] for e in p):.2e} "
        f"| {statistics.median(e[0] for e in q):.2e} | {statistics.median(e[1] for e in q):.2e} "
        f"| {sum(r.reaches('peak') for r in runs)}/{len(runs)} |"
    )


def run_case(case: Case, ladder: Ladder, seeds: int, out: Callable[[str], None]) -> None:
    out(f"load average before: {load()}")
    case.reference()
    out(f"\n## {case.label}\n\nreference: {case.reference_note}\n")
    out(
        "| method | evaluations | seeds | CPU (wall), median | mean (peak) | SD (peak) "
        "| mean (rms) | SD (rms) | seeds at 1 % (peak) |"
    )
    out("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    need: dict[str, dict[str, tuple[float, float]]] = {"peak": {}, "rms": {}}  # evals, CPU

    mc_runs: dict[int, list[Run]] = {}
    for n in ladder.mc_samples:
        mc_runs[n] = [run_method(case, MonteCarlo(samples=n), s, n) for s in range(2 * seeds)]
        out(row(f"monte-carlo, {n} samples", mc_runs[n]))
    big = max(mc_runs)
    for measure in need:
        e = worst(mc_runs[big], measure)
        samples = big * (e / TARGET) ** 2
        seconds = statistics.median(r.cpu for r in mc_runs[big]) / big * samples
        need[measure]["monte-carlo"] = (samples, seconds)

    for moments, levels in ladder.smolyak:
        label = f"collocation, Smolyak, {moments} moments"
        for level in levels:
            method = Collocation(order=level, sparse=True, moments=moments)
            run = run_method(case, method, 0)
            out(row(f"{label}, level {level}", [run]))
            for measure in need:
                if label not in need[measure] and run.reaches(measure):
                    need[measure][label] = (run.evaluations, run.cpu)

    for label, make, sizes in ladder.regression:
        key = f"regression-pce {label}"
        for n in sizes:
            runs = [run_method(case, make(n), s) for s in range(seeds)]
            out(row(key, runs))
            for measure in need:
                if key not in need[measure] and worst(runs, measure) <= TARGET:
                    need[measure][key] = (
                        runs[0].evaluations,
                        statistics.median(r.cpu for r in runs),
                    )

    for measure, found in need.items():
        out(f"\n### Evaluations to 1 % in mean and SD ({measure} measure)\n")
        mc = found["monte-carlo"][0]
        out("| method | evaluations | CPU | Monte Carlo's evaluations / these |")
        out("|---|---:|---:|---:|")
        for label, (evals, cpu) in found.items():
            extra = " (extrapolated)" if label == "monte-carlo" else ""
            out(f"| {label} | {evals:,.0f}{extra} | {cpu:.2f} s | {mc / evals:.1f}× |")
        missing = [f"regression-pce {x[0]}" for x in ladder.regression]
        missing = [m for m in missing if m not in found]
        if missing:
            out(f"\nnot at 1 % on the ladder: {', '.join(missing)}")
    out(f"\nload average after: {load()}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", choices=["all", *sorted(CASES)], default="all")
    parser.add_argument("--frequencies", type=int, help="log-spaced, the band (per case)")
    parser.add_argument("--seeds", type=int, default=3, help="designs per size (MC: twice)")
    args = parser.parse_args()
    keys = sorted(LADDERS) if args.case == "all" else [args.case]
    name = "regression_results.md" if args.case == "all" else f"regression_results-{args.case}.md"
    lines = [
        "# Model evaluations to 1 % in the mean and SD of the PSD",
        "",
        "Written by `python benchmarks/regression_cost.py"
        + ("" if args.case == "all" else f" --case {args.case}")
        + f"` (seeds {args.seeds}); see its docstring for what each row is.",
        "",
        *(f"- {line}" for line in machine()),
    ]
    for line in lines:
        print(line)

    def out(text: str) -> None:
        print(text, flush=True)
        lines.append(text)

    monitor = LoadMonitor()
    for key in keys:
        ladder = LADDERS[key]
        case = CASES[key](args.frequencies or ladder.frequencies)
        run_case(case, ladder, args.seeds, out)
    during = sorted(monitor.stop())
    out(
        f"\n1-minute load average while it ran (2 logical cores, shared): min {during[0]:.2f}, "
        f"median {statistics.median(during):.2f}, max {during[-1]:.2f} "
        f"({len(during)} samples, every 10 s)"
    )
    (HERE / name).write_text("\n".join(lines) + "\n")
    print(f"\nwritten: benchmarks/{name}")


if __name__ == "__main__":
    main()
