"""Dependent inputs through monte-carlo, regression-pce and collocation: the PSD
of a model linear in correlated parameters against its closed form.

The model's pseudo response is ``ỹ = (a·x) φ`` (one DOF of unit stiffness
driven through the gain ``a·x``, white force of PSD ``S0``), so the PSD is
``S = S0 (a·x)²``. With ``x`` normal, mean ``μ`` and covariance
``Σ = diag(σ) R diag(σ)`` (``R`` the Gaussian copula's correlation, the
Pearson one for normal laws), ``a·x`` is normal with mean ``m = a·μ`` and
variance ``v = aᵀ Σ a``, so ``E S = S0 (m² + v)`` and
``Var S = S0² (4 m² v + 2 v²)``. With uniform laws and rank correlations
``ρ_s`` the Pearson correlation of the parameters equals ``ρ_s`` (the ranks of
a uniform are a linear function of it), so ``E S = S0 (m² + aᵀ Σ a)`` with
``Σ = diag(σ) ρ_s diag(σ)``.
"""

import functools

import chaospy
import numpy as np
import pytest
from uqrail_methods.collocation import Collocation
from uqrail_methods.galerkin import GalerkinPCE
from uqrail_methods.monte_carlo import MonteCarlo
from uqrail_methods.regression import RegressionPCE
from uqrail_sdof import WhiteNoiseForce

import uqrail
from uqrail.dependence import Correlation
from uqrail.errors import ValidationError
from uqrail.interfaces import FrequencySystem, InputSpec, ModelParameter, OutputSpec
from uqrail.interfaces.structural import StructuralModel

NAMES = ("x1", "x2", "x3")
A = np.array([1.0, -0.5, 0.5])
MU = np.array([1.0, 2.0, 1.5])
SIGMA = np.array([0.1, 0.15, 0.2])
R = np.array([[1.0, 0.7, -0.3], [0.7, 1.0, 0.2], [-0.3, 0.2, 1.0]])
S0 = 2.0  # N² / Hz


class LinearGain(StructuralModel):
    """``D = 1``, ``B = a·x``, ``C = 1``: the pseudo response ``(a·x) φ``."""

    name = "test-linear-gain"
    affine_parameters = frozenset(NAMES)

    def parameter_table(self):
        return tuple(ModelParameter(n, m, "1", f"gain {n}") for n, m in zip(NAMES, MU, strict=True))

    def output_table(self):
        return (OutputSpec("y", "displacement", "m", "response"),)

    def input_spec(self):
        return InputSpec(names=("force",), quantity="force", units="N")

    def _system(self, omega, values, outputs):
        gain = sum(a * np.asarray(values[n])[..., None] for a, n in zip(A, NAMES, strict=True))
        batch = np.broadcast_shapes(np.shape(gain), omega.shape)
        gain = np.broadcast_to(gain, batch)
        return FrequencySystem(
            stiffness=np.ones((*batch, 1, 1), dtype=complex),
            input_matrix=gain[..., None, None] * np.ones((1, 1)),
            output_matrix=np.ones((*batch, 1, 1)),
        )


class LinearGainAssembled(LinearGain):
    """The same model without the affine declaration: solved by ``system``."""

    name = "test-linear-gain-assembled"
    affine_parameters = frozenset()


def problem(model_cls=LinearGain, laws="normal", kind="gaussian", matrix=R):
    key = None if matrix is None else tuple(map(tuple, np.asarray(matrix)))
    return _problem(model_cls, laws, kind, key)


@functools.cache  # chaospy's moments of the laws cost most of building a problem
def _problem(model_cls, laws, kind, matrix):
    if laws == "normal":
        dists = [chaospy.Normal(m, s) for m, s in zip(MU, SIGMA, strict=True)]
    else:  # uniform of the same mean and SD
        half = np.sqrt(3.0) * SIGMA
        dists = [chaospy.Uniform(m - h, m + h) for m, h in zip(MU, half, strict=True)]
    space = uqrail.ParameterSpace(
        tuple(uqrail.UncertainParameter(n, d) for n, d in zip(NAMES, dists, strict=True)),
        None if matrix is None else Correlation(NAMES, matrix, kind),
    )
    return uqrail.Problem(
        model_cls(), WhiteNoiseForce(level=S0), uqrail.FrequencyGrid.logspace(1.0, 10.0, 3), space
    )


