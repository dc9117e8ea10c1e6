"""The scaled condition numbers of ``uqrail_methods.conditioning`` against dense
references: numpy's 1-norm condition number, direct inverses of the shifted
systems, and a brute-force search over every frequency."""

import numpy as np
import pytest
from uqrail_methods.affine import AffineSolver
from uqrail_methods.conditioning import (
    DENSE_STRIDE,
    coarse_rank_one_condition_bounds,
    rank_one_condition_bounds,
    scaled_condition,
    worst_scaled_condition,
)

from uqrail.interfaces import FrequencySystem


def _random_systems(rng, nf=40, n=6):
    d0 = rng.normal(size=(nf, n, n)) + 1j * rng.normal(size=(nf, n, n))
    d0 += 4.0 * np.eye(n)  # comfortably invertible
    return d0


def _jacobi_scaled(d):
    s = 1.0 / np.sqrt(np.abs(np.diagonal(d, axis1=-2, axis2=-1)))
    return s[..., :, None] * d * s[..., None, :]


def test_scaled_condition_is_within_a_factor_two_of_numpy_cond():
    d = _random_systems(np.random.default_rng(1))
    ours = scaled_condition(d)
    exact = np.linalg.cond(_jacobi_scaled(d), p=1)
    assert np.all(ours >= exact * (1 - 1e-12))
    assert np.all(ours <= 2 * exact * (1 + 1e-12))


def test_singular_matrix_has_infinite_condition():
    d = np.zeros((2, 3, 3), dtype=complex)
    assert np.all(np.isinf(scaled_condition(d)))


@pytest.mark.parametrize("seed", range(5))
def test_rank_one_bounds_are_never_below_the_exact_value(seed):
    rng = np.random.default_rng(seed)
    nf, n, k = 40, 6, 3
    d0 = _random_systems(rng, nf, n)
    inverse = np.linalg.inv(d0)
    u = rng.normal(size=(nf, n, k)) + 1j * rng.normal(size=(nf, n, k))
    v = rng.normal(size=(nf, k, n)) + 1j * rng.normal(size=(nf, k, n))
    # shifts from small to ones that bring some systems close to singular
    shifts = rng.choice([-1.0, 1.0], size=(k, 2)) * 10.0 ** rng.uniform(-2, 1, size=(k, 2))
    derivatives = u.transpose(2, 0, 1)[..., :, None] * v.transpose(1, 0, 2)[..., None, :]
    diagonals = np.diagonal(derivatives, axis1=-2, axis2=-1).transpose(1, 0, 2)  # (nf, k, n)
    bounds, nominal = rank_one_condition_bounds(d0, inverse, u, v, diagonals, shifts)
    np.testing.assert_allclose(nominal, scaled_condition(d0), rtol=1e-10)
    for t in range(k):
        for e in range(2):
            exact = scaled_condition(d0 + shifts[t, e] * derivatives[t])  # direct inverses
            assert np.all(bounds[:, t, e] >= exact * (1 - 1e-9))
            # and tight enough to screen (only how often the exact check runs
            # depends on it): random complex factors and large shifts lose a
            # factor ~10-20 to the factorised outer products and the moduli
            assert np.median(bounds[:, t, e] / exact) < 30
    # the first stage of the screening bounds the second from above
    coarse, coarse_nominal = coarse_rank_one_condition_bounds(d0, inverse, u, v, diagonals, shifts)
    np.testing.assert_allclose(coarse_nominal, nominal, rtol=1e-12)
    assert np.all(coarse >= bounds)  # in floating point too (twice the margin)
    # and loses little more (norms of vectors for the maxima over the DOFs)
    assert np.median(coarse / bounds) < 5


