"""Zones and random fields of the track in studies: Monte Carlo against collocation for an
uncertain zone and for a random field, the field's KL variables taken by every
non-intrusive method and refused by galerkin-pce, and each bad input refused when the
study is built (one message naming the key, exit 2, nothing written)."""

from pathlib import Path

import numpy as np
import pytest

import uqrail
from uqrail.cli import main

STUDY = """
[study]
seed = 7
[vehicle]
name = "vehicle10"
[track]
name = "{track}"
{track_settings}
[excitation]
name = "xiang2016"
[operating]
speed = 240
[frequency]
values = [0.8, 6.0, 40.0, 70.0]
[output]
responses = ["carbody_acc_I", "contact_force_1", "contact_force_3"]
{uncertain}
[method]
{method}
"""
# a voided sleeper under the third wheelset (18 m behind the first: sleeper 33)
HANGING = """
[[track.zones]]
sleepers = [33]
factors = { k_b = 0.0, c_b = 0.0 }
"""
BALLAST = """
[[uncertain]]
parameter = "track.k_b"
distribution = "uniform"
lower = 3.0e8
upper = 6.6e8
"""
# a lognormal ballast field along the bogie, smooth and long-correlated: three KL terms
FIELD = """
[[track.fields]]
parameter = "k_b"
first = 25
last = 45
marginal = { distribution = "lognormal", std = 0.3 }
correlation = "squared-exponential"
length = 8.0
"""


def _text(settings="", uncertain="", method='name = "deterministic"', track="periodic-symplectic"):
    return STUDY.format(track=track, track_settings=settings, uncertain=uncertain, method=method)


def _run(settings, uncertain, method):
    return uqrail.run_study(uqrail.Study.from_text(_text(settings, uncertain, method)))


def _agree(mc, ref):
    gap = np.abs(mc["psd_mean"].values - ref["psd_mean"].values)
    assert np.all(gap <= 4.0 * mc["psd_mean_sem"].values)


def test_the_zone_changes_the_wheel_over_it():
    plain = _run("", "", 'name = "deterministic"')
    zoned = _run(HANGING, "", 'name = "deterministic"')
    force = {
        r: np.ravel(zoned["psd"].sel(output=r).values)
        for r in ("contact_force_1", "contact_force_3")
    }
    base = {r: np.ravel(plain["psd"].sel(output=r).values) for r in force}
    change = {r: np.max(np.abs(force[r] / base[r] - 1)) for r in force}
    assert change["contact_force_3"] > 0.05  # the wheel over the voided sleeper
    assert change["contact_force_1"] < change["contact_force_3"] / 10


def test_monte_carlo_agrees_with_collocation_for_an_uncertain_zone():
    mc = _run(HANGING, BALLAST, 'name = "monte-carlo"\nsamples = 200\nrule = "random"')
    ref = _run(HANGING, BALLAST, 'name = "collocation"\norder = 5')
    _agree(mc, ref)
    assert np.max(ref["psd_cv"].values) > 0.02


def test_a_random_field_enters_every_non_intrusive_method():
    built = uqrail.build_study(uqrail.Study.from_text(_text(FIELD, "", 'name = "monte-carlo"')))
    names = built.problems[0].parameters.names
    assert names == tuple(f"track.field_k_b[{j}]" for j in range(len(names)))
    assert 2 <= len(names) <= 5
    mc = _run(FIELD, "", 'name = "monte-carlo"\nsamples = 300\nrule = "random"')
    ref = _run(FIELD, "", 'name = "collocation"\norder = 3\nsparse = true')
    _agree(mc, ref)
    regression = _run(
        FIELD, "", 'name = "regression-pce"\nmax_degree = 3\nsamples = 120\nloo_threshold = 0.05'
    )
    scale = np.max(ref["psd_mean"].values, axis=-1, keepdims=True)
    assert np.max(np.abs(regression["psd_mean"].values - ref["psd_mean"].values) / scale) < 0.02
    # with uncertain pads on top: the field's variables follow the [[uncertain]] ones
    pads = '[[uncertain]]\nparameter = "track.k_p"\ndistribution = "lognormal"\nstd = 3e7\n'
    both = uqrail.build_study(uqrail.Study.from_text(_text(FIELD, pads, 'name = "monte-carlo"')))
    assert both.problems[0].parameters.names == ("track.k_p", *names)


def test_deterministic_runs_the_field_at_its_median():
    det = uqrail.build_study(uqrail.Study.from_text(_text(FIELD)))
    assert det.problems[0].parameters.dimension == 0


