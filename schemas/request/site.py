"""Real sites in a request: a geodetic start, obstacles and keep-out zones, a wind profile.

Obstacles are GeoJSON (RFC 7946: WGS84 longitude, latitude): a
``FeatureCollection`` of ``Polygon`` features with a height (tree lines,
buildings), ``LineString`` features with a height and a radius (power
lines), and ``Polygon`` no-fly zones the path may not cross. The wind
profile gives the wind's speed as a function of height above the ground:
a power law or a log law from the reference height at which ``speed_mps``
holds, or measured layers.

Rules the JSON schema cannot state field by field are checked on the
section as a whole, so a refusal names the section (``environment.wind``,
``environment.obstacles``, ``start``; see ``CROSS_FIELD_RULES``).
"""

from typing import Annotated, Literal

from pydantic import ConfigDict, Field, model_validator

from schemas.core.base import Strict
from schemas.core.enums import ObstacleKind

Bearing = Annotated[float, Field(ge=0.0, le=360.0, description="Compass bearing, degrees")]
MAX_OBSTACLES = 200
"""At most this many features: each is a constraint row at every node."""
MAX_VERTICES = 500
"""At most this many positions in one feature."""
MAX_WIND_LAYERS = 50
DEFAULT_OBSTACLE_MARGIN_M = 2.0
"""m: the planned path's distance from every obstacle unless the request says otherwise."""


def _tag_required(tag: str):
    def extra(schema: dict) -> None:
        schema["required"] = sorted({*schema.get("required", []), tag})

    return extra


class GeodeticStart(Strict):
    """The start as a WGS84 point: its bearing and distance from the target follow."""

    lat_deg: float = Field(ge=-90.0, le=90.0, description="WGS84 latitude of the start")
    lon_deg: float = Field(ge=-180.0, le=180.0, description="WGS84 longitude of the start")
    alt_m: float | None = Field(
        None,
        ge=-500.0,
        le=9500.0,
        description="Height of the start in alt_datum; null: start.altitude_m above the target",
    )
    alt_datum: Literal["ellipsoid", "amsl"] = Field(
        "ellipsoid",
        description="What alt_m is measured from: the WGS84 ellipsoid or mean sea level (EGM96)",
    )


Position = Annotated[
    list[float],
    Field(min_length=2, max_length=3, description="GeoJSON position: [lon_deg, lat_deg(, alt)]"),
]


class PolygonGeometry(Strict):
    """A GeoJSON Polygon: closed rings of [lon, lat], the first the outline, then holes."""

    type: Literal["Polygon"] = Field(description="GeoJSON geometry type")
    coordinates: list[list[Position]] = Field(
        min_length=1, description="Linear rings, each closed (its last position is its first)"
    )


class LineStringGeometry(Strict):
    """A GeoJSON LineString of [lon, lat] positions (a power line's span)."""

    type: Literal["LineString"] = Field(description="GeoJSON geometry type")
    coordinates: list[Position] = Field(min_length=2, description="Positions along the line")


class ObstacleProperties(Strict):
    """What a feature is and how tall: ``obstacle`` (a polygon with a height: trees,
    buildings), ``power_line`` (a line with a height and a radius), ``no_fly`` (a polygon
    the path may not cross at any height)."""

    kind: ObstacleKind = Field(description="obstacle, power_line or no_fly")
    height_m: float | None = Field(
        None, ge=0.5, le=500.0, description="Top of the obstacle or the wire above the ground"
    )
    radius_m: float | None = Field(
        None, ge=0.1, le=100.0, description="A power line's radius: wire sag and sway about it"
    )
    name: str | None = Field(
        None, min_length=1, max_length=80, description="Named in the plan when it binds"
    )


Geometry = Annotated[PolygonGeometry | LineStringGeometry, Field(discriminator="type")]


class ObstacleFeature(Strict):
    """One GeoJSON Feature: an obstacle, a power line or a no-fly zone."""

    model_config = ConfigDict(json_schema_extra=_tag_required("type"))

    type: Literal["Feature"] = Field("Feature", description="GeoJSON object type")
    geometry: Geometry = Field(description="Polygon (obstacle, no_fly) or LineString")
    properties: ObstacleProperties = Field(description="The kind, its height and radius")
    id: str | None = Field(None, max_length=80, description="The feature's id, if it has one")


