"""The Site folder in the viewer against the fake service: a DEM and obstacles loaded,
drawn, named in the requests; bad files refused in words."""

from __future__ import annotations

import json

import numpy as np
import pymap3d
import pytest
import viser
from dem_files import LAT0, LON0
from fake_service import FakeService, free_port
from site_files import dem_tiff, hill, obstacles_bytes, obstacles_geojson

import schemas
from firedrop.client import PlanningError
from planner import check_request
from viewer.app import ViewerApp


@pytest.fixture(scope="module")
def viewer():
    service = FakeService()
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    app = ViewerApp(server, service)
    yield app, service
    app.close()
    server.stop()


def nodes(app) -> set[str]:
    return set(app.server.scene._handle_from_node_name)


def status(app) -> str:
    return app.site_panel.status.content


def test_a_bad_dem_is_refused_in_the_services_words_once(viewer):
    app, service = viewer
    app.site_panel.load_dem(b"II*\x00 not really a tiff", "broken.tif")
    assert "The service refused the DEM broken.tif" in status(app)
    assert status(app).count("is not a readable GeoTIFF") == 1
    assert "Traceback" not in status(app)
    assert app.site_panel.info is None
    assert app.controls.request().environment.terrain.dem_id is None


def test_a_dem_is_stored_drawn_and_named_in_the_request(viewer):
    app, service = viewer
    app.site_panel.load_dem(dem_tiff(), "hill.tif")
    *_, (_, (size, datum, name)) = [c for c in service.calls if c[0] == "upload_terrain"]
    assert (size, datum, name) == (len(dem_tiff()), "egm96", "hill.tif")
    request = app.controls.request()
    info = app.site_panel.info
    assert request.environment.terrain.dem_id == info.id
    assert request.environment.terrain.grade_percent == 0.0
    # The target's height is the DEM's: null, and the planner takes it from the DEM.
    assert request.target.alt_m is None
    check_request(request)  # the service's admission takes it
    # The target starts at the DEM's middle pixel: the synthetic raster (10 m pixels) is
    # centred on LAT0, LON0.
    east, north, _ = pymap3d.geodetic2enu(
        request.target.lat_deg, request.target.lon_deg, 0.0, LAT0, LON0, 0.0
    )
    assert np.hypot(east, north) < 10.0 * np.sqrt(2.0)  # within a pixel
    drawn = nodes(app)
    assert {"/site/dem/mesh", "/site/dem/contours", "/site/dem/graticule"} <= drawn
    assert "/site/terrain" not in drawn and "/site/grid" not in drawn  # the plane gave way
    # The mesh is the ground: 0 at the target, the hill as the raster was written about
    # (LAT0, LON0), less the ground at the target (twice bilinear on 10 m: within 0.6 m).
    ground = app.site_panel.site.ground
    assert float(ground.height(0.0, 0.0)) == pytest.approx(0.0, abs=0.05)
    for e, n in [(-110.0, 110.0), (150.0, -200.0), (-300.0, -50.0)]:
        expected = hill(e + east, n + north) - hill(east, north)
        assert float(ground.height(e, n)) == pytest.approx(expected, abs=0.6)


