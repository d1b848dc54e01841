"""The plan's request is the one asked, with what the maths does not read carried through."""

from __future__ import annotations

from dataclasses import asdict

from hypothesis import given
from hypothesis import strategies as st

import schemas
from planner.model.scenario import Scenario

FAST = {
    "constraints": {"heading_deg": 0.0},
    "risk": {"samples": 0},
    "conventional": {"enabled": False},
}


def test_the_operators_name_and_target_come_back_with_the_plan(planner):
    target = {"lat_deg": 49.2, "lon_deg": 16.6, "alt_m": 310.0}
    asked = {"payload": {"mass_kg": 0.85}, "name": "Ridge A, run 2", "target": target, **FAST}
    plan = schemas.Plan.model_validate(planner.plan(asked).to_dict())
    assert plan.status == "optimal"
    assert plan.request.name == "Ridge A, run 2"
    assert plan.request.target is not None and plan.request.target.lat_deg == 49.2
    unnamed = schemas.Plan.model_validate(
        planner.plan({"payload": {"mass_kg": 0.85}, **FAST}).to_dict()
    )
    assert unnamed.request.name is None


@st.composite
def requests(draw):
    """Requests over the sections a scenario carries: release models, wind, terrain, a
    heading sector or none, the failsafe and the fire zone."""
    release = draw(
        st.sampled_from(
            [{"model": "immediate"}, {"model": "pump", "flow_kg_per_s": 2.0}, {"model": "bucket"}]
        )
    )
    low = draw(st.floats(0.0, 300.0))
    sector = draw(st.none() | st.just({"min_deg": low, "max_deg": low + 40.0}))
    return {
        "payload": {"mass_kg": draw(st.floats(0.4, 1.0)), "release": release},
        "environment": {
            "wind": {
                "speed_mps": draw(st.floats(0.0, 5.0)),
                "from_bearing_deg": draw(st.floats(0.0, 359.0)),
            },
            "terrain": {"grade_percent": draw(st.floats(0.0, 30.0))},
        },
        "constraints": {"heading_sector_deg": sector},
        "safety": {"failsafe": draw(st.sampled_from(["none", "stuck_payload"]))},
    }


@given(requests())
def test_a_scenarios_request_is_the_asked_one_with_its_defaults_and_a_copy(asked):
    scenario = Scenario.from_dict(asked)
    echoed = scenario.to_request()
    # The same as dataclasses.asdict, which it replaces for speed, less the planner's flag
    # and the DEM's ground and the obstacles in ENU it attaches (the request names the DEM
    # by its id and has the obstacles as GeoJSON).
    expected = asdict(scenario)
    expected.pop("within_envelope")
    expected.pop("site")
    expected.pop("start_given")  # what a WGS84 start was given as: the plan's, not the request's
    expected.pop("airspace")
    sector = expected["constraints"]["heading_sector_deg"]
    if sector is not None:
        expected["constraints"]["heading_sector_deg"] = {"min_deg": sector[0], "max_deg": sector[1]}
    assert echoed == {**expected, "target": None}
    assert Scenario.from_dict(echoed) == scenario  # a request that plans the same drop
    echoed["environment"]["wind"]["speed_mps"] = -1.0  # a copy: the scenario is untouched
    assert scenario.to_request()["environment"]["wind"]["speed_mps"] >= 0.0
