"""The multicopter and its payload in the scene, under ``/anim``, posed along a plan.

The model is built once (:func:`viewer.geometry.animation.multicopter_parts`); posing it
sends only what changed since the last frame, because every message costs the
browser a re-render and a software renderer has none to spare. Its size follows the
camera (:meth:`VehicleView.fit_to`): about :data:`SCREEN_SPAN_PX` across wherever the
camera stands, so a 1.2 m hexacopter reads at 100 m and does not cover the target close up.
"""

from __future__ import annotations

import threading

import numpy as np
import viser

import schemas
from viewer.geometry import animation, manoeuvre
from viewer.geometry.labels import Camera, metres_per_px
from viewer.geometry.terrain import FloatArray
from viewer.geometry.trajectory import Trajectory

SCREEN_SPAN_PX = 80.0
"""How wide the model is drawn on screen, rotor tip to rotor tip."""
SCALE_LIMITS = (1.0, 25.0)
"""Never smaller than life, never so large it hides the manoeuvre."""
PAYLOAD_RADIUS_M = 0.12
PAYLOAD_BELOW_M = 0.16


class VehicleView:
    """The vehicle, the payload aboard and the falling parcels of the inspected plan."""

    def __init__(self, server: viser.ViserServer, lock: threading.RLock) -> None:
        self._server = server
        self._lock = lock
        self._plan: schemas.Plan | None = None
        self._trajectory: Trajectory | None = None
        self._parcels_shown = 0
        self._parcels_last: FloatArray | None = None
        self.scale = animation.MODEL_SCALE
        self._aboard = 1.0
        scene_api = server.scene
        self.frame = scene_api.add_frame("/anim", show_axes=False)
        self.vehicle = scene_api.add_frame("/anim/vehicle", show_axes=False, visible=False)
        self.parts = [
            scene_api.add_mesh_simple(
                f"/anim/vehicle/{part.name}",
                part.vertices,
                part.faces,
                color=part.color,
                side="double",
                flat_shading=True,
                scale=self.scale,
            )
            for part in animation.multicopter_parts()
        ]
        self.payload_aboard = scene_api.add_icosphere(
            "/anim/vehicle/payload",
            radius=PAYLOAD_RADIUS_M,
            color=manoeuvre.PAYLOAD_COLOR,
            position=(0.0, 0.0, -PAYLOAD_BELOW_M * self.scale),
            scale=self.scale,
        )
        self.parcels = scene_api.add_point_cloud(
            "/anim/parcels",
            points=np.zeros((1, 3)),
            colors=manoeuvre.PAYLOAD_COLOR,
            point_size=0.6,
            point_shape="circle",
            visible=False,
        )

    def fit_to(self, camera: Camera) -> None:
        """Draw the model :data:`SCREEN_SPAN_PX` wide for ``camera`` (at the vehicle's
        depth), within :data:`SCALE_LIMITS`; nothing is sent for a change under 10 %."""
        with self._lock:
            where = np.asarray(self.vehicle.position) + np.asarray(self.frame.position)
            wanted = SCREEN_SPAN_PX * metres_per_px(camera, where) / animation.MODEL_SPAN_M
            scale = float(np.clip(wanted, *SCALE_LIMITS))
            if abs(scale - self.scale) < 0.1 * self.scale:
                return
            self.scale = scale
            with self._server.atomic():
                for part in self.parts:
                    part.scale = scale
                self.payload_aboard.position = (0.0, 0.0, -PAYLOAD_BELOW_M * scale)
                self.payload_aboard.scale = scale * self._aboard ** (1.0 / 3.0)

    def move_to(self, target: FloatArray) -> None:
        """Follow the target: the plans, and so the animation, are relative to it."""
        self.frame.position = target

    def show(self, plan: schemas.Plan) -> Trajectory:
        """Fly ``plan`` from now on; return its trajectory (for the clock)."""
        with self._lock:
            self._plan = plan
            self._trajectory = Trajectory.from_plan(plan)
            self.vehicle.visible = True
            return self._trajectory

    def pose(self, t_s: float) -> None:
        """Put the vehicle and the payload where the plan has them at ``t_s``."""
        with self._lock:
            plan, trajectory = self._plan, self._trajectory
            if plan is None or trajectory is None or plan.heading_deg is None:
                return
            position, wxyz = animation.vehicle_pose(trajectory, plan.heading_deg, t_s)
            aboard = animation.payload_aboard_fraction(
                trajectory, plan.request.vehicle.mass_kg, t_s
            )
            parcels = (
                animation.falling_parcels(
                    trajectory, plan.release, manoeuvre.plan_gradient(plan), t_s
                )
                if plan.release is not None
                else np.zeros((0, 3))
            )
            with self._server.atomic():
                self.vehicle.position = position
                self.vehicle.wxyz = wxyz
                self._show_aboard(aboard)
                self._show_parcels(parcels)

    def _show_aboard(self, aboard: float) -> None:
        """The payload still carried: hidden once gone, shrinking as it drains."""
        carried = aboard > 0.02
        if self.payload_aboard.visible != carried:
            self.payload_aboard.visible = carried
        if carried and abs(aboard - self._aboard) > 1e-3:
            self.payload_aboard.scale = self.scale * aboard ** (1.0 / 3.0)
        self._aboard = aboard

    def _show_parcels(self, parcels: FloatArray) -> None:
        """The parcels in the air; nothing is sent while they lie still on the ground."""
        landed = len(parcels) == self._parcels_shown and not self._parcels_moving(parcels)
        if len(parcels) and not landed:
            self.parcels.points = parcels.astype(np.float32)
            self.parcels.colors = np.tile(
                np.array(manoeuvre.PAYLOAD_COLOR, dtype=np.uint8), (len(parcels), 1)
            )
        if self.parcels.visible != bool(len(parcels)):
            self.parcels.visible = bool(len(parcels))
        self._parcels_shown = len(parcels)
        self._parcels_last = parcels

    def _parcels_moving(self, parcels: FloatArray) -> bool:
        last = self._parcels_last
        return last is None or last.shape != parcels.shape or not np.allclose(last, parcels)
