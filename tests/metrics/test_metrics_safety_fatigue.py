"""The ``wheel-unloading`` and ``fatigue`` post-processors: Rice's rates against
up-crossings counted in time series synthesised from the PSD by random phases,
the spectral damage rates against rainflow counting (the ``rainflow`` package)
of the same series, and on an uncertain result the mean of ``σ²`` against the
integral of the mean PSD.

The synthesised series ``x(t) = Σ A_i cos(2π f_i t + φ_i)`` has lines at a
uniform grid with ``A_i² / 2 = a_i G(f_i)``, ``a_i`` the moment weights, so its
spectral moments are exactly those the code forms; its period ``1/Δf`` is the
record length. The sampling error is the standard error over independent
realisations (phases), and each check allows four of them (plus, for the
wide-band damage, the method's stated bias)."""

import numpy as np
import pytest
import rainflow
from metrics_reference import registry
from uqrail_metrics.spectral_moments import (
    dirlik_damage_rate,
    moment_weights,
    narrow_band_damage_rate,
    rice_rate,
    tovo_benasciutti_damage_rate,
)

import uqrail

pytestmark = pytest.mark.filterwarnings("ignore::uqrail.diagnostics.AccuracyWarning")

DF = 1.0 / 400.0  # Hz: record length 400 s
F = np.arange(1, int(40.0 / DF) + 1) * DF  # 0.0025 to 40 Hz
DT = 1.0 / 400.0  # s, ten or more samples per period at the highest line


def peak(f: np.ndarray, fn: float, zeta: float) -> np.ndarray:
    return 1.0 / ((1.0 - (f / fn) ** 2) ** 2 + (2.0 * zeta * f / fn) ** 2)


NARROW = 1.0e6 * peak(F, 5.0, 0.02)  # N2/Hz
WIDE = 1.0e6 * (peak(F, 2.0, 0.05) + 0.5 * peak(F, 15.0, 0.05))


def moments(psd: np.ndarray) -> dict[int, float]:
    return {k: float(moment_weights(F, k) @ psd) for k in (0, 1, 2, 4)}


