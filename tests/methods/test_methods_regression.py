"""regression-pce: least-squares polynomial chaos on an experimental design.

The fitting function is checked on synthetic data against what is known
independently (a polynomial in the basis is recovered exactly, with its
sparsity pattern by the sparse fits; the closed-form leave-one-out residuals
equal refitting without each point; the corrected leave-one-out error is of
the order of the error on an independent validation set); the method against
the exact SDOF reference and against galerkin-pce; bad settings are refused
when the study is built.
"""

from __future__ import annotations

import warnings

import chaospy
import numpy as np
import pytest
from methods_reference import KC_LAWS, LAWS, exact_k_moments, sdof_problem
from uqrail_methods.galerkin import GalerkinPCE
from uqrail_methods.regression import (
    VAR_LOO_ERROR,
    VAR_SELECTED_TERMS,
    RegressionPCE,
)
from uqrail_methods.regression_fit import fit_design, loo_prefixes
from uqrail_methods.surrogate import surrogate_moments
from uqrail_sdof import SDOFOscillator

from uqrail import schema
from uqrail.cli import main
from uqrail.diagnostics import AccuracyWarning
from uqrail.errors import ValidationError
from uqrail.parameters import ParameterSpace, UncertainParameter
from uqrail.pce import OrthonormalBasis, hyperbolic_indices, multi_indices
from uqrail.pce.products import multi_index_positions
from uqrail.testing import check_uq_method


def _space() -> ParameterSpace:
    return ParameterSpace(
        (
            UncertainParameter("a", chaospy.Uniform(-1.0, 1.0)),
            UncertainParameter("b", chaospy.Normal(0.0, 1.0)),
            UncertainParameter("c", chaospy.Uniform(0.0, 2.0)),
        )
    )


def _design(space: ParameterSpace, n: int, seed: int) -> np.ndarray:
    return space.from_uniform(np.random.default_rng(seed).random((n, space.dimension)))


# -- the q-norm set --------------------------------------------------------------------
def test_hyperbolic_set_by_its_definition():
    total = multi_indices(4, 4, "total")
    for q in (1.0, 0.75, 0.5, 0.3):
        rows = hyperbolic_indices(4, 4, q)
        norm = np.sum(total.astype(float) ** q, axis=1) ** (1 / q)
        assert {tuple(r) for r in rows} == {tuple(r) for r in total[norm <= 4 + 1e-9]}
        kept = [t for t, r in enumerate(total.tolist()) if tuple(r) in {tuple(x) for x in rows}]
        np.testing.assert_array_equal(rows, total[kept])  # the same relative order
    np.testing.assert_array_equal(hyperbolic_indices(4, 4, 1.0), total)
    # q -> 0 keeps the single-variable terms only: 1 + 4·4
    assert hyperbolic_indices(4, 4, 0.05).shape[0] == 17
    for q in (0.0, 1.5, -1.0):
        with pytest.raises(ValidationError, match="q must be in"):
            hyperbolic_indices(4, 4, q)


def test_terms_are_found_by_their_multi_indices_on_thirty_variables():
    # 30 variables at degree 3: a lookup over every multi-index of the degree would hold
    # 4^30 entries; the rows are matched against a dictionary of the table's rows
    table = multi_indices(30, 3, "total")
    rows = hyperbolic_indices(30, 3, 0.5)[::-1]
    where = {tuple(r): i for i, r in enumerate(table.tolist())}
    expected = [where[tuple(r)] for r in rows.tolist()]
    np.testing.assert_array_equal(multi_index_positions(table, rows), expected)
    np.testing.assert_array_equal(multi_index_positions(table, table), np.arange(table.shape[0]))
    with pytest.raises(ValueError, match="not in the table"):
        multi_index_positions(table[1:], table[:2])


# -- the fitting function on synthetic data ------------------------------------------
def _sparse_polynomial(basis: OrthonormalBasis) -> tuple[np.ndarray, list[np.ndarray]]:
    """Two targets in the basis: a sparse mix of terms and a linear one."""
    true = np.zeros((basis.n_terms, 2))
    true[[0, 2, 7, 15], 0] = [1.0, 0.5, -0.3, 0.1]
    true[[0, 1], 1] = [2.0, 1.0]
    return true, [np.flatnonzero(true[:, i]) for i in range(2)]


