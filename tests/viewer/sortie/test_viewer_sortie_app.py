"""viewer.sortie in the app, against a fake service (a real viser server, no browser): a
sortie sent, its progress shown, drawn in the scene and the Sortie tab, the site moved to
it, a drop opened in the plan view as any plan."""

from __future__ import annotations

import html
import time

import numpy as np
import pytest
import viser
from fake_service import FakeService, free_port
from made_up_sorties import LAT0, LON0, TARGETS, make_sortie

import schemas
from viewer.app import ViewerApp
from viewer.sortie.view import ROOT


class FakeSortieService(FakeService):
    """Answers a sortie with a job (1 of 3 drops done), then the made-up sortie."""

    def __init__(self) -> None:
        super().__init__()
        self.sortie, self.drop_plans = make_sortie()
        self.polls = 0
        self.sent: list[schemas.SortieRequest] = []

    def _job(self, done: int) -> schemas.SortieJob:
        return schemas.SortieJob(
            id="s-test-1",
            state="running",
            created_at="2026-12-24T00:00:00Z",
            location="/v1/sorties/s-test-1",
            drops_total=3,
            drops_done=done,
        )

    def submit_sortie(self, request, deadline_s=None):
        self.sent.append(request)
        return self._job(0)

    def poll_sortie(self, sortie_id):
        self.polls += 1
        return self._job(1) if self.polls == 1 else self.sortie

    def get_plan(self, plan_id, wait_s=0.0):
        self.calls.append(("get_plan", plan_id))
        plan = self.drop_plans[plan_id]
        drop = next(d for d in self.sortie.drops if d.plan_id == plan_id)
        target = schemas.GeodeticPoint(
            lat_deg=drop.target.lat_deg, lon_deg=drop.target.lon_deg, alt_m=0.0
        )
        request = plan.request.model_copy(update={"target": target})
        return plan.model_copy(update={"request": request})


@pytest.fixture
def service():
    return FakeSortieService()


@pytest.fixture
def app(service):
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    app = ViewerApp(server, service)
    yield app
    app.close()
    server.stop()


def wait_until(condition, timeout_s: float = 10.0) -> None:
    give_up = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < give_up, "timed out"
        time.sleep(0.05)


def node(app, name):
    return app.server.scene.get_handle_by_name(name)


def test_a_sortie_is_polled_drawn_and_the_site_moves_to_it(app, service):
    assert app.sortie.submit(service.sortie.request)
    wait_until(lambda: app.sortie.sortie is not None and not app.sortie.run.busy)
    assert service.polls == 2
    for name in ("fire_line", "ground", "routes/alpha", "drops/drop0/marker", "bases/base0"):
        assert node(app, f"{ROOT}/{name}") is not None, name
    assert node(app, f"{ROOT}/routes/bravo") is None  # its only drop was not planned
    assert node(app, f"{ROOT}/drops/drop1/label").text == "1 ✕ infeasible"
    values = app.controls.values()
    assert values.geodetic and (values.site_lat_deg, values.site_lon_deg) == (LAT0, LON0)
    assert values.grade_percent == 20.0 and values.uphill_deg == 120.0
    assert "rate" in app.sortie.words.content and "infeasible: the solver" in (
        app.sortie.words.content
    )
    assert app.sortie._chart is not None and app.sortie._chart.title.startswith("Timeline")
    assert app.sortie.drop.value == "drop 0 (alpha): optimal"
    assert not app.sortie.open_button.disabled
    # Only the planned drops' plans were fetched, for their routes.
    assert [c[1] for c in service.calls if c[0] == "get_plan"] == ["p-drop-0", "p-drop-2"]


def test_a_drop_opens_in_the_plan_view_and_the_sortie_follows_the_site(app, service):
    app.sortie.submit(service.sortie.request)
    wait_until(lambda: app.sortie.sortie is not None and not app.sortie.run.busy)
    app.sortie.drop.value = "drop 2 (alpha): optimal"
    app.sortie.open_chosen()
    wait_until(lambda: app.active is not None)
    assert app.active.plan.id == "p-drop-2"
    assert app.stale_reason() is None
    values = app.controls.values()
    drop = service.sortie.drops[2]
    assert (values.site_lat_deg, values.site_lon_deg) == (
        drop.target.lat_deg,
        drop.target.lon_deg,
    )
    # The sortie is drawn about the new site origin: drop 2 stands at it.
    marker = node(app, f"{ROOT}/drops/drop2/marker")
    np.testing.assert_allclose(marker.position[:2], [0.0, 0.0], atol=0.01)
    drop0 = node(app, f"{ROOT}/drops/drop0/marker")
    np.testing.assert_allclose(drop0.position[:2], np.subtract(TARGETS[0], TARGETS[2]), atol=0.05)
    assert node(app, f"/plans/{app.active.key}/path") is not None


def test_an_unplanned_drop_does_not_open_and_says_why(app, service):
    app.sortie.submit(service.sortie.request)
    wait_until(lambda: app.sortie.sortie is not None and not app.sortie.run.busy)
    app.sortie.drop.value = "drop 1 (bravo): infeasible"
    app.sortie.open_chosen()
    assert app.active is None
    assert "the solver found no plan within the deadline" in app.sortie.status.content


def test_a_typed_line_at_the_site_makes_the_sortie_sent(app, service):
    app.sortie.line.value = "0, 0; 150, 0"
    app.sortie.base.value = "75, -200"
    app.sortie.vehicles.value = 1
    app.sortie.submit_typed()
    wait_until(lambda: service.sent)
    (sent,) = service.sent
    assert len(sent.vehicles) == 1 and sent.vehicles[0].name == "alpha"
    assert sent.drop.risk.samples == 0
    assert sent.drop.constraints.heading_deg is None
    assert len(sent.fire_line.coordinates) == 2


def test_a_bad_position_is_refused_before_anything_is_sent(app, service):
    app.sortie.line.value = "0, 0; 150"
    app.sortie.submit_typed()
    assert not service.sent
    assert "position 1 ('150') is not two numbers" in html.unescape(app.sortie.status.content)