def closed_form(correlation=R):
    cov = np.outer(SIGMA, SIGMA) * correlation
    m, v = A @ MU, A @ cov @ A
    return S0 * (m * m + v), S0 * np.sqrt(4.0 * m * m * v + 2.0 * v * v)


def moments(result):
    d = result.sel(output="y")
    return d["psd_mean"].values, d["psd_std"].values


def test_the_correlation_changes_the_closed_form_by_far_more_than_the_tolerances():
    """Guards the tests below: ignoring the correlation would fail them."""
    mean, std = closed_form()
    mean0, std0 = closed_form(np.eye(3))
    assert abs(mean - mean0) / mean > 0.03  # MC: 4 SEM of the mean is ~0.013 relative
    assert abs(std - std0) / std > 0.5  # MC: 4 SEM of the SD is ~0.05 relative


@pytest.mark.parametrize("model_cls", [LinearGain, LinearGainAssembled])
def test_monte_carlo_within_four_standard_errors_of_the_closed_form(model_cls):
    result = MonteCarlo(samples=4000, chunk_size=4000).run(problem(model_cls), rng=11)
    mean, std = closed_form()
    d = result.sel(output="y")
    assert np.all(np.abs(d["psd_mean"].values - mean) < 4.0 * d["psd_mean_sem"].values)
    assert np.all(np.abs(d["psd_std"].values - std) < 4.0 * d["psd_std_sem"].values)


def test_monte_carlo_keeps_the_dependent_parameter_samples():
    """The kept parameter samples are the correlated values: their Pearson
    correlation within 4 standard errors of R in Fisher's z (SE 1/√(N−3))."""
    n = 4000
    result = MonteCarlo(samples=n, chunk_size=n, keep_samples=True).run(problem(), rng=5)
    x = result["parameter_samples"].transpose("parameter", "sample").values
    z = np.arctanh(np.corrcoef(x)[np.triu_indices(3, 1)])
    assert np.all(np.abs(z - np.arctanh(R[np.triu_indices(3, 1)])) < 4.0 / np.sqrt(n - 3))
    psd = result["psd_samples"].sel(output="y").values[:, 0]
    np.testing.assert_allclose(psd, S0 * (A @ x) ** 2, rtol=1e-12)


@pytest.mark.parametrize("model_cls", [LinearGain, LinearGainAssembled])
def test_regression_pce_is_exact_for_the_linear_model(model_cls):
    """Normal laws: the Nataf transform is linear in the germs, so the pseudo
    response is of degree 1 in them and OLS recovers it exactly."""
    method = RegressionPCE(max_degree=2, fit="ols", samples=40)
    mean, std = moments(method.run(problem(model_cls), rng=3))
    exact = closed_form()
    np.testing.assert_allclose(mean, exact[0], rtol=1e-9)
    np.testing.assert_allclose(std, exact[1], rtol=1e-9)


@pytest.mark.parametrize("model_cls", [LinearGain, LinearGainAssembled])
@pytest.mark.parametrize("moments_route", ["surrogate", "quadrature"])
def test_collocation_is_exact_for_the_linear_model(model_cls, moments_route):
    method = Collocation(order=1, quadrature_order=2, moments=moments_route)
    result = method.run(problem(model_cls), rng=0)
    exact = closed_form()
    mean, std = moments(result)
    np.testing.assert_allclose(mean, exact[0], rtol=1e-9)
    np.testing.assert_allclose(std, exact[1], rtol=1e-9)


def test_rank_correlations_of_uniform_parameters_give_the_closed_form_mean():
    """Uniform laws with Spearman correlations: collocation converges to the
    closed-form mean as its order rises (the transform is not polynomial in
    uniform germs), and Monte Carlo is within 4 of its standard errors."""
    rho_s = np.array([[1.0, 0.7, -0.4], [0.7, 1.0, 0.1], [-0.4, 0.1, 1.0]])
    exact, _ = closed_form(rho_s)
    independent, _ = closed_form(np.eye(3))
    spearman = problem(laws="uniform", kind="spearman", matrix=rho_s)
    errors = []
    for order in (2, 6):
        mean, _ = moments(Collocation(order=order, sparse=True).run(spearman))
        errors.append(np.max(np.abs(mean - exact)) / exact)
    assert errors[1] < 2e-4 < abs(independent - exact) / exact
    assert errors[1] < errors[0]
    d = MonteCarlo(samples=4000, chunk_size=4000).run(spearman, rng=2).sel(output="y")
    assert np.all(np.abs(d["psd_mean"].values - exact) < 4.0 * d["psd_mean_sem"].values)


