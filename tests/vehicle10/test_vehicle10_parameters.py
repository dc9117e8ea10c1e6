"""Parameter table and validation of the 10-DOF vehicle."""

import numpy as np
import pytest
from uqrail_vehicle10 import (
    PARAMETER_NAMES,
    VEHICLE_PARAMETERS,
    broadcast_parameters,
    nominal_values,
    resolve_parameters,
    validate_overrides,
    vehicle_matrices,
)

# Table 1 of the seed paper, typed in again here (J in kg m2, see PHYSICS.md errata).
TABLE_1 = {
    "M_c": (34e3, "kg"),
    "J_c": (2.277e6, "kg m2"),
    "M_t": (3000.0, "kg"),
    "J_t": (2710.0, "kg m2"),
    "M_w": (1400.0, "kg"),
    "l_t": (1.2, "m"),
    "l_c": (9.0, "m"),
    **{f"k_t[{i}]": (1100e3, "N m-1") for i in range(1, 5)},
    **{f"c_t[{i}]": (12e3, "N s m-1") for i in range(1, 5)},
    **{f"k_c[{j}]": (800e3, "N m-1") for j in (1, 2)},
    **{f"c_c[{j}]": (160e3, "N s m-1") for j in (1, 2)},
}


def test_table_matches_paper():
    for name, (value, units) in TABLE_1.items():
        spec = VEHICLE_PARAMETERS[name]
        assert spec.nominal == value
        assert spec.units == units
        assert spec.description
    # the only extra parameter is the (assumed) carbody half-length
    assert set(PARAMETER_NAMES) - set(TABLE_1) == {"l_body"}
    assert VEHICLE_PARAMETERS["l_body"].nominal == 12.5
    assert "not given" in VEHICLE_PARAMETERS["l_body"].description.lower()


def test_spec_is_a_tuple_and_table_read_only():
    nominal, units, description = VEHICLE_PARAMETERS["M_c"]
    assert (nominal, units) == (34e3, "kg")
    assert isinstance(description, str)
    with pytest.raises(TypeError):
        VEHICLE_PARAMETERS["M_c"] = VEHICLE_PARAMETERS["M_w"]  # type: ignore[index]


def test_nominal_and_resolve():
    nom = nominal_values()
    assert list(nom) == list(PARAMETER_NAMES)
    res = resolve_parameters({"k_t[3]": 2e6})
    assert res["k_t[3]"] == 2e6
    assert all(res[n] == nom[n] for n in PARAMETER_NAMES if n != "k_t[3]")


@pytest.mark.parametrize(
    ("bad", "suggestion"),
    [
        ("kt[1]", "'k_t[1]'"),
        ("k_t[5]", "'k_t["),
        ("M_C", "'M_c'"),
        ("J_T", "'J_t'"),
        ("c_c1", "'c_c[1]'"),
        ("lbody", "'l_body'"),
        ("k_c[1 ]", "'k_c[1]'"),
    ],
)
def test_unknown_name_suggests_closest(bad, suggestion):
    with pytest.raises(ValueError, match="did you mean") as info:
        validate_overrides({bad: 1.0})
    assert suggestion in str(info.value).split("did you mean")[1]
    assert repr(bad) in str(info.value)


def test_unknown_name_without_close_match_lists_names():
    with pytest.raises(ValueError, match="valid names") as info:
        validate_overrides({"zzzzzzzzzz": 1.0})
    assert "k_t[1]" in str(info.value)


@pytest.mark.parametrize(
    "value",
    [
        0.0,
        -1.0,
        np.nan,
        np.inf,
        -np.inf,
        np.array([1.0, 2.0, -3.0]),
        np.array([1.0, np.nan]),
        np.array([np.nan, 1.0]),
        np.array([[1.0, np.inf]]),
        np.array([-np.inf, 2.0]),
        np.array(np.nan),
    ],
)
@pytest.mark.parametrize("name", ["M_c", "M_w", "J_c", "k_t[2]", "c_c[1]", "l_t"])
def test_non_positive_or_non_finite_rejected(name, value):
    with pytest.raises(ValueError, match=name.replace("[", r"\[").replace("]", r"\]")):
        validate_overrides({name: value})


def test_non_positive_mass_rejected_by_assembly():
    with pytest.raises(ValueError, match="M_w"):
        vehicle_matrices({"M_w": -1400.0})
    with pytest.raises(ValueError, match="M_c"):
        vehicle_matrices({"M_c": 0.0})


@pytest.mark.parametrize("value", ["abc", 1 + 2j, True, None, np.array([])])
def test_non_numeric_rejected(value):
    with pytest.raises((TypeError, ValueError), match="M_t"):
        validate_overrides({"M_t": value})


def test_arrays_converted_and_copied():
    src = np.array([1.0e6, 1.2e6], dtype=np.float32)
    out = validate_overrides({"k_t[1]": src, "M_c": 30000})
    assert out["k_t[1]"].dtype == np.float64
    assert isinstance(out["M_c"], float)
    src[0] = -1.0
    assert out["k_t[1]"][0] == pytest.approx(1.0e6)


def test_broadcast_shapes():
    arrays, shape = broadcast_parameters({"k_t[1]": np.ones(3), "M_c": np.ones((2, 1))})
    assert shape == (2, 3)
    assert all(a.shape == (2, 3) for a in arrays.values())
    with pytest.raises(ValueError, match="broadcast"):
        broadcast_parameters({"k_t[1]": np.ones(3), "M_c": np.ones(4)})
