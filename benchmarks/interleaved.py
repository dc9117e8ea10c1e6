"""Ratios of run times measured in interleaved runs, so that both methods see the
same state of the machine.

On a shared machine a slow stretch that falls on one method's block of runs
moves a ratio of two medians taken minutes apart; here each round runs every
method once, on freshly built problems, in an order that rotates from round to
round, and the ratio is the median of the rounds' ratios.
"""

from __future__ import annotations

import gc
import statistics
import time
from collections.abc import Callable, Sequence

import uqrail


def timed_run(method, problem: uqrail.Problem) -> float:
    """Wall time of ``method.run(problem, rng=2016)`` after a garbage collection, s."""
    gc.collect()
    start = time.perf_counter()
    method.run(problem, rng=2016)
    return time.perf_counter() - start


def interleaved_ratios(
    make_problem: Callable[[], uqrail.Problem],
    numerator,
    denominators: Sequence,
    rounds: int,
) -> list[float]:
    """Median over ``rounds`` of ``t(numerator) / t(denominator)``, one per denominator.

    Parameters
    ----------
    make_problem : callable
        A fresh problem (fresh model: the track is condensed again).
    numerator, denominators : UQMethod
        The methods timed; each is run once untimed first.
    rounds : int
        Rounds of one run of every method.

    Returns
    -------
    list of float
        One ratio per denominator, in order.
    """
    methods = [numerator, *denominators]
    for method in methods:
        method.run(make_problem(), rng=2016)
    ratios: list[list[float]] = [[] for _ in denominators]
    for k in range(rounds):
        times = [0.0] * len(methods)
        for j in range(len(methods)):
            i = (j + k) % len(methods)  # the order rotates: no method always runs first
            times[i] = timed_run(methods[i], make_problem())
        for d in range(len(denominators)):
            ratios[d].append(times[0] / times[d + 1])
    return [statistics.median(r) for r in ratios]
