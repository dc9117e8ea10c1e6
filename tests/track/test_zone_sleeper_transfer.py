"""Quantities under the sleepers of a zoned track: the infinite track with a hanging
sleeper against the long finite FE track with the same zone, the hanging sleeper carrying
nothing, and the static balance of the ballast forces over a soft zone. Sleeper ``n``
stands at ``x = −n L``."""

import numpy as np
import pytest
from uqrail_track.models import FiniteFETrack, PeriodicSymplecticTrack

FREQS = np.geomspace(0.5, 80.0, 8)  # Hz
QUANTITIES = ("pad_force", "sleeper_displacement", "ballast_force")
HANGING = [{"sleepers": [2], "factors": {"k_b": 0.0, "c_b": 0.0}}]
SOFT = [{"first": 1, "last": 6, "factors": {"k_p": 0.3, "k_b": 0.5}}]


def requests(sleepers):
    return [(q, int(k)) for q in QUANTITIES for k in sleepers]


def max_rel(a, b):
    """Largest difference relative to the largest entry of each quantity's block."""
    return max(
        float(np.max(np.abs(x - y)) / np.max(np.abs(y)))
        for x, y in zip(np.split(a, 3, axis=-2), np.split(b, 3, axis=-2), strict=True)
    )


def test_a_zone_lists_its_sleepers():
    assert PeriodicSymplecticTrack(zones=HANGING).listed_sleepers() == (2,)
    assert PeriodicSymplecticTrack(zones=SOFT).listed_sleepers() == (1, 2, 3, 4, 5, 6)
    assert PeriodicSymplecticTrack().listed_sleepers() == ()


@pytest.mark.parametrize(
    ("zones", "fields", "listed"),
    [
        ([{"first": 5, "factors": {"k_b": 4.0}}], None, (5,)),  # a transition to the rear
        ([{"last": -2, "factors": {"k_b": 4.0}}], None, (-2,)),  # and one ahead
        ([{"sleepers": [2, 5], "factors": {"k_b": 0.0}}], None, (2, 5)),
        (  # the transition example: a ramp 10..19, the stiff track from 20 on
            [
                {"first": 10, "last": 19, "factors": {"k_b": 2.0}},
                {"first": 20, "factors": {"k_b": 4.0}},
            ],
            None,
            tuple(range(10, 21)),
        ),
        (
            [{"sleepers": [12], "factors": {"k_b": 0.0}}],
            [
                {
                    "parameter": "k_p",
                    "first": -3,
                    "last": 9,
                    "marginal": {"distribution": "lognormal", "std": 0.2},
                    "length": 2.0,
                }
            ],
            (*range(-3, 10), 12),
        ),
    ],
    ids=["rear-transition", "ahead-transition", "gaps", "ramp-and-transition", "field-and-zone"],
)
def test_the_listed_sleepers_are_those_in_a_zone_or_field(zones, fields, listed):
    """Against each zone's own definition (``Zone.covers``) and each field's range, among
    the sleepers with a support of their own: the sleeper beside an open zone's boundary,
    which keeps the track's support, is not listed."""
    track = PeriodicSymplecticTrack(zones=zones, fields=fields)
    assert track.listed_sleepers() == listed
    supports = track.zone_supports()
    explicit = -(supports.first_bay + np.arange(supports.n_z))
    for k in explicit:
        inside = any(z.covers(np.array([k]))[0] for z in track.zones_) or any(
            f.first <= k <= f.last for f in track.fields_
        )
        assert (int(k) in listed) == inside, k


def test_a_hanging_sleeper_passes_nothing_to_the_ballast():
    x = np.array([0.3, -1.5])
    sleepers = [1, 2, 3]
    periodic = PeriodicSymplecticTrack(zones=HANGING).transfer(FREQS, x, requests(sleepers))
    finite = FiniteFETrack(n_bays=300, zones=HANGING).transfer(FREQS, x, requests(sleepers))
    ballast = np.split(periodic, 3, axis=-2)[2]
    pad = np.split(periodic, 3, axis=-2)[0]
    assert np.max(np.abs(ballast[:, 1])) < 1e-12 * np.max(np.abs(pad))
    assert np.max(np.abs(ballast[:, [0, 2]])) > 0.05 * np.max(np.abs(pad))  # neighbours carry
    assert max_rel(periodic, finite) < 1e-8
    # the uniform track gives another answer: the zone's supports are the ones used
    uniform = PeriodicSymplecticTrack().transfer(FREQS, x, requests(sleepers))
    assert max_rel(uniform, periodic) > 1e-2


def test_static_ballast_forces_over_a_soft_zone_carry_the_load():
    ks = np.arange(-60, 61)
    t = PeriodicSymplecticTrack(zones=SOFT).transfer(
        np.array([0.01]), np.array([-2.0]), requests(ks)
    )
    ballast = np.split(t[0, :, 0], 3)[2]
    assert abs(ballast.sum() + 1.0) < 1e-6  # an upward unit force: the supports in tension


def test_the_supports_of_many_bays_are_those_of_each_bay():
    """``ZoneSupports.at_bays`` (all sets and bays at once) against ``bay_values`` (one bay
    of one set), inside a ramp, on both sides of it and far beyond, over parameter sets."""
    track = PeriodicSymplecticTrack(
        zones=[{"first": 2, "last": 5, "factors": {"k_p": [0.2, 0.4, 0.6, 0.8]}}]
    )
    values = {"k_p": np.array([0.7, 1.0, 1.4]) * 1.2e8, "k_b": np.array([2e8, 4e8, 6e8])}
    supports = track.zone_supports(values)
    bays = [*range(-9, 4), -400, 400]
    many = supports.at_bays(bays)
    for s in range(3):
        for j, k in enumerate(bays):
            one = supports.bay_values(k, s)
            assert {n: many[n][s, j] for n in one} == one
    assert len({many["k_p"][0, j] for j in range(len(bays))}) > 2  # the ramp is seen