@pytest.mark.parametrize("method", ["ols", "lars", "omp"])
def test_a_polynomial_in_the_basis_is_recovered_exactly(method):
    space = _space()
    basis = OrthonormalBasis.from_parameters(space, 3, "total")  # 20 terms
    x = _design(space, 40, 0)
    psi = basis.evaluate(x)
    true, pattern = _sparse_polynomial(basis)
    fit = fit_design(psi, psi @ true, method=method)
    np.testing.assert_allclose(fit.coef, true, rtol=0, atol=1e-12)
    assert np.all(fit.relative_loo() < 1e-20)
    if method != "ols":  # the sparsity pattern too
        for i in range(2):
            np.testing.assert_array_equal(np.flatnonzero(fit.coef[:, i]), pattern[i])


def test_lars_recovers_the_pattern_with_fewer_points_than_terms():
    space = _space()
    basis = OrthonormalBasis.from_parameters(space, 5, "total")  # 56 terms
    psi = basis.evaluate(_design(space, 30, 1))
    true, pattern = _sparse_polynomial(basis)
    fit = fit_design(psi, psi @ true, method="lars")
    np.testing.assert_allclose(fit.coef, true, rtol=0, atol=1e-10)
    for i in range(2):
        np.testing.assert_array_equal(np.flatnonzero(fit.coef[:, i]), pattern[i])


def test_a_group_shares_the_union_of_its_terms():
    space = _space()
    basis = OrthonormalBasis.from_parameters(space, 3, "total")
    psi = basis.evaluate(_design(space, 40, 2))
    true, pattern = _sparse_polynomial(basis)
    fit = fit_design(psi, psi @ true, groups=np.array([0, 0]), method="lars")
    np.testing.assert_array_equal(np.flatnonzero(fit.support[0]), np.union1d(*pattern))
    np.testing.assert_allclose(fit.coef, true, rtol=0, atol=1e-12)


def test_closed_form_leave_one_out_equals_refitting():
    """``r_n/(1 − h_n)`` on every prefix, times Chapelle's factor, against
    deleting each point and refitting."""
    space = _space()
    basis = OrthonormalBasis.from_parameters(space, 2, "total")
    x = _design(space, 25, 3)
    a = basis.evaluate(x)
    y = np.exp(x[0]) + x[1] * x[2]
    n, k = a.shape
    got = loo_prefixes(a, y)
    for size in range(1, k + 1):
        sub = a[:, :size]
        resid = []
        for i in range(n):
            keep = np.arange(n) != i
            c, *_ = np.linalg.lstsq(sub[keep], y[keep], rcond=None)
            resid.append(y[i] - sub[i] @ c)
        factor = n / (n - size) * (1 + np.trace(np.linalg.inv(sub.T @ sub / n)) / n)
        np.testing.assert_allclose(got[size - 1], factor * np.sum(np.square(resid)), rtol=1e-9)


def test_corrected_loo_is_of_the_order_of_the_validation_error():
    """On a smooth function that no degree represents exactly: per degree the
    corrected LOO error is of the order of (within a factor 10 of) the error on 20 000
    independent points, and where it falls by more than half from one degree
    to the next, so does the validation error."""
    space = _space()

    def f(x):
        return np.exp(0.8 * x[0]) * np.cos(0.7 * x[1]) + 0.3 * x[2] ** 2 * x[0]

    xv = _design(space, 20000, 99)
    yv = f(xv)
    for seed in (3, 4, 5):
        x = _design(space, 100, seed)
        loo, val = [], []
        for degree in (1, 2, 3, 4):
            basis = OrthonormalBasis.from_parameters(space, degree, "total")
            fit = fit_design(basis.evaluate(x), f(x)[:, None], method="ols")
            loo.append(fit.relative_loo()[0])
            val.append(np.mean((basis.evaluate(xv) @ fit.coef[:, 0] - yv) ** 2) / np.var(yv))
        loo, val = np.array(loo), np.array(val)
        assert np.all(np.abs(np.log10(loo / val)) < 1.0), (seed, loo, val)
        falls = loo[1:] < 0.5 * loo[:-1]
        assert np.all(val[1:][falls] < 0.5 * val[:-1][falls]), (seed, loo, val)


