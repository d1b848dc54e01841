"""The viewer's wiring (viewer.app) against a fake service: what it asks, what it shows.

A real viser server runs on a free port (no browser); the service is a fake
(fake_service.py) that records its calls.
"""

from __future__ import annotations

import time

import pytest
import viser
from fake_service import FakeService, free_port, problem
from made_up_flights import make_flight
from made_up_plans import make_plan

import schemas
from viewer.app import ViewerApp
from viewer.panels.controls import HIGHLIGHT_MARK
from viewer.panels.planning import CURRENT_NOTE
from viewer.views.plans import STALE_LABEL


@pytest.fixture
def service():
    return FakeService()


@pytest.fixture
def app(service):
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    app = ViewerApp(server, service)
    yield app
    app.close()
    server.stop()


def press_plan(app):
    app.request_plan("button")
    assert app.planning.worker.wait_idle(timeout_s=10.0)


def operator_sets(app, **fields):
    """As if the operator typed each value: the panel reacts, then the app."""
    app.controls.set(**fields)
    for name in fields:
        app.controls.notify_changed(name)


def settle(app):
    assert app.planning.worker.wait_idle(timeout_s=10.0)
    assert app.envelope.worker.wait_idle(timeout_s=10.0)


def planning_calls(service):
    return service.planning_calls()


def test_plan_sends_the_controls_request_and_shows_the_plan(app, service):
    operator_sets(app, payload_kg=1.0, nodes_approach=12)
    settle(app)
    assert planning_calls(service) == []  # No plan yet: changes alone do not plan.
    press_plan(app)
    assert [kind for kind, _ in planning_calls(service)] == ["plan"]
    request = planning_calls(service)[0][1]
    assert request == app.controls.request()
    assert request.payload.mass_kg == 1.0 and request.nodes.approach == 12
    assert "fake0" in app.results.summary.content
    assert app.server.scene.get_handle_by_name("/plans/plan1/path") is not None
    assert app.server.scene.get_handle_by_name("/plans/plan1/payload_arc") is not None


def test_a_wind_change_replans_from_the_stored_plan(app, service):
    press_plan(app)
    operator_sets(app, wind_speed_mps=3.0, wind_from_deg=135.0)
    settle(app)
    kind, (plan_id, replan) = planning_calls(service)[-1]
    assert kind == "replan" and plan_id == "fake0"
    assert replan.wind == schemas.Wind(speed_mps=3.0, from_bearing_deg=135.0)
    assert len(planning_calls(service)) == 2


def test_any_other_change_makes_a_new_plan(app, service):
    press_plan(app)
    operator_sets(app, wind_speed_mps=2.0, payload_kg=0.5)
    settle(app)
    assert [kind for kind, _ in planning_calls(service)] == ["plan", "plan"]
    assert planning_calls(service)[-1][1].payload.mass_kg == 0.5


def test_a_burst_of_slider_moves_sends_one_request(app, service):
    press_plan(app)
    for speed in range(1, 15):
        operator_sets(app, wind_speed_mps=float(speed))
    settle(app)
    assert len(planning_calls(service)) == 2
    assert planning_calls(service)[-1][1][1].wind.speed_mps == 14.0


def test_moving_the_target_on_a_local_site_needs_no_plan(app, service):
    press_plan(app)
    operator_sets(app, target_east_m=12.0, target_north_m=-4.0)
    settle(app)
    assert len(planning_calls(service)) == 1
    frame = app.server.scene.get_handle_by_name("/plans/plan1")
    assert tuple(frame.position[:2]) == pytest.approx((12.0, -4.0))
    assert tuple(app.server.scene.get_handle_by_name("/safety").position[:2]) == pytest.approx(
        (12.0, -4.0)
    )


def test_the_safety_modes_re_plan_with_the_request_they_make(app, service):
    press_plan(app)
    # The fire zone is in the request now (the plan's exposure is measured against it).
    operator_sets(app, fire_radius_auto=False, fire_radius_m=9.0, plume_height_m=20.0)
    settle(app)
    operator_sets(app, failsafe=True, risk_bounded=True, max_ground_contact_probability=2e-3)
    settle(app)
    kinds = [kind for kind, _ in planning_calls(service)]
    assert kinds == ["plan", "plan", "plan"]
    zone_request, safety_request = planning_calls(service)[1][1], planning_calls(service)[2][1]
    assert zone_request.fire_zone.radius_m == 9.0 and zone_request.fire_zone.plume_height_m == 20.0
    assert zone_request.safety.failsafe == "none"
    assert safety_request.safety.failsafe == "stuck_payload"
    assert safety_request.safety.max_ground_contact_probability == 2e-3
    ring = app.server.scene.get_handle_by_name("/site/fire_ring")
    assert ring is not None  # the radius the operator set, on the ground


