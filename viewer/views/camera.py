"""Framing a plan: every camera looks at it from the side, as in the paper's Fig. 3."""

from __future__ import annotations

import math

import numpy as np
import viser

import schemas
from viewer.geometry import manoeuvre
from viewer.geometry.terrain import FloatArray


def plan_points(geometry: manoeuvre.PlanGeometry, target: FloatArray) -> FloatArray:
    """(N, 3) points a view of the plan must hold, in the site frame: path, target,
    payload arc and the stuck-payload path."""
    parts = [geometry.path_segments.reshape(-1, 3), np.zeros((1, 3))]
    for extra in (geometry.payload_arc, geometry.failure_segments):
        if extra is not None:
            parts.append(extra.reshape(-1, 3))
    return np.vstack(parts) + target


def release_zone_points(geometry: manoeuvre.PlanGeometry, target: FloatArray) -> FloatArray:
    """(N, 3) points of the release zone in the site frame: release, payload arc, impact,
    footprint, minimum clearance and the target; the approach is left out, so they fill
    the view."""
    parts = [np.zeros((1, 3))]
    for marker in (
        geometry.release,
        geometry.impact,
        geometry.min_clearance,
        geometry.footprint_centroid,
        geometry.failure_impact,
    ):
        if marker is not None:
            parts.append(np.asarray(marker.position_m, dtype=np.float64)[None])
    for extra in (geometry.payload_arc, geometry.footprint_points):
        if extra is not None and len(extra):
            parts.append(np.asarray(extra, dtype=np.float64).reshape(-1, 3))
    return np.vstack(parts) + target


def narrower_fov(fov_rad: float, aspect: float) -> float:
    """The narrower of a camera's vertical field of view and its horizontal one."""
    horizontal = 2.0 * math.atan(math.tan(fov_rad / 2.0) * aspect)
    return min(fov_rad, horizontal)


def frame_plan(
    server: viser.ViserServer,
    plan: schemas.Plan,
    target: FloatArray,
    r: FloatArray,
    release_zone: bool = False,
) -> None:
    """Point the initial camera and every client's camera at ``plan`` from the side.

    ``target`` is where the plan's frame stands on the site, ``r`` the site's
    terrain gradient; ``release_zone`` frames only the release, the payload's
    fall and the clearance, large (the second camera preset).
    """
    if plan.heading_deg is None:
        return
    geometry = manoeuvre.plan_geometry(plan)
    if release_zone:
        points = release_zone_points(geometry, target)
    else:
        points = plan_points(geometry, target)
    position, look_at = manoeuvre.side_view(points, plan.heading_deg, r)
    server.initial_camera.position = tuple(position)
    server.initial_camera.look_at = tuple(look_at)
    for client in server.get_clients().values():
        camera = client.camera
        fov = narrower_fov(camera.fov, camera.aspect)
        position, look_at = manoeuvre.side_view(points, plan.heading_deg, r, fov)
        with client.atomic():
            camera.position = position
            camera.look_at = look_at
