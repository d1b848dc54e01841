"""The plans in the scene, each under ``/plans/<key>`` in a frame at the target.

The geometry comes from :func:`viewer.geometry.manoeuvre.plan_geometry`; this puts it on
screen. Only the plans chosen are drawn (the inspected one and Compare's A and B; the
others are listed in the Plans folder): the inspected plan bold with every marker and
label, the abort gate among them; the others with only their path, arcs, release and
impact. An inspected plan that is not for the current inputs is drawn grey and says so.
Labels go through the :class:`viewer.views.labels.LabelBoard`, so they never overlap.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Literal

import numpy as np
import viser

from viewer.geometry import manoeuvre, terrain
from viewer.geometry.manoeuvre import Marker, PlanGeometry
from viewer.geometry.terrain import FloatArray
from viewer.session.history import KeptPlan
from viewer.views.labels import LabelBoard

Anchor = Literal[
    "top-left", "top-center", "top-right", "bottom-left", "bottom-center", "bottom-right"
]

LABELLED_MARKERS = frozenset({"entry", "release", "failure_impact", "abort_gate"})
"""Markers near the target crowd each other: these few carry a label in 3D, the
rest are named by the legend (and their figures are in the summary)."""

ALWAYS_SHOWN_MARKERS = frozenset({"release", "impact"})
"""The markers a plan that is not inspected keeps."""
STALE_LABEL = "not the current inputs"
"""What a grey plan says over its entry."""


PLAN_COLORS: tuple[tuple[int, int, int], ...] = (
    (31, 119, 180),
    (214, 39, 40),
    (148, 103, 189),
    (23, 190, 207),
    (255, 127, 14),
    (44, 160, 44),
)
"""One colour per kept plan (the inspected one keeps the paper's stage colours)."""


def plan_color(kept: KeptPlan) -> tuple[int, int, int]:
    """The colour of a kept plan that is not inspected: by its number, so it stays put."""
    return PLAN_COLORS[(kept.number - 1) % len(PLAN_COLORS)]


def plan_root(kept: KeptPlan) -> str:
    """The scene node of a kept plan's frame."""
    return f"/plans/{kept.key}"


def markers(geometry: PlanGeometry) -> dict[str, tuple[Marker | None, Anchor]]:
    """Each marker of a plan by its node name, with where its label hangs."""
    return {
        "entry": (geometry.entry, "bottom-center"),
        "release": (geometry.release, "bottom-right"),
        "impact": (geometry.impact, "bottom-center"),
        "min_clearance": (geometry.min_clearance, "top-left"),
        "centroid": (geometry.footprint_centroid, "top-right"),
        "failure_impact": (geometry.failure_impact, "top-center"),
        "abort_gate": (geometry.abort_gate, "bottom-left"),
    }


class PlanView:
    """Draws, moves and removes the plans on screen."""

    def __init__(self, server: viser.ViserServer, board: LabelBoard | None = None) -> None:
        self._server = server
        self._scene = server.scene
        self._board = board or LabelBoard(server)
        self._drawn: set[str] = set()

    def draw(
        self,
        kept: KeptPlan,
        emphasised: bool,
        target: FloatArray,
        tag: str | None = None,
        stale: bool = False,
    ) -> None:
        """Draw one plan afresh at ``target``; only the inspected one gets labels.

        ``tag`` ("A", "B") names the plan in the comparison, beside its entry;
        ``stale``: the plan is not for the current inputs, so it is grey and says so.
        """
        geometry = manoeuvre.plan_geometry(kept.plan)
        root = plan_root(kept)
        with self._server.atomic():
            self._remove(root)
            self._scene.add_frame(root, show_axes=False, position=target)
            self._board.move_frame(root, target)
            self._drawn.add(root)
            color = manoeuvre.STALE_COLOR if stale else plan_color(kept)
            self._draw_path(root, geometry, emphasised and not stale, color)
            if tag is not None:
                self._board.add(
                    f"{root}/tag",
                    f"{tag}: #{kept.number}",
                    geometry.entry.position_m + [0.0, 0.0, 2.5],
                    "tag",
                    font_screen_scale=1.3,
                    frame=root,
                )
            if stale and emphasised:
                self._board.add(
                    f"{root}/stale",
                    STALE_LABEL,
                    geometry.entry.position_m + [0.0, 0.0, 5.0],
                    "stale",
                    font_screen_scale=1.2,
                    frame=root,
                )
            self._draw_markers(root, geometry, emphasised)
            if emphasised and geometry.min_clearance is not None:
                self._draw_clearance(root, kept, geometry.min_clearance)
            self._draw_payload(root, geometry, emphasised)
            if geometry.failure_segments is not None:
                self._scene.add_line_segments(
                    f"{root}/release_failure",
                    geometry.failure_segments,
                    geometry.failure_color,
                    thickness=2.5 if emphasised else 1.5,
                    thickness_units="screen",
                )

    def keep_only(self, kept_plans: Iterable[KeptPlan]) -> None:
        """Remove every drawn plan but ``kept_plans`` (the ones chosen to show)."""
        wanted = {plan_root(k) for k in kept_plans}
        for root in self._drawn - wanted:
            self._remove(root)

    def remove(self, kept: KeptPlan) -> None:
        self._remove(plan_root(kept))

    def _remove(self, root: str) -> None:
        self._scene.remove_by_name(root)
        self._board.drop(root)
        self._drawn.discard(root)

    def drawn(self) -> set[str]:
        """The scene roots of the plans on screen."""
        return set(self._drawn)

    def move_to(self, kept_plans: Iterable[KeptPlan], target: FloatArray) -> None:
        """Plans are relative to the target: their frames follow it."""
        for kept in kept_plans:
            handle = self._scene.get_handle_by_name(plan_root(kept))
            if handle is not None:
                handle.position = target
                self._board.move_frame(plan_root(kept), target)

    def _draw_path(
        self, root: str, geometry: PlanGeometry, emphasised: bool, color: tuple[int, int, int]
    ) -> None:
        """The inspected plan's path in stage colours with its heading arrow; another's in
        its own colour."""
        self._scene.add_line_segments(
            f"{root}/path",
            geometry.path_segments,
            geometry.path_colors if emphasised else color,
            thickness=4.0 if emphasised else 2.0,
            thickness_units="screen",
        )
        if emphasised:
            self._scene.add_arrows(
                f"{root}/heading",
                geometry.heading_arrow[None],
                manoeuvre.ENTRY_COLOR,
                shaft_radius=0.12,
                head_radius=0.45,
                head_length=1.2,
            )

    def _draw_markers(self, root: str, geometry: PlanGeometry, emphasised: bool) -> None:
        for name, (marker, anchor) in markers(geometry).items():
            if marker is None or (not emphasised and name not in ALWAYS_SHOWN_MARKERS):
                continue
            self._scene.add_icosphere(
                f"{root}/{name}",
                radius=marker.radius_m if emphasised else 0.6 * marker.radius_m,
                color=marker.color,
                position=marker.position_m,
                subdivisions=2,
            )
            if emphasised and marker.label and name in LABELLED_MARKERS:
                lift = marker.radius_m + 0.3
                self._board.add(
                    f"{root}/{name}_label",
                    marker.label,
                    marker.position_m + [0.0, 0.0, -lift if anchor.startswith("top") else lift],
                    name,
                    anchor=anchor,
                    frame=root,
                )

    def _draw_clearance(self, root: str, kept: KeptPlan, closest: Marker) -> None:
        """A plumb line from the closest point down to the terrain shows the clearance."""
        p = closest.position_m
        foot = terrain.on_terrain(manoeuvre.plan_gradient(kept.plan), p[:2])
        self._scene.add_line_segments(
            f"{root}/clearance_line",
            np.stack([p, foot])[None],
            manoeuvre.CLEARANCE_COLOR,
            thickness=2.0,
            thickness_units="screen",
        )

    def _draw_payload(self, root: str, geometry: PlanGeometry, emphasised: bool) -> None:
        """The payload's arcs (first and last parcel) and the footprint of its parcels."""
        for name, path in (
            ("payload_arc", geometry.payload_arc),
            ("last_parcel_arc", geometry.last_parcel_arc),
        ):
            if path is not None:
                self._scene.add_line_segments(
                    f"{root}/{name}",
                    manoeuvre.polyline_segments(path),
                    manoeuvre.PAYLOAD_COLOR,
                    thickness=2.5 if emphasised else 1.5,
                    thickness_units="screen",
                )
        if geometry.footprint_points is not None and len(geometry.footprint_points):
            self._scene.add_point_cloud(
                f"{root}/footprint",
                points=geometry.footprint_points + [0.0, 0.0, 0.1],
                colors=manoeuvre.IMPACT_COLOR,
                point_size=0.35,
                point_shape="circle",
            )
