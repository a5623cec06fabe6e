"""Table 1 as data, parameter validation, units."""

import dataclasses
import math

import pytest

from wig_gym.physics import HEIGHTS, TABLE1, X113, VehicleParams, table_derivatives, trim
from wig_gym.physics.table import column


def test_table_matches_the_clean_reading_of_the_note():
    # Values typed from the note's Table 1 (clean reading in issue 2), not from the code.
    assert HEIGHTS == (math.inf, 1.0, 0.4, 0.168, 0.084)
    assert column(0.168) == {
        "CL0": 0.9, "CD0": 0.06, "CLa": 5.6, "CLh": -1.1, "CDa": 0.82, "CDh": 0.005,
        "Cma": -0.85, "Cmh": 0.100, "Cmad": -1.11, "Cmq": -4.44,
    }
    assert TABLE1["CLh"] == (0, -0.035, -0.35, -1.1, -2.9)
    assert TABLE1["Cmh"] == (0, 0.003, 0.055, 0.100, 0.210)
    with pytest.raises(TypeError):
        TABLE1["CLa"] = (1, 2, 3, 4, 5)  # read-only mapping


@pytest.mark.parametrize("i", range(5))
def test_interpolation_passes_through_every_column(i):
    d = table_derivatives(HEIGHTS[i])
    for name, row in TABLE1.items():
        assert d[name] == pytest.approx(row[i], abs=1e-12), name


def test_interpolation_is_shape_preserving_between_columns():
    import numpy as np

    hs = np.geomspace(0.084, 50, 400)
    cla = np.array([table_derivatives(float(h))["CLa"] for h in hs])
    clh = np.array([table_derivatives(float(h))["CLh"] for h in hs])
    assert np.all(np.diff(cla) <= 1e-12)  # C_La falls monotonically with height
    assert np.all(np.diff(clh) >= -1e-12)  # |C_Lh| falls monotonically with height
    cda = np.array([table_derivatives(float(h))["CDa"] for h in hs])
    assert cda.max() <= 0.86 + 1e-12 and cda.min() >= 0.70 - 1e-12  # no overshoot


def test_units_follow_the_nomenclature():
    p = X113
    assert p.v_n == pytest.approx(math.sqrt(p.wing_loading / (p.rho / 2)))
    assert p.t_n == pytest.approx(p.v_n / p.g)
    assert p.s_n == pytest.approx(p.v_n**2 / p.g)
    # mu = 2W/(rho S g c)  <=>  c = 2 (W/S) / (rho g mu)
    assert p.chord == pytest.approx(2 * p.wing_loading / (p.rho * p.g * p.mu))
    # The default is an X-113-sized craft: chord ~1.9 m, cruise 80-100 km/h.
    assert 1.5 < p.chord < 2.5
    assert 80 < p.v_ref * p.v_n * 3.6 < 100


@pytest.mark.parametrize(
    ("field", "value"),
    [("mu", 0.0), ("mu", -3.0), ("mu", math.nan), ("mu", math.inf), ("iy_over_c", 0.0),
     ("iy_over_c", math.nan), ("thrust_max", -0.1), ("cm_de", 0.2), ("wing_loading", 0.0),
     ("rho", math.inf), ("stall_width", 0.0), ("mu", "30"), ("cm_de", -0.05)],
)
def test_bad_parameters_raise_naming_the_parameter(field, value):
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(X113, **{field: value})


@pytest.mark.parametrize("h", [0.0, -0.1, math.nan, math.inf, "0.3"])
def test_trim_rejects_bad_heights(h):
    with pytest.raises(ValueError, match="h_over_c"):
        trim(h)


def test_trim_reports_when_no_trim_exists():
    with pytest.raises(ValueError, match="throttle"):
        trim(5.0, gamma=math.radians(15))  # climbing at 15 deg needs more than full thrust
    weak = VehicleParams(cl_de=0.05, cm_de=-0.2, elevator_limit=0.02)
    with pytest.raises(ValueError, match="elevator"):
        trim(0.084, weak)
    with pytest.raises(ValueError, match="cl"):
        trim(0.3, cl=-1.0)
