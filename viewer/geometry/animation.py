"""The animated multicopter: its model, its pose along the plan, the falling payload.

The vehicle flies in the manoeuvre plane T of heading psi, with
``x_T = (sin psi, cos psi, 0)`` forward and ``y_T = (-cos psi, sin psi, 0)``
to its left. Pitching by theta (eq. 6) turns the body about y_T, so its thrust
axis is ``z_B = sin(theta) x_T + cos(theta) e_z``: a positive pitch tilts the
rotors forward and accelerates along the heading.

:class:`Playback` holds the play/pause/scrub/speed state; everything else is
a pure function of the plan and the time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
import viser.transforms as vtf

import schemas
from viewer.geometry import ballistics
from viewer.geometry.terrain import FloatArray, unit_vector
from viewer.geometry.trajectory import Trajectory

Rgb = tuple[int, int, int]

MODEL_SCALE = 4.0
"""The model's first size, four times its own (a 1 m hexacopter is a speck at 50 m); the
view then keeps it a constant size on screen (:mod:`viewer.views.vehicle`)."""

ARM_LENGTH_M = 0.45
ROTOR_RADIUS_M = 0.17
MODEL_SPAN_M = 2.0 * (ARM_LENGTH_M + ROTOR_RADIUS_M)
"""The model across, rotor tip to rotor tip, at scale 1."""
ROTOR_COUNT = 6
BODY_COLOR: Rgb = (60, 60, 70)
FRONT_ROTOR_COLOR: Rgb = (230, 60, 40)
"""Front rotors in red, like the navigation lights, so the heading reads at a glance."""
REAR_ROTOR_COLOR: Rgb = (200, 200, 205)
PARCELS_PER_GRADUAL_RELEASE = 16


@dataclass(frozen=True)
class MeshPart:
    """One coloured piece of the vehicle model, in the body frame (x forward, z up)."""

    name: str
    vertices: FloatArray
    faces: npt.NDArray[np.int64]
    color: Rgb


def _box(center: npt.ArrayLike, size: npt.ArrayLike, yaw_rad: float = 0.0) -> tuple:
    """Vertices and faces of a box, turned by ``yaw_rad`` about z."""
    c = np.asarray(center, dtype=np.float64)
    half = np.asarray(size, dtype=np.float64) / 2.0
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
    cos, sin = math.cos(yaw_rad), math.sin(yaw_rad)
    turn = np.array([[cos, -sin, 0.0], [sin, cos, 0.0], [0.0, 0.0, 1.0]])
    vertices = corners @ turn.T + c
    # Corner index = 4 ix + 2 iy + iz; each face is two triangles, outward.
    faces = np.array(
        [
            [0, 1, 3],
            [0, 3, 2],  # x-
            [4, 6, 7],
            [4, 7, 5],  # x+
            [0, 4, 5],
            [0, 5, 1],  # y-
            [2, 3, 7],
            [2, 7, 6],  # y+
            [0, 2, 6],
            [0, 6, 4],  # z-
            [1, 5, 7],
            [1, 7, 3],  # z+
        ]
    )
    return vertices, faces


def _disc(center: npt.ArrayLike, radius: float, thickness: float, sides: int = 20) -> tuple:
    """Vertices and faces of a flat prism approximating a rotor disc."""
    c = np.asarray(center, dtype=np.float64)
    angles = np.linspace(0.0, 2.0 * math.pi, sides, endpoint=False)
    ring = np.stack([radius * np.cos(angles), radius * np.sin(angles)], axis=-1)
    bottom = np.column_stack([ring, np.full(sides, -thickness / 2)]) + c
    top = np.column_stack([ring, np.full(sides, thickness / 2)]) + c
    vertices = np.vstack([bottom, top, c - [0, 0, thickness / 2], c + [0, 0, thickness / 2]])
    b_center, t_center = 2 * sides, 2 * sides + 1
    faces = []
    for k in range(sides):
        k1 = (k + 1) % sides
        faces += [[k, k1, sides + k1], [k, sides + k1, sides + k]]
        faces += [[b_center, k1, k], [t_center, sides + k, sides + k1]]
    return vertices, np.array(faces)


def rotor_positions(count: int = ROTOR_COUNT, arm_length_m: float = ARM_LENGTH_M) -> FloatArray:
    """Rotor hubs of an X-configured multicopter, body frame: (count, 3).

    The arms sit half a spacing off the nose, so two rotors flank the front.
    """
    angles = 2.0 * math.pi * (np.arange(count) + 0.5) / count
    return np.stack(
        [arm_length_m * np.cos(angles), arm_length_m * np.sin(angles), np.zeros(count)], axis=-1
    )


def multicopter_parts() -> list[MeshPart]:
    """A simple hexacopter: a body, six arms and six rotor discs (front two red)."""
    body_v, body_f = _box([0, 0, 0], [0.28, 0.22, 0.1])
    arm_v, arm_f = [], []
    rotors = rotor_positions()
    for k, hub in enumerate(rotors):
        v, f = _box(hub / 2, [ARM_LENGTH_M, 0.04, 0.03], yaw_rad=math.atan2(hub[1], hub[0]))
        arm_v.append(v)
        arm_f.append(f + 8 * k)
    frame_v = np.vstack([body_v, *arm_v])
    frame_f = np.vstack([body_f, *[f + len(body_v) for f in arm_f]])
    parts = [MeshPart("frame", frame_v, frame_f, BODY_COLOR)]
    front: list[tuple[FloatArray, npt.NDArray[np.int64]]] = []
    rear: list[tuple[FloatArray, npt.NDArray[np.int64]]] = []
    for hub in rotors:
        # The two rotors either side of the nose; the side ones (x = 0) are rear.
        (front if hub[0] > 0.25 * ARM_LENGTH_M else rear).append(
            _disc(hub + [0, 0, 0.04], ROTOR_RADIUS_M, 0.015)
        )
    for name, discs, color in (
        ("rotors_front", front, FRONT_ROTOR_COLOR),
        ("rotors_rear", rear, REAR_ROTOR_COLOR),
    ):
        offsets = np.cumsum([0] + [len(v) for v, _ in discs[:-1]])
        parts.append(
            MeshPart(
                name,
                np.vstack([v for v, _ in discs]),
                np.vstack([f + o for (_, f), o in zip(discs, offsets, strict=True)]),
                color,
            )
        )
    return parts


def body_rotation(heading_deg: float, pitch_rad: float) -> FloatArray:
    """Body-to-ENU rotation matrix: columns x_B, y_B, z_B for a heading and a pitch."""
    x_t = np.array([*unit_vector(heading_deg), 0.0])
    y_t = np.array([-x_t[1], x_t[0], 0.0])
    up = np.array([0.0, 0.0, 1.0])
    c, s = math.cos(pitch_rad), math.sin(pitch_rad)
    return np.column_stack([c * x_t - s * up, y_t, s * x_t + c * up])


def vehicle_pose(
    trajectory: Trajectory, heading_deg: float, t_s: float
) -> tuple[FloatArray, FloatArray]:
    """Position (3,) and orientation quaternion wxyz (4,) of the vehicle at ``t_s``."""
    rotation = body_rotation(heading_deg, trajectory.pitch_at(t_s))
    wxyz = np.asarray(vtf.SO3.from_matrix(rotation).wxyz, dtype=np.float64)
    return trajectory.position_at(t_s), wxyz


def payload_aboard_fraction(trajectory: Trajectory, vehicle_mass_kg: float, t_s: float) -> float:
    """Share of the payload still carried at ``t_s``: 1 before the release, 0 once gone."""
    initial = float(trajectory.mass_kg[0]) - vehicle_mass_kg
    if initial <= 1e-9:
        return 0.0
    return float(np.clip((trajectory.mass_at(t_s) - vehicle_mass_kg) / initial, 0.0, 1.0))


def parcel_release_times(release: schemas.ReleaseEvent) -> FloatArray:
    """When each drawn parcel leaves: one for an immediate release, a stream otherwise."""
    if release.end_time_s <= release.time_s:
        return np.array([release.time_s])
    return np.linspace(release.time_s, release.end_time_s, PARCELS_PER_GRADUAL_RELEASE)


def falling_parcels(
    trajectory: Trajectory, release: schemas.ReleaseEvent, r: FloatArray, t_s: float
) -> FloatArray:
    """Positions (K, 3) of the parcels released by ``t_s``, on their arcs or landed.

    Each parcel leaves with the vehicle's state at its release time and falls
    ballistically (no drag) until it meets the terrain, where it stays.
    """
    positions = []
    for k, tau in enumerate(parcel_release_times(release)):
        if tau > t_s:
            break
        if k == 0:
            p0, v0 = np.asarray(release.position_m), np.asarray(release.velocity_mps)
        else:
            p0, v0 = trajectory.position_at(tau), trajectory.velocity_at(tau)
        flight = min(t_s - tau, ballistics.fall_time(p0, v0, r))
        positions.append(ballistics.position_after(p0, v0, flight))
    return np.array(positions, dtype=np.float64).reshape(-1, 3)


@dataclass
class Playback:
    """Play, pause, scrub and speed of the animation clock, in plan time.

    The clock loops: after the end it starts over, so an operator watching the
    3D view sees the drop again without reaching for the controls.
    """

    duration_s: float = 0.0
    time_s: float = 0.0
    playing: bool = False
    speed: float = 1.0
    _start_s: float = field(default=0.0, repr=False)

    def load(self, start_s: float, duration_s: float) -> None:
        """Start over on a new plan, from its first sample."""
        self._start_s = start_s
        self.duration_s = max(duration_s, 0.0)
        self.time_s = start_s

    def advance(self, wall_dt_s: float) -> float:
        """Move the clock by ``wall_dt_s`` of wall time at the playback speed."""
        if self.playing and self.duration_s > 0.0:
            elapsed = self.time_s - self._start_s + wall_dt_s * self.speed
            self.time_s = self._start_s + math.fmod(elapsed, self.duration_s)
        return self.time_s

    def scrub(self, time_s: float) -> float:
        """Jump to ``time_s``, clamped to the plan."""
        self.time_s = float(np.clip(time_s, self._start_s, self._start_s + self.duration_s))
        return self.time_s
