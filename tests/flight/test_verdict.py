"""The go/no-go verdict (flight/verdict.py): from the plan's JSON alone, every check naming
its figure, its value and its threshold; in every export that can carry it."""

import copy
import csv
import io
import json

import pytest
from flight_stack_plans import dive_plan

import schemas
from flight.exports import COMMENTED_FORMATS, FORMATS, export
from flight.finish import finish
from flight.verdict import verdict


def _loop(contacts: int, samples: int, cep90: float = 2.0) -> dict:
    share = contacts / samples
    # The Wilson 95 % upper bound at zero events: 3.84 / (n + 3.84).
    upper = (
        3.84 / (samples + 3.84)
        if contacts == 0
        else min(1.0, share + 2.5 * share**0.5 / samples**0.5)
    )
    return {
        "ground_contact_probability": {"estimate": share, "ci95": [0.0, upper]},
        "cep90_m": cep90,
    }


def _plan(**verdict_settings) -> dict:
    """A finished-looking plan: the dive, a risk, a verification, the request's thresholds."""
    plan = dive_plan()
    plan["request"] = {
        "safety": {"failsafe": "none"},
        "verdict": verdict_settings,
        "vehicle": {"mass_kg": 3.02, "max_thrust_n": 51.0},
        "payload": {"mass_kg": 0.85},
    }
    plan["risk"] = {"samples": 500, "closed_loop": _loop(0, 500)}
    plan["verification"] = {
        "survives_release_failure": True,
        "release_failure": {
            "min_clearance_m": 3.2,
            "impact_speed_mps": None,
            "impact_time_s": None,
        },
    }
    return finish(plan)


def test_a_plan_within_every_threshold_is_a_go():
    result = _plan()["verdict"]
    assert result["go"] is True
    [contact, stuck] = [r["words"] for r in result["reasons"]]
    assert [r["passed"] for r in result["reasons"]] == [True, True]
    assert result["reasons"][0]["value"] == pytest.approx(3.84 / 503.84)
    assert result["reasons"][0]["threshold"] == 0.01
    assert "ground contact: up to 0.76 %" in contact and "0 of 500" in contact and "1 %" in contact
    assert "stuck payload" in stuck and "3.2 m" in stuck


def test_each_failed_check_names_its_figure_value_and_threshold_first():
    plan = _plan(max_ground_contact_probability=0.001, max_cep90_m=1.5)
    result = plan["verdict"]
    assert result["go"] is False
    contact, cep = [r["words"] for r in result["reasons"][:2]]
    assert [r["passed"] for r in result["reasons"]] == [False, False, True]
    assert result["reasons"][1]["figure"] == "risk.closed_loop.cep90_m"
    assert (
        "above the 0.1 % allowed" in contact and "verdict.max_ground_contact_probability" in contact
    )
    assert "CEP90: 2.0 m" in cep and "above the 1.5 m allowed" in cep
    assert (
        "stuck payload" in result["reasons"][2]["words"]
    )  # the passed checks after the failed ones


def test_too_few_samples_cannot_show_the_bound():
    plan = _plan()
    plan["risk"] = {"samples": 200, "closed_loop": _loop(0, 200)}  # upper bound 1.9 %
    result = verdict(plan)
    assert not result["go"] and "0 of 200" in result["reasons"][0]["words"]


def test_a_plan_without_risk_is_no_go_with_the_reason_it_has_none():
    plan = _plan()
    plan["risk"] = None
    plan["omitted"] = [{"part": "risk", "reason": "0.1 s of the deadline was left"}]
    result = verdict(plan)
    assert not result["go"]
    assert "not assessed (0.1 s of the deadline was left)" in result["reasons"][0]["words"]


