"""``/v1/terrains``: store a DEM (a GeoTIFF body), read it back, list and delete them.

The body is checked by the planner's one DEM reader (``planner.read_dem``) before
anything is stored: a refusal is a 422 naming ``dem`` (or ``vertical_datum``),
what is wrong, the limit and what to change. Its size is capped before it is read
whole (:data:`upload_cap`, ``FIREDROP_MAX_TERRAIN_BYTES``), its pixels by
``FIREDROP_MAX_TERRAIN_PIXELS``. Whether a DEM covers a manoeuvre is a plan's
question, not the upload's.
"""

from __future__ import annotations

import uuid
from datetime import UTC, datetime
from typing import Annotated, Literal

from fastapi import APIRouter, Path, Query, Request, Response
from starlette.concurrency import run_in_threadpool

from planner import DemError, VerticalDatum, describe_dem, read_dem
from schemas import FieldError, TerrainInfo, TerrainPage
from server.api.admission import require_writable
from server.api.deps import KeyRequired, SettingsDep, TerrainStoreDep
from server.api.json_body import StrictJsonRoute
from server.api.lookup import load_terrain, store_call, terrain_not_found
from server.api.pages import Cursor, decode_cursor, encode_cursor
from server.core.config import Settings
from server.core.middleware import BodyCap
from server.core.problems import ServiceError, responses
from server.store import TerrainRecord

PREFIX = "/v1/terrains"
TIFF = "image/tiff"

router = APIRouter(prefix=PREFIX, tags=["terrains"], route_class=StrictJsonRoute)

TerrainId = Annotated[
    str,
    Path(
        description="The DEM's id, as POST /v1/terrains answered it",
        examples=["5b1e0c6f2d9a4c3e8f7a6b5c4d3e2f1a"],
    ),
]

_TIFF_SCHEMA = {"type": "string", "format": "binary"}
_UPLOAD = {
    "requestBody": {
        "required": True,
        "description": "The DEM: a one-band GeoTIFF (any CRS PROJ knows, north-up), as the "
        "file's bytes. At most FIREDROP_MAX_TERRAIN_BYTES and FIREDROP_MAX_TERRAIN_PIXELS",
        "content": {TIFF: {"schema": _TIFF_SCHEMA}},
    }
}


def upload_cap(settings: Settings) -> dict[str, BodyCap]:
    """The body cap of a DEM upload, for ``server.core.middleware.BodyLimit``."""
    cap = BodyCap(
        settings.max_terrain_bytes,
        settings.terrain_body_timeout_s,
        bytes_setting="FIREDROP_MAX_TERRAIN_BYTES",
        timeout_setting="FIREDROP_TERRAIN_BODY_TIMEOUT_S",
        too_large="Crop the DEM to the site (a few kilometres about the target are plenty) "
        "or coarsen it",
        too_slow="send the DEM over a faster link, or cropped to the site",
    )
    return {PREFIX: cap}


def _require_tiff(content_type: str | None) -> None:
    media = (content_type or "").split(";", 1)[0].strip().lower()
    if media != TIFF:
        raise ServiceError(
            415,
            f"a DEM is uploaded as {TIFF} (the GeoTIFF's bytes as the body), not as "
            f"{media or 'a body without Content-Type'}; send Content-Type: {TIFF}",
            slug="not-a-tiff-upload",
        )


def _dem_refused(exc: DemError, settings: Settings) -> ServiceError:
    message = exc.message
    if exc.loc == "dem" and exc.limit == settings.max_terrain_pixels:
        message += " (this service's FIREDROP_MAX_TERRAIN_PIXELS)"
    return ServiceError(
        422,
        f"the DEM cannot be used: {exc.loc}: {message}",
        title="DEM refused",
        slug="dem-rejected",
        errors=[FieldError(loc=exc.loc, message=message, value=exc.value, limit=exc.limit)],
    )


def _described(body: bytes, vertical_datum: VerticalDatum | None, settings: Settings) -> dict:
    """``schemas.DemSummary`` of a checked body; raises ``DemError``."""
    import pyproj

    dem = read_dem(
        body,
        vertical_datum=vertical_datum,
        max_pixels=settings.max_terrain_pixels,
        max_bytes=settings.max_terrain_bytes,
    )
    try:
        return describe_dem(dem)
    except pyproj.exceptions.ProjError as exc:
        # read_dem takes any CRS PROJ can parse, an engineering (local) one too; a DEM is
        # described, and planned, on WGS84, so one without a way there is refused here.
        raise DemError(
            "dem",
            f"has a CRS PROJ cannot transform to WGS84 ({exc}); give it a geographic or "
            "projected CRS (gdalwarp -t_srs EPSG:...)",
        ) from None


