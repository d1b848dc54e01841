"""The DEMs a plan job names, from the store to the worker: found, or refused by name.

A request names a stored DEM in ``environment.terrain.dem_id``. The service
checks that it is kept before a job is accepted (``server.api.admission``), and
the job board reads its file and datum when it hands the job to the pool
(:func:`terrain_files`), on whichever replica runs the job: the jobs table keeps
the request alone, the worker gets the file with the task
(``server.pool.base.SolveTask.terrains``), and the planner never reads a store.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

from schemas import FieldError
from server.core.problems import ServiceError
from server.pool import TerrainFile
from server.store import TerrainStore

DEM_ID_LOC = "environment.terrain.dem_id"


class UnknownDem(ServiceError):
    """A request naming a DEM the store does not keep (never uploaded, or deleted)."""

    def __init__(self, dem_id: str):
        message = (
            f"names no stored DEM ({dem_id}): upload the GeoTIFF with POST /v1/terrains and "
            "give the id it answers (GET /v1/terrains lists the DEMs kept)"
        )
        super().__init__(
            422,
            f"{DEM_ID_LOC} {message}",
            slug="invalid-request",
            errors=[FieldError(loc=DEM_ID_LOC, message=message, value=dem_id)],
        )


def dem_ids(payload: Mapping[str, Any]) -> list[str]:
    """The DEM ids a job names: a plan's request's, or the previous plan's of a re-plan."""
    request = payload.get("request") or (payload.get("previous_plan") or {}).get("request")
    terrain = ((request or {}).get("environment") or {}).get("terrain") or {}
    dem_id = terrain.get("dem_id")
    return [dem_id] if dem_id else []


def terrain_files(store: TerrainStore, payload: Mapping[str, Any]) -> dict[str, TerrainFile]:
    """The files of the DEMs a job names, by id; raises :class:`UnknownDem` for one not kept,
    ``StoreError`` when the store fails."""
    files = {}
    for dem_id in dem_ids(payload):
        record = store.get_terrain(dem_id)
        tiff = store.terrain_file(dem_id) if record is not None else None
        if record is None or tiff is None:
            raise UnknownDem(dem_id)
        datum = json.loads(record.metadata_json)["vertical_datum"]
        files[dem_id] = TerrainFile(tiff, datum)
    return files
