"""The lean re-plan (planner.replan.lean): the flight loop's setpoints are the full re-plan's
numbers, and what it leaves out gives the full re-plan's figures when asked.

Speed is measured in bench/replan/bench_replan.py, never here.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planner.replan.lean import FLIGHT_KEYS

NODES = {"approach": 12, "release": 4, "recovery": 12}
REQUESTS = {
    "immediate": {"payload": {"mass_kg": 0.85}},
    "pump": {"payload": {"mass_kg": 0.85, "release": {"model": "pump", "flow_kg_per_s": 2.0}}},
    # The stuck-payload branch: its own sampled trajectory goes to the loop as well.
    "failsafe": {"payload": {"mass_kg": 0.85}, "safety": {"failsafe": "stuck_payload"}},
}


def _request(name: str) -> dict:
    return {
        **REQUESTS[name],
        "environment": {"wind": {"speed_mps": 3.0, "from_bearing_deg": 135.0}},
        "constraints": {"heading_deg": 20.0},
        "nodes": NODES,
        "risk": {"samples": 0},
    }


@pytest.fixture(scope="module")
def plans(planner):
    out = {}
    for name in REQUESTS:
        result = planner.plan(_request(name))
        assert result.status == "optimal", result.reason
        out[name] = result
    return out


def _state(result, seconds):
    sample = min(result.to_dict()["trajectory"], key=lambda s: abs(s["t_s"] - seconds))
    return {k: sample[k] for k in ("position_m", "velocity_mps", "pitch_rad")}


def _without_wall_time(plan: dict) -> dict:
    """A plan's dict without the one figure two runs of the same solve differ in."""
    return {**plan, "solver": {**plan["solver"], "wall_ms": None}}


@pytest.mark.parametrize("name", list(REQUESTS))
def test_the_loops_setpoints_are_the_full_replans_numbers(planner, plans, name):
    previous, request = plans[name], {"state": _state(plans[name], 0.3)}
    lean = planner.replan_lean(previous, request)
    full = planner.replan(previous, request).to_dict()
    flight = lean.flight_dict()
    assert set(flight) == {*FLIGHT_KEYS, "solver"}
    for key in FLIGHT_KEYS:
        assert flight[key] == full[key], key  # the very same numbers, not close ones
    assert flight["solver"]["iterations"] == full["solver"]["iterations"]
    assert (flight["failsafe_trajectory"] is not None) == (name == "failsafe")


@pytest.mark.parametrize("name", ["immediate", "failsafe"])
def test_what_is_left_out_gives_the_full_replans_figures_when_asked(planner, plans, name):
    previous, request = plans[name], {"state": _state(plans[name], 0.3)}
    lean = planner.replan_lean(previous, request)
    lean.flight_dict()
    assert lean.status == "optimal" and lean.reason is None
    assert lean._full is None  # the loop's reads built no re-flight
    asked = lean.result().to_dict()
    assert lean.result() is lean.result()  # built once
    full = planner.replan(previous, request).to_dict()
    assert _without_wall_time(asked) == _without_wall_time(full)
    assert asked["verification"]["miss_distance_m"] == full["verification"]["miss_distance_m"]


def test_a_chain_of_lean_replans_is_the_chain_of_full_ones(planner, plans):
    """As the executor re-plans: each re-plan from the last, the lean chain and the
    full chain from the same states."""
    lean, full = plans["immediate"], plans["immediate"]
    for seconds in (0.2, 0.4, 0.6):
        request = {"state": _state(full, seconds)}
        lean = planner.replan_lean(lean, request)
        full = planner.replan(full, request)
        assert lean.flight_dict()["trajectory"] == full.to_dict()["trajectory"]
        assert np.array_equal(lean.raw.w, full.raw.w)


@settings(
    max_examples=4, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(seconds=st.floats(0.1, 0.8), stronger=st.floats(-0.5, 1.0))
def test_in_any_state_and_wind_the_lean_setpoints_are_the_full_ones(
    planner, plans, seconds, stronger
):
    previous = plans["pump"]
    wind = {"speed_mps": 3.0 + stronger, "from_bearing_deg": 135.0}
    request = {"state": _state(previous, seconds), "wind": wind}
    lean = planner.replan_lean(previous, request)
    full = planner.replan(previous, request)
    assert lean.status == full.status
    if full.status == "optimal":
        flight, whole = lean.flight_dict(), full.to_dict()
        assert all(flight[key] == whole[key] for key in FLIGHT_KEYS)


class _FullReplans:
    """The planner with every closed-loop re-plan the full one (``Planner.replan``)."""

    def __init__(self, planner):
        self.planner = planner

    def replan_lean(self, previous, request, max_wall_s=5.0):
        return self.planner.replan(previous, request, max_wall_s=max_wall_s)


def test_the_closed_loop_flies_the_same_flights_on_lean_replans(planner, plans):
    from planner.replan.closed_loop import replanning_monte_carlo
    from planner.risk import Uncertainty

    plan, u = plans["immediate"], Uncertainty()
    lean = replanning_monte_carlo(planner, plan, u, samples=2, seed=3, rate_hz=2.0)
    full = replanning_monte_carlo(_FullReplans(planner), plan, u, samples=2, seed=3, rate_hz=2.0)
    assert lean.replans == full.replans > 0
    for name in ("along", "across", "min_clearance"):
        assert np.array_equal(getattr(lean.replanning, name), getattr(full.replanning, name))


def test_among_obstacles_the_reason_is_the_full_replans(planner):
    """A plan among obstacles: its reason (an obstacle's margin broken or not) needs the
    re-flight, so the lean re-plan builds the whole plan for it, and says what it says."""
    from dem_files import LAT0, LON0

    from planner.terrain.coordinates import Origin, geodetic_of

    corners = [(-40, -24), (40, -24), (40, -18), (-40, -18), (-40, -24)]  # a tree line
    east, north = np.asarray(corners, dtype=float).T
    lat, lon, _ = geodetic_of(Origin(LAT0, LON0, 0.0), east, north, 0.0 * east)
    ring = [[float(a), float(b)] for a, b in zip(lon, lat, strict=True)]
    trees = {
        "type": "Feature",
        "geometry": {"type": "Polygon", "coordinates": [ring]},
        "properties": {"kind": "obstacle", "name": "tree line", "height_m": 10.0},
    }
    request = {
        "payload": {"mass_kg": 0.85},
        "target": {"lat_deg": LAT0, "lon_deg": LON0},
        "constraints": {"heading_deg": 0.0},
        "nodes": NODES,
        "risk": {"samples": 0},
        "conventional": {"enabled": False},
        "environment": {
            "obstacles": {"type": "FeatureCollection", "features": [trees], "margin_m": 2.0}
        },
    }
    plan = planner.plan(request, max_wall_s=30.0)
    assert plan.status == "optimal", plan.reason
    state = _state(plan, 0.5)
    state["position_m"][2] -= 1.0  # a metre under the plan, towards the trees
    lean = planner.replan_lean(plan, {"state": state})
    full = planner.replan(plan, {"state": state})
    assert lean.status == full.status == "optimal"
    assert lean.reason == full.reason
    assert lean._full is not None  # the reason built the re-flight
    assert lean.result().to_dict()["obstacles"] == full.to_dict()["obstacles"]