@router.post(
    "",
    status_code=201,
    response_model=TerrainInfo,
    dependencies=[KeyRequired],
    openapi_extra=_UPLOAD,
    responses={
        201: {"description": "Stored: its id, CRS, bounds, resolution, datum, heights"},
        **responses(400, 401, 408, 413, 415, 422, 503, 507),
    },
    summary="Store a DEM (GeoTIFF body)",
)
async def upload_terrain(
    request: Request,
    store: TerrainStoreDep,
    settings: SettingsDep,
    vertical_datum: Annotated[
        VerticalDatum | None,
        Query(
            description="What the heights are measured from, when the file does not say "
            "(a compound CRS does): egm96 for SRTM, egm2008 for Copernicus GLO-30, "
            "ellipsoid for heights above WGS84",
            examples=["egm96"],
        ),
    ] = None,
    name: Annotated[
        str | None,
        Query(
            min_length=1,
            max_length=80,
            description="The operator's name for the DEM, shown in lists (free text)",
            examples=["Zion, north rim"],
        ),
    ] = None,
) -> Response:
    """Check a GeoTIFF DEM and keep it; name it in a plan as ``environment.terrain.dem_id``."""
    _require_tiff(request.headers.get("content-type"))
    require_writable(store)
    body = await request.body()
    try:
        summary = await run_in_threadpool(_described, body, vertical_datum, settings)
    except DemError as exc:
        raise _dem_refused(exc, settings) from None
    terrain_id, created_at = uuid.uuid4().hex, datetime.now(UTC)
    upload = {"id": terrain_id, "created_at": created_at, "name": name, "file_bytes": len(body)}
    info = TerrainInfo.model_validate({**summary, **upload})
    record = TerrainRecord(terrain_id, created_at, info.model_dump_json(), body)
    await store_call(store.put_terrain, record)
    return Response(
        record.metadata_json,
        status_code=201,
        media_type="application/json",
        headers={"Location": f"{PREFIX}/{terrain_id}"},
    )


def _wants_file(format: str | None, accept: str | None) -> bool:
    if format is not None:
        return format == "tiff"
    return TIFF in (accept or "").lower()


@router.get(
    "/{terrain_id}",
    response_model=TerrainInfo,
    responses={
        200: {
            "description": "The DEM's metadata, or with format=tiff (or Accept: image/tiff) "
            "its GeoTIFF as uploaded",
            "content": {TIFF: {"schema": _TIFF_SCHEMA}},
        },
        **responses(404, 422, 503),
    },
    summary="Get a DEM: its metadata, or its file",
)
async def get_terrain(
    terrain_id: TerrainId,
    request: Request,
    store: TerrainStoreDep,
    format: Annotated[
        Literal["json", "tiff"] | None,
        Query(
            description="json: the metadata; tiff: the GeoTIFF as uploaded. Unset: by the "
            "Accept header (image/tiff gives the file), else json",
            examples=["tiff"],
        ),
    ] = None,
) -> Response:
    record = await load_terrain(store, terrain_id)
    if not _wants_file(format, request.headers.get("accept")):
        return Response(record.metadata_json, media_type="application/json")
    tiff = await store_call(store.terrain_file, terrain_id)
    if tiff is None:  # Deleted between the two reads.
        raise terrain_not_found(terrain_id)
    disposition = f'attachment; filename="terrain-{terrain_id}.tif"'
    return Response(tiff, media_type=TIFF, headers={"Content-Disposition": disposition})


@router.get(
    "",
    response_model=TerrainPage,
    responses=responses(422, 503),
    summary="List stored DEMs, newest first",
)
async def list_terrains(
    store: TerrainStoreDep,
    limit: Annotated[
        int, Query(ge=1, le=500, description="DEMs per page, 1-500", examples=[20])
    ] = 50,
    cursor: Cursor = None,
) -> TerrainPage:
    before = decode_cursor(cursor) if cursor else None
    records = await store_call(store.list_terrains, limit=limit + 1, before=before)
    items = [TerrainInfo.model_validate_json(r.metadata_json) for r in records[:limit]]
    next_cursor = None
    if len(records) > limit:
        last = records[limit - 1]
        next_cursor = encode_cursor(last.created_at, last.id)
    return TerrainPage(items=items, next_cursor=next_cursor)


@router.delete(
    "/{terrain_id}",
    status_code=204,
    dependencies=[KeyRequired],
    responses=responses(401, 404, 422, 503),
    summary="Delete a DEM",
)
async def delete_terrain(terrain_id: TerrainId, store: TerrainStoreDep) -> Response:
    """Delete a DEM. A plan job still waiting for a worker that names it then fails (422 at
    ``environment.terrain.dem_id``) instead of planning over another ground."""
    if not await store_call(store.delete_terrain, terrain_id):
        raise terrain_not_found(terrain_id)
    return Response(status_code=204)