def test_a_stuck_payload_that_hits_the_terrain_fails_only_when_survival_is_required():
    hits = {
        "survives_release_failure": False,
        "release_failure": {"min_clearance_m": -1.0, "impact_speed_mps": 6.8, "impact_time_s": 5.4},
    }
    plain = _plan()
    plain["verification"] = hits
    assert verdict(plain)["go"]  # a plain plan: said, not required
    assert "hits the terrain at 6.8 m/s, 5.4 s" in verdict(plain)["reasons"][1]["words"]
    failsafe = copy.deepcopy(plain)
    failsafe["request"]["safety"]["failsafe"] = "stuck_payload"  # required by default
    result = verdict(failsafe)
    assert (
        not result["go"]
        and "survival is required (safety.failsafe" in result["reasons"][0]["words"]
    )
    asked = copy.deepcopy(plain)
    asked["request"]["verdict"] = {"require_stuck_payload_survival": True}
    assert not verdict(asked)["go"]


@pytest.mark.parametrize("stack", ["px4", "ardupilot"])
def test_a_flight_stack_that_cannot_be_set_to_the_plan_is_no_go(stack):
    # The dive descends at 10 m/s: beyond MPC_Z_VEL_MAX_DN's and WPNAV_SPEED_DN's ranges.
    result = _plan(require_flight_stack=stack)["verdict"]
    assert not result["go"]
    words = result["reasons"][0]["words"]
    parameter = "MPC_Z_VEL_MAX_DN" if stack == "px4" else "WPNAV_SPEED_DN"
    assert (
        parameter in words
        and "beyond its range" in words
        and "verdict.require_flight_stack" in words
    )


def test_an_infeasible_plan_is_no_go_with_its_reason():
    result = verdict({"status": "infeasible", "reason": "cannot hover", "request": {}})
    [reason] = result["reasons"]
    assert not result["go"] and reason["words"] == "no plan: infeasible (cannot hover)"
    assert (reason["passed"], reason["figure"], reason["value"]) == (False, "status", "infeasible")


def test_the_plan_schema_carries_the_verdict_and_the_request_its_thresholds():
    assert schemas.Verdict.model_validate(_plan()["verdict"]).go
    settings = schemas.VerdictSettings()
    assert settings.max_ground_contact_probability == 0.01
    assert settings.require_stuck_payload_survival is None
    assert settings.require_flight_stack is None and settings.max_cep90_m is None
    with pytest.raises(ValueError):
        schemas.VerdictSettings.model_validate({"require_flight_stack": "betaflight"})


def test_every_export_that_can_carry_the_verdict_leads_with_it():
    plan = _plan(require_flight_stack="px4")
    plan["request"]["target"] = {"lat_deg": 50.0, "lon_deg": 14.0, "alt_m": 200.0}
    for fmt in COMMENTED_FORMATS:
        first = export(plan, fmt, 0.1, 1000).splitlines()[0]
        assert first.startswith("# firedrop verdict: NO-GO | PX4: MPC_Z_VEL_MAX_DN"), fmt
    # CSV has no comments: its first line stays the header.
    for fmt in ("csv", "px4", "px4_setpoints", "ardupilot_guided"):
        rows = list(csv.DictReader(io.StringIO(export(plan, fmt, 0.1, 1000))))
        assert "verdict" not in "".join(rows[0]), fmt
    assert json.loads(export(plan, "json", 0.1, 1000))["verdict"] == plan["verdict"]
    assert json.loads(export(plan, "mrs_meta", 0.2, 1000))["verdict"] == plan["verdict"]
    assert json.loads(export(plan, "qgc", 0.1, 1000))["firedrop"]["verdict"] == plan["verdict"]
    # The MRS loader's lines and the .waypoints file take no comment: they carry none.
    for fmt in ("mrs", "ardupilot_waypoints"):
        assert "verdict" not in export(plan, fmt, 0.2, 1000), fmt
    assert set(COMMENTED_FORMATS) < set(FORMATS)


def test_a_plan_finished_before_verdicts_gets_one_in_its_exports():
    plan = _plan()
    del plan["verdict"]
    assert export(plan, "px4_params", 0.1, 1000).startswith("# firedrop verdict: GO")
