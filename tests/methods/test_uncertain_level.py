"""An uncertain excitation level (``[[uncertain]] parameter = "excitation.level"``).

The SDOF oscillator under a white force of uncertain PSD level ``X`` and an
uncertain stiffness ``k``. The input PSD is proportional to ``X``, so the
response PSD is ``λ S(f; k)``, ``λ = X / X_nom``. References:

* the level's moments by hand: for ``X ~ U(a, b)``,
  ``E X = (a + b)/2``, ``E X² = (a² + ab + b²)/3``;
* the closed-form SDOF PSD integrated over ``(k, X)`` on a 2-D Gauss–Legendre
  tensor rule (numpy's nodes), without using the independence of k and X.
"""

import dataclasses
import sys
from pathlib import Path

import chaospy
import numpy as np
import pytest
from uqrail_methods.collocation import Collocation
from uqrail_methods.galerkin import GalerkinPCE
from uqrail_methods.monte_carlo import MonteCarlo
from uqrail_methods.regression import RegressionPCE

import uqrail
from uqrail.level import draw_level_factors
from uqrail.sampling import stream_root
from uqrail.study import Study, build_study

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "metrics"))
from metrics_reference import sdof_closed_form_psd

pytestmark = pytest.mark.filterwarnings("ignore::uqrail.diagnostics.AccuracyWarning")

M, C = 1.0, 20.0
K_LOW, K_HIGH = 9000.0, 11000.0
NOMINAL = 1.0e-2  # N^2/Hz, the white force's nominal level
X_LOW, X_HIGH = 0.4e-2, 2.2e-2
M1 = (X_LOW + X_HIGH) / 2 / NOMINAL
M2 = (X_LOW**2 + X_LOW * X_HIGH + X_HIGH**2) / 3 / NOMINAL**2
FREQUENCY = uqrail.FrequencyGrid.logspace(2.0, 60.0, 40)
OUTPUTS = ("displacement", "acceleration")


def problems():
    from uqrail_sdof import SDOFOscillator, WhiteNoiseForce

    base = uqrail.Problem(
        model=SDOFOscillator(),
        excitation=WhiteNoiseForce(level=NOMINAL),
        frequency=FREQUENCY,
        parameters=uqrail.ParameterSpace(
            (uqrail.UncertainParameter("k", chaospy.Uniform(K_LOW, K_HIGH)),)
        ),
        outputs=OUTPUTS,
    )
    level = uqrail.UncertainParameter("excitation.level", chaospy.Uniform(X_LOW, X_HIGH))
    return base, dataclasses.replace(base, level=level)


def reference_moments(points: int = 80):
    """E and SD of λ S(f; k) over (k, X) on a tensor Gauss–Legendre rule."""
    x, w = np.polynomial.legendre.leggauss(points)
    k = K_LOW + (x + 1) / 2 * (K_HIGH - K_LOW)
    level = X_LOW + (x + 1) / 2 * (X_HIGH - X_LOW)
    weight = np.outer(w, w).ravel() / 4  # probability weights of the two uniforms
    kk, ll = (a.ravel() for a in np.meshgrid(k, level, indexing="ij"))
    f = FREQUENCY.values
    out = {}
    for order, name in ((0, "displacement"), (2, "acceleration")):
        psd = sdof_closed_form_psd(f[None, :], M, kk[:, None], C, ll[:, None], order)
        mean = weight @ psd
        out[name] = (mean, np.sqrt(weight @ psd**2 - mean**2))
    return out


METHODS = [
    Collocation(order=6),
    GalerkinPCE(order=6),
    RegressionPCE(max_degree=6, fit="ols", samples=40),
    MonteCarlo(samples=300, keep_samples=True),
]