def realisations(psd: np.ndarray, count: int, seed: int) -> np.ndarray:
    """``count`` random-phase series, shape (count, n_t), one period each."""
    rng = np.random.default_rng(seed)
    amplitude = np.sqrt(2.0 * moment_weights(F, 0) * psd)
    n_t = round(1.0 / (DF * DT))
    index = np.rint(F / DF).astype(int)
    spectrum = np.zeros((count, n_t // 2 + 1), dtype=complex)
    phase = rng.uniform(0.0, 2.0 * np.pi, (count, F.size))
    spectrum[:, index] = 0.5 * n_t * amplitude * np.exp(1j * phase)
    return np.fft.irfft(spectrum, n=n_t, axis=-1)


def test_synthesis_has_the_moments():
    """Exact up to round-off: the series' variance is m0."""
    x = realisations(NARROW, 2, 0)
    assert np.var(x, axis=1) == pytest.approx(moments(NARROW)[0], rel=1e-10)


@pytest.mark.parametrize("psd", [NARROW, WIDE], ids=["narrow", "wide"])
@pytest.mark.parametrize("level", [0.0, 1.0, 2.0])
def test_rice_rate_against_counted_up_crossings(psd, level):
    m = moments(psd)
    a = level * np.sqrt(m[0])
    x = realisations(psd, 16, 1)
    # periodic record: count across the wrap as well
    up = np.sum((x < a) & (np.roll(x, -1, axis=1) >= a), axis=1) * DF
    down = np.sum((x > -a) & (np.roll(x, -1, axis=1) <= -a), axis=1) * DF
    expected = rice_rate(m[0], m[2], a)
    for counted in (up, down):
        sem = counted.std(ddof=1) / np.sqrt(counted.size)
        assert abs(counted.mean() - expected) < 4.0 * sem + 1e-3 * expected


def rainflow_damage(x: np.ndarray, m: float, c: float) -> np.ndarray:
    out = []
    for row in x:
        cycles = np.array([(r, n) for r, n in rainflow.count_cycles(row)])
        out.append(np.sum(cycles[:, 1] * (cycles[:, 0] / 2.0) ** m) / c * DF)
    return np.array(out)


@pytest.mark.parametrize("m_exp", [3.0, 5.0])
def test_damage_of_a_narrow_band_process_against_rainflow(m_exp):
    """One resonance (ζ = 0.02, α2 = 0.91): narrow band, Dirlik and TB all within
    the sampling error (four standard errors) plus 3 % of rainflow (measured:
    NB +1.3 % / +3.2 %, Dirlik +0.1 % / +1.9 %, TB −1.5 % / −1.9 % at m = 3 / 5,
    standard errors 0.5 % / 2.4 %)."""
    mo = moments(NARROW)
    c = 1.0e20
    d = rainflow_damage(realisations(NARROW, 12, 2), m_exp, c)
    ref, sem = d.mean(), d.std(ddof=1) / np.sqrt(d.size)
    args = (mo[0], mo[1], mo[2], mo[4], m_exp, c)
    for value in (
        narrow_band_damage_rate(mo[0], mo[2], m_exp, c),
        dirlik_damage_rate(*args),
        tovo_benasciutti_damage_rate(*args),
    ):
        assert abs(value - ref) < 4.0 * sem + 0.03 * ref


@pytest.mark.parametrize("m_exp", [3.0, 5.0])
def test_damage_of_a_wide_band_process_against_rainflow(m_exp):
    """Bimodal spectrum (α2 = 0.83): narrow band conservative (above rainflow by
    more than the sampling error); Dirlik and TB within the sampling error plus
    10 %, the order of their known error on bimodal spectra (measured: NB +17 % /
    +26 %, Dirlik −3.6 % / −6.9 %, TB −4.3 % / −11.7 % at m = 3 / 5, standard
    errors 0.14 % / 0.6 %)."""
    mo = moments(WIDE)
    c = 1.0e20
    d = rainflow_damage(realisations(WIDE, 12, 3), m_exp, c)
    ref, sem = d.mean(), d.std(ddof=1) / np.sqrt(d.size)
    args = (mo[0], mo[1], mo[2], mo[4], m_exp, c)
    assert narrow_band_damage_rate(mo[0], mo[2], m_exp, c) > ref + 4.0 * sem
    for value in (dirlik_damage_rate(*args), tovo_benasciutti_damage_rate(*args)):
        assert abs(value - ref) < 4.0 * sem + 0.10 * ref


STUDY = """
[study]
title = "wheel unloading and fatigue"
seed = 7
[vehicle]
name = "vehicle10"
[track]
name = "rigid"
[contact]
load = "wheel"
[excitation]
name = "xiang2016"
[operating]
speed = [300]
[frequency]
min = 0.5
max = 80.0
points = 120
spacing = "log"
{uncertain}
[method]
{method}
[[postprocess]]
name = "wheel-unloading"
[[postprocess]]
name = "fatigue"
m = 5.0
c = 1.0e30
[output]
responses = ["carbody_acc_I", "contact_force_1", "contact_force_4"]
"""

UNCERTAIN = """
[[uncertain]]
parameter = "M_c"
distribution = "uniform"
lower = 32000.0
upper = 36000.0
[[uncertain]]
parameter = "k_t[1]"
distribution = "uniform"
lower = 1.0e6
upper = 1.2e6
"""


def test_deterministic_study_static_load_and_per_km():
    text = STUDY.format(uncertain="", method='name = "deterministic"')
    result = uqrail.run_study(uqrail.Study.from_text(text), registry=registry()).squeeze()
    forces = ["contact_force_1", "contact_force_4"]
    p0 = result["wheel_unloading_static_load"].sel(output=forces).values
    # (M_c + 2 M_t + 4 M_w) g / 4 per contact
    np.testing.assert_allclose(p0, (34000 + 2 * 3000 + 4 * 1400) * 9.81 / 4, rtol=1e-3)
    sigma = result["wheel_unloading_sigma"].sel(output=forces).values
    f = result["frequency"].values
    psd = result["psd"].sel(output=forces).values
    np.testing.assert_allclose(sigma**2, psd @ moment_weights(f, 0), rtol=1e-12)
    rate = result["wheel_unloading_rate"].sel(output=forces).values
    per_km = result["wheel_unloading_rate_km"].sel(output=forces).values
    np.testing.assert_allclose(per_km, rate * 1000.0 / (300.0 / 3.6), rtol=1e-12)
    assert np.isnan(result["wheel_unloading"].sel(output="carbody_acc_I"))
    assert np.all(result["fatigue_dirlik"].sel(output=forces) > 0)


def test_mean_of_sigma_squared_is_the_integral_of_the_mean_psd():
    """Monte Carlo with kept samples: the sample mean of m0 equals the weights
    against psd_mean (the sample mean of the PSD) up to round-off; P0 varies
    with the uncertain carbody mass."""
    text = STUDY.format(
        uncertain=UNCERTAIN, method='name = "monte-carlo"\nsamples = 24\nkeep_samples = true'
    )
    result = uqrail.run_study(uqrail.Study.from_text(text), registry=registry()).squeeze()
    forces = ["contact_force_1", "contact_force_4"]
    f = result["frequency"].values
    mean_psd = result["psd_mean"].sel(output=forces).values
    np.testing.assert_allclose(
        result["wheel_unloading_m0_mean"].sel(output=forces).values,
        mean_psd @ moment_weights(f, 0),
        rtol=1e-12,
    )
    ratio = result["wheel_unloading_samples"].sel(output=forces).values
    assert ratio.shape == (24, 2) and np.all(ratio > 0) and np.std(ratio[:, 0]) > 0
    assert "fatigue_dirlik_mean" in result and "wheel_unloading_rate_mean" in result


def test_safety_fatigue_example_builds_on_the_german_low_spectrum():
    """The example runs on german-low, whose short-wave content does not jump inside
    the band (xiang2016's branch below 1 m does; user guide, sigma/P0 against speed)."""
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "examples" / "xiang2016" / "safety_fatigue.toml"
    built = uqrail.build_study(uqrail.Study.from_file(path), registry())
    assert built.problems[0].excitation.name == "german-low"
    assert [p.name for p in built.postprocessors] == ["wheel-unloading", "fatigue"]
    assert all(p.sobol for p in built.postprocessors)  # with their Sobol indices