def _solver_singular_at(frequency, nf=12, n=4, end=-0.5, seed=3):
    """An affine system, well conditioned at the nominal point, whose rank-one
    derivative makes ``D0 + end · ∂D`` singular to round-off at ``frequency``."""
    rng = np.random.default_rng(seed)
    d0 = _random_systems(rng, nf, n)
    u = rng.normal(size=(nf, n)) + 1j * rng.normal(size=(nf, n))
    v = rng.normal(size=(nf, n)) + 1j * rng.normal(size=(nf, n))
    z = np.einsum("fn,fnm,fm->f", v, np.linalg.inv(d0), u)
    v[frequency] *= -1.0 / (end * z[frequency]) * (1 - 1e-13)  # 1 + end vᵀ D0⁻¹ u ≈ 0
    derivative = u[:, :, None] * v[:, None, :]
    b = np.ones((nf, n, 1))
    c = np.ones((nf, 1, n))
    base = FrequencySystem(d0, b, c)
    deriv = FrequencySystem(derivative, np.zeros_like(b), np.zeros_like(c))
    solver = AffineSolver(base, [deriv], np.ones((nf, 1, 1)), np.array([1.0]))
    assert solver.low_rank and solver.rank == 1
    return solver, d0, derivative


@pytest.mark.parametrize("frequency", [5, 8])  # off and on the dense stride
def test_a_near_singular_end_is_found_at_its_frequency(frequency):
    assert 5 % DENSE_STRIDE != 0
    solver, _, _ = _solver_singular_at(frequency)
    worst, where = worst_scaled_condition(solver, np.array([[-0.5, 0.4]]), 1e10)
    assert where == frequency
    assert worst > 1e10


def test_worst_equals_a_brute_force_search_where_everything_is_checked_exactly():
    solver, d0, derivative = _solver_singular_at(5)
    ends = np.array([[-0.3, 0.4]])
    # with the limit at the nominal maximum, every end value above it must be
    # found (exactly), so the worst is the brute-force one
    limit = scaled_condition(d0).max()
    worst, where = worst_scaled_condition(solver, ends, limit)
    ends_exact = np.array([scaled_condition(d0 + s * derivative) for s in ends[0]])
    assert ends_exact.max() > limit  # the case is not trivial
    assert worst == pytest.approx(ends_exact.max(), rel=1e-8)
    assert where == np.unravel_index(np.argmax(ends_exact), ends_exact.shape)[1]


def test_well_conditioned_system_reports_nothing():
    solver, _, _ = _solver_singular_at(5)
    worst, where = worst_scaled_condition(solver, np.array([[-0.05, 0.05]]), 1e10)
    assert where is None
    assert worst < 1e10


def test_bounds_hold_near_singular_ends_with_real_factors():
    """Real u, v and a complex δ = 1 + s vᵀD0⁻¹u near its smallest modulus, at every
    angle: the factor s/δ must enter by its modulus |Re| + |Im|, not by |s/δ|."""
    rng = np.random.default_rng(11)
    n, trials = 4, 300
    worst = worst_coarse = 0.0
    for _ in range(trials):
        d0 = (
            rng.normal(size=(n, n))
            + 4 * np.eye(n)
            + 1j * rng.uniform(0.01, 1) * rng.normal(size=(n, n))
        )
        u = np.zeros(n)
        v = np.zeros(n)
        u[:2], v[2:] = rng.normal(size=2), rng.normal(size=2)  # no diagonal: no rescaling
        z = v @ np.linalg.solve(d0, u)
        nearest = -np.real(np.conj(z)) / abs(z) ** 2  # the real s of the smallest |δ|
        s = nearest + rng.uniform(-2, 2) * abs(1 + nearest * z) / abs(z)
        terms = (
            d0[None],
            np.linalg.inv(d0)[None],
            u[None, :, None],
            v[None, None, :],
            np.zeros((1, 1, n)),
            np.array([[s]]),
        )
        bounds, _ = rank_one_condition_bounds(*terms)
        coarse, _ = coarse_rank_one_condition_bounds(*terms)
        exact = scaled_condition((d0 + s * np.outer(u, v))[None])[0]
        worst = max(worst, exact / bounds[0, 0, 0])
        worst_coarse = max(worst_coarse, exact / coarse[0, 0, 0])
    assert worst <= 1.0 and worst_coarse <= 1.0
    assert worst > 0.5  # the bound is tight here, so the test can fail


def test_a_singular_matrix_is_reported_at_its_own_frequency():
    d = _random_systems(np.random.default_rng(4), nf=10, n=3)
    d[7] = 0.0
    values = scaled_condition(d)
    assert np.isinf(values[7]) and np.isfinite(np.delete(values, 7)).all()