def test_the_services_message_is_shown_as_it_is(app, service):
    press_plan(app)
    service.refuse_with = problem(
        422, "Scenario not flyable", "cannot hover: T/W = 0.52 < 1; use a payload below 1.14 kg"
    )
    operator_sets(app, payload_kg=5.0)
    settle(app)
    # Escaped for HTML (the "<" would otherwise open a tag), otherwise untouched.
    status = app.plan_panel.status.content
    assert status.count(str(service.refuse_with).replace("<", "&lt;")) == 1
    assert "firedrop-error" in status
    assert "NOT THE CURRENT INPUTS" in app.results.summary.content


def test_plans_are_kept_compared_and_only_a_and_b_are_drawn(app, service):
    press_plan(app)
    operator_sets(app, payload_kg=0.6)
    settle(app)
    operator_sets(app, grade_percent=20.0, failsafe=True)
    settle(app)
    first, second, third = list(app.history)
    assert app.compare.a.value == second.label and app.compare.b.value == third.label
    assert f"A: {second.label}" in app.compare.table.content
    assert f"B: {third.label}" in app.compare.table.content
    assert "fake1" in app.compare.table.content and "fake2" in app.compare.table.content
    # The scene draws the inspected plan and A and B; the first is only listed.
    assert app.plans.drawn() == {"/plans/plan2", "/plans/plan3"}
    assert app.server.scene.get_handle_by_name(f"/plans/{first.key}") is None
    assert first.label in app.plan_list.note.content
    # Labels differ where the plans do, naming the fields.
    assert second.label == "#2 payload 0.6 kg"
    assert third.label == "#3 slope 20 %, failsafe on"
    app.compare.offer(app.history.labels(), a=first.label, b=third.label)
    assert app.plans.drawn() == {"/plans/plan1", "/plans/plan3"}


def test_a_change_that_does_not_plan_marks_the_plan_stale_until_the_inputs_match(app, service):
    press_plan(app)
    app.plan_panel.auto_replan.value = False
    operator_sets(app, payload_kg=0.6)
    settle(app)
    assert len(planning_calls(service)) == 1
    summary = app.results.summary.content
    assert "NOT THE CURRENT INPUTS: changed since it was planned: payload" in summary
    assert "firedrop-stale" in summary
    assert app.exports.download.disabled and app.exports.download_plan.disabled
    assert app.server.scene.get_handle_by_name("/plans/plan1/stale") is not None
    assert app.server.scene.get_handle_by_name("/plans/plan1/stale").text == STALE_LABEL
    operator_sets(app, payload_kg=0.85)  # back to the plan's inputs
    settle(app)
    assert "firedrop-stale" not in app.results.summary.content
    assert not app.exports.download.disabled and not app.exports.download_plan.disabled
    assert app.server.scene.get_handle_by_name("/plans/plan1/stale") is None


def test_a_refusal_then_the_plans_inputs_again_leaves_no_stale_message(app, service):
    press_plan(app)
    service.refuse_with = problem(422, "Scenario not flyable", "cannot hover")
    service.refuse_with.problem.errors.append(
        schemas.FieldError(loc="payload.mass_kg", message="cannot hover")
    )
    operator_sets(app, payload_kg=5.0)
    settle(app)
    payload = app.controls._handles["payload_kg"]
    assert payload.label.startswith(HIGHLIGHT_MARK) and "cannot hover" in (payload.hint or "")
    assert app.controls.highlighted == {"payload_kg"}
    assert app.exports.download.disabled
    # Back to the inputs of the plan on screen: no plan is needed, and nothing stale is left.
    service.refuse_with = None
    operator_sets(app, payload_kg=0.85)
    settle(app)
    assert len(planning_calls(service)) == 2
    assert CURRENT_NOTE in app.plan_panel.status.content
    assert "cannot hover" not in app.plan_panel.status.content
    assert "firedrop-stale" not in app.results.summary.content
    assert not payload.label.startswith(HIGHLIGHT_MARK) and not app.controls.highlighted
    assert not app.exports.download.disabled


def test_an_infeasible_plan_highlights_the_option_its_reason_names(app, service):
    press_plan(app)
    service.infeasible = True
    service.reason = (
        "the risk bound (safety.max_ground_contact_probability = 0.001 at 95% confidence) "
        "cannot be met"
    )
    operator_sets(app, risk_bounded=True)
    settle(app)
    assert app.controls.highlighted == {"risk_bounded", "max_ground_contact_probability"}
    assert app.plan_panel.status.content.count("cannot be met") == 1
    assert "NOT THE CURRENT INPUTS" in app.results.summary.content


