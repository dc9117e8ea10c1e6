"""``examples/sdof/distribution_convergence.py``: collocation against the closed form
converges geometrically for bounded laws of the stiffness and stalls for a normal one,
as the user guide states."""

import importlib.util
from pathlib import Path

import pytest

import uqrail
from uqrail.errors import ValidationError

SCRIPT = Path(__file__).resolve().parents[2] / "examples" / "sdof" / "distribution_convergence.py"


@pytest.fixture(scope="module")
def example():
    spec = importlib.util.spec_from_file_location("distribution_convergence", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def base(example):
    return uqrail.build_study(uqrail.Study.from_file(example.STUDY)).problems[0]


@pytest.mark.parametrize("name", ["semicircle", "uniform"])
def test_bounded_laws_converge_geometrically(example, base, name):
    law = example.laws(1.0e4, 0.20)[name]
    sd_errors = [example.errors(base, law, order)[1] for order in (4, 8, 12)]
    # each four orders gain more than a decade
    assert sd_errors[1] < 0.1 * sd_errors[0] and sd_errors[2] < 0.1 * sd_errors[1]
    assert sd_errors[2] < 1e-4


def test_a_normal_stiffness_stalls_and_high_orders_are_refused(example, base):
    law = example.laws(1.0e4, 0.20)["normal"]
    sd_errors = [example.errors(base, law, order)[1] for order in (4, 8)]
    assert min(sd_errors) > 0.3  # the far tail sets the SD at low frequencies
    with pytest.raises(ValidationError, match="outside the model's admissible"):
        example.errors(base, law, 12)


def test_the_reference_matches_the_closed_form_at_a_point_law(example, base):
    """A law narrow enough to be a point: the reference is the closed-form PSD there."""
    from uqrail_sdof.closed_form import response_psd

    law = example.laws(1.0e4, 1e-9)["uniform"]
    model = base.model.nominal_values()
    mean, sd = example.reference(base.frequency.values, law, model, 1.0)
    exact = response_psd(base.frequency.values, model["m"], model["k"], model["c"], 1.0)
    assert abs(mean - exact).max() < 1e-8 * exact.max()
    assert sd.max() < 1e-6 * exact.max()
