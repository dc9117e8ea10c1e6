"""regression-pce's wild bootstrap on the terms the fit uses against the whole stored
basis, in one process: CPU time of each, their ratio and the largest difference of the
replicates.

The method passes the partial basis of the used terms (``_used_part``); the whole
total-degree basis is what it passed before. 300 design points, 20 frequencies, 2
outputs, 61 terms in use, 20 replicates; 8 variables at degree 4 and 14 at degree 3.

Run::

    python benchmarks/bootstrap_terms.py
"""

from __future__ import annotations

import time

import chaospy
import numpy as np
from uqrail_methods.regression import _used_part
from uqrail_methods.regression_bootstrap import bootstrap_indices

from uqrail.parameters import ParameterSpace, UncertainParameter
from uqrail.pce import OrthonormalBasis

SHAPE = (20, 2, 1)  # frequencies, outputs, load cases
POINTS, USED, REPLICATES = 300, 60, 20


def timed(psi, columns, supports, basis) -> tuple[float, tuple[np.ndarray, ...]]:
    start = time.process_time()
    out = bootstrap_indices(
        psi, columns, supports, basis, SHAPE, REPLICATES, np.random.default_rng(1)
    )
    return time.process_time() - start, out


def main() -> None:
    for d, degree in ((8, 4), (14, 3)):
        laws = (UncertainParameter(f"x{i}", chaospy.Uniform(-1, 1)) for i in range(d))
        space = ParameterSpace(tuple(laws))
        basis = OrthonormalBasis.from_parameters(space, degree, "total")
        rng = np.random.default_rng(0)
        x = space.from_uniform(rng.random((POINTS, d)))
        columns = rng.standard_normal((POINTS, int(np.prod(SHAPE)) * 2))
        used = np.union1d([0], rng.choice(basis.n_terms, USED, replace=False))
        supports = [(used, np.arange(columns.shape[1]))]
        whole, a = timed(basis.evaluate(x), columns, supports, basis)
        part, part_supports = _used_part(basis, supports)
        partial, b = timed(part.evaluate(x), columns, part_supports, part)
        diff = max(float(np.max(np.abs(u - v))) for u, v in zip(a, b, strict=True))
        print(
            f"{d} variables, degree {degree}: {basis.n_terms} terms, {used.size} used: "
            f"whole basis {whole:.2f} s, used terms {partial:.2f} s CPU, "
            f"{whole / partial:.1f}x; largest difference {diff:.1e}"
        )


if __name__ == "__main__":
    main()
