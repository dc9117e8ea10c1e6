"""The core's vehicle–track coupling, checked against hand assembly and statics."""

import numpy as np
import pytest
from uqrail_vehicle10.model import Vehicle10

import uqrail
from uqrail.contact import LinearHertzContact
from uqrail.coupling import CoupledVehicleTrack
from uqrail.interfaces import TrackModel


class SpringTrack(TrackModel):
    """Each contact on its own spring of stiffness ``k`` (0 = rigid)."""

    name = "test-springs"
    description = "independent support springs"

    def __init__(self, k: float = 0.0):
        self.k = k

    def _receptance(self, frequency, positions):
        n = positions.size
        value = 0.0 if self.k == 0 else 1.0 / self.k
        return np.broadcast_to(value * np.eye(n), (frequency.size, n, n)).astype(complex)


def test_contact_stiffness_conventions():
    wheelset_load = 111834.0
    per_wheel = LinearHertzContact(load="wheel").stiffness(np.array([wheelset_load]))[0]
    per_set = LinearHertzContact(load="wheelset").stiffness(np.array([wheelset_load]))[0]
    assert per_wheel == pytest.approx(2 * 1.5 * (wheelset_load / 2) ** (1 / 3) / 5.135e-8)
    assert per_set == pytest.approx(1.5 * wheelset_load ** (1 / 3) / 5.135e-8)
    assert per_wheel / per_set == pytest.approx(2 ** (2 / 3))


def test_rigid_track_equals_hand_assembly():
    vehicle = Vehicle10()
    model = CoupledVehicleTrack(vehicle, SpringTrack(0.0))
    f = np.array([0.7, 3.0, 12.0])
    system = model.system(f, outputs=["carbody_acc_I", "contact_force_2"])
    m, c, k = vehicle.matrices(vehicle.merged_values({}))
    kh = LinearHertzContact().stiffness(vehicle.static_contact_loads(vehicle.merged_values({})))
    w = 2 * np.pi * f[:, None, None]
    d = k + 1j * w * c - w**2 * m
    d[:, range(6, 10), range(6, 10)] += kh
    np.testing.assert_allclose(system.stiffness, d, rtol=1e-12)
    b = np.zeros((3, 10, 4))
    b[:, range(6, 10), range(4)] = kh
    np.testing.assert_allclose(system.input_matrix, b, rtol=1e-12)


def test_series_track_spring_softens_the_contact():
    kt = 5.0e8
    model = CoupledVehicleTrack(Vehicle10(), SpringTrack(kt))
    ke = model.contact_stiffness(np.array([1.0]))[0]
    kh = LinearHertzContact().stiffness(np.full(4, 111834.0))
    np.testing.assert_allclose(np.diag(ke).real, kh * kt / (kh + kt), rtol=1e-12)


@pytest.mark.parametrize("kt", [0.0, 2.0e8])
def test_vehicle_follows_a_uniform_quasi_static_irregularity(kt):
    model = CoupledVehicleTrack(Vehicle10(), SpringTrack(kt))
    f = np.array([1e-4])
    system = model.system(
        f, outputs=["carbody_disp_I", "carbody_disp_III", "wheelset_disp_3", "contact_force_1"]
    )
    y = system.pseudo_response(np.ones((1, 4, 1)))[0, :, 0]
    # a uniform slow rise lifts the whole vehicle rigidly; the rail spring then carries
    # the static weight, unchanged: the dynamic contact force vanishes
    np.testing.assert_allclose(y[:3], 1.0, atol=1e-6)
    assert abs(y[3]) < 1e-3 * 1.0e8


def test_affine_in_vehicle_parameters():
    model = CoupledVehicleTrack(Vehicle10(), SpringTrack(3.0e8))
    f = np.geomspace(0.5, 80, 9)
    base, (dk,) = model.affine_terms(f, ["k_t[2]"])
    shifted = model.system(f, {"k_t[2]": 1.3e6})
    np.testing.assert_allclose(
        shifted.stiffness, base.stiffness + 0.2e6 * dk.stiffness, rtol=1e-12, atol=1e-3
    )
    assert "k_t[2]" in model.affine_parameters and "l_c" not in model.affine_parameters


def test_closed_form_affine_terms_equal_the_generic_difference_quotients():
    """The coupled model's affine_terms (from the vehicle's M, C, K and rows) against
    the generic one (a whole coupled system per parameter), every affine parameter,
    every output including the contact forces."""
    from uqrail.interfaces import StructuralModel

    model = CoupledVehicleTrack(Vehicle10(), SpringTrack(3.0e8))
    f = np.geomspace(0.5, 80, 9)
    names = sorted(model.affine_parameters)
    outputs = [o.name for o in model.output_table()]
    _, closed = model.affine_terms(f, names, outputs)
    _, generic = StructuralModel.affine_terms(model, f, names, outputs)
    for name, a, b in zip(names, closed, generic, strict=True):
        for field in ("stiffness", "input_matrix", "output_matrix", "feedthrough"):
            x, y = getattr(a, field), getattr(b, field)
            x = np.zeros(1) if x is None else x
            y = np.zeros(1) if y is None else y
            scale = max(float(np.abs(y).max()), 1.0)
            assert np.abs(x - y).max() <= 1e-13 * scale, (name, field)
        assert np.any(a.stiffness != 0), name
    with pytest.raises(uqrail.ValidationError, match="affinely"):
        model.affine_terms(f, ["l_c"])


class RowsOfMass(Vehicle10):
    """Output rows that depend on an affine parameter (an output scaled by M_c)."""

    name = "rows-of-mass"

    def output_rows(self, outputs, values):
        rows = super().output_rows(outputs, values)
        return rows * (values["M_c"] / 34000.0)[..., None, None]


class UnbatchedRows(Vehicle10):
    """Output rows returned without the batch axis (they do not depend on the values)."""

    name = "unbatched-rows"

    def output_rows(self, outputs, values):
        return super().output_rows(outputs, {})


@pytest.mark.parametrize("vehicle", [RowsOfMass(), UnbatchedRows()], ids=lambda v: v.name)
def test_closed_form_affine_terms_with_rows_that_depend_on_a_parameter_or_are_unbatched(vehicle):
    from uqrail.interfaces import StructuralModel

    model = CoupledVehicleTrack(vehicle, SpringTrack(3.0e8))
    f = np.geomspace(0.5, 80, 5)
    names = ["M_c", "k_t[1]"]
    outputs = ["carbody_acc_I", "carbody_acc_III", "contact_force_2"]
    _, closed = model.affine_terms(f, names, outputs)
    _, generic = StructuralModel.affine_terms(model, f, names, outputs)
    for a, b in zip(closed, generic, strict=True):
        for field in ("stiffness", "output_matrix"):
            x, y = getattr(a, field), getattr(b, field)
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-12 * max(np.abs(y).max(), 1.0))
    moved = np.any(closed[0].output_matrix != 0)
    assert moved == isinstance(vehicle, RowsOfMass)
    batched = model.system(f, {"M_c": np.array([3.0e4, 4.0e4])}, outputs)
    assert batched.output_matrix.shape == (2, 5, 3, 10)
