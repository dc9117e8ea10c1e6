"""Karhunen-Loeve discretisation of a random field: the Nystrom eigenpairs of the
exponential kernel against their closed form on an interval (Ghanem & Spanos 1991,
sec. 2.3), the field's covariance and sample covariance against the kernel, the
truncation by captured variance and the translation to another marginal."""

import chaospy
import numpy as np
import pytest
from scipy.optimize import brentq
from threadpoolctl import threadpool_limits

from uqrail.errors import ValidationError
from uqrail.random_field import correlation, karhunen_loeve


@pytest.fixture(autouse=True)
def _one_blas_thread():
    """Dense eigenproblems of a few hundred points: threads only add overhead."""
    with threadpool_limits(limits=1, user_api="blas"):
        yield


def _exponential_eigenpairs(a, length, count):
    """Eigenpairs of exp(-|x - y| / length) on [-a, a], largest first."""
    c = 1.0 / length
    pairs = []
    for k in range(count):
        # cosine modes: c - w tan(w a) = 0, w in (k pi, (k + 1/2) pi) / a
        w = brentq(
            lambda w: c - w * np.tan(w * a), k * np.pi / a + 1e-12, (k + 0.5) * np.pi / a - 1e-12
        )
        norm = np.sqrt(a + np.sin(2 * w * a) / (2 * w))
        pairs.append((2 * c / (w * w + c * c), lambda x, w=w, n=norm: np.cos(w * x) / n))
        # sine modes: w + c tan(w a) = 0, w in ((k + 1/2) pi, (k + 1) pi) / a
        w = brentq(
            lambda w: w + c * np.tan(w * a),
            (k + 0.5) * np.pi / a + 1e-12,
            (k + 1) * np.pi / a - 1e-12,
        )
        norm = np.sqrt(a - np.sin(2 * w * a) / (2 * w))
        pairs.append((2 * c / (w * w + c * c), lambda x, w=w, n=norm: np.sin(w * x) / n))
    pairs.sort(key=lambda p: -p[0])
    return pairs[:count]


def test_the_exponential_kernel_on_an_interval_matches_its_closed_form_eigenpairs():
    a, length = 5.0, 2.0
    exact = _exponential_eigenpairs(a, length, 6)
    errors = []
    for n in (101, 401):
        x = np.linspace(-a, a, n)
        h = x[1] - x[0]
        weights = np.full(n, h)
        weights[[0, -1]] = h / 2  # trapezoidal rule
        kl = karhunen_loeve(x, "exponential", length, weights=weights, max_terms=6)
        lam_err = max(abs(kl.eigenvalues[j] - exact[j][0]) / exact[j][0] for j in range(6))
        phi_err = max(
            min(np.max(np.abs(s * kl.modes[:, j] - exact[j][1](x))) for s in (1, -1))
            for j in range(6)
        )
        errors.append((lam_err, phi_err))
    assert errors[-1][0] < 3e-4 and errors[-1][1] < 1e-3, errors
    # second order in the grid step: four times finer, about sixteen times closer
    assert errors[1][0] < errors[0][0] / 8 and errors[1][1] < errors[0][1] / 8


def test_the_full_expansion_is_the_kernel_and_samples_have_its_covariance():
    x = np.arange(40) * 0.545
    for kind in ("exponential", "squared-exponential"):
        full = karhunen_loeve(x, kind, 3.0, captured_variance=1.0)
        kernel = correlation(kind, x[:, None] - x[None, :], 3.0)
        assert np.max(np.abs(full.covariance() - kernel)) < 1e-10
        assert full.captured == pytest.approx(1.0)
        rng = np.random.default_rng(3)
        n = 20000
        g = full.gaussian(rng.standard_normal((n, full.terms)))
        sample = np.cov(g, rowvar=False)
        # the SE of a sample covariance of unit-variance normals is sqrt((1 + rho^2) / n)
        se = np.sqrt((1 + kernel**2) / n)
        assert np.max(np.abs(sample - kernel) / se) < 5.0