def _cli(tmp_path, capsys, text):
    study = tmp_path / "study.toml"
    study.write_text(text)
    out = tmp_path / "out.nc"
    code = main(["run", str(study), "-o", str(out)])
    assert not out.exists() and not list(tmp_path.glob("*.nc"))
    return code, capsys.readouterr().err


@pytest.mark.parametrize(
    ("settings", "uncertain", "method", "track", "key"),
    [
        (  # a zone off the finite track
            "n_bays = 60\n" + HANGING.replace("[33]", "[300]"),
            "",
            'name = "deterministic"',
            "finite-fe",
            "track.zones[0]: zones[0] changes sleepers 300..300",
        ),
        (  # a field alone off the finite track: named by its own key
            "n_bays = 60\n"
            + FIELD.replace("first = 25", "first = 20").replace("last = 45", "last = 95"),
            "",
            'name = "deterministic"',
            "finite-fe",
            "track.fields[0]: fields[0] covers sleepers 20..95",
        ),
        (  # a negative fraction
            HANGING.replace("k_b = 0.0", "k_b = -0.3"),
            "",
            'name = "deterministic"',
            "periodic-symplectic",
            "zones[0].factors.k_b",
        ),
        (  # a correlation length <= 0
            FIELD.replace("length = 8.0", "length = 0.0"),
            "",
            'name = "monte-carlo"',
            "periodic-symplectic",
            "track.fields[0].length: 'periodic-symplectic' rejected its settings: fields[0]",
        ),
        (  # a field on a parameter that is not per sleeper
            FIELD.replace('"k_b"', '"EI"'),
            "",
            'name = "monte-carlo"',
            "periodic-symplectic",
            "track.fields[0].parameter: 'periodic-symplectic' rejected",
        ),
        (  # an uncertain bay length
            HANGING,
            '[[uncertain]]\nparameter = "track.L"\ndistribution = "uniform"\n'
            "lower = 0.5\nupper = 0.6\n",
            'name = "monte-carlo"',
            "periodic-symplectic",
            "uncertain[0].parameter",
        ),
        (  # a KL variable restated as uncertain
            FIELD,
            '[[uncertain]]\nparameter = "track.field_k_b[0]"\ndistribution = "normal"\nstd = 1.0\n',
            'name = "monte-carlo"',
            "periodic-symplectic",
            "uncertain[0].parameter: track.field_k_b[0] is a KL variable",
        ),
        (  # a KL variable correlated with another parameter
            FIELD,
            BALLAST + '[correlation]\nparameters = ["track.k_b", "track.field_k_b[0]"]\n'
            "matrix = [[1.0, 0.5], [0.5, 1.0]]\n",
            'name = "monte-carlo"',
            "periodic-symplectic",
            "correlation.parameters: track.field_k_b[0] is a KL variable",
        ),
        (  # zones and a field that together span more bays than a zone may
            FIELD + HANGING.replace("[33]", "[-5000]"),
            "",
            'name = "deterministic"',
            "periodic-symplectic",
            "track.zones: 'periodic-symplectic' rejected its settings: zones and fields span",
        ),
        (  # a finite track too short for the contacts
            "n_bays = 20\n",
            "",
            'name = "deterministic"',
            "finite-fe",
            "track.n_bays: n_bays = 20: a finite track of 20 bays",
        ),
        (  # galerkin-pce, which the field's variables do not enter affinely
            FIELD,
            "",
            'name = "galerkin-pce"',
            "periodic-symplectic",
            "'collocation' or 'monte-carlo'",
        ),
    ],
    ids=[
        "zone-off-track",
        "field-off-track",
        "negative",
        "length",
        "not-per-sleeper",
        "L",
        "germ",
        "germ-correlated",
        "zones-and-fields-span",
        "short-finite-track",
        "galerkin",
    ],
)
def test_bad_input_is_refused_before_anything_is_written(
    tmp_path, capsys, settings, uncertain, method, track, key
):
    code, err = _cli(tmp_path, capsys, _text(settings, uncertain, method, track))
    assert code == 2
    assert key in err
    assert len([line for line in err.splitlines() if "error" in line]) == 1


@pytest.mark.parametrize("name", ["hanging_sleeper", "transition", "random_pads"])
def test_the_example_studies_build(name):
    path = Path(__file__).resolve().parents[2] / "examples" / "track" / f"{name}.toml"
    built = uqrail.build_study(uqrail.Study.from_file(path))
    assert built.problems[0].model.track.zoned
