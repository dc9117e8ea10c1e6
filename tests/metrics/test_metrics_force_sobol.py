"""Sobol indices of the force indices by pick-freeze on the surrogate: the
wheel-unloading ratio σ/P0 and Rice's unloading rate (``wheel-unloading``), and
each method's damage rate (``fatigue``), on the xiang2016 vehicle on a rigid track.

References, each independent of the pick-freeze code: one uncertain parameter
(every index's first-order and total indices are 1); a surrogate whose PSD
ignores one parameter, which the static loads ignore too (its indices are 0 to
round-off, the estimators' differences vanishing term by term); and the
variance decomposition of each index on a tensor Gauss-Legendre grid of the
surrogate, the PSD formed from ``pce_coef`` and the basis, the moments by the
trapezoid rule, ``P0`` from the vehicle's static loads and the indices written
out (``Var E[Y | X_i]`` and ``E Var(Y | X_~i)`` by the rule). The estimates lie
within four of their own standard errors (the half-width of the interval over
its normal quantile) of the reference."""

from __future__ import annotations

import numpy as np
import pytest
from metrics_reference import registry
from scipy import special, stats
from uqrail_methods.collocation import Collocation
from uqrail_metrics.fatigue import Fatigue
from uqrail_metrics.safety import WheelUnloading
from uqrail_metrics.spectral_moments import dirlik_damage_rate, tovo_benasciutti_damage_rate

import uqrail
from uqrail.cli import main
from uqrail.errors import ValidationError
from uqrail.pce import OrthonormalBasis

pytestmark = pytest.mark.filterwarnings("ignore::uqrail.diagnostics.AccuracyWarning")

STUDY = """
[study]
seed = 7
[vehicle]
name = "vehicle10"
[track]
name = "rigid"
[contact]
load = "wheel"
[excitation]
name = "german-low"
[operating]
speed = [300]
[frequency]
min = 0.5
max = 80.0
points = 40
spacing = "log"
{uncertain}
[method]
{method}
{post}
[output]
responses = ["carbody_acc_I", "contact_force_1", "contact_force_4"]
"""
#: Uniform laws: the masses move the static loads and the dynamics, the damping
#: only the dynamics.
RANGES = {"M_c": (30000.0, 38000.0), "M_w": (1300.0, 1500.0), "c_t[1]": (2.0e3, 8.0e4)}
FORCES = ["contact_force_1", "contact_force_4"]
#: The indices with Sobol indices, and the fatigue curve of the post-processor.
INDICES = (
    "wheel_unloading",
    "wheel_unloading_rate",
    "fatigue_narrow_band",
    "fatigue_dirlik",
    "fatigue_tovo_benasciutti",
)
M_EXP, C_SN, LIMIT = 5.0, 1.0e30, 0.6
CONFIDENCE = 0.99


def uncertain(names) -> str:
    return "".join(
        f'[[uncertain]]\nparameter = "{n}"\ndistribution = "uniform"\n'
        f"lower = {RANGES[n][0]}\nupper = {RANGES[n][1]}\n"
        for n in names
    )


def study(names, method: str, post: str = "") -> str:
    return STUDY.format(uncertain=uncertain(names), method=method, post=post)


def sobol_posts(samples: int) -> str:
    common = f"samples = 200\nsobol = true\nsobol_samples = {samples}\n"
    return (
        f'[[postprocess]]\nname = "wheel-unloading"\nlimit = {LIMIT}\n{common}'
        f"sobol_confidence = {CONFIDENCE}\n"
        f'[[postprocess]]\nname = "fatigue"\nm = {M_EXP}\nc = {C_SN}\n{common}'
        f"sobol_confidence = {CONFIDENCE}\n"
    )


def sem(interval: np.ndarray) -> np.ndarray:
    """The estimator's standard error from its interval ``estimate ∓ z sem``."""
    lo, hi = interval
    return (hi - lo) / (2.0 * stats.norm.ppf(0.5 + CONFIDENCE / 2.0))


