"""A non-uniform zone in the infinite periodic track: against the periodic track (a zone
equal to it), a long finite FE track with the same defect (its truncation error falling
with its length), the periodic track with point springs at the changed sleepers (the
Woodbury identity), the balance of forces at low frequency, and the refusals."""

import itertools

import numpy as np
import pytest
from uqrail_track import TrackParameters, receptance, receptance_finite, receptance_sets
from uqrail_track.cell import support_stiffness_of
from uqrail_track.models import FiniteFETrack, PeriodicSymplecticTrack
from uqrail_track.zone_chain import receptance_zoned
from uqrail_track.zones import SUPPORT_PARAMETERS, parse_zones, resolve_supports

from uqrail.errors import ValidationError
from uqrail.testing import check_track_model

P = TrackParameters()
F = np.array([0.5, 3.0, 20.0, 47.0, 80.0])
# wheels on a sleeper, mid-bay and near a sleeper, over the zone and off it
X = np.array([0.27, 0.0, -2.4, -18.0, 1.5])
HANGING = [{"sleepers": [0, 1], "factors": {"k_b": 0.0, "c_b": 0.0}}]
SOFT = [{"first": -5, "last": 20, "factors": {"k_b": 0.3, "k_p": 0.5}}]


def _nominal(n_sets=1):
    return {k: np.full(n_sets, getattr(P, k)) for k in SUPPORT_PARAMETERS}


def _zoned(zones, f=F, x=X):
    return receptance_zoned(f, x, P, resolve_supports(parse_zones(zones), _nominal()))[0]


