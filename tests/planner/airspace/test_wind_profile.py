"""The wind with height: the laws by hand, the layers through every measurement, the same on
numbers and on CasADi symbols, and today's uniform wind without a profile."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import schemas
from planner import ScenarioError, check_request
from planner.airspace.wind_profile import wind_at
from planner.model.scenario import Wind as PlannerWind


def _wind(**fields) -> schemas.Wind:
    return schemas.Wind.model_validate(fields)


def test_no_profile_is_todays_uniform_wind():
    wind = _wind(speed_mps=4.0, from_bearing_deg=90.0)  # from the east: blows west
    for z in (0.0, 3.0, 80.0):
        east, north = wind_at(wind, z)
        assert (east, north) == pytest.approx((-4.0, 0.0), abs=1e-12)
    assert wind_at(PlannerWind(4.0, 90.0), 10.0) == pytest.approx((-4.0, 0.0), abs=1e-12)


def test_the_power_law_by_hand():
    wind = _wind(speed_mps=5.0, from_bearing_deg=180.0, profile={"model": "power_law"})
    _, north = wind_at(wind, 40.0)
    assert north == pytest.approx(5.0 * (40.0 / 10.0) ** 0.143, rel=1e-5)  # the smooth floor
    assert wind_at(wind, 10.0)[1] == pytest.approx(5.0, rel=1e-5)  # the reference height


def test_the_log_law_by_hand():
    profile = {"model": "log_law", "reference_height_m": 10.0, "roughness_length_m": 0.1}
    wind = _wind(speed_mps=6.0, from_bearing_deg=0.0, profile=profile)
    _, north = wind_at(wind, 25.0)
    assert north == pytest.approx(-6.0 * math.log(250.0) / math.log(100.0), rel=1e-5)


def test_near_the_ground_a_law_is_held_finite_and_smooth():
    wind = _wind(speed_mps=5.0, profile={"model": "power_law"})
    z = ca.SX.sym("z")
    _, north = wind_at(wind, z)
    shear = ca.Function("shear", [z], [ca.jacobian(north, z)])
    for height in (-2.0, 0.0, 0.3, 1.0):
        assert np.isfinite(float(shear(height)))
    assert abs(wind_at(wind, 0.0)[1]) > 0.0


LAYERS = {
    "model": "layers",
    "layers": [
        {"height_m": 2.0, "speed_mps": 1.0, "from_bearing_deg": 270.0},
        {"height_m": 20.0, "speed_mps": 6.0, "from_bearing_deg": 300.0},
        {"height_m": 60.0, "speed_mps": 9.0, "from_bearing_deg": 320.0},
    ],
}


def _vector(speed, bearing):
    b = math.radians(bearing)
    return (-speed * math.sin(b), -speed * math.cos(b))


def test_layers_pass_through_every_measurement_and_hold_beyond():
    wind = _wind(profile=LAYERS)
    for layer in LAYERS["layers"]:
        expected = _vector(layer["speed_mps"], layer["from_bearing_deg"])
        assert wind_at(wind, layer["height_m"]) == pytest.approx(expected, abs=1e-12)
    assert wind_at(wind, 0.0) == pytest.approx(_vector(1.0, 270.0))
    assert wind_at(wind, 500.0) == pytest.approx(_vector(9.0, 320.0))


@settings(max_examples=50)
@given(st.floats(-10.0, 100.0))
def test_numbers_and_symbols_give_one_wind(height):
    z = ca.SX.sym("z")
    for profile in (LAYERS, {"model": "power_law"}, {"model": "log_law"}):
        fields = (
            {"profile": profile} if profile is LAYERS else {"speed_mps": 5.0, "profile": profile}
        )
        wind = _wind(**fields)
        symbolic = ca.Function("w", [z], list(wind_at(wind, z)))
        got = [float(v) for v in symbolic(height)]
        assert got == pytest.approx(list(wind_at(wind, height)), abs=1e-9)


def test_layers_between_two_measurements_stay_between_them():
    wind = _wind(profile=LAYERS)
    heights = np.linspace(2.0, 20.0, 50)
    east, _ = wind_at(wind, heights)
    low, high = _vector(1.0, 270.0)[0], _vector(6.0, 300.0)[0]
    assert np.all(np.diff(east) * np.sign(high - low) >= -1e-12)


@pytest.mark.parametrize(
    "wind,words",
    [
        ({"speed_mps": 3.0, "profile": LAYERS}, "not both"),
        (
            {
                "profile": {
                    "model": "layers",
                    "layers": [
                        {"height_m": 20.0, "speed_mps": 1.0, "from_bearing_deg": 0.0},
                        {"height_m": 5.0, "speed_mps": 2.0, "from_bearing_deg": 0.0},
                    ],
                }
            },
            "must rise",
        ),
        (
            {"profile": {"model": "log_law", "reference_height_m": 1.0, "roughness_length_m": 1.5}},
            "above the roughness",
        ),
    ],
)
def test_a_profile_that_does_not_fit_is_refused_on_the_wind(wind, words):
    with pytest.raises(ScenarioError) as caught:
        check_request({"payload": {"mass_kg": 0.85}, "environment": {"wind": wind}})
    assert caught.value.loc == "environment.wind" and words in caught.value.message