def assert_near(result, index: str, truth: dict[str, np.ndarray]) -> None:
    for role in ("first", "total"):
        got = result[f"sobol_{index}_{role}"].sel(output=FORCES).values
        interval = result[f"sobol_{index}_{role}_interval"].sel(output=FORCES).values
        error = sem(interval)
        assert np.all(np.abs(got - truth[role]) <= 4.0 * error), (index, role, got, truth[role])
        assert np.all(interval[1] - interval[0] < 0.2), (index, role, interval)


@pytest.fixture(scope="module")
def surrogate():
    """Collocation of order 3 over M_c, M_w and c_t[1]."""
    text = study(RANGES, 'name = "collocation"\norder = 3')
    problem = uqrail.build_study(uqrail.Study.from_text(text), registry()).problems[0]
    return problem, Collocation(order=3).run(problem, rng=7)


def test_one_parameter_every_index_is_one(tmp_path):
    """One uncertain parameter holds all the variance: S = T = 1 for each index; the
    study's result carries the variables with their units and labels."""
    text = study(["M_c"], 'name = "collocation"\norder = 4', sobol_posts(3000))
    result = uqrail.run_study(uqrail.Study.from_text(text), registry=registry())
    result = result.squeeze("velocity")
    for index in INDICES:
        assert_near(result, index, {"first": np.ones((1, 2)), "total": np.ones((1, 2))})
        first = result[f"sobol_{index}_first"]
        assert first.dims == ("parameter", "output") and list(first["parameter"]) == ["M_c"]
        assert first.attrs["units"] == "1" and "first-order Sobol index" in first.attrs["long_name"]
        interval = result[f"sobol_{index}_total_interval"]
        assert interval.dims == ("bound", "parameter", "output")
        assert interval.attrs["units"] == "1" and interval.attrs["confidence"] == CONFIDENCE
        assert "long_name" in interval.attrs
        # not a force: not evaluated
        assert np.isnan(first.sel(output="carbody_acc_I")).all()
    back = uqrail.load(uqrail.save(result, tmp_path / "r.nc"))
    np.testing.assert_array_equal(
        back["sobol_fatigue_dirlik_total"].values, result["sobol_fatigue_dirlik_total"].values
    )


def test_plot_draws_the_indices_sobol_indices_per_output(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure

    from uqrail.cli import main

    path = tmp_path / "s.toml"
    path.write_text(study(["M_c", "M_w"], 'name = "collocation"\norder = 2', sobol_posts(300)))
    result = tmp_path / "r.nc"
    assert main(["run", str(path), "-o", str(result), "-q"]) == 0
    saved, original = [], Figure.savefig

    def keep(self, *args, **kwargs):
        saved.append(self)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keep)
    assert main(["plot", str(result)]) == 0
    axes = saved[0].axes
    panels = {ax.get_title(): ax for ax in axes if "indices of the indices" in ax.get_title()}
    assert sorted(panels) == sorted(
        f"{out}: Sobol indices of the indices" for out in ["carbody_acc_I", *FORCES]
    )
    # five indices, first order and total, two parameters each; none for an acceleration
    force = panels["contact_force_1: Sobol indices of the indices"]
    assert len(force.patches) == 5 * 2 * 2
    labels = [t.get_text() for t in force.get_legend().get_texts()]
    assert "wheel_unloading, total (300 km/h)" in labels
    assert "fatigue_dirlik, first order (300 km/h)" in labels
    # each index's first-order bars beside its total ones
    firsts, totals = labels[::2], labels[1::2]
    pairs = [(a.split(",")[0], b.split(",")[0]) for a, b in zip(firsts, totals, strict=True)]
    assert all(a == b for a, b in pairs) and len(pairs) == 5, labels
    assert all("first order" in a for a in labels[::2]), labels
    assert not panels["carbody_acc_I: Sobol indices of the indices"].patches