@pytest.mark.parametrize("method", METHODS, ids=lambda m: m.name)
def test_mean_and_sd_scale_as_the_level_does(method):
    """Same method and seed with and without the level: E = E[λ] E[S] and
    Var = E[λ²] Var S + Var λ (E S)², with the level's moments by hand."""
    base, with_level = problems()
    a = method.run(base, rng=3)
    b = method.run(with_level, rng=3)
    mean, std = a["psd_mean"].values, a["psd_std"].values
    np.testing.assert_allclose(b["psd_mean"].values, M1 * mean, rtol=1e-12)
    expected = np.sqrt(M2 * std**2 + (M2 - M1**2) * mean**2)
    np.testing.assert_allclose(b["psd_std"].values, expected, rtol=1e-12)
    np.testing.assert_allclose(b["psd_cv"].values, expected / (M1 * mean), rtol=1e-12)
    assert b.attrs["excitation_level"] == "excitation.level"
    assert b["psd_mean"].attrs["units"] == a["psd_mean"].attrs["units"]


@pytest.mark.parametrize(
    ("method", "rtol"), [(METHODS[0], 1e-6), (METHODS[1], 1e-6), (METHODS[2], 1e-4)],
    ids=lambda m: getattr(m, "name", ""),
)  # fmt: skip
def test_surrogate_methods_against_the_closed_form(method, rtol):
    """The PCE methods with the level against the 2-D quadrature of the closed
    form: the mean to ``rtol`` and the SD to 100 ``rtol`` relative (order 6 in
    k; the level itself adds no error; regression-pce's least-squares fit on 80
    points is 1.4e-6 off in the mean at the resonance)."""
    _, with_level = problems()
    result = method.run(with_level, rng=3)
    for name, (mean, std) in reference_moments().items():
        np.testing.assert_allclose(result["psd_mean"].sel(output=name), mean, rtol=rtol)
        np.testing.assert_allclose(result["psd_std"].sel(output=name), std, rtol=100 * rtol)


def test_monte_carlo_with_a_level_against_the_closed_form():
    """Monte Carlo's mean within 4 standard errors of the closed form, at every
    frequency; the kept samples are λ_i times the structural ones, λ_i the kept
    level values over the nominal, and their own mean within 4 of its standard
    errors too; the SD within 4 of its (upper) standard error."""
    base, with_level = problems()
    n = 2000
    plain = MonteCarlo(samples=n, keep_samples=True).run(base, rng=8)
    result = MonteCarlo(samples=n, keep_samples=True).run(with_level, rng=8)
    factors = result["level_samples"].values / NOMINAL
    assert result["level_samples"].attrs["units"] == "N2 Hz-1"
    assert X_LOW <= factors.min() * NOMINAL and factors.max() * NOMINAL <= X_HIGH
    np.testing.assert_allclose(
        result["psd_samples"].values, factors[:, None, None] * plain["psd_samples"].values,
        rtol=1e-13,
    )  # fmt: skip
    for name, (mean, std) in reference_moments().items():
        r = result.sel(output=name)
        assert np.all(np.abs(r["psd_mean"].values - mean) < 4 * r["psd_mean_sem"].values)
        assert np.all(np.abs(r["psd_std"].values - std) < 4 * r["psd_std_sem"].values)
        kept = r["psd_samples"].values
        sem = kept.std(axis=0, ddof=1) / np.sqrt(n)
        assert np.all(np.abs(kept.mean(axis=0) - mean) < 4 * sem)


def test_level_draws_follow_the_structural_draws():
    """The kept Monte Carlo level values are the draws after the structural ones
    from the run's generator (what a surrogate post-processor draws too)."""
    _, with_level = problems()
    result = MonteCarlo(samples=50, keep_samples=True).run(with_level, rng=21)
    rng = np.random.default_rng(21)
    stream_root(rng)  # the structural draws of rule 'random': the root of their streams
    factors, values = draw_level_factors(with_level, 50, rng)
    np.testing.assert_array_equal(result["level_samples"].values, values)
    np.testing.assert_allclose(factors, values / NOMINAL, rtol=1e-15)


