"""viewer.panels.planning: which call goes to the service, and what becomes of its answer.

Planning runs with the real control panel and Plan folder on a viser server
(no browser) and a fake service (fake_service.py).
"""

from __future__ import annotations

import pytest
from fake_service import FakeService, problem

import schemas
from viewer.panels.controls import ControlPanel
from viewer.panels.plan import PlanPanel
from viewer.panels.planning import Planning
from viewer.session.history import PlanHistory


class Rig:
    """Planning and what it talks to; records the plans it shows and its failures."""

    def __init__(self, server) -> None:
        self.service = FakeService()
        self.history = PlanHistory()
        self.controls = ControlPanel(server.gui)
        self.panel = PlanPanel(server.gui)
        self.shown: list[tuple[str, bool]] = []
        self.failures = 0
        self.planning = Planning(
            self.service,
            self.history,
            self.controls,
            self.panel,
            self._show,
            self._fail,
            quiet_s=0.2,
        )

    def _show(self, kept, evicted, frame) -> None:
        self.shown.append((kept.plan.id, frame))

    def _fail(self, message: str, paths: list[str]) -> None:
        self.failures += 1

    def plan(self, trigger="button", **fields) -> None:
        self.controls.set(**fields)
        self.planning.request(trigger)
        assert self.planning.worker.wait_idle(timeout_s=10.0)

    def kinds(self) -> list[str]:
        return [kind for kind, _ in self.service.planning_calls()]


@pytest.fixture
def rig(viser_server):
    rig = Rig(viser_server)
    yield rig
    rig.planning.close()


def test_the_button_plans_the_controls_and_frames_the_plan(rig):
    rig.plan(payload_kg=1.0)
    assert rig.kinds() == ["plan"]
    assert rig.service.calls[0][1] == rig.controls.request()
    assert rig.shown == [("fake0", True)]
    assert "Plan fake0 planned in" in rig.panel.status.content
    assert rig.planning.requests_sent == 1
    assert not rig.panel.plan_button.disabled and not rig.panel.progress.visible


def test_a_wind_change_replans_the_kept_plan_and_leaves_the_camera(rig):
    rig.plan()
    rig.plan("change", wind_speed_mps=3.0)
    assert rig.kinds() == ["plan", "replan"]
    plan_id, replan = rig.service.planning_calls()[-1][1]
    assert plan_id == "fake0" and replan.wind.speed_mps == 3.0
    assert rig.shown[-1] == ("fake1", False)
    assert "re-planned" in rig.panel.status.content


def test_a_wind_replan_asks_for_the_risk_the_plan_on_screen_has(rig):
    # The service assesses a re-plan only when asked: without the request's risk
    # settings the re-planned plan came back with risk null (the flaky browser test).
    rig.plan()
    rig.plan("change", wind_speed_mps=3.0)
    _, replan = rig.service.planning_calls()[-1][1]
    sent = rig.service.planning_calls()[0][1]
    assert replan.risk == sent.risk
    assert replan.risk.samples > 0 and replan.risk.sample_flights > 0


def test_a_change_to_nothing_sends_nothing(rig):
    rig.plan()
    rig.plan("change")
    assert rig.kinds() == ["plan"]


def test_any_other_change_plans_afresh(rig):
    rig.plan()
    rig.plan("change", wind_speed_mps=2.0, payload_kg=0.5)
    assert rig.kinds() == ["plan", "plan"]


def test_a_refused_replan_falls_back_to_a_new_plan(rig):
    rig.plan()
    rig.service.replan_refusal = problem(404, "Not Found", "no plan fake0")
    rig.plan("change", wind_speed_mps=5.0)
    assert rig.kinds() == ["plan", "replan", "plan"]
    assert "(re-plan failed with HTTP 404; planned afresh)" in rig.panel.status.content
    assert rig.planning.requests_sent == 3


@pytest.mark.parametrize("status", [0, 429, 503])
def test_an_unreachable_or_busy_service_gets_no_second_call(rig, status):
    rig.plan()
    rig.service.replan_refusal = problem(status, "Service busy", "try again later")
    rig.plan("change", wind_speed_mps=5.0)
    assert rig.kinds() == ["plan", "replan"]
    assert "firedrop-error" in rig.panel.status.content and rig.failures == 1


def test_an_infeasible_plan_is_reported_not_kept(rig):
    rig.service.infeasible = True
    rig.plan()
    assert len(rig.history) == 0 and rig.shown == [] and rig.failures == 1
    assert "No drop planned (infeasible): no path clears the terrain" in rig.panel.status.content


def test_a_burst_of_changes_sends_one_request(rig):
    rig.plan()
    for speed in range(1, 10):
        rig.controls.set(wind_speed_mps=float(speed))
        rig.planning.request("change")
    assert rig.planning.worker.wait_idle(timeout_s=10.0)
    assert rig.kinds() == ["plan", "replan"]
    assert rig.service.planning_calls()[-1][1][1].wind == schemas.Wind(
        speed_mps=9.0, from_bearing_deg=0.0
    )