def gauss_reference(problem, result, points: int = 12) -> dict[str, dict[str, np.ndarray]]:
    """Each index's first-order and total indices on a tensor Gauss-Legendre grid of
    the surrogate, ``(parameter, output)``."""
    x, w = np.polynomial.legendre.leggauss(points)
    w = w / 2.0  # uniform densities
    axes = [(lo + hi) / 2.0 + (hi - lo) / 2.0 * x for lo, hi in RANGES.values()]
    grid = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")])
    index = result["pce_multi_index"].transpose("term", "parameter").values
    basis = OrthonormalBasis.from_multi_indices(problem.parameters, index)
    coef = result["pce_coef"].sel(output=FORCES)
    coef = coef.transpose("output", "frequency", "term", "load_case").values
    y = np.einsum("nt,pftq->npfq", basis.evaluate(grid), coef)
    psd = np.sum(np.abs(y) ** 2, axis=-1)  # (node, output, frequency)
    f = problem.frequency.values
    m0, m1, m2, m4 = (np.trapezoid(f**k * psd, f, axis=-1) for k in (0, 1, 2, 4))
    vehicle = problem.model.vehicle
    values = vehicle.merged_values({"M_c": grid[0], "M_w": grid[1]})
    p0 = np.asarray(vehicle.static_contact_loads(values))[:, [0, 3]]
    nu0 = np.sqrt(m2 / m0)
    miles = nu0 / C_SN * np.sqrt(2.0 * m0) ** M_EXP * special.gamma(1.0 + M_EXP / 2.0)
    scalars = {
        "wheel_unloading": np.sqrt(m0) / p0,
        "wheel_unloading_rate": nu0 * np.exp(-((LIMIT * p0) ** 2) / (2.0 * m0)),
        "fatigue_narrow_band": miles,
        "fatigue_dirlik": dirlik_damage_rate(m0, m1, m2, m4, M_EXP, C_SN),
        "fatigue_tovo_benasciutti": tovo_benasciutti_damage_rate(m0, m1, m2, m4, M_EXP, C_SN),
    }
    out = {}
    for name, value in scalars.items():
        cube = value.reshape(points, points, points, -1)
        mean = np.einsum("a,b,c,abcp->p", w, w, w, cube)
        var = np.einsum("a,b,c,abcp->p", w, w, w, (cube - mean) ** 2)
        first, total = [], []
        for i in range(3):
            along = np.moveaxis(cube, i, 0)  # parameter i first
            conditional = np.einsum("abcp,b,c->ap", along, w, w)  # E[Y | X_i]
            first.append(w @ (conditional - mean) ** 2 / var)
            spread = along - np.einsum("a,abcp->bcp", w, along)[None]
            inner = np.einsum("a,abcp->bcp", w, spread**2)  # Var(Y | X_~i)
            total.append(np.einsum("b,c,bcp->p", w, w, inner) / var)
        out[name] = {"first": np.array(first), "total": np.array(total)}
    return out


def test_indices_against_a_gauss_rule_on_the_surrogate(surrogate):
    problem, result = surrogate
    wheel = WheelUnloading(
        limit=LIMIT, samples=200, sobol=True, sobol_samples=6000, sobol_confidence=CONFIDENCE
    )
    fatigue = Fatigue(
        m=M_EXP, c=C_SN, samples=200, sobol=True, sobol_samples=6000, sobol_confidence=CONFIDENCE
    )
    out = fatigue.apply(wheel.apply(result, problem), problem)
    reference = gauss_reference(problem, result)
    # the reference is converged in its points
    coarse = gauss_reference(problem, result, points=8)
    for index in INDICES:
        for role in ("first", "total"):
            np.testing.assert_allclose(
                coarse[index][role], reference[index][role], rtol=0, atol=1e-6
            )
        assert_near(out, index, reference[index])
        assert list(out[f"sobol_{index}_first"]["parameter"].values) == list(RANGES)
    # not a degenerate case: the masses share the ratio's variance, with interactions
    # in the rate's; the damping governs the damage at its wheel
    ratio = reference["wheel_unloading"]["first"][:, 0]
    assert np.all(ratio > 0.15)
    rate = reference["wheel_unloading_rate"]
    assert np.all(rate["total"][:, 0] - rate["first"][:, 0] > 0.1)
    assert reference["fatigue_dirlik"]["first"][2, 0] > 0.2