def test_index_of_a_surrogate_carries_the_level():
    """ISO 2631-1 a_w on a collocation surrogate with the level against
    Monte Carlo's kept samples on common random numbers: each sample's a_w
    agrees to the order-8 surrogate's accuracy (largest relative difference
    measured 2.8e-6), and a_w of the level run is √λ_i
    times that of the run without."""
    from uqrail_metrics import ISO2631

    base, with_level = problems()
    processor = ISO2631(samples=200, seed=4, f_min=2.0, f_max=60.0)
    sur = processor.apply(Collocation(order=8).run(with_level, rng=4), with_level)
    mc = processor.apply(
        MonteCarlo(samples=200, keep_samples=True).run(with_level, rng=4), with_level
    )
    a = sur["iso2631_samples"].sel(output="acceleration").values
    b = mc["iso2631_samples"].sel(output="acceleration").values
    np.testing.assert_allclose(a, b, rtol=1e-5)
    plain = processor.apply(Collocation(order=8).run(base, rng=4), base)
    c = plain["iso2631_samples"].sel(output="acceleration").values
    factors = mc["level_samples"].values / NOMINAL
    np.testing.assert_allclose(a, np.sqrt(factors) * c, rtol=1e-12)
    assert "excitation.level" in sur["iso2631_mean"].attrs["source"]


def test_sensitivity_at_the_mean_takes_the_level_at_its_mean():
    """Derivatives at the mean point of a run with an uncertain level against
    those of the same problem whose white force is set to the level's mean
    (1.3e-2 N^2/Hz) with no level: the raw ones alike, the normalised ones
    unchanged by the level; at the nominal point the level stays nominal."""
    from uqrail_metrics import Sensitivity
    from uqrail_sdof import WhiteNoiseForce

    base, with_level = problems()
    at_mean = dataclasses.replace(base, excitation=WhiteNoiseForce(level=M1 * NOMINAL))
    result = Collocation(order=2).run(with_level, rng=1)
    processor = Sensitivity(parameters=["k"], method="analytic", at="mean")
    got = processor.apply(result, with_level)
    expected = processor.apply(Collocation(order=2).run(at_mean, rng=1), at_mean)
    for name in ("sensitivity_raw", "sensitivity"):
        np.testing.assert_allclose(got[name].values, expected[name].values, rtol=1e-12)
    assert got["sensitivity_raw"].attrs["excitation_level_factor"] == pytest.approx(M1)
    nominal = Sensitivity(parameters=["k"], method="analytic", at="nominal")
    plain = nominal.apply(Collocation(order=2).run(base, rng=1), base)
    np.testing.assert_allclose(
        nominal.apply(result, with_level)["sensitivity_raw"].values,
        plain["sensitivity_raw"].values,
        rtol=1e-12,
    )


STUDY = """
[model]
name = "sdof"
[excitation]
name = "white-noise"
level = 0.01
[frequency]
min = 2.0
max = 60.0
points = 20
[method]
name = "{method}"
{extra}
[[uncertain]]
parameter = "k"
distribution = "uniform"
lower = 9000.0
upper = 11000.0
"""


def build(tmp_path, level_entry, method="collocation", extra=""):
    path = tmp_path / "study.toml"
    path.write_text(STUDY.format(method=method, extra=extra) + level_entry)
    return build_study(Study.from_file(path))


def test_study_file_level(tmp_path):
    built = build(
        tmp_path,
        '[[uncertain]]\nparameter = "excitation.level"\ndistribution = "lognormal"\nstd = 0.003\n',
    )
    level = built.problems[0].level
    assert level.name == "excitation.level"
    assert level.mean == pytest.approx(0.01, rel=1e-9)  # mean defaults to the nominal level
    assert built.problems[0].parameters.names == ("k",)