def test_the_envelope_of_the_payload_shows_before_any_plan(app, service):
    operator_sets(app, payload_kg=1.1)
    settle(app)
    kind, request = service.calls[-1]
    assert kind == "envelope" and request.payload_mass_kg == 1.1
    import re

    loaded = make_plan().envelope.loaded
    shown = re.sub(r"<[^>]+>", "", app.envelope.note.content)  # the words, hover texts aside
    assert f"T/W {loaded.thrust_to_weight:.2f}" in shown
    assert f"v_nd {loaded.v_nd_mps:.1f} m/s" in shown
    assert 'title="T/W: thrust-to-weight' in app.envelope.note.content


def test_release_model_and_heading_rule_reach_the_request_and_the_gui(app, service):
    operator_sets(
        app,
        release_model="bucket",
        hole_area_m2=2e-3,
        heading_rule="sector",
        sector_min_deg=300.0,
        sector_max_deg=40.0,
    )
    press_plan(app)
    request = planning_calls(service)[-1][1]
    assert request.payload.release == schemas.BucketRelease(hole_area_m2=2e-3)
    assert request.constraints.heading_sector_deg == schemas.HeadingSector(
        min_deg=300.0, max_deg=40.0
    )
    # Only the inputs of the chosen model and rule are on show.
    handles = app.controls._handles
    assert handles["hole_area_m2"].visible and not handles["pump_flow_kg_per_s"].visible
    assert handles["sector_min_deg"].visible and not handles["heading_deg"].visible


def test_editing_the_vehicle_makes_it_custom(app):
    operator_sets(app, max_thrust_n=60.0)
    assert app.controls.preset.value == "Custom"
    assert app.controls.request().vehicle.max_thrust_n == 60.0


def test_the_plots_now_line_follows_the_player_and_compare_overlays_a_and_b(app, service):
    import time

    from viewer.plots import charts

    press_plan(app)
    press_plan(app)
    first, second = list(app.history)
    # Paused at a time of the operator's: the charts' now line catches up with it.
    app.player.toggle()
    assert not app.player.playback.playing
    now_s = app.player.playback.scrub(1.23)
    give_up = time.monotonic() + 5.0
    while time.monotonic() < give_up:
        drawn = app.results.charts.drawn()
        if drawn and all(charts.now_time(c) == now_s for c in drawn):
            break
        time.sleep(0.05)
    assert len(drawn) == 5 and [charts.now_time(c) for c in drawn] == [now_s] * 5

    # A and B (the two plans) overlaid in Compare, each chart with both plans' series.
    overlaid = app.compare.overlay.drawn()
    assert len(overlaid) == 5
    for chart in overlaid:
        tags = {s["label"][:2] for s in chart.series[1:]}
        assert tags == {"A ", "B "}
        assert charts.now_time(chart) is None, "the overlay has its own time axis, no now line"
    # One plan chosen twice: no overlay, as no table.
    app.compare.offer(app.history.labels(), a=first.label, b=first.label)
    assert app.compare.overlay.drawn() == [] and not app.compare.overlay_note.visible
    app.compare.offer(app.history.labels(), a=first.label, b=second.label)
    assert len(app.compare.overlay.drawn()) == 5


def test_the_keys_are_commands_with_hotkeys(app):
    keys = {handle.hotkey: handle.label for handle in app.shortcuts}
    assert keys == {"space": "Play / pause", "F": "Frame plan", "P": "Plan"}
    assert "(P)" in (app.plan_panel.plan_button.hint or "")
    assert "(Space)" in (app.player.play_button.hint or "")


def test_a_change_that_plans_turns_the_export_off_until_its_plan_is_shown(app, service):
    press_plan(app)
    operator_sets(app, wind_speed_mps=4.0)  # re-plans after the quiet period
    assert app.exports.download.disabled, "the old plan is not for the inputs any more"
    assert "firedrop-stale" not in app.results.summary.content  # its plan is on its way
    settle(app)
    assert len(planning_calls(service)) == 2
    assert not app.exports.download.disabled and app.stale is None


def test_a_plan_with_flights_shows_its_latest_flown_path_and_miss(app, service):
    press_plan(app)
    plan = app.active.plan
    service.flights[plan.id] = [make_flight(plan, "newest"), make_flight(plan, "older")]
    app.inspect(app.active)
    deadline = time.monotonic() + 10.0
    while app.flown.flight is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert app.flown.flight is not None and app.flown.flight.id == "newest"
    assert app.server.scene.get_handle_by_name("/flown/path") is not None
    assert app.server.scene.get_handle_by_name("/flown/landing") is not None
    box = app.results.flight_box.content
    assert 'data-flight-id="newest"' in box and "Miss (flown)" in box and "0.50 m" in box
    labels = {label.name: label.text for label in app.labels.labels()}
    assert labels["/flown/label"] == "flown"