def test_a_parameter_the_surrogate_ignores_has_no_index(surrogate):
    """With every term of c_t[1] taken out of the surrogate, and the static loads
    independent of it, f(AB_i) = f(A) at every row for c_t[1]: both estimates (and
    their intervals) vanish to round-off, however large the other indices."""
    problem, result = surrogate
    frozen = result.copy(deep=True)
    degree = frozen["pce_multi_index"].sel(parameter="c_t[1]").values
    frozen["pce_coef"].values[:, :, degree > 0, :] = 0.0
    wheel = WheelUnloading(samples=200, sobol=True, sobol_samples=1000)
    fatigue = Fatigue(samples=200, sobol=True, sobol_samples=1000)
    out = fatigue.apply(wheel.apply(frozen, problem), problem).sel(output=FORCES)
    for index in INDICES:
        for role in ("first", "total"):
            ignored = out[f"sobol_{index}_{role}"].sel(parameter="c_t[1]").values
            bounds = out[f"sobol_{index}_{role}_interval"].sel(parameter="c_t[1]").values
            assert np.all(np.abs(ignored) < 1e-10) and np.all(np.abs(bounds) < 1e-10), index
        kept = out[f"sobol_{index}_total"].sel(parameter=["M_c", "M_w"]).values
        assert np.all(kept.sum(axis=0) > 0.5), index
    # seeded: the same estimates again
    again = fatigue.apply(frozen, problem).sel(output=FORCES)
    np.testing.assert_array_equal(
        again["sobol_fatigue_dirlik_first"].values, out["sobol_fatigue_dirlik_first"].values
    )


def test_refused_on_a_deterministic_result_when_applied():
    text = study([], 'name = "deterministic"')
    built = uqrail.build_study(uqrail.Study.from_text(text), registry())
    result = uqrail.run_study(uqrail.Study.from_text(text), registry=registry())
    for post in (WheelUnloading(sobol=True), Fatigue(sobol=True)):
        with pytest.raises(ValidationError, match="PCE surrogate"):
            post.apply(result, built.problems[0])


LEVEL = (
    '[[uncertain]]\nparameter = "excitation.A_v"\ndistribution = "uniform"\n'
    "lower = 3.0e-7\nupper = 5.0e-7\n"
)


@pytest.mark.parametrize(
    ("method", "post", "key", "fragment"),
    [
        (
            'name = "monte-carlo"\nsamples = 10\nkeep_samples = true',
            'name = "wheel-unloading"\nsobol = true',
            "postprocess[0]",
            "needs a PCE surrogate (pce_coef)",
        ),
        ('name = "deterministic"', 'name = "fatigue"\nsobol = true', "postprocess[0]", "PCE"),
        (
            'name = "collocation"',
            'name = "fatigue"\nsobol = true\nsobol_samples = 1',
            "postprocess[0].sobol_samples",
            ">= 2",
        ),
        (
            'name = "collocation"',
            'name = "wheel-unloading"\nsobol_confidence = 1.5',
            "postprocess[0].sobol_confidence",
            "(0, 1)",
        ),
        (
            'name = "collocation"',
            'name = "wheel-unloading"\nsobol = "yes"',
            "postprocess[0].sobol",
            "true or false",
        ),
        (
            'name = "collocation"',
            'name = "fatigue"\nsobol = true\nsobol_samples = 1000000000000',
            "postprocess[0].sobol_samples",
            "surrogate evaluations of post-processor 'fatigue' would need",
        ),
        (
            'name = "collocation"',
            'name = "wheel-unloading"\nsobol = true\nsobol_samples = 1000000000000',
            "postprocess[0].sobol_samples",
            "surrogate evaluations of post-processor 'wheel-unloading' would need",
        ),
        (
            'name = "collocation"',
            'name = "wheel-unloading"\nsobol = true\n' + LEVEL,
            "postprocess[0]",
            "set sobol = false",
        ),
    ],
    ids=[
        "monte-carlo",
        "deterministic",
        "samples",
        "confidence",
        "not a bool",
        "fatigue size",
        "wheel size",
        "level",
    ],
)
def test_bad_sobol_settings_refused_at_build(method, post, key, fragment, tmp_path, capsys):
    """Exit status 2, one line naming the key, nothing written; the level's entry
    follows the post-processor (a table array may come anywhere)."""
    names = [] if "deterministic" in method else ["M_c"]
    text = study(names, method, f"[[postprocess]]\n{post}")
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["run", str(path), "-o", str(tmp_path / "out.nc"), "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0, err
    assert err.startswith(f"uqrail: error: {key}"), err
    assert fragment in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]
