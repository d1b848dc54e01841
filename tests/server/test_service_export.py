"""Every export format, read back by an independent reader.

The plan comes from the real planner. CSVs are read by the csv module, the
QGroundControl plan by pymavlink's mission loader, and geodetic positions
are checked by converting them back to ENU with pymap3d.
"""

from __future__ import annotations

import csv
import io
import json
import math

import httpx
import numpy as np
import pymap3d
import pytest
from egm96_grid import undulation_m
from pymavlink import mavutil, mavwp
from service_harness import API_KEY, SMALL_NODES

from flight.events import with_events
from flight.exports import (
    export,
    mrs_csv,
    px4_csv,
    qgc_plan,
    trajectory_csv,
    trajectory_json,
)
from flight.samples import ExportError, resample
from planner import Planner
from schemas import Plan, PlanRequest

TARGET = {"lat_deg": 49.2, "lon_deg": 16.6, "alt_m": 310.0}


@pytest.fixture(scope="module")
def plan() -> dict:
    """A real plan with a geodetic target and a heading that is not a multiple of 90 deg."""
    request = PlanRequest.model_validate(
        {
            "payload": {"mass_kg": 0.85},
            "nodes": SMALL_NODES,
            "constraints": {"heading_deg": 60.0},
            "target": TARGET,
        }
    ).model_dump(mode="json")
    result = Planner().plan(request, max_wall_s=10.0)
    assert result.status == "optimal", result.to_dict().get("reason")
    document = result.to_dict()
    document["id"] = "p" * 32
    return Plan.model_validate(document).model_dump(mode="json")


def _source(plan: dict, key: str) -> tuple[np.ndarray, np.ndarray]:
    t = np.array([s["t_s"] for s in plan["trajectory"]])
    values = np.array([s[key] for s in plan["trajectory"]], dtype=float)
    return t, values


def test_resample_keeps_a_fixed_dt_and_interpolates_the_plan(plan):
    samples = resample(plan, 0.05)
    steps = np.diff(samples.t_s)
    t, position = _source(plan, "position_m")
    # A fixed dt, and the plan's own end as the last row when dt does not divide it.
    assert np.allclose(steps[:-1], 0.05) and 0.0 < steps[-1] <= 0.05 + 1e-9
    assert samples.t_s[-1] == pytest.approx(t[-1], abs=1e-9)
    for axis in range(3):
        # Away from events the plan is smooth, so the two interpolations agree.
        assert np.allclose(
            samples.position_m[:, axis], np.interp(samples.t_s, t, position[:, axis]), atol=1e-6
        )


def test_csv_has_a_header_and_one_row_per_dt(plan):
    text = trajectory_csv(plan, 0.1)
    rows = list(csv.DictReader(io.StringIO(text)))
    duration = plan["trajectory"][-1]["t_s"] - plan["trajectory"][0]["t_s"]
    # One row per dt, plus the release as its own row at t_rel (flight/events) and the
    # plan's last sample when dt does not divide the duration (flight/samples).
    on_grid = [r for r in rows if abs(float(r["t_s"]) / 0.1 - round(float(r["t_s"]) / 0.1)) < 1e-6]
    assert len(on_grid) == math.floor(duration / 0.1 + 1e-9) + 1
    assert len(rows) - len(on_grid) <= 2  # 0 when t_rel and the end fall on the grid.
    assert float(rows[-1]["t_s"]) == pytest.approx(plan["trajectory"][-1]["t_s"], abs=1e-6)
    assert list(rows[0]) == [
        "t_s",
        "stage",
        "x_m",
        "y_m",
        "z_m",
        "vx_mps",
        "vy_mps",
        "vz_mps",
        "pitch_rad",
        "pitch_ref_rad",
        "thrust_n",
        "mass_kg",
        "event",
        "lat_deg",
        "lon_deg",
        "alt_ellipsoid_m",
        "alt_amsl_m",
    ]
    times = [float(r["t_s"]) for r in rows if not r["event"]]  # Events: their own rows.
    assert np.allclose(np.diff(times)[:-1], 0.1, atol=2e-6)  # the last: to the plan's end
    assert {r["stage"] for r in rows} <= {"approach", "release", "recovery"}
    assert rows[0]["stage"] == "approach" and rows[-1]["stage"] == "recovery"
    releases = [r for r in rows if r["event"] == "release"]
    assert len(releases) == 1
    release_time = plan["release"]["time_s"]
    assert release_time - 1e-6 <= float(releases[0]["t_s"]) < release_time + 0.1
    # The mass drops at the release (immediate model): before it the payload is aboard.
    before = [float(r["mass_kg"]) for r in rows if float(r["t_s"]) < release_time - 0.1]
    after = [float(r["mass_kg"]) for r in rows if float(r["t_s"]) > release_time + 0.1]
    assert min(before) > max(after)


