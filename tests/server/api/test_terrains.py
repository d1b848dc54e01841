"""DEMs over REST on a real service, on each store: stored, described, given back, listed,
deleted, kept across a restart; every bad upload refused by name with nothing stored; a
plan naming a DEM checked before any job is accepted.

The module's server (one per store) has small caps, so the limits are reached with
small files: FIREDROP_MAX_TERRAIN_BYTES 400 000 and FIREDROP_MAX_TERRAIN_PIXELS 250 000
(the real SRTM sample, 300 kB and 212 505 pixels, fits both). Its workers are not waited
for: no test here solves.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor

import httpx
import numpy as np
import pyproj
import pytest
from dem_files import LAT0, LON0, SRTM_ZION, UTM, flat, ridge, site_tiff, tiff_bytes
from rasterio.transform import from_origin
from service_harness import API_KEY, Server, small_request

MAX_BYTES = 400_000
MAX_PIXELS = 250_000
KEY = {"X-API-Key": API_KEY}
TIFF = {**KEY, "Content-Type": "image/tiff"}
X0, Y0 = pyproj.Transformer.from_crs("EPSG:4326", UTM, always_xy=True).transform(LON0, LAT0)
SMALL = from_origin(X0 - 50.0, Y0 + 50.0, 5.0, 5.0)


@pytest.fixture(scope="module", params=["sqlite", "postgres"])
def site(request, tmp_path_factory) -> Iterator[Server]:
    env = {
        "FIREDROP_API_KEYS": API_KEY,
        "FIREDROP_MAX_TERRAIN_BYTES": str(MAX_BYTES),
        "FIREDROP_MAX_TERRAIN_PIXELS": str(MAX_PIXELS),
        "FIREDROP_MAX_NODES_TOTAL": "120",
        "FIREDROP_LOG_LEVEL": "warning",
    }
    if request.param == "postgres":
        env["FIREDROP_DATABASE_URL"] = request.getfixturevalue("pg_cluster").create_database()
    server = Server(tmp_path_factory.mktemp(f"terrains-{request.param}") / "data", env=env)
    server.start()
    try:
        server.wait_healthy()
        yield server
    finally:
        server.cleanup()


def upload(site: Server, body: bytes, headers: dict | None = None, **params) -> httpx.Response:
    return httpx.post(
        f"{site.url}/v1/terrains",
        content=body,
        params=params,
        headers=TIFF if headers is None else headers,
        timeout=60,
    )


def stored(site: Server) -> set[str]:
    page = httpx.get(f"{site.url}/v1/terrains", params={"limit": 500}, timeout=30).json()
    return {item["id"] for item in page["items"]}


def test_a_utm_dem_is_stored_described_and_given_back_byte_for_byte(site):
    body = site_tiff(ridge)
    answer = upload(site, body, vertical_datum="egm96", name="ridge")
    assert answer.status_code == 201, answer.text
    info = answer.json()
    assert answer.headers["location"] == f"/v1/terrains/{info['id']}"
    assert info["crs"]["epsg"] == 32633 and info["crs"]["unit"] == "metre"
    assert info["size"] == {"width": 120, "height": 120}
    assert info["resolution"] == {"x": 5.0, "y": 5.0}
    bounds, box = info["bounds"], info["bounds_wgs84"]
    assert bounds["right"] - bounds["left"] == pytest.approx(600.0)
    assert box["west_deg"] < LON0 < box["east_deg"] and box["south_deg"] < LAT0 < box["north_deg"]
    assert info["vertical_datum"] == "egm96" and info["voids"] == 0
    assert info["height_range"]["min_m"] == pytest.approx(300.0, abs=0.01)
    assert info["height_range"]["max_m"] == pytest.approx(312.0, abs=0.01)
    assert info["name"] == "ridge" and info["file_bytes"] == len(body)
    url = f"{site.url}/v1/terrains/{info['id']}"
    assert httpx.get(url).json() == info
    for asked in ({"params": {"format": "tiff"}}, {"headers": {"Accept": "image/tiff"}}):
        file = httpx.get(url, **asked)
        assert file.status_code == 200 and file.headers["content-type"] == "image/tiff"
        assert file.content == body
        assert f"terrain-{info['id']}.tif" in file.headers["content-disposition"]


def test_the_real_srtm_sample_is_described_as_srtm(site):
    answer = upload(site, SRTM_ZION.read_bytes(), vertical_datum="egm96")
    assert answer.status_code == 201, answer.text
    info = answer.json()
    assert info["crs"]["epsg"] == 4326 and info["crs"]["unit"] == "degree"
    assert info["size"] == {"width": 465, "height": 457}
    assert info["resolution"]["x"] == pytest.approx(3 / 3600, rel=1e-6)
    assert info["height_range"] == {"min_m": 1024.0, "max_m": 2892.0}
    # A geographic DEM's bounds are its WGS84 bounds: Zion, Utah.
    assert info["bounds_wgs84"]["west_deg"] == pytest.approx(info["bounds"]["left"])
    assert -113.3 < info["bounds"]["left"] < info["bounds"]["right"] < -112.8


def test_dems_are_listed_newest_first_page_by_page_and_deleted(site):
    ids = [upload(site, site_tiff(flat, half_m=50.0), vertical_datum="ellipsoid").json()["id"]]
    ids += [upload(site, site_tiff(flat, half_m=50.0), vertical_datum="ellipsoid").json()["id"]]
    first = httpx.get(f"{site.url}/v1/terrains", params={"limit": 1}).json()
    assert [item["id"] for item in first["items"]] == [ids[1]]
    second = httpx.get(
        f"{site.url}/v1/terrains", params={"limit": 1, "cursor": first["next_cursor"]}
    )
    assert [item["id"] for item in second.json()["items"]] == [ids[0]]
    bad = httpx.get(f"{site.url}/v1/terrains", params={"cursor": "nonsense"})
    assert bad.status_code == 422 and bad.json()["errors"][0]["loc"] == "cursor"
    url = f"{site.url}/v1/terrains/{ids[0]}"
    assert httpx.delete(url).status_code == 401
    assert httpx.delete(url, headers=KEY).status_code == 204
    gone = httpx.get(url)
    assert (
        gone.status_code == 404 and gone.json()["type"] == "urn:firedrop:problem:terrain-not-found"
    )
    assert httpx.delete(url, headers=KEY).status_code == 404
    assert ids[0] not in stored(site) and ids[1] in stored(site)


def _refusals() -> list[tuple[str, bytes, dict, dict, int, str, str]]:
    """(what, body, headers, query, status, loc or "", words) of every bad upload."""
    heights = np.full((20, 20), 300.0)
    spike = heights.copy()
    spike[3, 4] = 10_000.0
    egm96 = {"vertical_datum": "egm96"}
    return [
        ("not a TIFF", b"GIF89a" + b"\0" * 100, TIFF, egm96, 422, "dem", "is not a TIFF"),
        ("no CRS", tiff_bytes(heights, SMALL, None), TIFF, egm96, 422, "dem", "has no CRS"),
        ("3 bands", tiff_bytes(heights, SMALL, UTM, bands=3), TIFF, egm96, 422, "dem", "3 bands"),
        ("no datum", tiff_bytes(heights, SMALL, UTM), TIFF, {}, 422, "vertical_datum", "declare"),
        ("bad datum", tiff_bytes(heights, SMALL, UTM), TIFF, {"vertical_datum": "navd88"}, 422,
         "vertical_datum", "egm96"),
        ("all nodata", tiff_bytes(np.full((20, 20), -9999.0), SMALL, UTM, nodata=-9999.0), TIFF,
         egm96, 422, "dem", "has no data"),
        ("implausible", tiff_bytes(spike, SMALL, UTM), TIFF, egm96, 422, "dem", "10000 m at row 3"),
        ("pixels", tiff_bytes(np.zeros((600, 600)), SMALL, UTM, dtype="uint8"), TIFF, egm96, 422,
         "dem", "FIREDROP_MAX_TERRAIN_PIXELS"),
        ("bytes", b"II*\x00" + bytes(MAX_BYTES), TIFF, egm96, 413, "",
         "FIREDROP_MAX_TERRAIN_BYTES"),
        ("media type", site_tiff(flat, half_m=50.0), {**KEY, "Content-Type": "application/json"},
         egm96, 415, "", "Content-Type: image/tiff"),
        ("no key", site_tiff(flat, half_m=50.0), {"Content-Type": "image/tiff"}, egm96, 401, "",
         "API key"),
        ("truncated", site_tiff(ridge)[:20_000], TIFF, egm96, 422, "dem", "not a readable"),
        ("cut in its header", site_tiff(ridge)[:100], TIFF, egm96, 422, "dem", "not a readable"),
        ("declares 60000 x 60000", _declaring(60_000, 60_000), TIFF, egm96, 422, "dem",
         "3600000000 pixels"),
        ("garbage after the magic", b"II*\x00" + bytes(range(256)) * 8, TIFF, egm96, 422, "dem",
         "not a readable"),
        ("local CRS", tiff_bytes(heights, SMALL, 'LOCAL_CS["site",UNIT["metre",1]]'), TIFF, egm96,
         422, "dem", "cannot transform to WGS84"),
    ]  # fmt: skip


def _declaring(width: int, height: int) -> bytes:
    """A small GeoTIFF whose header says it is ``width`` x ``height`` pixels (a bomb's)."""
    tiff = bytearray(tiff_bytes(np.full((20, 20), 300.0), SMALL, UTM))
    ifd = struct.unpack("<I", tiff[4:8])[0]
    for entry in range(struct.unpack("<H", tiff[ifd : ifd + 2])[0]):
        at = ifd + 2 + 12 * entry
        tag, kind = struct.unpack("<HH", tiff[at : at + 4])
        if tag in (256, 257):  # ImageWidth, ImageLength: SHORT or LONG.
            value = width if tag == 256 else height
            tiff[at + 8 : at + 12] = struct.pack("<I", value) if kind == 4 else b"\0\0\0\0"
            if kind == 3:
                tiff[at + 8 : at + 10] = struct.pack("<H", min(value, 65_535))
    return bytes(tiff)


def test_every_bad_upload_is_refused_by_name_and_stores_nothing(site):
    before = stored(site)
    for what, body, headers, query, status, loc, words in _refusals():
        answer = upload(site, body, headers, **query)
        assert answer.status_code == status, (what, answer.text)
        problem = answer.json()
        assert answer.headers["content-type"] == "application/problem+json", what
        if loc:
            assert problem["errors"][0]["loc"] == loc, (what, problem)
        said = " ".join([problem["detail"], *(e["message"] for e in problem["errors"])])
        assert words in said, (what, said)
        assert stored(site) == before, what
    pixels = upload(site, _refusals()[7][1], **{"vertical_datum": "egm96"}).json()["errors"][0]
    assert pixels["limit"] == MAX_PIXELS and pixels["value"] == 360_000
    assert (
        str(MAX_BYTES) in upload(site, _refusals()[8][1], vertical_datum="egm96").json()["detail"]
    )


def test_a_chunked_body_past_the_cap_is_refused_before_it_is_read_whole(site):
    def chunks() -> Iterator[bytes]:
        yield b"II*\x00"
        for _ in range(10):
            yield bytes(MAX_BYTES // 8)

    before = stored(site)
    answer = httpx.post(f"{site.url}/v1/terrains", content=chunks(), headers=TIFF, timeout=60)
    assert answer.status_code == 413 and "FIREDROP_MAX_TERRAIN_BYTES" in answer.json()["detail"]
    assert stored(site) == before


def _plan(site: Server, terrain: dict) -> httpx.Response:
    body = small_request(environment={"terrain": terrain})
    return httpx.post(f"{site.url}/v1/plans", json=body, headers=KEY, timeout=60)


def test_a_plan_naming_a_dem_is_checked_before_any_job_is_accepted(site):
    plans = httpx.get(f"{site.url}/v1/plans").json()["items"]
    unknown = _plan(site, {"dem_id": "0" * 32})
    assert unknown.status_code == 422
    error = unknown.json()["errors"][0]
    assert (
        error["loc"] == "environment.terrain.dem_id" and "names no stored DEM" in error["message"]
    )
    dem_id = upload(site, site_tiff(ridge), vertical_datum="egm96").json()["id"]
    known = _plan(site, {"dem_id": dem_id})
    assert known.status_code == 422 and known.json()["type"].endswith("scenario-rejected")
    error = known.json()["errors"][0]
    # Known, and handed to the planner: without the request's target it cannot be placed.
    assert error["loc"] == "target" and "a DEM needs the target" in error["message"]
    both = _plan(site, {"dem_id": dem_id, "grade_percent": 10.0})
    assert both.status_code == 422 and both.json()["errors"][0]["loc"] == "environment.terrain"
    assert "a DEM replaces the plane" in both.json()["errors"][0]["message"]
    junk = _plan(site, {"dem_id": "../etc/passwd"})
    assert (
        junk.status_code == 422 and junk.json()["errors"][0]["loc"] == "environment.terrain.dem_id"
    )
    assert httpx.get(f"{site.url}/v1/plans").json()["items"] == plans


def test_a_restart_keeps_an_uploaded_dem(site):
    body = site_tiff(ridge, half_m=100.0)
    info = upload(site, body, vertical_datum="egm2008").json()
    site.kill()  # as a power cut would: a 201 was committed first
    site.start()
    site.wait_healthy()
    url = f"{site.url}/v1/terrains/{info['id']}"
    assert httpx.get(url).json() == info
    assert httpx.get(url, params={"format": "tiff"}).content == body


def test_concurrent_uploads_on_a_full_disk_store_only_what_they_answered(make_server, tmp_path):
    """Eight clients upload 16 DEMs of 360 kB into a 3 MB tmpfs at once: each is 201 or a
    507 naming the DEM's size and DELETE /v1/terrains; exactly the 201s are kept, byte for
    byte; a DEM deleted on the full disk makes room for the next."""
    data = tmp_path / "tmpfs"
    data.mkdir()
    mount = 'mount -t tmpfs -o size=3m firedrop-test "$0" && exec "$@"'
    server = make_server(
        "tmpfs",
        env={"FIREDROP_API_KEYS": API_KEY, "FIREDROP_MAX_TERRAIN_BYTES": str(MAX_BYTES)},
        prefix=["unshare", "-m", "--propagation", "private", "sh", "-c", mount, str(data)],
    ).start()
    server.wait_healthy()
    rng = np.random.default_rng(38)
    square = from_origin(X0 - 750.0, Y0 + 750.0, 5.0, 5.0)
    bodies = [tiff_bytes(300.0 + rng.random((300, 300)), square, UTM) for _ in range(16)]
    with ThreadPoolExecutor(8) as clients:
        answers = list(
            clients.map(lambda body: upload(server, body, vertical_datum="egm96"), bodies)
        )
    statuses = [answer.status_code for answer in answers]
    assert set(statuses) == {201, 507}, statuses
    kept = {
        a.json()["id"]: body
        for a, body in zip(answers, bodies, strict=True)
        if a.status_code == 201
    }
    for answer in answers:
        if answer.status_code == 507:
            assert answer.headers["content-type"] == "application/problem+json"
            detail = answer.json()["detail"]
            assert "(a DEM)" in detail and "DELETE /v1/terrains/{id}" in detail, detail
    assert stored(server) == set(kept)
    for terrain_id, body in kept.items():
        url = f"{server.url}/v1/terrains/{terrain_id}"
        assert httpx.get(url, params={"format": "tiff"}).content == body
    gone = next(iter(kept))
    assert httpx.delete(f"{server.url}/v1/terrains/{gone}", headers=KEY).status_code == 204
    assert upload(server, bodies[-1], vertical_datum="egm96").status_code == 201
    assert "Traceback" not in server.log()