def _rel(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


@pytest.mark.parametrize(
    "zones",
    [
        [{"first": -5, "last": 40, "factors": {"k_b": 1.0}}],
        [{"sleepers": [3, 60], "values": {"k_p": P.k_p}}],
        [{"first": 10, "factors": {"k_p": 1.0}}],  # without end towards the rear
        [{"last": 2, "factors": {"c_b": 1.0}}, {"first": 30, "factors": {"m_s": 1.0}}],
    ],
)
def test_a_zone_equal_to_the_periodic_track_gives_its_receptance(zones):
    got = _zoned(zones)
    assert _rel(got, receptance(F, X, P)) <= 1e-10
    assert np.max(np.abs(got - got.swapaxes(-1, -2))) <= 1e-12 * np.max(np.abs(got))


def test_a_unit_zone_at_many_parameter_sets_equals_the_batched_periodic_track():
    values = {"k_p": P.k_p * np.array([0.8, 1.0, 1.3]), "EI": P.EI * np.array([1.0, 1.2, 0.9])}
    nominal = _nominal(3)
    nominal["k_p"] = values["k_p"]
    supports = resolve_supports(
        parse_zones([{"first": 0, "last": 9, "factors": {"k_b": 1.0}}]), nominal
    )
    got = receptance_zoned(F, X, P, supports, {"EI": values["EI"]})
    assert _rel(got, receptance_sets(F, X, P, values)) <= 1e-10


@pytest.mark.parametrize("zones", [HANGING, SOFT], ids=["hanging", "soft"])
def test_a_defect_agrees_with_a_long_finite_track(zones):
    """The finite track's error against the zone falls with its length (its ends reflect
    less the longer it is), down to round-off."""
    supports = resolve_supports(parse_zones(zones), _nominal())
    f = np.array([20.0, 47.0, 60.0, 80.0])
    x = X[:3]
    got = _zoned(zones, f, x)
    assert _rel(got, receptance(f, x, P)) > 0.05  # the defect matters
    errors = [
        _rel(receptance_finite(f, x, P, n, supports=lambda k: supports.bay_values(k, 0)), got)
        for n in (50, 70, 100, 400)
    ]
    assert errors[0] > 1e-7  # a short track is visibly truncated
    assert all(b < a / 5 for a, b in itertools.pairwise(errors[:3]))
    assert errors[-1] < 1e-10


@pytest.mark.parametrize("zones", [HANGING, SOFT], ids=["hanging", "soft"])
def test_a_finite_zone_is_the_periodic_track_with_springs_at_its_sleepers(zones):
    """Woodbury: the changed supports are point springs of ``Δs_k`` on the periodic rail at
    the zone's sleepers, ``α_z = α_xx − α_xs Δ (I + α_ss Δ)⁻¹ α_sx``."""
    supports = resolve_supports(parse_zones(zones), _nominal())
    xs = (supports.first_bay + np.arange(supports.n_z)) * P.L
    A = receptance(F, np.concatenate([X, xs]), P)
    w = 2.0 * np.pi * F
    delta = support_stiffness_of(w[:, None], {k: v[0][None, :] for k, v in supports.bays.items()})
    delta -= support_stiffness_of(w, vars(P))[:, None]
    n = X.size
    inner = np.eye(xs.size)[None] + A[:, n:, n:] * delta[:, None, :]
    expected = A[:, :n, :n] - A[:, :n, n:] @ (
        delta[:, :, None] * np.linalg.solve(inner, A[:, n:, :n])
    )
    assert _rel(_zoned(zones), expected) <= 1e-10


def test_the_ballast_forces_over_the_zone_balance_the_wheel_load():
    """At 0.01 Hz the ballast under the sleepers of a long soft zone (one sleeper in it
    hanging) carries the unit load on the rail: the rail displacement at every sleeper from
    the zone's receptance, the ballast force from the support's own chain."""
    zones = [
        {"first": -80, "last": 80, "factors": {"k_b": 0.5, "k_f": 0.7}},
        {"sleepers": [1], "factors": {"k_b": 0.0, "c_b": 0.0}},
    ]
    supports = resolve_supports(parse_zones(zones), _nominal())
    sleepers = supports.first_bay + np.arange(supports.n_z)
    f = np.array([0.01])
    x = np.concatenate([[-0.3], sleepers * P.L])  # the wheel mid-bay behind sleeper 0
    alpha = _zoned(zones, f, x)[0]
    w_rail = alpha[1:, 0]  # rail displacement at each sleeper per unit upward load
    w = 2.0 * np.pi * f[0]
    v = {k: val[0] for k, val in supports.bays.items()}
    z_p, z_b, z_f = (
        v[k] + 1j * w * v[c] for k, c in (("k_p", "c_p"), ("k_b", "c_b"), ("k_f", "c_f"))
    )
    d_b = z_b + z_f - w * w * v["m_b"]
    d_s = z_p + z_b - w * w * v["m_s"] - z_b * z_b / d_b
    w_s = z_p * w_rail / d_s
    ballast = z_b * (w_s - z_b * w_s / d_b)  # force in each ballast spring, tension +
    hanging = np.flatnonzero(-sleepers == 1)
    assert np.all(ballast[hanging] == 0)
    # an upward unit load on the rail: the ballast springs are pulled by exactly that load
    # (inertia at 0.01 Hz: ~1e-7 of it)
    assert abs(np.sum(ballast) - 1.0) < 1e-6


def test_the_track_plugins_take_zones():
    zones = HANGING
    periodic = PeriodicSymplecticTrack(zones=zones)
    finite = FiniteFETrack(n_bays=300, zones=zones)
    x = X[:3]
    a = periodic.receptance(F, x)
    assert _rel(a, _zoned(zones, F, x)) == 0
    assert _rel(finite.receptance(F, x), a) < 1e-9
    # an uncertain pad stiffness under the zone: the batch equals each set alone
    k_p = P.k_p * np.array([0.7, 1.2])
    batch = periodic.receptance(F, x, {"k_p": k_p})
    for i in range(2):
        alone = PeriodicSymplecticTrack({"k_p": float(k_p[i])}, zones=zones).receptance(F, x)
        assert _rel(batch[i], alone) <= 1e-12
    assert _rel(finite.receptance(F, x, {"k_p": k_p})[1], batch[1]) < 1e-9


@pytest.mark.parametrize(
    ("zones", "match"),
    [
        ([{"sleepers": [2], "factors": {"k_b": -0.5}}], r"zones\[0\]\.factors\.k_b: .*>= 0"),
        ([{"sleepers": [2], "factors": {"EI": 2.0}}], r"zones\[0\]\.factors\.EI: .*rail"),
        ([{"sleepers": [2], "factors": {"L": 2.0}}], r"zones\[0\]\.factors\.L: .*geometry"),
        ([{"first": 5, "last": 2, "factors": {"k_b": 0.5}}], r"zones\[0\]\.last"),
        ([{"sleepers": [2], "first": 1, "factors": {"k_b": 0.5}}], r"zones\[0\]\.sleepers"),
        ([{"sleepers": [2, 3], "factors": {"k_b": [0.5]}}], r"one per sleeper"),
        ([{"first": 2, "factors": {"k_b": 0.0}}], r"without end must be > 0"),
        ([{"sleepers": [2], "factors": {"m_s": 0.0}}], r"mass factor must be > 0"),
        ([{"sleepers": [2]}], r"zones\[0\]\.factors: a zone changes"),
        ([{"sleepers": [2], "factor": {"k_b": 1}}], r"zones\[0\]\.factor: unknown key"),
        (
            [
                {"first": 0, "last": 9, "values": {"k_b": 1e8}},
                {"sleepers": [4], "values": {"k_b": 0}},
            ],
            r"zones\[1\]\.values\.k_b: zones\[0\]",
        ),
    ],
)
def test_bad_zones_are_refused_naming_the_key(zones, match):
    with pytest.raises(ValueError, match=match):
        parse_zones(zones)


def test_a_zone_off_the_finite_track_is_refused():
    track = FiniteFETrack(n_bays=60, zones=[{"sleepers": [100], "factors": {"k_b": 0.5}}])
    with pytest.raises(ValidationError, match=r"^zones\[0\] changes sleepers 100\.\.100"):
        track.check_positions(X[:3])
    FiniteFETrack(n_bays=300, zones=track.zones).check_positions(X[:3])


FIELD = [
    {
        "parameter": "k_b",
        "first": -3,
        "last": 10,
        "marginal": {"distribution": "lognormal", "std": 0.3},
        "length": 2.0,
    }
]


def test_a_field_factor_has_the_asked_marginal_at_every_sleeper():
    """The user guide's field (lognormal factor, SD 0.25, exponential, 2 m, 95 %) on 61
    sleepers: the factor at every sleeper is ``exp(μ + s G)`` with ``G`` of unit variance,
    so its SD is 0.25 exactly (closed form from the Gaussian field's variance at each
    sleeper, the sum of squares of its linear map of the KL variables), and the sample
    mean, SD and distribution of many draws match the asked law."""
    from scipy import stats

    field = {
        "parameter": "k_p",
        "first": -10,
        "last": 50,
        "marginal": {"distribution": "lognormal", "std": 0.25},
        "length": 2.0,
    }
    f = PeriodicSymplecticTrack(fields=[field]).fields_[0]
    assert f.kl.terms < f.sleepers.size and f.kl.captured < 1.0
    s2 = np.log1p(0.25**2)
    variance = np.sum(f.kl.gaussian(np.eye(f.kl.terms)) ** 2, axis=0)
    sd = np.exp(-s2 / 2 + s2 * variance / 2) * np.sqrt(np.expm1(s2 * variance))
    np.testing.assert_allclose(sd, 0.25, rtol=1e-12)
    n = 100000
    xi = np.random.default_rng(11).standard_normal((n, f.kl.terms))
    g = f.factors(dict(zip(f.germs, xi.T, strict=True)), n)
    law = stats.lognorm(s=np.sqrt(s2), scale=np.exp(-s2 / 2))
    assert law.std() == pytest.approx(0.25) and law.mean() == pytest.approx(1.0)
    # SEs: of the mean, SD / sqrt(n); of the SD, sqrt((m4 / s^4 - 1) / (4 n)) s
    dev = g - g.mean(axis=0)
    kurtosis = np.mean(dev**4, axis=0) / np.mean(dev**2, axis=0) ** 2
    assert np.max(np.abs(g.mean(axis=0) - 1.0)) < 5 * 0.25 / np.sqrt(n)
    se_sd = 0.25 * np.sqrt((kurtosis - 1) / (4 * n))
    assert np.max(np.abs(g.std(axis=0, ddof=1) - 0.25) / se_sd) < 5
    for k in (0, 30, 60):  # the ends and the middle: one sleeper's draws are independent
        assert stats.kstest(g[:, k], law.cdf).pvalue > 1e-3


def test_zoned_tracks_pass_the_track_conformance_checks():
    """Reciprocity, passivity, batching against one set at a time, frequency batching."""
    zones = [*HANGING, {"first": 5, "factors": {"k_p": 0.5}}]
    check_track_model(PeriodicSymplecticTrack, {"zones": zones, "fields": FIELD})
    check_track_model(FiniteFETrack, {"zones": zones, "fields": FIELD, "n_bays": 80})


def test_a_field_sample_agrees_with_the_finite_track_and_scales_the_sleepers():
    periodic = PeriodicSymplecticTrack(fields=FIELD)
    finite = FiniteFETrack(n_bays=300, fields=FIELD)
    germs = periodic.fields_[0].germs
    assert [p.name for p in periodic.parameter_table()][-len(germs) :] == list(germs)
    assert all(p.standard_normal and p.nominal == 0 for p in periodic.parameter_table()[-2:])
    xi = {g: np.random.default_rng(1).standard_normal(2) for g in germs}
    x = X[:3]
    a = periodic.receptance(F, x, xi)
    assert _rel(finite.receptance(F, x, xi), a) < 1e-9
    # the field multiplies k_b of its sleepers, nothing else
    supports = periodic.zone_supports(xi)
    factor = periodic.fields_[0].factors(xi, 2)
    sleepers = -(supports.first_bay + np.arange(supports.n_z))
    inside = (sleepers >= -3) & (sleepers <= 10)
    assert np.allclose(supports.bays["k_b"][:, inside], P.k_b * factor[:, ::-1], rtol=1e-14)
    assert np.all(supports.bays["k_p"] == P.k_p)


def test_frequency_chunks_and_set_batches_give_the_same_receptance():
    nominal = _nominal(3)
    nominal["k_p"] = P.k_p * np.array([0.8, 1.0, 1.2])
    supports = resolve_supports(parse_zones(SOFT), nominal)
    f = np.geomspace(0.5, 80.0, 23)
    whole = receptance_zoned(f, X, P, supports)
    for budget in (30 * 7, 30 * 30):  # a few frequencies, then one set, per batch
        assert _rel(receptance_zoned(f, X, P, supports, budget=budget), whole) <= 1e-14