def test_geodetic_columns_agree_with_pymap3d(plan):
    rows = list(csv.DictReader(io.StringIO(trajectory_csv(plan, 0.2))))
    for row in rows:
        e, n, u = pymap3d.geodetic2enu(
            float(row["lat_deg"]),
            float(row["lon_deg"]),
            float(row["alt_ellipsoid_m"]),
            TARGET["lat_deg"],
            TARGET["lon_deg"],
            TARGET["alt_m"],
        )
        assert (
            math.dist((e, n, u), (float(row["x_m"]), float(row["y_m"]), float(row["z_m"]))) < 1e-3
        )
        # AMSL = ellipsoidal - N, N read from the EGM96 grid file itself.
        geoid_n = undulation_m(float(row["lat_deg"]), float(row["lon_deg"]))
        assert float(row["alt_amsl_m"]) == pytest.approx(
            float(row["alt_ellipsoid_m"]) - geoid_n, abs=1e-3
        )


def test_json_samples(plan):
    document = json.loads(trajectory_json(plan, 0.02))
    assert document["dt_s"] == 0.02 and document["target"].items() >= TARGET.items()
    samples = document["samples"]
    assert len(samples) == len(with_events(plan, resample(plan, 0.02)))
    assert [s["event"] for s in samples].count("release") == 1
    first = samples[0]
    assert set(first) >= {
        "t_s",
        "stage",
        "position_m",
        "velocity_mps",
        "pitch_rad",
        "thrust_n",
        "mass_kg",
        "lat_deg",
        "lon_deg",
        "alt_ellipsoid_m",
        "alt_amsl_m",
    }
    assert "EGM96" in document["geodetic"] and document["geoid"] == "EGM96"
    lat, lon, alt = pymap3d.enu2geodetic(*first["position_m"], *TARGET.values())
    assert first["lat_deg"] == pytest.approx(lat, abs=1e-8)
    assert first["lon_deg"] == pytest.approx(lon, abs=1e-8)


def test_mrs_is_x_y_z_heading_with_enu_yaw(plan):
    lines = list(csv.reader(io.StringIO(mrs_csv(plan, 0.2))))
    assert all(len(line) == 4 for line in lines)
    values = np.array(lines, dtype=float)  # No header: every line is numbers.
    # A fixed dt (the loader's), one line past the plan's end when 0.2 s does not divide it.
    grid = resample(plan, 0.2, tail="extrapolate")
    assert len(values) == len(grid)
    # Heading 60 deg (compass, clockwise from north) is 30 deg counter-clockwise from east.
    assert np.allclose(values[:, 3], math.radians(30.0), atol=1e-6)
    assert np.allclose(values[:, :3], grid.position_m, atol=1e-5)
    # The vehicle flies along its heading: the track's direction is the yaw.
    track = values[-1, :2] - values[0, :2]
    assert math.atan2(track[1], track[0]) == pytest.approx(math.radians(30.0), abs=1e-3)


