"""Plans that keep clear of obstacles: a tree line across the approach flown over by the
margin at every millisecond and named as binding, a building beside the approach that
changes nothing, a power line over the approach, no-fly zones around which the heading
search goes (and which refuse a heading or a start that crosses them), the stuck-payload
branch kept clear too.

Every clearance here is the test's own: the plan's controls flown by SciPy at 1 ms
(``reflight.reflown``), and the distances by shapely and numpy on the ENU corners the
test wrote (not the planner's splines or its verifier)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from dem_files import LAT0, LON0
from reflight import reflown

from planner import Planner, ScenarioError, check_request
from planner.terrain.coordinates import Origin, geodetic_of

ORIGIN = Origin(LAT0, LON0, 0.0)
MARGIN = 2.0
REFLIGHT_TOLERANCE_M = 0.03
"""The plan's RK4 steps against solve_ivp's 1 ms (as over a DEM): centimetres."""
BASE = {
    "payload": {"mass_kg": 0.85},
    "target": {"lat_deg": LAT0, "lon_deg": LON0},
    "constraints": {"heading_deg": 0.0},
    "nodes": {"approach": 24, "release": 4, "recovery": 16},
    "risk": {"samples": 0},
    "conventional": {"enabled": False},
}
TREES = [(-40, -24), (40, -24), (40, -18), (-40, -18)]  # across the northbound approach
TREES_TOP = 10.0
BUILDING = [(20, -30), (40, -30), (40, -10), (20, -10)]  # 20 m east of the approach
FAR = [(900, 900), (950, 900), (950, 950), (900, 950)]
WIRE = [(-50, -20), (50, -20)]
WIRE_HEIGHT, WIRE_RADIUS = 11.0, 1.0


def _lonlat(corners) -> list[list[float]]:
    east, north = np.asarray(corners, dtype=float).T
    lat, lon, _ = geodetic_of(ORIGIN, east, north, 0.0 * east)
    return [[float(a), float(b)] for a, b in zip(lon, lat, strict=True)]


def _polygon(kind: str, corners, name: str, **props) -> dict:
    ring = _lonlat([*corners, corners[0]])
    return {
        "type": "Feature",
        "geometry": {"type": "Polygon", "coordinates": [ring]},
        "properties": {"kind": kind, "name": name, **props},
    }


def _wire(name: str) -> dict:
    return {
        "type": "Feature",
        "geometry": {"type": "LineString", "coordinates": _lonlat(WIRE)},
        "properties": {
            "kind": "power_line",
            "name": name,
            "height_m": WIRE_HEIGHT,
            "radius_m": WIRE_RADIUS,
        },
    }


def _with(*features, **sections) -> dict:
    obstacles = {"type": "FeatureCollection", "features": list(features), "margin_m": MARGIN}
    return {**BASE, "environment": {"obstacles": obstacles}, **sections}


def _enu_path(plan: dict) -> tuple[np.ndarray, np.ndarray]:
    """(times, ENU points n x 3) of the plan re-flown at 1 ms."""
    times, states = reflown(plan, plan["request"])
    psi = math.radians(plan["heading_deg"])
    px = states[:, 0]
    return times, np.column_stack((px * math.sin(psi), px * math.cos(psi), states[:, 2]))


def _prism_clearance(corners, top: float, points: np.ndarray) -> np.ndarray:
    """Distance from each point to the prism (negative inside it), by shapely."""
    polygon = shapely.Polygon(corners)
    out = []
    for e, n, u in points:
        point = shapely.Point(e, n)
        if polygon.contains(point):
            out.append(u - top if u > top else -min(top - u, polygon.exterior.distance(point)))
        else:
            out.append(math.hypot(polygon.distance(point), max(u - top, 0.0)))
    return np.array(out)


def _wire_clearance(points: np.ndarray) -> np.ndarray:
    """Distance from each point to the wire's segment (it stands on level ground), less
    its radius."""
    a = np.array([*WIRE[0], WIRE_HEIGHT])
    b = np.array([*WIRE[1], WIRE_HEIGHT])
    t = np.clip((points - a) @ (b - a) / float((b - a) @ (b - a)), 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * (b - a)), axis=1) - WIRE_RADIUS


@pytest.fixture(scope="module")
def planner() -> Planner:
    return Planner(helper=False, library=False)


@pytest.fixture(scope="module")
def plain(planner):
    result = planner.plan(BASE, max_wall_s=30.0)
    assert result.status == "optimal", result.reason
    return result


@pytest.fixture(scope="module")
def over_trees(planner):
    result = planner.plan(
        _with(_polygon("obstacle", TREES, "tree line", height_m=TREES_TOP)), max_wall_s=30.0
    )
    assert result.status == "optimal", result.reason
    return result.to_dict()


def test_the_plain_plan_flies_through_the_tree_line(plain):
    _, points = _enu_path(plain.to_dict())
    assert _prism_clearance(TREES, TREES_TOP, points).min() < 0.0


def test_a_tree_line_is_cleared_by_the_margin_at_every_millisecond(over_trees):
    times, points = _enu_path(over_trees)
    clearance = _prism_clearance(
        TREES, TREES_TOP, points[times <= over_trees["stages"][-1]["end_s"]]
    )
    assert clearance.min() >= MARGIN - REFLIGHT_TOLERANCE_M
    # It binds: the path passes within the binding tolerance of the margin.
    assert clearance.min() <= MARGIN + 0.05


def test_the_tree_line_is_named_as_binding(over_trees):
    (reported,) = over_trees["obstacles"]
    assert reported["name"] == "tree line" and reported["kind"] == "obstacle"
    assert reported["binds"] and reported["margin_m"] == MARGIN
    assert MARGIN - 0.03 <= reported["least_clearance_m"] <= MARGIN + 0.05
    # Where it is nearest is at the tree line's top edge, the margin away.
    east, north, up = reported["at_m"]
    assert -26.0 <= north <= -16.0 and up >= TREES_TOP
    assert over_trees["reason"] is None


def test_obstacles_that_cannot_bind_leave_the_plan_as_it_was(planner, plain):
    result = planner.plan(
        _with(
            _polygon("obstacle", BUILDING, "barn", height_m=15.0),
            _polygon("obstacle", FAR, "far barn", height_m=15.0),
        ),
        max_wall_s=30.0,
    )
    assert result.status == "optimal", result.reason
    assert result.raw.cost == pytest.approx(plain.raw.cost, abs=1e-6)
    barn, far = result.to_dict()["obstacles"]
    assert (barn["name"], far["name"]) == ("barn", "far barn")
    assert not barn["binds"] and not far["binds"]
    assert barn["least_clearance_m"] == pytest.approx(20.0, abs=0.5)  # the path is on x = 0


def test_a_power_line_over_the_approach_is_cleared_at_every_millisecond(planner, plain):
    _, before = _enu_path(plain.to_dict())
    assert _wire_clearance(before).min() < MARGIN  # the plain plan comes too near it
    result = planner.plan(_with(_wire("feeder")), max_wall_s=30.0)
    assert result.status == "optimal", result.reason
    plan = result.to_dict()
    times, points = _enu_path(plan)
    flown = _wire_clearance(points[times <= plan["stages"][-1]["end_s"]])
    assert flown.min() >= MARGIN - REFLIGHT_TOLERANCE_M
    (reported,) = plan["obstacles"]
    assert reported["kind"] == "power_line" and reported["binds"]


def test_the_stuck_payload_branch_keeps_clear_of_the_tree_line(planner):
    result = planner.plan(
        _with(
            _polygon("obstacle", TREES, "tree line", height_m=TREES_TOP),
            safety={"failsafe": "stuck_payload"},
        ),
        max_wall_s=30.0,
    )
    assert result.status == "optimal", result.reason
    plan = result.to_dict()
    branch = np.array([s["position_m"] for s in plan["failsafe_trajectory"]])
    assert _prism_clearance(TREES, TREES_TOP, branch).min() >= MARGIN - REFLIGHT_TOLERANCE_M


SCHOOL = [(-15, -30), (15, -30), (15, -20), (-15, -20)]  # a no-fly zone south of the target


def test_a_heading_across_a_no_fly_zone_is_refused_naming_it():
    with pytest.raises(ScenarioError) as caught:
        check_request(_with(_polygon("no_fly", SCHOOL, "school")))
    assert caught.value.loc == "environment.obstacles"
    assert "school" in caught.value.message and "no-fly" in caught.value.message


def test_the_heading_search_goes_around_a_no_fly_zone(planner):
    sector = {"min_deg": 300.0, "max_deg": 60.0}
    request = _with(
        _polygon("no_fly", SCHOOL, "school"),
        constraints={"heading_sector_deg": sector},
    )
    result = planner.plan(request, max_wall_s=60.0)
    assert result.status == "optimal", result.reason
    plan = result.to_dict()
    # Not across the school: its bearing from the target is more than 27 degrees off south.
    heading = plan["heading_deg"]
    assert abs((heading + 180.0) % 360.0 - 180.0) > 20.0
    times, points = _enu_path(plan)
    zone = shapely.Polygon(SCHOOL)
    flown = points[times <= plan["stages"][-1]["end_s"]]
    gaps = shapely.distance(zone, shapely.points(flown[:, 0], flown[:, 1]))
    assert gaps.min() >= MARGIN - REFLIGHT_TOLERANCE_M
    (reported,) = plan["obstacles"]
    assert reported["kind"] == "no_fly" and reported["least_clearance_m"] >= MARGIN - 0.03


def test_a_no_fly_ring_around_the_target_refuses_every_heading():
    outer = [(-80, -80), (80, -80), (80, 80), (-80, 80), (-80, -80)]
    inner = [(-20, -20), (-20, 20), (20, 20), (20, -20), (-20, -20)]
    ring = {
        "type": "Feature",
        "geometry": {"type": "Polygon", "coordinates": [_lonlat(outer), _lonlat(inner)]},
        "properties": {"kind": "no_fly", "name": "ring"},
    }
    request = _with(ring, constraints={})
    with pytest.raises(ScenarioError) as caught:
        check_request(request)
    assert caught.value.message.startswith("no allowed heading can be flown")
    assert "ring" in caught.value.message


def test_a_start_inside_an_obstacle_is_refused():
    around_start = [(-10, -50), (10, -50), (10, -30), (-10, -30)]
    with pytest.raises(ScenarioError) as caught:
        check_request(_with(_polygon("obstacle", around_start, "silo", height_m=40.0)))
    assert caught.value.loc == "start.altitude_m"
    assert "silo" in caught.value.message and "margin" in caught.value.message


def test_a_replan_from_the_stored_plan_still_keeps_clear(planner, over_trees):
    # From the stored plan (JSON: its obstacles put about the target again), 0.5 s in and
    # a metre lower than planned.
    stored = {**over_trees, "id": "trees-1"}
    sample = min(stored["trajectory"], key=lambda s: abs(s["t_s"] - 0.5))
    east, north, up = sample["position_m"]
    state = {
        "position_m": [east, north, up - 1.0],
        "velocity_mps": sample["velocity_mps"],
        "pitch_rad": sample["pitch_rad"],
    }
    again = planner.replan(stored, {"state": state}).to_dict()
    assert again["status"] == "optimal", again["reason"]
    (reported,) = again["obstacles"]
    assert reported["name"] == "tree line"
    times, points = _enu_path(again)
    flown = points[times <= again["stages"][-1]["end_s"]]
    assert _prism_clearance(TREES, TREES_TOP, flown).min() >= MARGIN - REFLIGHT_TOLERANCE_M


def _hill(east, north):
    """A hill 4 m high under the tree line (its crest 21 m south of the target)."""
    return 4.0 * np.exp(-(((np.asarray(north) + 21.0) / 15.0) ** 2)) + 0 * np.asarray(east)


def test_over_a_dem_the_tree_line_stands_on_its_ground(planner):
    from dem_files import UTM, site_tiff

    from planner.terrain.dem import read_dem

    dem = read_dem(site_tiff(_hill, UTM, half_m=250.0, step_m=2.5), vertical_datum="egm96")
    request = _with(_polygon("obstacle", TREES, "tree line", height_m=TREES_TOP))
    request["environment"]["terrain"] = {"dem_id": "hill"}
    result = planner.plan(request, max_wall_s=30.0, dems={"hill": dem})
    assert result.status == "optimal", result.reason
    plan = result.to_dict()
    # ENU heights are above the target's ground: the trees' top is the hill's crest under
    # them, less the target's ground, plus their height.
    top = float(_hill(0.0, -21.0) - _hill(0.0, 0.0)) + TREES_TOP
    times, points = _enu_path(plan)
    flown = _prism_clearance(TREES, top, points[times <= plan["stages"][-1]["end_s"]])
    assert MARGIN - REFLIGHT_TOLERANCE_M <= flown.min() <= MARGIN + 0.05  # it shapes the plan
    (reported,) = plan["obstacles"]
    # The verifier's re-flight is the truth model's (the motors' lag, eq. 2's drag): a few
    # centimetres off this one, which may put it past the 0.05 m of "binds".
    assert abs(reported["least_clearance_m"] - MARGIN) <= 0.1 and reported["at_m"][2] >= top


def test_a_tree_line_in_a_wind_that_grows_with_height_is_cleared(planner):
    """Obstacles and a wind profile in one problem: both sets of parameters in p, in order."""
    request = _with(_polygon("obstacle", TREES, "trees", height_m=TREES_TOP))
    request["environment"]["wind"] = {
        "speed_mps": 4.0,
        "from_bearing_deg": 0.0,
        "profile": {"model": "power_law", "reference_height_m": 10.0, "exponent": 0.2},
    }
    plan = planner.plan(request, max_wall_s=60.0).to_dict()
    assert plan["status"] == "optimal", plan["reason"]
    (trees,) = plan["obstacles"]
    assert trees["name"] == "trees" and trees["least_clearance_m"] >= MARGIN - 0.05
    assert plan["verification"]["miss_distance_m"] < 0.3


def test_the_monte_carlo_flies_into_obstacles_as_into_the_ground(planner):
    """The sampled flights' clearance is to the obstacles too: without uncertainty each
    flight is the plan, whose least clearance is to the tree line (2 m), not the ground."""
    import dataclasses

    import shapely

    from planner.airspace.obstacles import Prism
    from planner.risk import Uncertainty, monte_carlo
    from planner.risk.recovery import grid_clearance
    from planner.sim.grid import step_grid

    result = planner.plan(_with(_polygon("obstacle", TREES, "trees", height_m=TREES_TOP)))
    plan = result.to_dict()
    (trees,) = plan["obstacles"]
    assert plan["verification"]["min_clearance_m"] > trees["least_clearance_m"] + 0.5
    flights = monte_carlo(result.manoeuvre, Uncertainty.none(), 2, 1, closed_loop=False)
    # At the Monte Carlo's steps (one per interval open loop), not the verifier's 1 ms.
    assert flights.open_loop.min_clearance.min() == pytest.approx(
        trees["least_clearance_m"], abs=0.2
    )
    # The clearance of a state, against the distance worked out by hand: a box 10 m high
    # from north -24 to -18 under a northbound track; 1.5 m across the track is east -1.5.
    grid = step_grid(result.manoeuvre, 1)
    box = Prism("box", shapely.box(-40.0, -24.0, 40.0, -18.0), 10.0)
    grid = dataclasses.replace(grid, obstacles=(box,), heading_xy=(0.0, 1.0))
    z = np.zeros((9, 3))
    z[0], z[5], z[2] = [-21.0, -30.0, -21.0], [1.5, 0.0, 50.0], [13.0, 12.0, 12.0]
    # Above the box by 3 m; 6 m south of it at 12 m (2 m above its top: hypot(6, 2));
    # 12 m up at x = -21 but 50 m across (east -50: 10 m off the box's end, 2 m over its
    # top), nearer the box than the ground.
    expected = [3.0, math.hypot(6.0, 2.0), math.hypot(10.0, 2.0)]
    assert grid_clearance(grid, z) == pytest.approx(expected, abs=1e-9)