# -- the method ------------------------------------------------------------------------
def _peak(x: np.ndarray, ref: np.ndarray) -> float:
    return float(np.max(np.abs(x - ref).max(axis=-1) / np.abs(ref).max(axis=-1)))


@pytest.fixture(scope="module")
def sdof():
    problem = sdof_problem({"k": LAWS["semicircle"].distribution}, outputs=["displacement"])
    return problem, exact_k_moments("semicircle")


@pytest.mark.parametrize("fit", ["ols", "lars"])
def test_sdof_against_galerkin_to_the_regressions_own_error(sdof, fit):
    """k uncertain (semicircle, SD 2.5 %): regression-pce of degree 4 against
    galerkin-pce of order 4, within the error the corrected LOO implies
    (a relative error ε of the pseudo response moves the mean PSD by at most
    2√ε of its size), and both against the exact reference."""
    problem, reference = sdof
    result = RegressionPCE(fit=fit, max_degree=4, oversampling=3.0).run(problem, rng=5)
    galerkin = GalerkinPCE(order=4).run(problem)
    loo = float(result[VAR_LOO_ERROR].max())
    assert 0 < loo < 1e-3
    mean, gal_mean = result[schema.VAR_PSD_MEAN].values, galerkin[schema.VAR_PSD_MEAN].values
    assert _peak(mean, gal_mean) <= 2 * np.sqrt(loo)
    assert _peak(mean, reference[0]) <= 2 * np.sqrt(loo)
    std, gal_std = result[schema.VAR_PSD_STD].values, galerkin[schema.VAR_PSD_STD].values
    assert _peak(std, gal_std) <= 4 * np.sqrt(loo)
    assert result.attrs["design_size"] == 15
    assert result[schema.VAR_PCE_COEF].attrs["n_nodes"] == 15


def test_result_layout_and_the_loo_warning(sdof):
    problem, _ = sdof
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = RegressionPCE(max_degree=1, samples=8, loo_threshold=1e-6).run(problem, rng=1)
    loo = result[VAR_LOO_ERROR]
    assert loo.dims == (schema.DIM_OUTPUT, schema.DIM_FREQUENCY)
    assert loo.attrs["units"] == "1" and loo.attrs["long_name"]
    selected = result[VAR_SELECTED_TERMS]
    assert selected.dims == (schema.DIM_FREQUENCY, schema.DIM_TERM)
    assert np.all(selected.values[:, 0] == 1)  # the constant is always fitted
    messages = [str(w.message) for w in caught if issubclass(w.category, AccuracyWarning)]
    high = problem.frequency.values[loo.values.max(axis=0) > 1e-6]
    assert any("loo_threshold" in m and f"{high[0]:.4g}" in m for m in messages), messages


@pytest.mark.parametrize("fit", ["ols", "lars"])
def test_moments_on_the_used_terms_equal_those_of_the_stored_surrogate(fit):
    """The PSD's moments are taken on the terms some frequency uses (a q-norm set,
    a sparse selection); they equal the exact moments of the stored surrogate on
    its whole total-degree set (zeros elsewhere) by the tensor Gauss grid."""
    problem = sdof_problem(KC_LAWS, outputs=["displacement"])
    result = RegressionPCE(fit=fit, max_degree=4, q_norm=0.5, samples=40).run(problem, rng=2)
    used = result[VAR_SELECTED_TERMS].values.any(axis=0)
    assert 1 < used.sum() < used.size  # a strict subset of the stored terms
    basis = OrthonormalBasis.from_multi_indices(
        problem.parameters, result[schema.VAR_PCE_MULTI_INDEX].values
    )
    coef = result[schema.VAR_PCE_COEF].values
    mean, std = surrogate_moments(coef, basis, route="grid")
    np.testing.assert_allclose(result[schema.VAR_PSD_MEAN].values, mean, rtol=1e-12)
    np.testing.assert_allclose(result[schema.VAR_PSD_STD].values, std, rtol=1e-10)


class PlainSDOF(SDOFOscillator):
    """The SDOF oscillator declaring no parameter affine: solved by its ``system``."""

    name = "sdof-plain"
    affine_parameters = frozenset()


