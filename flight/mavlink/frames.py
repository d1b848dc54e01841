"""The plan in the vehicle's local frame: the target placed from its WGS84 point and the EKF origin.

A plan is ENU about the target on the ground (shared/DESIGN.md); a vehicle's
LOCAL_POSITION_NED and SET_POSITION_TARGET_LOCAL_NED (MAV_FRAME_LOCAL_NED) are NED
about its EKF origin, whose WGS84 position GPS_GLOBAL_ORIGIN gives with its
altitude above mean sea level (MAVLink common.xml: "Altitude (MSL)"). The
target's NED offset from the origin is pymap3d's ``geodetic2ned``, both heights
in the same datum (AMSL: a plan's target given ellipsoidal is lowered by the
EGM96 undulation, :mod:`planner.terrain.geoid`); the undulation is the same at both
points to well under a centimetre over a drop's few hundred metres.

The plane T of the plan (heading psi): ``x_T = (sin psi, cos psi)`` east, north,
``y_T`` to its left, the terrain's rise along and across it (eq. 18).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np


class PlacementError(ValueError):
    """The plan cannot be placed in the vehicle's frame: the words say why and what to change."""


@dataclass(frozen=True)
class Origin:
    """The EKF origin: WGS84 latitude, longitude (deg) and altitude above mean sea level (m)."""

    lat_deg: float
    lon_deg: float
    alt_amsl_m: float


def enu_to_ned(v: Any) -> np.ndarray:
    """(east, north, up) -> (north, east, down), row-wise or one vector."""
    a = np.asarray(v, dtype=float)
    return a[..., [1, 0, 2]] * np.array([1.0, 1.0, -1.0])


def ned_to_enu(v: Any) -> np.ndarray:
    """(north, east, down) -> (east, north, up); the inverse of :func:`enu_to_ned`."""
    a = np.asarray(v, dtype=float)
    return a[..., [1, 0, 2]] * np.array([1.0, 1.0, -1.0])


def target_amsl_m(target: dict[str, Any]) -> float:
    """The target ground's height above mean sea level (the request's datum converted)."""
    alt = float(target.get("alt_m", 0.0))
    if target.get("alt_datum", "ellipsoid") == "amsl":
        return alt
    from planner.terrain import geoid

    if not geoid.available():
        raise PlacementError(
            "request.target.alt_m is ellipsoidal and the EGM96 grid is not installed, so its "
            "height above mean sea level (the EKF origin's datum) is unknown: install Debian's "
            "proj-data or plan with target.alt_datum 'amsl'"
        )
    lat, lon = float(target["lat_deg"]), float(target["lon_deg"])
    return float(geoid.amsl_m(lat, lon, alt)[0])


def target_ned_m(target: dict[str, Any] | None, origin: Origin) -> np.ndarray:
    """The target's position in the vehicle's local NED frame (m)."""
    if not target:
        raise PlacementError(
            "the plan has no request.target: without the target's WGS84 position the plan "
            "cannot be placed in the vehicle's frame; plan again with target.lat_deg/lon_deg"
        )
    import pymap3d

    n, e, d = pymap3d.geodetic2ned(
        float(target["lat_deg"]),
        float(target["lon_deg"]),
        target_amsl_m(target),
        origin.lat_deg,
        origin.lon_deg,
        origin.alt_amsl_m,
    )
    return np.array([float(n), float(e), float(d)])


def origin_of_home(home_lat: float, home_lon: float, home_alt: float, home_ned: Any) -> Origin:
    """The EKF origin from HOME_POSITION: the home's WGS84 point less its local position."""
    import pymap3d

    n, e, d = (float(v) for v in home_ned)
    lat, lon, alt = pymap3d.ned2geodetic(-n, -e, -d, home_lat, home_lon, home_alt)
    return Origin(float(lat), float(lon), float(alt))


@dataclass(frozen=True)
class LocalFrame:
    """The plan's ENU about the target <-> the vehicle's NED about its EKF origin."""

    target_ned: np.ndarray

    def to_local(self, enu: Any) -> np.ndarray:
        return self.target_ned + enu_to_ned(enu)

    def to_plan(self, ned: Any) -> np.ndarray:
        return ned_to_enu(np.asarray(ned, dtype=float) - self.target_ned)


@dataclass(frozen=True)
class Plane:
    """The plane T of a plan: ``x_T`` along its heading, ``y_T`` to the left (ENU), the
    terrain's rise per metre along (``rise`` = x_T . r) and across (``side`` = y_T . r)."""

    x_t: np.ndarray
    y_t: np.ndarray
    rise: float
    side: float

    @classmethod
    def of_plan(cls, plan: dict[str, Any]) -> Plane:
        psi = math.radians(float(plan["heading_deg"]))
        x_t = np.array([math.sin(psi), math.cos(psi), 0.0])
        y_t = np.array([-math.cos(psi), math.sin(psi), 0.0])
        terrain = ((plan.get("request") or {}).get("environment") or {}).get("terrain") or {}
        grade = float(terrain.get("grade_percent", 0.0)) / 100.0
        bearing = math.radians(float(terrain.get("uphill_bearing_deg", 0.0)))
        r = grade * np.array([math.sin(bearing), math.cos(bearing), 0.0])
        return cls(x_t, y_t, float(x_t @ r), float(y_t @ r))

    def rows(self, position_enu: np.ndarray, velocity_enu: np.ndarray) -> np.ndarray:
        """(p_x, v_x, p_z, v_z, p_y, v_y) in T, shape (6, 1): the trigger's measured rows."""
        p, v = np.asarray(position_enu, float), np.asarray(velocity_enu, float)
        return np.array(
            [[p @ self.x_t], [v @ self.x_t], [p[2]], [v[2]], [p @ self.y_t], [v @ self.y_t]]
        )

    def pitch_rad(self, thrust_up_enu: np.ndarray) -> float:
        """theta of eq. 6 (positive tilts thrust forward along x_T) of a thrust direction."""
        u = np.asarray(thrust_up_enu, dtype=float)
        return math.atan2(float(u @ self.x_t), float(u[2]))