def test_truncation_keeps_the_fewest_terms_holding_the_captured_variance():
    x = np.arange(60) * 0.545
    for target in (0.8, 0.95, 0.99):
        kl = karhunen_loeve(x, "exponential", 2.0, captured_variance=target)
        full = karhunen_loeve(x, "exponential", 2.0, captured_variance=1.0)
        share = np.cumsum(full.eigenvalues) / np.sum(full.eigenvalues)
        assert kl.captured >= target > share[kl.terms - 2]
        assert kl.captured == pytest.approx(share[kl.terms - 1])
        # the truncated sum's variance, summed over the grid, is the captured share
        assert np.mean(kl.variance) == pytest.approx(kl.captured)
    # a smoother or longer-correlated field needs fewer terms
    assert (
        karhunen_loeve(x, "squared-exponential", 2.0).terms
        < karhunen_loeve(x, "exponential", 2.0).terms
        < karhunen_loeve(x, "exponential", 0.5).terms
    )


def test_a_lognormal_translation_has_the_stated_marginal():
    x = np.arange(20) * 0.545
    kl = karhunen_loeve(x, "exponential", 4.0, captured_variance=1.0)
    law = chaospy.LogNormal(mu=-0.5 * np.log1p(0.04), sigma=np.sqrt(np.log1p(0.04)))
    rng = np.random.default_rng(5)
    g = kl.translate(rng.standard_normal((40000, kl.terms)), law.inv)
    assert np.all(g > 0)
    assert np.max(np.abs(g.mean(axis=0) - 1.0)) < 5 * 0.2 / np.sqrt(40000)
    assert np.max(np.abs(g.std(axis=0) - 0.2)) < 0.01
    # the same germs through the exponential: exp(mu + sigma G)
    xi = rng.standard_normal((3, kl.terms))
    direct = np.exp(-0.5 * np.log1p(0.04) + np.sqrt(np.log1p(0.04)) * kl.gaussian(xi))
    assert np.allclose(kl.translate(xi, law.inv), direct, rtol=1e-9)


@pytest.mark.parametrize("kind", ["exponential", "squared-exponential"])
def test_a_truncated_field_has_unit_variance_at_every_point(kind):
    """The truncated sum holds less than the unit variance at each point (``variance``, the
    sum of ``λ_j φ_j²``); the field it gives is scaled back to unit variance there: the
    variance of its linear map of the germs (the sum of squares of ``gaussian(I)``, one
    column per point) is 1, and so is the sample variance of many draws."""
    x = np.arange(61) * 0.6
    kl = karhunen_loeve(x, kind, 2.0, captured_variance=0.8)
    assert kl.terms < x.size and np.all(kl.variance < 1.0 - 1e-3)
    assert kl.variance.min() < 0.8 < kl.variance.max()  # less captured near the ends
    columns = kl.gaussian(np.eye(kl.terms))  # (m, n): G = xi @ columns
    np.testing.assert_allclose(np.sum(columns**2, axis=0), 1.0, rtol=1e-12)
    np.testing.assert_allclose(np.diag(kl.covariance()), 1.0, rtol=1e-12)
    n = 40000
    g = kl.gaussian(np.random.default_rng(8).standard_normal((n, kl.terms)))
    # the SE of the sample variance of a unit normal is sqrt(2 / (n - 1))
    assert np.max(np.abs(g.var(axis=0, ddof=1) - 1.0)) < 5 * np.sqrt(2 / (n - 1))
    assert np.max(np.abs(g.mean(axis=0))) < 5 / np.sqrt(n)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"length": 0.0}, "length"),
        ({"length": -1.0}, "length"),
        ({"kind": "gaussian"}, "correlation must be one of"),
        ({"captured_variance": 0.0}, "captured_variance"),
        ({"captured_variance": 1.5}, "captured_variance"),
    ],
)
def test_bad_settings_are_refused(kwargs, match):
    args = {"kind": "exponential", "length": 1.0, **kwargs}
    with pytest.raises(ValidationError, match=match):
        karhunen_loeve(np.arange(5.0), args.pop("kind"), args.pop("length"), **args)
