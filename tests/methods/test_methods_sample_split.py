"""``monte-carlo`` split over samples: the block tree's association is fixed by the
block numbers, so any split gives the unsplit result bit for bit; a pick-freeze run
(``sobol = true``) is split over blocks of its base rows, bit for bit too."""

import itertools

import numpy as np
import pytest
from methods_reference import KC_LAWS, sdof_problem
from uqrail_methods.block_tree import BlockTree, reduce_nodes
from uqrail_methods.monte_carlo import MonteCarlo, StreamingMoments

from uqrail.checkpoint import ChunkStore
from uqrail.compute import ComputeSettings, solve_locally


def _bracket(a: str, b: str) -> str:
    """A merge that records its association (string concatenation is not enough)."""
    return f"({a} {b})"


def _tree(n_blocks: int, level: int, index: int) -> str | None:
    """The root of the canonical tree, written out recursively (independent of BlockTree)."""
    start = index << level
    if start >= n_blocks:
        return None
    if level == 0:
        return str(index)
    left, right = _tree(n_blocks, level - 1, 2 * index), _tree(n_blocks, level - 1, 2 * index + 1)
    return left if right is None else _bracket(left, right)


def _split(n_blocks, cuts):
    nodes = []
    for a, b in itertools.pairwise([0, *cuts, n_blocks]):
        tree = BlockTree(_bracket)
        for block in range(a, b):
            tree.push(block, str(block))
        nodes += tree.nodes()
    return reduce_nodes(nodes[::-1], n_blocks, _bracket)


@pytest.mark.parametrize("n_blocks", [1, 2, 5, 6, 8, 13])
def test_every_split_associates_the_blocks_alike(n_blocks):
    expected = _tree(n_blocks, max(0, (n_blocks - 1).bit_length()), 0)
    if n_blocks == 5:
        assert expected == "(((0 1) (2 3)) 4)"
    inner = range(1, n_blocks)
    for k in range(min(3, n_blocks - 1) + 1):
        for cuts in itertools.combinations(inner, k):
            assert _split(n_blocks, cuts) == expected, cuts


def test_nodes_that_do_not_cover_the_blocks_once_are_refused():
    with pytest.raises(ValueError, match="do not cover"):
        reduce_nodes([(0, 0, "0"), (0, 2, "2")], 3, _bracket)
    with pytest.raises(ValueError, match="do not cover"):
        reduce_nodes([(1, 0, "01"), (0, 1, "1"), (0, 2, "2")], 3, _bracket)


def test_tree_merged_moments_against_two_pass_sums():
    rng = np.random.default_rng(3)
    data = 5.0 + rng.gamma(2.0, 3.0, size=(1000, 4))
    tree = BlockTree(StreamingMoments.merge)
    for block, start in enumerate(range(0, 1000, 77)):
        tree.push(block, StreamingMoments.of(data[start : start + 77]))
    moments = reduce_nodes(tree.nodes(), 13, StreamingMoments.merge)
    exact = data.astype(np.longdouble)
    dev = exact - exact.mean(axis=0)
    assert moments.count == 1000
    np.testing.assert_allclose(moments.mean, exact.mean(axis=0).astype(float), rtol=1e-14)
    for k, m in ((2, moments.m2), (3, moments.m3), (4, moments.m4)):
        np.testing.assert_allclose(m, (dev**k).sum(axis=0).astype(float), rtol=1e-11)


@pytest.mark.parametrize("rule", ["random", "sobol"])
def test_split_over_samples_is_the_unsplit_run_bit_for_bit(rule):
    problem = sdof_problem(KC_LAWS, points=9)
    method = MonteCarlo(samples=256, rule=rule, chunk_size=26, keep_samples=True)
    whole = method.run(problem, rng=21)
    n_blocks = method.sample_blocks(problem)
    assert n_blocks == 10
    for cuts in ([3], [1, 2, 7], list(range(1, n_blocks))):
        bounds = list(itertools.pairwise([0, *cuts, n_blocks]))
        parts = [method.run_blocks(problem, b, rng=21) for b in bounds]
        split = method.combine_blocks(problem, parts[::-1], rng=21)
        assert split.identical(whole), cuts


