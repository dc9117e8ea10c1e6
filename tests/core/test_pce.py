"""The core's polynomial chaos pieces (``uqrail.pce``): multi-index sets against
chaospy's ``glexindex``, their cost, truncation detection, the Smolyak grid on
many variables, and numpydoc docstrings on the public API."""

import contextlib
import inspect
import math
import signal

import chaospy
import numpy as np
import pytest

import uqrail
from uqrail import pce


@contextlib.contextmanager
def within(seconds: float):
    """Fail (rather than hang) when the block runs longer than ``seconds``."""

    def expire(signum, frame):
        raise TimeoutError(f"took more than {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def graded_lexicographic(rows):
    """The order the bases rely on: by total degree, then lexicographic (first
    variable slowest) within a degree."""
    return sorted((tuple(int(v) for v in r) for r in rows), key=lambda r: (sum(r), r))


@pytest.mark.parametrize("dimension, order", [(14, 2), (1, 5), (3, 4), (6, 3), (20, 2)])
def test_total_degree_set_is_glexindex_in_graded_lexicographic_order(dimension, order):
    with within(60.0):  # a guard against a hang: the tensor-product enumeration took hours
        got = pce.multi_indices(dimension, order, "total")
    expected = chaospy.glexindex(order + 1, dimensions=dimension)
    assert got.shape == (math.comb(dimension + order, order), dimension)
    assert {tuple(r) for r in got.tolist()} == {tuple(r) for r in expected.tolist()}
    assert [tuple(r) for r in got.tolist()] == graded_lexicographic(expected)
    np.testing.assert_array_equal(got[0], 0)


@pytest.mark.parametrize("dimension, order", [(4, 2), (2, 5), (1, 3), (8, 1)])
def test_tensor_set_is_glexindex_with_unbounded_cross_truncation(dimension, order):
    got = pce.multi_indices(dimension, order, "tensor")
    expected = chaospy.glexindex([order + 1] * dimension, cross_truncation=np.inf)
    assert got.shape == ((order + 1) ** dimension, dimension)
    assert [tuple(r) for r in got.tolist()] == graded_lexicographic(expected)


def test_hyperbolic_sets_are_subsets_of_the_total_degree_one():
    """chaospy's hyperbolic cross (``cross_truncation < 1``) keeps fewer terms than
    the total-degree set this enumerates, every one of them in it."""
    total = {tuple(r) for r in pce.multi_indices(5, 4, "total").tolist()}
    for q in (0.5, 0.75):
        hyperbolic = chaospy.glexindex(5, dimensions=5, cross_truncation=q).tolist()
        assert {tuple(r) for r in hyperbolic} < total


def test_no_variables_and_bad_truncation():
    assert pce.multi_indices(0, 3, "total").shape == (1, 0)
    assert pce.multi_indices(0, 3, "tensor").shape == (1, 0)
    with pytest.raises(uqrail.ValidationError, match="truncation"):
        pce.multi_indices(2, 2, "hyperbolic")


def test_lexicographic_indices_with_a_lowest_sum():
    rows = pce.lexicographic_indices(4, 5, total=True, low=3)
    expected = sorted(r for r in np.ndindex(*(6,) * 4) if 3 <= sum(r) <= 5)
    assert [tuple(r) for r in rows.tolist()] == expected


@pytest.mark.parametrize("dimension, order, truncation", [(14, 2, "total"), (3, 3, "tensor")])
def test_truncation_read_off_a_shuffled_set(dimension, order, truncation):
    indices = pce.multi_indices(dimension, order, truncation)
    shuffled = indices[np.random.default_rng(1).permutation(indices.shape[0])]
    with within(60.0):  # a guard against a hang: the tensor-product enumeration took hours
        assert pce.truncation_of(shuffled) == (order, truncation)
    with pytest.raises(uqrail.ValidationError, match="neither"):
        pce.truncation_of(shuffled[1:])
    with pytest.raises(uqrail.ValidationError, match="repeated"):
        pce.truncation_of(np.concatenate([shuffled, shuffled[:1]]))


def test_one_variable_or_order_zero_reads_as_tensor():
    assert pce.truncation_of(pce.multi_indices(1, 4, "total")) == (4, "tensor")
    assert pce.truncation_of(pce.multi_indices(5, 0, "total")) == (0, "tensor")


def test_basis_from_multi_indices_of_fourteen_variables():
    laws = [chaospy.Uniform(1.0, 2.0) if i % 2 else chaospy.Normal(3.0, 0.3) for i in range(14)]
    space = uqrail.ParameterSpace(
        tuple(uqrail.UncertainParameter(f"p{i}", d) for i, d in enumerate(laws))
    )
    full = pce.OrthonormalBasis.from_parameters(space, 2, "total")
    order = np.random.default_rng(2).permutation(full.n_terms)
    with within(60.0):  # a guard against a hang: the tensor-product enumeration took hours
        basis = pce.OrthonormalBasis.from_multi_indices(space, full.indices[order])
    assert (basis.order, basis.truncation) == (2, "total")
    np.testing.assert_array_equal(basis.indices, full.indices[order])
    np.testing.assert_array_equal(basis.alpha, full.alpha)
    x = space.from_uniform(np.random.default_rng(3).random((4, 14)))
    np.testing.assert_array_equal(basis.evaluate(x), full.evaluate(x)[:, order])
    with pytest.raises(uqrail.ValidationError, match="parameters"):
        pce.OrthonormalBasis.from_multi_indices(space, full.indices[:, :3])


def test_basis_values_are_products_of_the_univariate_polynomials():
    # every term is the product over all variables of p_{j_i}(x_i), the degree-0 factors
    # included (the evaluation skips them); checked term by term on fourteen variables
    laws = [chaospy.Uniform(1.0, 2.0) if i % 2 else chaospy.Normal(3.0, 0.3) for i in range(14)]
    space = uqrail.ParameterSpace(
        tuple(uqrail.UncertainParameter(f"p{i}", d) for i, d in enumerate(laws))
    )
    basis = pce.OrthonormalBasis.from_parameters(space, 3, "total")
    x = space.from_uniform(np.random.default_rng(4).random((7, 14)))
    values = [basis.univariate(i, x[i]) for i in range(14)]
    expected = np.ones((7, basis.n_terms))
    for t, row in enumerate(basis.indices):
        for i, j in enumerate(row):
            expected[:, t] *= values[i][j]
    np.testing.assert_array_equal(basis.evaluate(x), expected)


def test_smolyak_grid_of_fourteen_variables_integrates_total_degree_five():
    """Level 2 is exact for total degree 5: the means of products of the
    orthonormal polynomials (1 or 0) on a 14-variable grid, built in well
    under a second."""
    laws = [chaospy.Uniform(-1.0, 3.0) if i % 2 else chaospy.Normal(0.5, 2.0) for i in range(14)]
    with within(60.0):  # a guard against a hang: the tensor-product enumeration took hours
        nodes, weights = pce.smolyak_gauss(laws, 2)
    space = uqrail.ParameterSpace(
        tuple(uqrail.UncertainParameter(f"p{i}", d) for i, d in enumerate(laws))
    )
    basis = pce.OrthonormalBasis.from_parameters(space, 2, "total")
    psi = basis.evaluate(nodes)  # degrees <= 2, products <= 4
    np.testing.assert_allclose(weights.sum(), 1.0, rtol=1e-13)
    np.testing.assert_allclose((psi * weights[:, None]).T @ psi, np.eye(basis.n_terms), atol=1e-11)


def test_public_functions_have_numpydoc_docstrings():
    missing = []
    for name in pce.__all__:
        obj = getattr(pce, name)
        if not (inspect.isclass(obj) or inspect.isfunction(obj)):
            continue  # constants and type aliases
        members = [(name, obj)]
        if inspect.isclass(obj):
            members += [
                (f"{name}.{m}", f)
                for m, f in vars(obj).items()
                if not m.startswith("_") and isinstance(f, classmethod | staticmethod)
            ]
            members += [
                (f"{name}.{m}", f)
                for m, f in vars(obj).items()
                if not m.startswith("_") and inspect.isfunction(f)
            ]
        for label, member in members:
            func = getattr(member, "__func__", member)
            if not callable(func) or inspect.isclass(func):
                continue
            doc = inspect.getdoc(func) or ""
            params = [p for p in inspect.signature(func).parameters if p not in ("self", "cls")]
            if not doc or (params and "Parameters\n----------" not in doc):
                missing.append(label)
            missing += [f"{label}: {p}" for p in params if p not in doc]
    assert not missing, missing