def test_the_result_records_the_correlation():
    result = MonteCarlo(samples=50).run(problem(kind="spearman", matrix=R), rng=0)
    c = result["parameter_correlation"]
    assert c.dims == ("parameter_i", "parameter_j")
    assert list(c["parameter_i"].values) == list(NAMES)
    np.testing.assert_array_equal(c.values, R)
    assert c.attrs["units"] == "1" and c.attrs["kind"] == "spearman"
    assert "Spearman" in c.attrs["long_name"]
    independent = MonteCarlo(samples=50).run(problem(matrix=None), rng=0)
    assert "parameter_correlation" not in independent.coords


def test_galerkin_refuses_dependent_parameters_naming_the_methods_that_work():
    with pytest.raises(ValidationError) as info:
        GalerkinPCE(order=1).run(problem())
    message = str(info.value)
    assert "galerkin-pce" in message and "x1, x2, x3 are correlated" in message
    for name in ("monte-carlo", "regression-pce", "collocation"):
        assert name in message


def test_sobol_indices_are_those_of_the_germs_in_the_cholesky_order():
    """With normal laws ``a·x = m + b·ζ``, ``ζ`` the independent standard normal
    germs and ``b = Lᵀ diag(σ) a`` (``L`` the Cholesky factor in the parameters'
    order), so ``S/S0 = (m + b·ζ)²`` has ``Var = 4 m² v + 2 v²`` (``v = Σ b_j²``),
    first-order parts ``4 m² b_j² + 2 b_j⁴`` and total parts ``Var − 4 m² (v − b_j²)
    − 2 (v − b_j²)²``; the first parameter's index is its full one."""
    from uqrail_metrics.sobol import Sobol

    p = problem()
    result = Sobol().apply(Collocation(order=2).run(p), p)
    b = np.linalg.cholesky(R).T @ (SIGMA * A)
    m, v = A @ MU, np.sum(b**2)
    var = 4 * m * m * v + 2 * v * v
    first = (4 * m * m * b**2 + 2 * b**4) / var
    rest = v - b**2
    total = (var - 4 * m * m * rest - 2 * rest**2) / var
    got = result.sel(output="y")
    np.testing.assert_allclose(got["sobol_first"].values, first[:, None] * np.ones(3), rtol=1e-9)
    np.testing.assert_allclose(got["sobol_total"].values, total[:, None] * np.ones(3), rtol=1e-9)
    # x1 first: its full first-order index, Var E[S | x1] / Var S, with E[a·x | x1] linear
    c1 = (np.outer(SIGMA, SIGMA) * R)[:, 0] @ A / SIGMA[0]  # slope of E[a·x | x1] per SD
    assert first[0] == pytest.approx((4 * m * m * c1**2 + 2 * c1**4) / var, rel=1e-12)
    assert "Cholesky order x1, x2, x3" in got["sobol_first"].attrs["dependent_inputs"]


def test_pick_freeze_monte_carlo_gives_the_germs_indices_and_says_so():
    """Monte Carlo ``sobol = true`` on dependent parameters: the pick-freeze design is in
    the germs, evaluated at their Nataf transform, so its indices estimate the germs'
    closed form above (within 4 of the estimator's standard errors), and its attributes
    say what they are; its sample blocks run apart give the same result."""
    p = problem()
    method = MonteCarlo(samples=4000, sobol=True, sobol_replicates=0)
    got = method.run(p, rng=3).sel(output="y")
    b = np.linalg.cholesky(R).T @ (SIGMA * A)
    m, v = A @ MU, np.sum(b**2)
    var = 4 * m * m * v + 2 * v * v
    first = (4 * m * m * b**2 + 2 * b**4) / var
    rest = v - b**2
    total = (var - 4 * m * m * rest - 2 * rest**2) / var
    for name, exact in (("sobol_first", first), ("sobol_total", total)):
        estimate = got[name].values[:, 0]
        low, high = got[f"{name}_interval"].values[:, :, 0]
        sem = (high - low) / (2 * 1.959964)
        assert np.all(np.abs(estimate - exact) < 4 * sem), (name, estimate, exact)
        assert "Cholesky order x1, x2, x3" in got[name].attrs["dependent_inputs"]
    n_blocks = method.sample_blocks(p)
    parts = [method.run_blocks(p, b, rng=3) for b in ((0, 5), (5, n_blocks))]
    assert method.combine_blocks(p, parts, rng=3).sel(output="y").identical(got)