class Obstacles(Strict):
    """A GeoJSON FeatureCollection of obstacles and keep-out zones (WGS84)."""

    model_config = ConfigDict(json_schema_extra=_tag_required("type"))

    type: Literal["FeatureCollection"] = Field(
        "FeatureCollection", description="GeoJSON object type"
    )
    features: list[ObstacleFeature] = Field(
        default_factory=list, max_length=MAX_OBSTACLES, description="The obstacles"
    )
    margin_m: float = Field(
        DEFAULT_OBSTACLE_MARGIN_M,
        ge=0.0,
        le=50.0,
        description="The distance the path keeps from every obstacle (m; a no-fly zone: "
        "horizontally), at every point of the planned flight (a GeoJSON foreign member)",
    )

    @model_validator(mode="after")
    def _usable(self) -> "Obstacles":
        for i, feature in enumerate(self.features):
            problem = _feature_problem(feature)
            if problem is not None:
                raise ValueError(f"features[{i}]: {problem}")
        return self


def _feature_problem(feature: ObstacleFeature) -> str | None:
    """What is wrong with one feature that its fields alone do not say, or None."""
    kind, geometry = feature.properties.kind, feature.geometry
    wanted = "LineString" if kind == "power_line" else "Polygon"
    if geometry.type != wanted:
        return f"a {kind} is a {wanted}, not a {geometry.type}"
    props = feature.properties
    if kind != "no_fly" and props.height_m is None:
        return f"a {kind} needs height_m (its top above the ground)"
    if kind == "no_fly" and props.height_m is not None:
        return "a no_fly zone has no height (the path may not cross it at any height)"
    if (kind == "power_line") != (props.radius_m is not None):
        return "radius_m belongs to a power_line, which needs one"
    rings = (
        geometry.coordinates if isinstance(geometry, PolygonGeometry) else [geometry.coordinates]
    )
    if sum(len(ring) for ring in rings) > MAX_VERTICES:
        return f"has more than {MAX_VERTICES} positions: simplify it"
    for ring in rings:
        for lon, lat, *_ in ring:
            if not (-180.0 <= lon <= 180.0 and -90.0 <= lat <= 90.0):
                return f"position [{lon:g}, {lat:g}] is not [lon, lat] in degrees"
    if isinstance(geometry, PolygonGeometry):
        for ring in geometry.coordinates:
            if len(ring) < 4 or ring[0][:2] != ring[-1][:2]:
                return "a polygon's ring must be closed: at least 4 positions, the last the first"
    return None


class PowerLawProfile(Strict):
    """u(z) = u_ref (z / z_ref)^alpha: speed_mps holds at the reference height."""

    model_config = ConfigDict(json_schema_extra=_tag_required("model"))

    model: Literal["power_law"] = Field("power_law", description="Wind profile: power law")
    reference_height_m: float = Field(
        10.0, ge=0.5, le=200.0, description="z_ref: where speed_mps was measured, above ground"
    )
    exponent: float = Field(
        0.143, ge=0.0, le=0.6, description="alpha: 0.1 over water, 1/7 open land, 0.3 forest"
    )


class LogLawProfile(Strict):
    """u(z) = u_ref ln(z / z0) / ln(z_ref / z0): speed_mps holds at the reference height."""

    model_config = ConfigDict(json_schema_extra=_tag_required("model"))

    model: Literal["log_law"] = Field("log_law", description="Wind profile: log law")
    reference_height_m: float = Field(
        10.0, ge=0.5, le=200.0, description="z_ref: where speed_mps was measured, above ground"
    )
    roughness_length_m: float = Field(
        0.03, ge=1e-4, le=2.0, description="z0: 0.0002 water, 0.03 grass, 0.5-1 forest"
    )


class WindLayer(Strict):
    """The wind measured at one height above the ground."""

    height_m: float = Field(ge=0.0, le=1000.0, description="Height above the ground")
    speed_mps: float = Field(ge=0.0, le=40.0, description="Wind speed there")
    from_bearing_deg: Bearing = Field(description="Where it blows from there")


class LayeredProfile(Strict):
    """Measured layers, lowest first; between them the wind vector is interpolated, and
    below the lowest and above the highest it is that layer's."""

    model_config = ConfigDict(json_schema_extra=_tag_required("model"))

    model: Literal["layers"] = Field("layers", description="Wind profile: measured layers")
    layers: list[WindLayer] = Field(
        min_length=2, max_length=MAX_WIND_LAYERS, description="At least two, lowest first"
    )


WindProfile = Annotated[
    PowerLawProfile | LogLawProfile | LayeredProfile, Field(discriminator="model")
]


def wind_profile_problem(profile, speed_given: bool) -> str | None:
    """What is wrong with a profile that its fields alone do not say, or None."""
    if isinstance(profile, LayeredProfile):
        if speed_given:
            return "give the wind as speed_mps and from_bearing_deg or as layers, not both"
        heights = [layer.height_m for layer in profile.layers]
        if any(b <= a for a, b in zip(heights, heights[1:], strict=False)):
            return f"the layers' heights must rise, lowest first (got {heights})"
    if isinstance(profile, LogLawProfile):
        if profile.reference_height_m <= profile.roughness_length_m:
            return "the reference height must lie above the roughness length"
    return None
