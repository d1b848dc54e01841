"""Labels that do not overlap: where each 3D label lands on screen, and which anchor keeps
it clear of the others.

Viser draws a label at a constant screen size (12 CSS px per em at ``font_screen_scale``
1) beside its 3D point, on the side its anchor names. :func:`layout` projects every
label with the camera, estimates its box from its text, and places the labels in
priority order, each at the first anchor whose box is clear of those placed before it;
a label with no clear anchor is hidden (its figure is in the summary). Pure functions
of numbers: the view (:mod:`viewer.views.labels`) applies the result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from viewer.geometry.terrain import FloatArray

EM_PX = 12.0
"""Viser's screen-space label em at ``font_screen_scale`` 1, CSS px."""
CHAR_EM = 0.62
"""A character's advance, in em: wider than most sans-serif faces, so boxes are not
underestimated (a label that would touch another moves or hides)."""
LINE_EM = 1.45
"""The line's height with viser's 0.2-line background padding, in em."""
GAP_PX = 3.0
"""Space kept between two labels' boxes."""
ANCHORS = (
    "bottom-center",
    "top-center",
    "center-left",
    "center-right",
    "bottom-left",
    "bottom-right",
    "top-left",
    "top-right",
)
"""The anchors tried after a label's own, in order (``center-left``: the label's left edge
at its point, so it reads to the right of it)."""
Box = tuple[float, float, float, float]
"""(left, top, right, bottom) in screen px, y down."""


@dataclass(frozen=True)
class Camera:
    """A perspective camera as viser reports it: OpenCV axes (x right, y down, z forward)
    turned by ``wxyz``, the vertical field of view, the image's size in CSS px."""

    position: FloatArray
    wxyz: FloatArray
    fov_rad: float
    width_px: float
    height_px: float


@dataclass(frozen=True)
class Label:
    """A label to place: its scene name, text, world position, size, own anchor and rank
    (higher first)."""

    name: str
    text: str
    position_m: FloatArray
    font_scale: float = 1.0
    anchor: str = "bottom-center"
    priority: float = 0.0


def rotation(wxyz: npt.ArrayLike) -> FloatArray:
    """The rotation matrix of a unit quaternion (w, x, y, z)."""
    w, x, y, z = np.asarray(wxyz, dtype=np.float64) / np.linalg.norm(wxyz)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def quaternion(matrix: npt.ArrayLike) -> FloatArray:
    """The unit quaternion (w, x, y, z) of a rotation matrix."""
    m = np.asarray(matrix, dtype=np.float64)
    w = math.sqrt(max(0.0, 1.0 + m[0, 0] + m[1, 1] + m[2, 2])) / 2.0
    x = math.copysign(
        math.sqrt(max(0.0, 1.0 + m[0, 0] - m[1, 1] - m[2, 2])) / 2.0, m[2, 1] - m[1, 2]
    )
    y = math.copysign(
        math.sqrt(max(0.0, 1.0 - m[0, 0] + m[1, 1] - m[2, 2])) / 2.0, m[0, 2] - m[2, 0]
    )
    z = math.copysign(
        math.sqrt(max(0.0, 1.0 - m[0, 0] - m[1, 1] + m[2, 2])) / 2.0, m[1, 0] - m[0, 1]
    )
    return np.array([w, x, y, z])


def looking(
    position_m: npt.ArrayLike,
    look_at_m: npt.ArrayLike,
    fov_rad: float,
    width_px: float,
    height_px: float,
) -> Camera:
    """The camera at ``position_m`` looking at ``look_at_m`` with +z up (viser's)."""
    p = np.asarray(position_m, dtype=np.float64)
    forward = np.asarray(look_at_m, dtype=np.float64) - p
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    return Camera(
        p, quaternion(np.column_stack([right, down, forward])), fov_rad, width_px, height_px
    )


def project(camera: Camera, points_m: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    """(N, 2) screen px (y down) of world points, and their depth along the view (m)."""
    p = np.asarray(points_m, dtype=np.float64).reshape(-1, 3) - camera.position
    local = p @ rotation(camera.wxyz)  # columns: right, down, forward
    depth = local[:, 2]
    focal = camera.height_px / (2.0 * math.tan(camera.fov_rad / 2.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        x = camera.width_px / 2.0 + focal * local[:, 0] / depth
        y = camera.height_px / 2.0 + focal * local[:, 1] / depth
    return np.stack([x, y], axis=1), depth


def text_size(text: str, font_scale: float) -> tuple[float, float]:
    """The estimated (width, height) of a label's box, px."""
    em = EM_PX * font_scale
    lines = text.split("\n")
    width = max(len(line) for line in lines) * CHAR_EM * em + 0.2 * LINE_EM * em
    return width, LINE_EM * em * len(lines)


def box(at_px: npt.ArrayLike, size: tuple[float, float], anchor: str) -> Box:
    """The box of a label of ``size`` anchored at ``at_px`` by ``anchor``."""
    x, y = (float(v) for v in np.asarray(at_px, dtype=np.float64))
    width, height = size
    vertical, _, horizontal = anchor.partition("-")
    left = {"left": x, "right": x - width}.get(horizontal, x - width / 2.0)
    top = {"top": y, "bottom": y - height}.get(vertical, y - height / 2.0)
    return (left, top, left + width, top + height)


def overlaps(a: Box, b: Box, gap_px: float = GAP_PX) -> bool:
    """Whether two boxes come closer than ``gap_px``."""
    return not (
        a[2] + gap_px <= b[0]
        or b[2] + gap_px <= a[0]
        or a[3] + gap_px <= b[1]
        or b[3] + gap_px <= a[1]
    )


def on_screen(candidate: Box, camera: Camera) -> bool:
    """Whether a box lies wholly inside the image (a label cut at the edge reads wrong)."""
    left, top, right, bottom = candidate
    return left >= 0 and top >= 0 and right <= camera.width_px and bottom <= camera.height_px


def layout(camera: Camera, labels: list[Label]) -> dict[str, str | None]:
    """Each label's anchor, or None to hide it: in priority order, the first anchor (its
    own, then :data:`ANCHORS`) whose box lies on screen and keeps clear of every label
    placed before. A label whose point is behind the camera or off screen is left as it
    is (its own anchor): the renderer does not show it there."""
    if not labels:
        return {}
    at, depth = project(camera, np.array([label.position_m for label in labels]))
    placed: list[Box] = []
    chosen: dict[str, str | None] = {}
    order = sorted(range(len(labels)), key=lambda i: -labels[i].priority)
    for i in order:
        label = labels[i]
        x, y = at[i]
        if not (depth[i] > 0 and 0 <= x <= camera.width_px and 0 <= y <= camera.height_px):
            chosen[label.name] = label.anchor
            continue
        size = text_size(label.text, label.font_scale)
        chosen[label.name] = None
        for anchor in (label.anchor, *(a for a in ANCHORS if a != label.anchor)):
            candidate = box(at[i], size, anchor)
            clear = not any(overlaps(candidate, other) for other in placed)
            if clear and on_screen(candidate, camera):
                placed.append(candidate)
                chosen[label.name] = anchor
                break
    return chosen


def metres_per_px(camera: Camera, point_m: npt.ArrayLike) -> float:
    """How many metres one screen px spans at ``point_m``'s depth (at least 1 mm)."""
    _, depth = project(camera, np.asarray(point_m, dtype=np.float64)[None])
    d = max(float(depth[0]), 0.5)
    return max(2.0 * d * math.tan(camera.fov_rad / 2.0) / camera.height_px, 1e-3)