def test_the_target_picked_on_the_dem_moves_the_request_and_the_frame(viewer):
    app, _ = viewer
    site = app.site_panel.site
    # A ray from above straight down onto the ground 100 m east, 50 m north of the target.
    event = type("Click", (), {"ray_origin": (100.0, 50.0, 300.0), "ray_direction": (0, 0, -1)})
    app.site_panel._start_pick()
    app.site_panel._pick(event)
    moved = app.controls.request().target
    o = site.origin
    east, north, _ = pymap3d.geodetic2enu(
        moved.lat_deg, moved.lon_deg, o.h_ellipsoid_m, o.lat_deg, o.lon_deg, o.h_ellipsoid_m
    )
    assert east == pytest.approx(100.0, abs=0.05) and north == pytest.approx(50.0, abs=0.05)
    assert app.site_panel.target_text.value == f"{moved.lat_deg:.6f}, {moved.lon_deg:.6f}"
    assert float(app.site_panel.site.ground.height(0.0, 0.0)) == pytest.approx(0.0, abs=0.05)
    # East/North typed in the Target folder move the target on the DEM from where it is.
    before = app.site_panel.site.origin
    app.controls.set(target_east_m=-30.0)
    app.controls.notify_changed("target_east_m")
    after = app.site_panel.site.origin
    east, north, _ = pymap3d.geodetic2enu(
        after.lat_deg,
        after.lon_deg,
        before.h_ellipsoid_m,
        before.lat_deg,
        before.lon_deg,
        before.h_ellipsoid_m,
    )
    assert east == pytest.approx(-30.0, abs=0.05) and north == pytest.approx(0.0, abs=0.05)
    assert app.controls.values().target_east_m == 0.0
    assert app.controls.request().target.lat_deg == pytest.approx(after.lat_deg)
    app.site_panel.pick_to(LAT0, LON0)  # back, for the tests after


def test_obstacles_are_checked_drawn_and_sent(viewer):
    app, _ = viewer
    bad = obstacles_geojson()
    del bad["features"][0]["properties"]["height_m"]
    app.site_panel.load_obstacles(json.dumps(bad).encode(), "bad.geojson")
    assert "Obstacles not loaded: bad.geojson: features[0]: a obstacle needs height_m" in status(
        app
    )
    bad["features"][1]["properties"]["radius_m"] = 1000.0
    app.site_panel.load_obstacles(json.dumps(bad).encode(), "bad.geojson")
    assert "features.1.properties.radius_m: Input should be less than or equal to 100" in (
        status(app)
    )
    app.site_panel.load_obstacles(b"{not json", "junk.geojson")
    assert "junk.geojson is not JSON" in status(app)
    assert app.controls.request().environment.obstacles is None

    app.site_panel.load_obstacles(obstacles_bytes(), "site.geojson")
    assert "3 obstacles from site.geojson" in status(app)
    sent = app.controls.request().environment.obstacles
    assert [f.properties.name for f in sent.features] == ["barn", "22 kV line", "farm"]
    drawn = nodes(app)
    assert {"/site/obstacles/prism0", "/site/obstacles/wire0", "/site/obstacles/no_fly0"} <= drawn
    barn = app.site_panel.placed.prisms[0]
    # 8 m above the highest ground under it (its north edge, on the slope), from the target's
    # ground (the previous test put the target back at LAT0, LON0).
    highest = max(hill(e, n) for e in (40.0, 60.0) for n in (-10.0, 10.0)) - hill(0.0, 0.0)
    assert barn.top_m == pytest.approx(8.0 + highest, abs=0.15)
    labels = {label.text for label in app.labels.labels()}
    assert {"barn", "22 kV line", "no-fly: farm"} <= labels


def test_a_plans_obstacle_clearances_label_them_and_the_floor_follows_the_ground(viewer):
    app, service = viewer
    clearance = schemas.ObstacleClearance(
        name="barn",
        kind="obstacle",
        least_clearance_m=4.2,
        margin_m=3.0,
        binds=True,
        at_time_s=3.0,
        at_m=[40.0, 0.0, 9.0],
    )
    answer = service._answer

    def with_clearances(request, replanned_from=None):
        return answer(request, replanned_from).model_copy(update={"obstacles": [clearance]})

    service._answer = with_clearances
    app.request_plan("button")
    assert app.planning.worker.wait_idle(timeout_s=10.0)
    service._answer = answer
    labels = {label.text for label in app.labels.labels()}
    assert "barn: 4.2 m clear (binds)" in labels
    assert {"/site/dem/band/curtain", "/site/dem/band/floor"} <= nodes(app)
    # The terrain profile: the path's own heights over the DEM's ground under it.
    chart = app.site_panel.profile
    assert chart is not None and chart.title.startswith("Terrain profile: least clearance")
    path = np.array([s.position_m for s in app.active.plan.trajectory])
    distance, ground, floor, heights = (np.asarray(column) for column in chart.data)
    assert np.allclose(heights, path[:, 2])
    h_min = app.controls.values().min_clearance_m
    assert np.allclose(floor - ground, h_min, equal_nan=True)
    site_ground = app.site_panel.site.ground
    assert np.allclose(ground, site_ground.height(path[:, 0], path[:, 1]), equal_nan=True)
    steps = np.linalg.norm(np.diff(path[:, :2], axis=0), axis=1)
    assert distance[-1] == pytest.approx(steps.sum())
    least = np.nanmin(heights - ground)
    assert f"least clearance {least:.1f} m" in chart.title


