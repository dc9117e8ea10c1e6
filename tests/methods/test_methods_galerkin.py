"""``galerkin-pce``: the intrusive method of section 4.3 against collocation,
the dense Kronecker system of eqs 4.16-4.18 and exact references."""

import itertools
import json

import chaospy
import numpy as np
import pytest
from methods_reference import (
    K_MEAN,
    KC_LAWS,
    LAWS,
    exact_k_moments,
    exact_kc_moments,
    gain_exact_moments,
    gain_problem,
    sdof_problem,
)
from uqrail_methods.collocation import Collocation
from uqrail_methods.galerkin import ConvergenceWarning, GalerkinPCE
from uqrail_sdof import SDOFOscillator

import uqrail


def close_coefficients(a, b, rel):
    """Coefficients equal to ``rel`` of the largest one."""
    scale = np.abs(b).max()
    np.testing.assert_allclose(a, b, rtol=0, atol=rel * scale)


@pytest.mark.parametrize(
    "laws",
    [
        KC_LAWS,
        {"m": chaospy.Uniform(0.9, 1.1), "k": chaospy.Beta(1.5, 1.5, lower=9.0e3, upper=1.1e4)},
    ],
    ids=["k-c", "m-k"],
)
@pytest.mark.parametrize("order", [1, 3, 6])
def test_tensor_galerkin_equals_gauss_collocation(laws, order):
    """PHYSICS.md: with a tensor basis and an affine system, the order-m Galerkin
    solution is Gauss collocation with m + 1 nodes per variable (round-off)."""
    problem = sdof_problem(laws, outputs=("displacement", "acceleration"))
    galerkin = GalerkinPCE(order=order).run(problem)
    collocation = Collocation(order=order).run(problem)
    close_coefficients(galerkin["pce_coef"].values, collocation["pce_coef"].values, 1e-13)
    for var in ("psd_mean", "psd_std"):
        np.testing.assert_allclose(galerkin[var].values, collocation[var].values, rtol=1e-11)
    np.testing.assert_array_equal(
        galerkin["pce_multi_index"].values, collocation["pce_multi_index"].values
    )


@pytest.mark.parametrize("order", [1, 4])
def test_quadrature_moments_are_the_gauss_rule_of_the_node_systems(order):
    """moments="quadrature": the Gauss rule of order + 1 points per variable on
    the true PSD, the same numbers as numpy's Gauss-Hermite × Gauss-Legendre
    rule on the closed form, the same as collocation's, and the coefficients
    untouched."""
    problem = sdof_problem(KC_LAWS)
    rule = GalerkinPCE(order=order, moments="quadrature").run(problem)
    mean, std = exact_kc_moments(order + 1)
    out = {"output": "displacement"}
    np.testing.assert_allclose(rule["psd_mean"].sel(out).values, mean, rtol=1e-11)
    np.testing.assert_allclose(rule["psd_std"].sel(out).values, std, rtol=1e-9)
    assert json.loads(rule.attrs["uq_method_settings"])["moments"] == "quadrature"
    collocation = Collocation(order=order, moments="quadrature").run(problem)
    np.testing.assert_allclose(rule["psd_std"].values, collocation["psd_std"].values, rtol=1e-11)
    surrogate = GalerkinPCE(order=order).run(problem)
    np.testing.assert_array_equal(rule["pce_coef"].values, surrogate["pce_coef"].values)
    np.testing.assert_allclose(rule["psd_mean"].values, surrogate["psd_mean"].values, rtol=1e-12)


def test_block_diagonalisation_equals_the_dense_kronecker_system_of_eq_4_16():
    """k and c semicircular (κ = 10 %): A = G0⊗(T⊗T) + G̃1⊗(U⊗T) + G̃2⊗(T⊗U),
    b = F⊗E, with G̃i = κi ∂G/∂αi and U the 0.5-off-diagonal matrix, solved
    densely with numpy."""
    order = 4
    kappa_k, kappa_c = 0.1 * K_MEAN, 2.0
    laws = {
        "k": chaospy.Beta(1.5, 1.5, lower=K_MEAN - kappa_k, upper=K_MEAN + kappa_k),
        "c": chaospy.Beta(1.5, 1.5, lower=20.0 - kappa_c, upper=20.0 + kappa_c),
    }
    problem = sdof_problem(laws, outputs=("displacement",))
    result = GalerkinPCE(order=order).run(problem)
    size = order + 1
    t_mat = np.eye(size)
    u_mat = 0.5 * (np.eye(size, k=1) + np.eye(size, k=-1))
    e_vec = np.zeros(size * size)
    e_vec[0] = 1.0
    w = 2 * np.pi * problem.frequency.values
    coef = result["pce_coef"].sel(output="displacement").values[..., 0]  # (nf, T)
    index = [tuple(r) for r in result["pce_multi_index"].values.tolist()]
    for f, omega in enumerate(w):
        g0 = K_MEAN - omega**2 + 1j * omega * 20.0
        a = (
            g0 * np.kron(t_mat, t_mat)
            + kappa_k * 1.0 * np.kron(u_mat, t_mat)
            + kappa_c * 1j * omega * np.kron(t_mat, u_mat)
        )
        x = np.linalg.solve(a, 1.0 * e_vec).reshape(size, size)  # F = √S = 1
        expected = np.array([x[i, j] for i, j in index])
        np.testing.assert_allclose(coef[f], expected, rtol=0, atol=1e-13 * np.abs(x).max())


