"""Run time against the number of frequencies: a per-run part and a per-frequency part.

A method's run on ``nf`` frequencies costs about ``a + b·nf``: ``a`` is paid
once per run whatever the grid (building the models, set-ups, the labelled
result, Python's and numpy's per-call overheads), ``b`` per frequency (the
track's condensation, the factorisations, the node or sample solves). The
ratio of two methods' ``b`` is what their ratio tends to on long grids; the
``a`` of each is what pulls the ratio on a short grid away from it.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Sequence

import numpy as np
import scipy.stats
from interleaved import timed_run  # benchmarks/, the script's folder

import uqrail


def per_run_and_per_frequency(
    make_problem: Callable[[uqrail.FrequencyGrid], uqrail.Problem],
    methods: Sequence,
    sizes: Sequence[int],
    repeat: int,
    f_min: float = 0.5,
    f_max: float = 80.0,
) -> list[tuple[float, float, float]]:
    """Least-squares ``t = a + b·nf`` of each method's median run time.

    Parameters
    ----------
    make_problem : callable
        A fresh problem on the given frequency grid.
    methods : sequence of UQMethod
        Each is run once untimed per grid first.
    sizes : sequence of int
        Numbers of log-spaced frequencies over ``[f_min, f_max]`` Hz.
    repeat : int
        Timed runs per method and grid (the median is fitted); the grids
        alternate within each round of runs.

    Returns
    -------
    list of (float, float, float)
        ``(a, b, r²)`` per method: s, s per frequency, and the fit's
        coefficient of determination.
    """
    grids = [uqrail.FrequencyGrid.logspace(f_min, f_max, n) for n in sizes]
    times = {(m, g): [] for m in range(len(methods)) for g in range(len(grids))}
    for method in methods:
        for grid in grids:
            method.run(make_problem(grid), rng=2016)
    for _ in range(repeat):
        for m, method in enumerate(methods):
            for g, grid in enumerate(grids):
                times[m, g].append(timed_run(method, make_problem(grid)))
    out = []
    for m in range(len(methods)):
        medians = [statistics.median(times[m, g]) for g in range(len(grids))]
        fit = scipy.stats.linregress(np.asarray(sizes, dtype=float), medians)
        out.append((float(fit.intercept), float(fit.slope), float(fit.rvalue**2)))
    return out
