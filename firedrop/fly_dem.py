"""The DEM a plan over one re-plans over in flight: ``--dem FILE``, or the service's copy.

A plan over a DEM (``plan.site``) re-plans over the same ground (docs/sites.md): the
executor's re-planner needs the DEM's GeoTIFF. It is the ``--dem`` file when given
(checked to be the plan's DEM: the same ground at the target), else the service's copy
when the plan came from the service, else the flight is refused before anything moves.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

SAME_GROUND_M = 0.01
"""A --dem file is the plan's DEM when it puts the target's ground within this of the plan's."""


def plan_dems(plan: dict[str, Any], args: argparse.Namespace, from_service: bool) -> dict:
    """``{dem_id: DemFile}`` for a plan over a DEM, ``{}`` on the plane; raises ValueError
    (in words, with what to change) when the DEM cannot be had or is not the plan's."""
    from flight.executor.replanning import DemFile

    site = plan.get("site") or {}
    dem_id = site.get("dem_id")
    if not dem_id:
        return {}
    datum = str(getattr(args, "vertical_datum", None) or site.get("vertical_datum"))
    if getattr(args, "dem", None) is not None:
        try:
            tiff = Path(args.dem).read_bytes()
        except OSError as exc:
            raise ValueError(f"--dem {args.dem}: {exc}") from None
        file = DemFile(tiff, datum)
        _check_same_ground(plan, file, f"--dem {args.dem}")
        return {dem_id: file}
    if from_service:
        return {dem_id: DemFile(_service_copy(args.server, dem_id), datum)}
    raise ValueError(
        f"the plan flies over the DEM {dem_id}: give its GeoTIFF with --dem FILE so the "
        "re-plans fly over it too, or fly without re-plans (--replan-hz 0)"
    )


def _service_copy(server: str, dem_id: str) -> bytes:
    import httpx

    url = f"{server.rstrip('/')}/v1/terrains/{dem_id}"
    try:
        response = httpx.get(url, params={"format": "tiff"}, timeout=60)
    except httpx.HTTPError as exc:
        raise ValueError(f"the plan's DEM {dem_id} was not fetched from {url}: {exc}") from None
    if response.status_code != 200:
        raise ValueError(
            f"the plan's DEM {dem_id} is not on {server} (HTTP {response.status_code}): "
            "give its GeoTIFF with --dem FILE"
        )
    return response.content


def _check_same_ground(plan: dict[str, Any], file: Any, what: str) -> None:
    """The file puts the target's ground where the plan's DEM did, or it is another DEM."""
    from planner import read_dem
    from planner.terrain.surface import surface_about

    target = plan["request"]["target"]
    try:
        dem = read_dem(file.tiff, vertical_datum=file.vertical_datum)
        ground = surface_about(dem, target["lat_deg"], target["lon_deg"]).target_height.value_m
    except Exception as exc:  # noqa: BLE001 - a DemError or CoverageError, said in words
        raise ValueError(f"{what}: {getattr(exc, 'message', exc)}") from None
    planned = float(plan["site"]["target_ground_m"])
    if abs(ground - planned) > SAME_GROUND_M:
        raise ValueError(
            f"{what} is not the plan's DEM: it puts the target's ground at {ground:.2f} m, "
            f"the plan's DEM at {planned:.2f} m; give the file the plan was made over"
        )