@pytest.mark.parametrize("law", sorted(LAWS))
def test_order_8_matches_exact_moments(law):
    """Same tolerances and reasoning as the collocation test (they are the same
    numbers to round-off), for every distribution chaospy gives a recurrence."""
    result = GalerkinPCE(order=8).run(sdof_problem({"k": LAWS[law].distribution}))
    mean, std = exact_k_moments(law)
    d = result.sel(output="displacement")
    assert np.max(np.abs(d["psd_mean"].values / mean - 1)) < 2e-10
    assert np.max(np.abs(d["psd_std"].values / std - 1)) < 1e-6


def test_krylov_solver_equals_block_diagonalisation():
    problem = sdof_problem(KC_LAWS)
    direct = GalerkinPCE(order=4).run(problem)
    krylov = GalerkinPCE(order=4, solver="krylov", tol=1e-13).run(problem)
    assert float(krylov["krylov_residual"].max()) <= 1e-13
    close_coefficients(krylov["pce_coef"].values, direct["pce_coef"].values, 1e-11)
    assert "krylov_iterations" not in direct


def test_total_degree_converges_to_the_tensor_result_in_few_iterations():
    problem = sdof_problem(KC_LAWS)
    exact = exact_kc_moments()
    tensor = GalerkinPCE(order=8).run(problem).sel(output="displacement")
    std_tensor = tensor["psd_std"].values
    assert np.max(np.abs(std_tensor / exact[1] - 1)) < 1e-6
    gaps, iterations = [], []
    for order in (2, 4, 6, 8):
        total = GalerkinPCE(order=order, truncation="total", tol=1e-10).run(problem)
        assert float(total["krylov_residual"].max()) <= 1e-10
        iterations.append(int(total["krylov_iterations"].max()))
        d = total.sel(output="displacement")
        gaps.append(np.max(np.abs(d["psd_std"].values / std_tensor - 1)))
    assert all(b < a / 5 for a, b in itertools.pairwise(gaps))
    assert gaps[-1] < 1e-4
    # mean-based preconditioning: a few tens of iterations at most
    assert max(iterations) <= 40
    assert iterations == sorted(iterations)


@pytest.mark.parametrize(
    "settings",
    [
        {"order": 1},
        {"order": 1, "solver": "krylov"},
        {"order": 2, "truncation": "total"},
    ],
)
def test_polynomial_response_is_reproduced_exactly(settings):
    """GainModel: B affine in a, C and E affine in b, two load cases; the
    pseudo response is bilinear in (a, b), so these bases hold it exactly and
    the Galerkin coefficients are those of the exact expansion."""
    problem = gain_problem()
    result = GalerkinPCE(**settings).run(problem)
    mean, std = gain_exact_moments(problem)
    np.testing.assert_allclose(result["psd_mean"].values, mean, rtol=1e-12)
    np.testing.assert_allclose(result["psd_std"].values, std, rtol=1e-11)
    reference = Collocation(order=2, truncation="total").run(problem)
    got, expected = by_index(result), by_index(reference)
    scale = max(np.abs(c).max() for c in expected.values())
    for index, coef in got.items():
        np.testing.assert_allclose(coef, expected[index], rtol=0, atol=1e-12 * scale)
    for index in ((2, 0), (0, 2)):  # absent from the exact expansion
        assert np.abs(expected[index]).max() < 1e-12 * scale


def by_index(result):
    """``{multi-index: coefficients (output, frequency, load_case)}``."""
    rows = [tuple(r) for r in result["pce_multi_index"].values.tolist()]
    return {r: result["pce_coef"].values[:, :, t, :] for t, r in enumerate(rows)}


def test_parameter_outside_the_affine_set_is_refused():
    class NotAffineInK(SDOFOscillator):
        affine_parameters = frozenset({"m", "c"})

    problem = uqrail.Problem(
        model=NotAffineInK(),
        excitation=sdof_problem({"k": KC_LAWS["k"]}).excitation,
        frequency=uqrail.FrequencyGrid.logspace(1, 40, 5),
        parameters=uqrail.ParameterSpace((uqrail.UncertainParameter("k", KC_LAWS["k"]),)),
    )
    with pytest.raises(uqrail.ValidationError, match="affinely"):
        GalerkinPCE().run(problem)


def test_unconverged_krylov_solve_warns():
    problem = sdof_problem(KC_LAWS)
    with pytest.warns(ConvergenceWarning, match="GMRES stopped above"):
        result = GalerkinPCE(order=6, truncation="total", tol=1e-14, max_iterations=2).run(problem)
    assert int(result["krylov_iterations"].max()) <= 2


@pytest.mark.parametrize(
    "settings",
    [
        {"order": -1},
        {"truncation": "hyperbolic"},
        {"solver": "lu"},
        {"tol": 0.0},
        {"tol": True},
        {"moments": "nodal"},
        {"moments": "quadrature", "truncation": "total"},
        {"moments": "quadrature", "solver": "krylov"},
    ],
)
def test_bad_settings_are_refused(settings):
    with pytest.raises(uqrail.ValidationError):
        GalerkinPCE(**settings)
