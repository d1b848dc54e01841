"""The abort gate travels in every export that can carry it; a mission says what of the
dive it cannot fly, in figures."""

from __future__ import annotations

import json

import pytest
from flight_stack_plans import dive_plan

from flight.dispatch import mrs_meta
from flight.exports import export
from flight.missions.qgc import qgc_plan

GATE = {
    "time_s": 0.84,
    "height_m": 17.5,
    "position_m": [-20.1, -11.6, 17.5],
    "pull_out_min_clearance_m": 3.2,
}
TARGET = {"lat_deg": 50.0755, "lon_deg": 14.4378, "alt_m": 250.0, "alt_datum": "amsl"}


def gated(**fields) -> dict:
    plan = dive_plan()
    plan["release"]["velocity_mps"] = [6.0, 3.0, -4.0]
    plan["release"]["height_above_terrain_m"] = 6.2
    plan["request"] = {"target": TARGET}
    return {**plan, "abort_gate": GATE, "peak_horizontal_speed_mps": 15.1, **fields}


def test_the_json_export_carries_the_gate():
    document = json.loads(export(gated(), "json"))
    assert document["abort_gate"] == GATE
    assert json.loads(export(gated(abort_gate=None), "json"))["abort_gate"] is None


def test_the_mrs_sidecar_lists_the_gate_after_the_release_events():
    meta = json.loads(mrs_meta(gated(), 0.2, 10_000))
    names = [e["event"] for e in meta["events"]]
    assert names == ["release", "abort_gate"]  # a reader of events[0] still finds the release
    gate = meta["events"][1]
    assert gate["time_s"] == pytest.approx(0.84) and gate["sample"] == pytest.approx(0.84 / 0.2)
    assert meta["abort_gate"] == GATE


@pytest.mark.parametrize("fmt", ["px4_params", "ardupilot_params"])
def test_the_parameter_files_say_the_gate_in_a_comment(fmt):
    text = export({**gated(), "flight_stack_limits": None}, fmt)
    assert "# abort gate: the drop can be called off until t = 0.84 s, 17.5 m" in text


def test_the_qgc_mission_says_it_cannot_fly_the_dive_in_figures():
    document = json.loads(qgc_plan(gated()))["firedrop"]
    gap = document["cannot_fly_the_dive"]
    speed_item = [
        i for i in json.loads(qgc_plan(gated()))["mission"]["items"] if i["command"] == 178
    ]
    assert gap["mission_speed_mps"] == speed_item[0]["params"][1]
    assert gap["planned_peak_horizontal_speed_mps"] == 15.1
    assert gap["planned_release_speed_mps"] == pytest.approx((36 + 9 + 16) ** 0.5, abs=1e-3)
    assert gap["waypoints"] == 3  # entry, release, recovery
    note = document["note"]
    assert f"flies {gap['mission_speed_mps']:.1f} m/s" in note and "peaks at 15.1 m/s" in note
    assert "will not reach the target as planned" in note
    assert document["abort_gate"] == GATE
