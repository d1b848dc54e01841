"""Plans over a DEM: eq. 18 against the real ground, the payload's landing on it, the plane's
check, the same DEM in two CRSs, and a real SRTM sample.

The ridge plan is flown again here by SciPy's ``solve_ivp`` on the paper's equations
(eq. 2's drag, eq. 6's pitch loop, the mass step of eq. 8), the plan's controls held over
each interval, and its clearance checked against the raw raster (bilinear, every 1 ms):
an integrator and a ground of the test's own, not the verifier's.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from dem_files import LAT0, LON0, SRTM_ZION, UTM, cliff, ridge, site_tiff, valley
from reflight import reflown as _reflown

from planner import Planner, ScenarioError
from planner.model.constants import GRAVITY_MPS2
from planner.terrain.dem import read_dem
from planner.terrain.surface import surface_about

TARGET = {"lat_deg": LAT0, "lon_deg": LON0}
NORTHBOUND = {
    "payload": {"mass_kg": 0.85},
    "target": TARGET,
    "constraints": {"heading_deg": 0.0},
    "risk": {"samples": 0},
    "conventional": {"enabled": False},
}
H_MIN = 3.0
REFLIGHT_TOLERANCE_M = 0.03
"""The plan's RK4 steps of up to 0.1 s against solve_ivp's 1 ms: centimetres."""


def _dem(site, crs=UTM, step_m=2.5):
    return read_dem(site_tiff(site, crs, half_m=250.0, step_m=step_m), vertical_datum="egm96")


def _on(request: dict, dem_id: str) -> dict:
    return {**request, "environment": {"terrain": {"dem_id": dem_id}}}


@pytest.fixture(scope="module")
def planner() -> Planner:
    return Planner(helper=False, library=False)


@pytest.fixture(scope="module")
def ridge_dem():
    return _dem(ridge)


@pytest.fixture(scope="module")
def ridge_plan(planner, ridge_dem):
    return planner.plan(_on(NORTHBOUND, "ridge"), max_wall_s=30.0, dems={"ridge": ridge_dem})


def _reflown_clearance(plan: dict, dem, target=(LAT0, LON0)) -> tuple[np.ndarray, np.ndarray]:
    """(p_x, clearance) of the plan re-flown at 1 ms over the raw raster (bilinear)."""
    times, states = _reflown(plan, plan["request"])
    assert times[-1] == pytest.approx(plan["stages"][-1]["end_s"])
    psi = math.radians(plan["heading_deg"])
    px = states[:, 0]
    ground = surface_about(dem, *target).height_m(px * math.sin(psi), px * math.cos(psi))
    return px, states[:, 2] - ground


def _landing_miss(plan: dict, dem, target=(LAT0, LON0)) -> float:
    """From the target to where the payload, released from the re-flown state at t_rel,
    meets the raw raster (ideal ballistics, 0.1 ms steps)."""
    times, states = _reflown(plan, plan["request"])
    px, vx, pz, vz, _ = states[int(np.argmin(np.abs(times - plan["release"]["time_s"])))]
    t = np.arange(0.0, 10.0, 1e-4)
    x, z = px + vx * t, pz + vz * t - 0.5 * GRAVITY_MPS2 * t * t
    psi = math.radians(plan["heading_deg"])
    ground = surface_about(dem, *target).height_m(x * math.sin(psi), x * math.cos(psi))
    i = int(np.argmax(z - ground <= 0.0))
    return math.hypot(x[i], ground[i])


def test_a_ridge_across_the_approach_is_cleared_at_every_millisecond(ridge_plan, ridge_dem):
    plan = ridge_plan.to_dict()
    assert plan["status"] == "optimal"
    px, clearance = _reflown_clearance(plan, ridge_dem)
    assert clearance.min() >= H_MIN - REFLIGHT_TOLERANCE_M
    states = np.column_stack([px, clearance])
    # The ridge binds: the pass over it is within the dilation's metre (on a flank of
    # slope up to 1) of the bound (planner.terrain.site.DILATION_M).
    over_ridge = np.abs(states[:, 0] + 22.0) < 10.0
    assert clearance[over_ridge].min() < H_MIN + 1.0


def test_the_payload_lands_on_the_target_on_the_dem_surface(ridge_plan, ridge_dem):
    plan = ridge_plan.to_dict()
    assert plan["verification"]["miss_distance_m"] < 0.3
    assert _landing_miss(plan, ridge_dem) < 0.3
    impact = plan["verification"]["impact_m"]
    assert math.hypot(impact[0], impact[1]) < 0.3 and abs(impact[2]) < 0.3


def test_the_plan_says_the_same_plan_on_the_plane_would_hit_the_ridge(
    planner, ridge_plan, ridge_dem
):
    site = ridge_plan.to_dict()["site"]
    assert site["plane_would_hit"] and site["vertical_datum"] == "egm96"
    assert site["target_ground_m"] == pytest.approx(300.0 + ridge(0.0, 0.0), abs=0.05)
    worst = site["plane_strikes"][0]
    assert -30.0 < worst["worst_m"] < -15.0 and worst["depth_m"] > 5.0
    assert "would hit the DEM" in site["plane_check"]
    # And the plane's own plan does: flown as planned, it is in the ridge.
    flat = planner.plan(NORTHBOUND, max_wall_s=30.0)
    states = flat.manoeuvre.states
    surface = surface_about(ridge_dem, LAT0, LON0)
    assert (states[:, 2] - surface.height_m(0.0 * states[:, 0], states[:, 0])).min() < 0.0
    assert flat.to_dict().get("site") is None


def test_the_same_dem_in_utm_and_in_wgs84_gives_the_same_plan(planner):
    # 1 m pixels: at 2.5 m the two rasters' bilinear crests differ by 0.6 m themselves.
    plans = [
        planner.plan(
            _on(NORTHBOUND, "ridge"), max_wall_s=30.0, dems={"ridge": _dem(ridge, crs, 1.0)}
        )
        for crs in (UTM, "EPSG:4326")
    ]
    assert all(p.status == "optimal" for p in plans)
    a, b = (p.manoeuvre.states for p in plans)
    assert np.hypot(a[:, 0] - b[:, 0], a[:, 2] - b[:, 2]).max() < 0.5


@pytest.mark.parametrize(
    "site,heading",
    [(valley, 90.0), (cliff, 0.0)],
    ids=["valley-across", "cliff-behind-the-target"],
)
def test_a_valley_and_a_cliff_behind_the_target(planner, site, heading):
    dem = _dem(site)
    request = _on({**NORTHBOUND, "constraints": {"heading_deg": heading}}, "site")
    result = planner.plan(request, max_wall_s=30.0, dems={"site": dem})
    plan = result.to_dict()
    assert plan["status"] == "optimal"
    assert _reflown_clearance(plan, dem)[1].min() >= H_MIN - REFLIGHT_TOLERANCE_M
    assert _landing_miss(plan, dem) < 0.3


def test_a_free_heading_over_a_ridge_costs_what_crossing_it_costs(planner, ridge_dem, ridge_plan):
    free = {**NORTHBOUND, "constraints": {}}
    result = planner.plan(_on(free, "ridge"), max_wall_s=60.0, dems={"ridge": ridge_dem})
    assert result.status == "optimal"
    flat = planner.plan(NORTHBOUND, max_wall_s=30.0)
    # Crossing the ridge costs more than the plane's run, and the search found a heading at
    # least as good as the crossing.
    assert ridge_plan.manoeuvre.cost > flat.manoeuvre.cost + 0.1
    assert result.manoeuvre.cost <= ridge_plan.manoeuvre.cost + 1e-6
    clearance = _reflown_clearance(result.to_dict(), ridge_dem)[1]
    assert clearance.min() >= H_MIN - REFLIGHT_TOLERANCE_M


def test_a_dem_plan_needs_the_target_and_a_dem_that_covers_the_manoeuvre(planner):
    small = read_dem(site_tiff(ridge, UTM, half_m=40.0), vertical_datum="egm96")
    with pytest.raises(ScenarioError) as caught:
        planner.plan(_on(NORTHBOUND, "small"), dems={"small": small})
    assert caught.value.loc == "environment.terrain.dem_id"
    assert "no height along the approach" in caught.value.message
    no_target = {k: v for k, v in NORTHBOUND.items() if k != "target"}
    with pytest.raises(ScenarioError) as caught:
        planner.plan(_on(no_target, "small"), dems={"small": small})
    assert caught.value.loc == "target"


def test_a_plan_on_the_real_srtm_sample(planner):
    dem = read_dem(SRTM_ZION, vertical_datum="egm96")
    request = {
        **NORTHBOUND,
        "target": {"lat_deg": 37.30, "lon_deg": -113.05},
        "start": {"altitude_m": 40.0},
        "constraints": {},
        "environment": {"terrain": {"dem_id": "zion"}},
    }
    result = planner.plan(request, max_wall_s=60.0, dems={"zion": dem})
    plan = result.to_dict()
    assert plan["status"] == "optimal", plan["reason"]
    clearance = _reflown_clearance(plan, dem, (37.30, -113.05))[1]
    assert clearance.min() >= H_MIN - REFLIGHT_TOLERANCE_M
    assert _landing_miss(plan, dem, (37.30, -113.05)) < 0.3
    assert plan["site"]["vertical_datum"] == "egm96"


def test_the_monte_carlo_flies_over_the_dem(planner, ridge_dem):
    from planner.risk.recovery import grid_clearance
    from planner.sim.grid import step_grid

    request = {**_on(NORTHBOUND, "ridge"), "risk": {"samples": 40}}
    result = planner.plan(request, max_wall_s=30.0, dems={"ridge": ridge_dem})
    closed = result.to_dict()["risk"]["closed_loop"]
    assert closed["ground_contact_probability"]["estimate"] < 0.1
    assert closed["cep50_m"] < 3.0
    # Its clearance is over the raster: 20 m up over the crest is 8 m above the ridge.
    grid = step_grid(result.manoeuvre, 2)
    z = np.zeros((8, 1))
    z[0], z[2] = -22.0, 20.0
    assert grid_clearance(grid, z)[0] == pytest.approx(20.0 - 12.0, abs=0.3)


def test_a_dem_plan_re_plans_in_its_process_and_as_a_stored_plan_with_its_dem(
    planner, ridge_plan, ridge_dem
):
    state = ridge_plan.manoeuvre.states[5]
    asked = {
        "state": {
            "position_m": [0.0, state[0], state[2]],
            "velocity_mps": [0.0, state[1], state[3]],
            "pitch_rad": state[4],
        }
    }
    again = planner.replan(ridge_plan, asked)
    assert again.status == "optimal" and again.to_dict()["site"]["plane_would_hit"]
    stored = planner.replan(ridge_plan.to_dict(), asked, dems={"ridge": ridge_dem})
    assert stored.status == "optimal" and stored.to_dict()["site"] == again.to_dict()["site"]
    # The same problem from the same warm start: the same re-plan as in the plan's process.
    assert np.allclose(stored.manoeuvre.states, again.manoeuvre.states, atol=1e-6)
    with pytest.raises(ScenarioError) as caught:
        planner.replan(ridge_plan.to_dict(), asked)
    assert caught.value.loc == "environment.terrain.dem_id"
    assert "which the planner was not given" in caught.value.message


def test_a_gradual_release_lands_its_parcels_on_the_dem(planner):
    dem = _dem(valley)
    request = {
        **_on({**NORTHBOUND, "constraints": {"heading_deg": 90.0}}, "valley"),
        "payload": {"mass_kg": 0.85, "release": {"model": "pump", "aim": "centroid"}},
    }
    result = planner.plan(request, max_wall_s=30.0, dems={"valley": dem})
    plan = result.to_dict()
    assert plan["status"] == "optimal"
    footprint = plan["footprint"]
    surface = surface_about(dem, LAT0, LON0)
    parcels = np.array(footprint["parcels_m"])
    # Every parcel lies on the raster, and the valley's floor rises away from the target.
    ground = surface.height_m(parcels[:, 0], parcels[:, 1])
    assert np.abs(parcels[:, 2] - ground).max() < 1e-6
    assert footprint["length_m"] > 0.5
    # The centroid is aimed on the profile's tangent at the target; on the raster it lands
    # within what the valley's curvature over the 2.6 m footprint moves it (5 mm).
    assert math.hypot(*footprint["centroid_m"][:2]) < 0.1


def test_a_target_height_left_null_is_the_dems_ground(planner, ridge_dem):
    request = {**_on(NORTHBOUND, "ridge"), "target": {**TARGET, "alt_m": None}}
    plan = planner.plan(request, max_wall_s=30.0, dems={"ridge": ridge_dem}).to_dict()
    assert plan["status"] == "optimal"
    target = plan["request"]["target"]
    assert target["alt_datum"] == "amsl"
    assert target["alt_m"] == pytest.approx(plan["site"]["target_ground_m"])
    with pytest.raises(ScenarioError) as caught:
        planner.plan({**NORTHBOUND, "target": {**TARGET, "alt_m": None}})
    assert caught.value.loc == "target.alt_m"


def test_a_target_height_left_out_over_a_dem_is_the_dems_and_a_wrong_one_is_refused(
    planner, ridge_dem, ridge_plan
):
    # The ridge plan's target gives no alt_m: the DEM's ground, not the 0 m default.
    target = ridge_plan.to_dict()["request"]["target"]
    assert target["alt_m"] == pytest.approx(ridge_plan.to_dict()["site"]["target_ground_m"])
    # The synthetic site's ground is 300 m + the ridge's foot (EGM96): 0 m is refused by name.
    for alt_m, alt_datum in ((0.0, "ellipsoid"), (285.0, "amsl")):
        request = {**_on(NORTHBOUND, "ridge"), "target": {**TARGET, "alt_m": alt_m}}
        request["target"]["alt_datum"] = alt_datum
        with pytest.raises(ScenarioError) as caught:
            planner.plan(request, max_wall_s=30.0, dems={"ridge": ridge_dem})
        assert caught.value.loc == "target.alt_m" and "from the DEM's ground" in (
            caught.value.message
        )
    near = {**_on(NORTHBOUND, "ridge"), "target": {**TARGET, "alt_m": 302.0, "alt_datum": "amsl"}}
    assert planner.plan(near, max_wall_s=30.0, dems={"ridge": ridge_dem}).status == "optimal"


def test_a_start_in_the_ridge_is_refused_and_a_free_heading_avoids_it(planner, ridge_dem):
    over = {**NORTHBOUND, "start": {"distance_m": 22.0, "altitude_m": 10.0}}
    with pytest.raises(ScenarioError) as caught:
        planner.plan(_on(over, "ridge"), dems={"ridge": ridge_dem})
    assert caught.value.loc == "start.altitude_m"
    assert "above the DEM's ground under it" in caught.value.message
    assert caught.value.limit == pytest.approx(12.0 - ridge(0.0, 0.0) + H_MIN, abs=0.3)
    # With the heading free the headings whose start is in the ridge are no candidates.
    free = {**over, "constraints": {}}
    result = planner.plan(_on(free, "ridge"), max_wall_s=60.0, dems={"ridge": ridge_dem})
    assert result.status == "optimal"
    assert not -45.0 < ((result.manoeuvre.heading_deg + 180.0) % 360.0) - 180.0 < 45.0


def test_the_fire_zones_exposure_is_measured_above_the_dem(planner):
    dem = _dem(cliff)
    request = {**_on(NORTHBOUND, "cliff"), "fire_zone": {"radius_m": 30.0}}
    plan = planner.plan(request, max_wall_s=30.0, dems={"cliff": dem}).to_dict()
    samples = np.array([s["position_m"] for s in plan["trajectory"]])
    over = np.hypot(samples[:, 0], samples[:, 1]) <= 30.0
    ground = surface_about(dem, LAT0, LON0).height_m(samples[:, 0], samples[:, 1])
    lowest = (samples[:, 2] - ground)[over].min()
    assert plan["exposure"]["lowest_height_m"] == pytest.approx(lowest, abs=1e-9)


def test_a_dem_plan_exports_with_amsl_heights_from_the_dem(planner, ridge_dem):
    import json as json_module

    from flight.exports import trajectory_json

    request = {**_on(NORTHBOUND, "ridge"), "target": {**TARGET, "alt_m": None}}
    plan = planner.plan(request, max_wall_s=30.0, dems={"ridge": ridge_dem}).to_dict()
    first = json_module.loads(trajectory_json(plan, dt=0.5))["samples"][0]
    # The start is 25 m above the target's ground, which the DEM puts at 300.1 m AMSL.
    ground = plan["site"]["target_ground_m"]
    assert first["alt_amsl_m"] == pytest.approx(ground + 25.0, abs=1e-3)