def test_px4_is_ned_with_yaw_equal_to_the_bearing(plan):
    rows = list(csv.DictReader(io.StringIO(px4_csv(plan, 0.1))))
    samples = with_events(plan, resample(plan, 0.1))
    assert len(rows) == len(samples)
    for row, position, velocity in zip(rows, samples.position_m, samples.velocity_mps, strict=True):
        assert float(row["n_m"]) == pytest.approx(position[1], abs=1e-5)
        assert float(row["e_m"]) == pytest.approx(position[0], abs=1e-5)
        assert float(row["d_m"]) == pytest.approx(-position[2], abs=1e-5)
        assert float(row["vd_mps"]) == pytest.approx(-velocity[2], abs=1e-5)
        assert float(row["yaw_rad"]) == pytest.approx(math.radians(60.0), abs=1e-6)
    # Above the ground means negative down.
    assert float(rows[0]["d_m"]) < 0


def _wpl_from_plan(document: dict) -> str:
    """QGC WPL 110 text from a .plan's items (home first, as QGC writes it)."""
    lat, lon, alt = document["mission"]["plannedHomePosition"]
    lines = ["QGC WPL 110", f"0\t1\t0\t16\t0\t0\t0\t0\t{lat!r}\t{lon!r}\t{alt!r}\t1"]
    for seq, item in enumerate(document["mission"]["items"], start=1):
        p = [0.0 if v is None else float(v) for v in item["params"]]
        lines.append(
            "\t".join(
                map(str, [seq, 0, item["frame"], item["command"], *p, int(item["autoContinue"])])
            )
        )
    return "\n".join(lines) + "\n"


def test_qgc_plan_reads_back_in_pymavlink(plan, tmp_path):
    document = json.loads(qgc_plan(plan))
    assert document["fileType"] == "Plan" and document["mission"]["version"] == 2
    assert "timing" in document["firedrop"]["note"]
    assert all(
        item["type"] == "SimpleItem" and len(item["params"]) == 7
        for item in document["mission"]["items"]
    )
    path = tmp_path / "mission.waypoints"
    path.write_text(_wpl_from_plan(document))
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == 6
    items = [loader.wp(i) for i in range(loader.count())]
    mav = mavutil.mavlink.MAVLink(None)
    for item in items:
        item.pack(mav)  # A valid MISSION_ITEM on the wire.
    commands = [w.command for w in items]
    waypoint = mavutil.mavlink.MAV_CMD_NAV_WAYPOINT
    assert commands == [
        waypoint,  # The planned home (QGC writes it first).
        waypoint,
        mavutil.mavlink.MAV_CMD_DO_CHANGE_SPEED,
        waypoint,
        mavutil.mavlink.MAV_CMD_DO_GRIPPER,
        waypoint,
    ]
    gripper = items[4]
    assert gripper.command == 211
    assert gripper.param2 == mavutil.mavlink.GRIPPER_ACTION_RELEASE == 0
    # With the geoid installed, heights are AMSL (frame 0): h = H + N (the grid file's N).
    assert document["firedrop"]["heights"] == "amsl"
    assert document["mission"]["globalPlanAltitudeMode"] == 2
    home = items[0]
    entry, release = items[1], items[3]
    for item, enu in (
        (home, [*plan["entry"]["position_m"][:2], 0.0]),
        (entry, plan["entry"]["position_m"]),
        (release, plan["release"]["position_m"]),
    ):
        assert item.frame == mavutil.mavlink.MAV_FRAME_GLOBAL
        h = item.z + undulation_m(item.x, item.y)
        e, n, u = pymap3d.geodetic2enu(item.x, item.y, h, *TARGET.values())
        assert math.dist((e, n, u), enu) < 0.01
    assert entry.param4 == release.param4 == pytest.approx(60.0)
    # 310 m above the ellipsoid is about 265 m above sea level at Brno (N = 44.7 m).
    assert home.z == pytest.approx(310.0 - 44.71, abs=0.05)