def test_a_refused_upload_is_said_once_and_the_plane_comes_back(viewer):
    app, service = viewer
    service.terrain_refusal = PlanningError(
        413,
        schemas.Problem(
            title="Too large", status=413, detail="the DEM is 90 MB; the limit is 64 MB"
        ),
    )
    app.site_panel.load_dem(dem_tiff(), "big.tif")
    service.terrain_refusal = None
    assert status(app).count("the limit is 64 MB") == 1
    assert "The service refused the DEM" in status(app)
    # The DEM loaded before stays; turning it off gives the plane back and a plane request.
    app.site_panel.use_dem.value = False
    assert "/site/dem/mesh" not in nodes(app) and "/site/terrain" in nodes(app)
    assert app.site_panel.profile is None
    assert app.controls.request().environment.terrain.dem_id is None


def plan_status(app) -> str:
    return app.plan_panel.status.content


def test_a_saved_scenario_over_a_dem_loads_back_its_dem_target_and_obstacles(viewer):
    app, service = viewer
    app.site_panel.load_dem(dem_tiff(), "hill.tif")
    app.site_panel.pick_to(LAT0 + 0.0004, LON0 - 0.0003)
    app.site_panel.load_obstacles(obstacles_bytes(), "site.geojson")
    saved = app.controls.request()
    dem_id = saved.environment.terrain.dem_id
    assert dem_id is not None and len(saved.environment.obstacles.features) == 3
    scenario = saved.model_dump_json().encode()
    # Another viewer, which never had this DEM, on the same service: it reads the DEM back by
    # its id (no second upload) and makes the file's request again, target and obstacles too.
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    other = ViewerApp(server, service)
    try:
        uploads = sum(kind == "upload_terrain" for kind, _ in service.calls)
        other.scenario.load_file(scenario, "hill-scenario.json")
        assert "Loaded hill-scenario.json" in plan_status(other), plan_status(other)
        assert ("terrain_file", dem_id) in service.calls
        assert sum(kind == "upload_terrain" for kind, _ in service.calls) == uploads
        assert other.controls.request() == saved
        assert "/site/dem/mesh" in nodes(other) and "/site/obstacles/prism0" in nodes(other)
        # A plane scenario loaded over it: the DEM and the obstacles give way.
        plane = saved.model_copy(
            update={
                "environment": saved.environment.model_copy(
                    update={"terrain": schemas.Terrain(grade_percent=12.0), "obstacles": None}
                ),
                "target": None,
            }
        )
        other.scenario.load_file(plane.model_dump_json().encode(), "plane.json")
        again = other.controls.request()
        assert again.environment.terrain.dem_id is None and again.environment.obstacles is None
        assert again.environment.terrain.grade_percent == 12.0 and again.target is None
    finally:
        other.close()
        server.stop()


def test_a_scenario_whose_dem_the_service_lacks_is_not_loaded_and_says_so(viewer):
    app, service = viewer
    before = app.controls.request()
    lost = before.model_dump(mode="json")
    lost["environment"]["terrain"] = {"dem_id": "f" * 32}
    lost["target"] = {"lat_deg": LAT0, "lon_deg": LON0, "alt_m": None}
    lost["payload"]["mass_kg"] = 0.5
    app.scenario.load_file(json.dumps(lost).encode(), "lost.json")
    said = plan_status(app)
    assert "lost.json not loaded: its DEM ffffffff could not be read from the service" in said
    assert "upload that GeoTIFF in the Site folder" in said
    assert app.controls.request() == before  # nothing of the file was taken