def test_sample_chunks_of_a_local_run_give_its_result_bit_for_bit():
    problem = sdof_problem(KC_LAWS, points=12)
    method = MonteCarlo(samples=500, chunk_size=40)
    (one,) = solve_locally(method, (problem,), 8, ComputeSettings(frequency_chunks=2))
    for pieces in (2, 5, 13):
        settings = ComputeSettings(frequency_chunks=2, sample_chunks=pieces)
        (split,) = solve_locally(method, (problem,), 8, settings)
        for var in one.data_vars:
            np.testing.assert_array_equal(split[var].values, one[var].values, err_msg=var)


@pytest.mark.parametrize("rule", ["random", "sobol"])
def test_a_split_pick_freeze_run_is_the_unsplit_run_bit_for_bit(rule):
    """Indices, intervals, the bootstrap replicates, mean and SD of every split alike."""
    problem = sdof_problem(KC_LAWS, points=5)
    method = MonteCarlo(samples=128, rule=rule, chunk_size=20, sobol=True, sobol_replicates=8)
    whole = method.run(problem, rng=4)
    n_blocks = method.sample_blocks(problem)
    assert n_blocks == 7
    assert "sobol_first_replicates" in whole and whole.attrs["model_runs"] == 4 * 128
    for cuts in ([3], [1, 2, 6], list(range(1, n_blocks))):
        bounds = list(itertools.pairwise([0, *cuts, n_blocks]))
        parts = [method.run_blocks(problem, b, rng=4) for b in bounds]
        split = method.combine_blocks(problem, parts[::-1], rng=4)
        assert split.identical(whole), cuts
    # another seed draws other rows and another bootstrap
    other = method.run(problem, rng=5)
    assert not np.array_equal(other.sobol_first.values, whole.sobol_first.values)
    with pytest.raises(ValueError, match="do not cover"):
        method.combine_blocks(problem, [method.run_blocks(problem, (0, 3), rng=4)], rng=4)


def test_sample_chunks_split_a_pick_freeze_run_through_its_checkpoints(tmp_path):
    """``[compute] sample_chunks`` splits a local pick-freeze run into tasks whose partial
    results are checkpointed as netCDF; the run, and a resume from its checkpoints, give
    the unsplit result bit for bit."""
    problem = sdof_problem(KC_LAWS, points=6)
    method = MonteCarlo(samples=100, chunk_size=15, sobol=True, sobol_replicates=5)
    (one,) = solve_locally(method, (problem,), 3, ComputeSettings(frequency_chunks=2))
    settings = ComputeSettings(frequency_chunks=2, sample_chunks=3)
    store = ChunkStore(tmp_path / "parts", {"run": "pick-freeze"})
    (split,) = solve_locally(method, (problem,), 3, settings, store=store)
    assert store.done() == 6  # 2 frequency chunks x 3 sample chunks
    resumed_store = ChunkStore(tmp_path / "parts", {"run": "pick-freeze"}, resume=True)
    (resumed,) = solve_locally(method, (problem,), 3, settings, store=resumed_store)
    for var in one.data_vars:
        np.testing.assert_array_equal(split[var].values, one[var].values, err_msg=var)
        np.testing.assert_array_equal(resumed[var].values, one[var].values, err_msg=var)


def test_a_block_range_outside_the_run_is_refused():
    problem = sdof_problem(KC_LAWS, points=4)
    method = MonteCarlo(samples=50, chunk_size=20)
    with pytest.raises(Exception, match=r"sample blocks \[2, 4\) outside the run's 3 blocks"):
        method.run_blocks(problem, (2, 4), rng=1)
    with pytest.raises(ValueError, match="do not cover"):
        method.combine_blocks(problem, [method.run_blocks(problem, (0, 2), rng=1)], rng=1)