def test_qgc_without_a_target_names_the_field(plan):
    no_target = {**plan, "request": {**plan["request"], "target": None}}
    with pytest.raises(ExportError) as err:
        qgc_plan(no_target)
    assert err.value.loc == "request.target"
    # The other formats work without one, in ENU only.
    assert "lat_deg" not in trajectory_csv(no_target, 0.5).splitlines()[0]


def test_a_plan_without_trajectory_cannot_be_exported(plan):
    infeasible = {**plan, "status": "infeasible", "trajectory": [], "heading_deg": None}
    for fmt in ("json", "csv", "mrs", "px4"):
        with pytest.raises(ExportError) as err:
            export(infeasible, fmt)
        assert err.value.loc == "trajectory"


def test_too_many_samples_is_refused(plan):
    with pytest.raises(ExportError) as err:
        resample(plan, 1e-4, max_samples=1000)
    assert err.value.loc == "dt"


# The same exports through the service.


@pytest.fixture(scope="module")
def served_plan(service) -> dict:
    import httpx
    from service_harness import API_KEY, small_request

    response = httpx.post(
        f"{service.url}/v1/plans",
        json=small_request(target=TARGET),
        headers={"X-API-Key": API_KEY},
        timeout=60,
    )
    assert response.status_code == 201, response.text
    return response.json()


@pytest.mark.parametrize(
    "fmt,media",
    [
        ("json", "application/json"),
        ("csv", "text/csv"),
        ("mrs", "text/csv"),
        ("px4", "text/csv"),
        ("qgc", "application/json"),
    ],
)
def test_every_format_over_http(http, served_plan, fmt, media):
    response = http.get(
        f"/v1/plans/{served_plan['id']}/trajectory", params={"format": fmt, "dt": 0.1}
    )
    assert response.status_code == 200, response.text
    assert response.headers["content-type"].startswith(media)
    assert served_plan["id"] in response.headers["content-disposition"]
    assert response.text == export(served_plan, fmt, 0.1)


@pytest.mark.parametrize(
    "params,loc",
    [
        ({"format": "kml"}, "format"),
        ({"dt": 0}, "dt"),
        ({"dt": -1}, "dt"),
        ({"dt": 0.000001}, "dt"),
    ],
)
def test_bad_export_parameters_are_422_naming_them(http, served_plan, params, loc):
    response = http.get(f"/v1/plans/{served_plan['id']}/trajectory", params=params)
    assert response.status_code == 422
    assert response.headers["content-type"] == "application/problem+json"
    assert response.json()["errors"][0]["loc"] == loc


def test_qgc_of_a_plan_without_target_is_422_over_http(http, client):
    from service_harness import small_request

    plan = client.plan(small_request(), deadline_s=5)
    response = http.get(f"/v1/plans/{plan.id}/trajectory", params={"format": "qgc"})
    assert response.status_code == 422
    assert response.json()["errors"][0]["loc"] == "request.target"


def test_export_of_a_missing_plan_is_404(http):
    assert http.get("/v1/plans/" + "0" * 32 + "/trajectory").status_code == 404


def test_exports_need_the_key_as_writes_do(service, served_plan):
    url = f"{service.url}/v1/plans/{served_plan['id']}/trajectory"
    refused = httpx.get(url, params={"format": "csv"}, timeout=30)
    assert refused.status_code == 401, refused.text
    assert refused.headers["content-type"] == "application/problem+json"
    assert "writes and exports" in refused.json()["detail"]
    # The key is checked first: a bad format without it is 401 too, and nothing computed.
    assert httpx.get(url, params={"format": "kml"}, timeout=30).status_code == 401
    wrong = httpx.get(url, headers={"X-API-Key": "not-a-key"}, timeout=30)
    assert wrong.status_code == 401
    keyed = httpx.get(url, headers={"Authorization": f"Bearer {API_KEY}"}, timeout=30)
    assert keyed.status_code == 200, keyed.text