@pytest.mark.parametrize(
    ("entry", "method", "extra", "key", "words"),
    [
        ('parameter = "excitation.A_v"\ndistribution = "uniform"\nlower = 0.1\nupper = 0.2\n',
         "collocation", "", "uncertain[1].parameter", "excitation.level"),
        ('parameter = "excitation.level"\ndistribution = "normal"\nstd = 0.01\n',
         "collocation", "", "uncertain[1]", "negative"),
        ('parameter = "excitation.level"\ndistribution = "uniform"\nlower = 0.005\n'
         'upper = 0.02\nshared = true\n', "collocation", "", "uncertain[1].shared", "family"),
        ('parameter = "excitation.level"\ndistribution = "lognormal"\nstd = 0.002\n'
         '[[uncertain]]\nparameter = "excitation.level"\ndistribution = "lognormal"\n'
         'std = 0.002\n', "collocation", "", "uncertain[2].parameter", "only one"),
        ('parameter = "excitation.level"\ndistribution = "lognormal"\nstd = 0.002\n',
         "collocation", '[[postprocess]]\nname = "sobol"\n', "postprocess[0]",
         "structural"),
        ('parameter = "excitation.level"\ndistribution = "lognormal"\nstd = 0.002\n',
         "collocation", '[[postprocess]]\nname = "gb5599"\nsobol = true\n', "postprocess[0]",
         "sobol = false"),
        ('parameter = "excitation.level"\ndistribution = "lognormal"\nstd = 0.002\n',
         "collocation", '[[postprocess]]\nname = "iso2631"\nsobol = true\n',
         "postprocess[0]", "sobol = false"),
        ('parameter = "excitation.level"\ndistribution = "lognormal"\nstd = 0.002\n',
         "regression-pce", "max_degree = 2\nbootstrap = 10\n", "method.bootstrap",
         "bootstrap = 0"),
        ('parameter = "excitation.level"\ndistribution = "lognormal"\nstd = 0.002\n',
         "monte-carlo", "samples = 100\nsobol = true\n", "method.sobol",
         "sobol = false"),
    ],
)  # fmt: skip
def test_study_file_level_refusals(tmp_path, entry, method, extra, key, words):
    with pytest.raises(uqrail.StudyError) as info:
        build(tmp_path, "[[uncertain]]\n" + entry, method, extra)
    assert info.value.key == key
    assert words in str(info.value)


@pytest.mark.parametrize(
    ("method", "words"),
    [("monte-carlo", "besides the excitation level"), ("deterministic", "ignores uncertainty")],
)
def test_level_alone_is_refused_by_name(tmp_path, method, words):
    path = tmp_path / "study.toml"
    text = STUDY.format(method=method, extra="").split("[[uncertain]]")[0]
    path.write_text(
        text + '[[uncertain]]\nparameter = "excitation.level"\ndistribution = "lognormal"\n'
        "std = 0.002\n"
    )
    with pytest.raises(uqrail.StudyError, match=words):
        build_study(Study.from_file(path))


def test_problem_refuses_a_level_the_excitation_lacks():
    base, _ = problems()
    wrong = uqrail.UncertainParameter("excitation.A_v", chaospy.Uniform(1.0, 2.0))
    with pytest.raises(uqrail.ValidationError, match=r"excitation\.level"):
        dataclasses.replace(base, level=wrong)


def test_a_level_on_a_run_split_over_samples_gives_the_unsplit_result():
    """Sample blocks run apart and combined: the level's draws (after the run's own)
    and the result are those of the whole run, bit for bit."""
    _, with_level = problems()
    method = MonteCarlo(samples=300, chunk_size=64, keep_samples=True)
    whole = method.run(with_level, rng=5)
    blocks = method.sample_blocks(with_level)
    parts = [method.run_blocks(with_level, (b, b + 1), rng=5) for b in range(blocks)]
    combined = method.combine_blocks(with_level, parts[::-1], rng=5)
    assert combined.identical(whole)


def test_kept_level_draws_can_be_written_beside_the_samples(tmp_path):
    """``level_samples`` is what a Monte Carlo run with kept samples and an uncertain level
    holds, so ``[output] variables`` may name it, and the file holds it."""
    from uqrail.cli import main

    path = tmp_path / "study.toml"
    text = STUDY.format(method="monte-carlo", extra="samples = 50\nkeep_samples = true\n")
    path.write_text(
        text + '[[uncertain]]\nparameter = "excitation.level"\ndistribution = "lognormal"\n'
        'std = 0.002\n[output]\nvariables = ["psd_mean", "psd_samples", "level_samples"]\n'
    )
    out = tmp_path / "out.nc"
    assert main(["run", str(path), "-o", str(out), "-q"]) == 0
    result = uqrail.load(out)
    assert set(result.data_vars) == {"psd_mean", "psd_samples", "level_samples"}
    assert result["level_samples"].sizes["sample"] == 50