def test_a_non_affine_parameter_is_fitted_from_evaluations(sdof):
    """The SDOF model's k is declared affine; a problem where it is not (the
    model's own ``system`` path) gives the same result."""
    problem, _ = sdof
    other = type(problem)(
        PlainSDOF(), problem.excitation, problem.frequency, problem.parameters, problem.outputs
    )
    a = RegressionPCE(max_degree=2, fit="ols").run(problem, rng=3)
    b = RegressionPCE(max_degree=2, fit="ols").run(other, rng=3)
    np.testing.assert_allclose(b[schema.VAR_PSD_MEAN], a[schema.VAR_PSD_MEAN], rtol=1e-9)


@pytest.mark.parametrize(
    "settings", [{"fit": "ols", "max_degree": 4}, {"fit": "omp", "max_degree": 5, "q_norm": 0.75}]
)
def test_conformance(settings):
    check_uq_method(RegressionPCE, settings)


# -- refused when the study is built ----------------------------------------------
STUDY = """
[model]
name = "sdof"
[excitation]
name = "white-noise"
level = 1.0
[frequency]
min = 1.0
max = 40.0
points = 20
[[uncertain]]
parameter = "k"
distribution = "semicircle"
std = 500.0
[[uncertain]]
parameter = "c"
distribution = "semicircle"
std = 2.0
[method]
name = "regression-pce"
"""


@pytest.mark.parametrize(
    ("settings", "key", "fragment"),
    [
        ('fit = "ols"\nmax_degree = 3\nsamples = 10', "method.samples", "10 basis terms"),
        ('fit = "ols"\noversampling = 0.5', "method.oversampling", "basis terms"),
        ("q_norm = 0.0", "method.q_norm", "outside (0, 1]"),
        ("q_norm = 1.5", "method.q_norm", "outside (0, 1]"),
        ("samples = 1000000000000", "method.samples", "system solves"),
    ],
)
def test_bad_settings_refused_at_build(settings, key, fragment, tmp_path, capsys):
    study = tmp_path / "bad.toml"
    study.write_text(STUDY + settings + "\n")
    assert main(["run", str(study), "-o", str(tmp_path / "out.nc"), "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0, err
    assert err.startswith(f"uqrail: error: {key}:"), err
    assert fragment in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_a_sparse_fit_of_hours_warns_when_the_study_is_built():
    """28 variables at the default degree 3 (4 495 candidates, 8 990 points): each
    LARS path may run 4 494 steps; the build warns with the settings that cost less.
    Eight variables at the defaults, and least squares on 28, do not warn."""
    import types

    from uqrail.diagnostics import CostWarning
    from uqrail.problem import ProblemSizes

    def problem(variables, frequencies):
        return types.SimpleNamespace(sizes=ProblemSizes(frequencies, 10, 4, 2, 4, variables))

    with pytest.warns(CostWarning) as caught:
        RegressionPCE().check_size(problem(28, 30))
    message = str(caught[0].message)
    assert "4495 candidate terms" in message and "8990 design points" in message
    assert "up to 4494 steps" in message and "30 frequency bands" in message
    assert "q_norm < 1" in message and "fit = 'ols'" in message
    # the estimate grows as candidates × steps²: the same run on 6 bands is a fifth
    full, fifth = (RegressionPCE().sparse_fit_seconds(problem(28, n)) for n in (30, 6))
    assert full == pytest.approx(5 * fifth) and full > 3600
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        RegressionPCE().check_size(problem(8, 80))
        RegressionPCE(fit="ols", max_degree=2, samples=1000).check_size(problem(28, 30))
    assert RegressionPCE(fit="ols").sparse_fit_seconds(problem(28, 30)) == 0.0


def test_the_bootstraps_doubled_basis_is_counted_when_the_study_is_built():
    """30 variables, a hyperbolic set of 151 terms at degree 5 on 400 points: the fit
    fits in memory, but the bootstrap's PSD coefficients live on the doubled basis of
    degree 10 (8.5e8 terms), and the study is refused before any solve."""
    import types

    from uqrail.problem import ProblemSizes

    problem = types.SimpleNamespace(sizes=ProblemSizes(30, 10, 4, 2, 4, 30))
    settings = dict(fit="ols", max_degree=5, q_norm=0.3, samples=400)
    RegressionPCE(**settings).check_size(problem)
    with pytest.raises(ValidationError, match=r"samples = 400: .* would need about .* of memory"):
        RegressionPCE(**settings, bootstrap=10).check_size(problem)
