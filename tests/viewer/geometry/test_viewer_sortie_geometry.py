"""viewer.geometry.sortie: the fire line, drops, bases and routes in the viewer's site
frame, against the sortie's own local frame computed here by the ellipsoid's radii
(made_up_sorties.local, not pymap3d)."""

from __future__ import annotations

import numpy as np
import pytest
from made_up_sorties import BASE, GRADE, LAT0, LINE, LON0, TARGETS, UPHILL, lonlat, make_sortie

from viewer.geometry.sortie import (
    DROP_COLORS,
    UNPLANNED_COLOR,
    SiteOrigin,
    ground_patch,
    overview,
    sortie_geometry,
)

R = GRADE / 100.0 * np.array([np.sin(np.radians(UPHILL)), np.cos(np.radians(UPHILL))])


def on_plane(xy) -> np.ndarray:
    """A local point on the sortie's terrain plane through the line's first point."""
    xy = np.asarray(xy, dtype=float)
    return np.array([xy[0], xy[1], xy @ R])


def target_site(index: int) -> SiteOrigin:
    """The site origin a drop's plan puts the viewer at: its target on the plane."""
    lon, lat = lonlat(*TARGETS[index])
    return SiteOrigin(lat, lon, float(np.asarray(TARGETS[index]) @ R))


def expected_route(plans, drops) -> list[np.ndarray]:
    """base -> start -> release -> end -> base for each drop, local frame."""
    base = on_plane(BASE)
    stops = []
    for index, plan_id in drops:
        target = on_plane(TARGETS[index])
        plan = plans[plan_id]
        stops += [
            base,
            target + plan.trajectory[0].position_m,
            target + plan.release.position_m,
            target + plan.trajectory[-1].position_m,
        ]
    return [*stops, base]


def test_at_the_sortie_origin_the_site_frame_is_the_sortie_frame():
    sortie, plans = make_sortie()
    shape = sortie_geometry(sortie, plans, SiteOrigin(LAT0, LON0, 0.0))
    np.testing.assert_allclose(shape.line_m, [on_plane(p) for p in LINE], atol=0.05)
    for drop, xy in zip(shape.drops, TARGETS, strict=True):
        np.testing.assert_allclose(drop.position_m, on_plane(xy), atol=0.05)
    ((names, base),) = shape.bases
    assert names == "alpha, bravo"
    np.testing.assert_allclose(base, on_plane(BASE), atol=0.05)


def test_the_routes_run_base_start_release_end_base_and_skip_the_unplanned_drop():
    sortie, plans = make_sortie()
    shape = sortie_geometry(sortie, plans, SiteOrigin(LAT0, LON0, 0.0))
    alpha, bravo = shape.routes
    stops = expected_route(plans, [(0, "p-drop-0"), (2, "p-drop-2")])
    assert alpha.segments.shape == (len(stops) - 1, 2, 3)
    np.testing.assert_allclose(alpha.segments[:, 0], stops[:-1], atol=0.05)
    np.testing.assert_allclose(alpha.segments[:, 1], stops[1:], atol=0.05)
    # The trips join: each segment starts where the one before it ended.
    np.testing.assert_allclose(alpha.segments[1:, 0], alpha.segments[:-1, 1])
    # Bravo's only drop was not planned: it flies nothing, so it has no route.
    assert bravo.segments.shape == (0, 2, 3)
    assert alpha.color != bravo.color


@pytest.mark.parametrize("index", [0, 2])
def test_with_the_site_at_a_drop_s_target_everything_moves_by_that_target(index):
    """Opening a drop puts the site origin at its target: the drawing follows."""
    sortie, plans = make_sortie()
    shape = sortie_geometry(sortie, plans, target_site(index))
    shift = on_plane(TARGETS[index])
    np.testing.assert_allclose(shape.line_m, [on_plane(p) - shift for p in LINE], atol=0.1)
    np.testing.assert_allclose(shape.drops[index].position_m, np.zeros(3), atol=0.01)
    stops = expected_route(plans, [(0, "p-drop-0"), (2, "p-drop-2")])
    np.testing.assert_allclose(
        shape.routes[0].segments[:, 0], [s - shift for s in stops[:-1]], atol=0.1
    )


def test_drops_are_numbered_and_coloured_by_status():
    sortie, plans = make_sortie()
    shape = sortie_geometry(sortie, plans, SiteOrigin(LAT0, LON0, 0.0))
    assert [d.label for d in shape.drops] == ["0", "1 ✕ infeasible", "2"]
    assert [d.color for d in shape.drops] == [
        DROP_COLORS["optimal"],
        UNPLANNED_COLOR,
        DROP_COLORS["optimal"],
    ]
    assert shape.drops[1].reason == "the solver found no plan within the deadline"


def test_the_ground_patch_lies_on_the_plane_under_everything_and_the_camera_sees_it():
    sortie, plans = make_sortie()
    shape = sortie_geometry(sortie, plans, SiteOrigin(LAT0, LON0, 0.0))
    vertices, faces = ground_patch(shape, R)
    np.testing.assert_allclose(vertices[:, 2], vertices[:, :2] @ R - 0.05)
    low, high = shape.extent()
    assert (vertices[:, :2].min(axis=0) < low[:2]).all()
    assert (vertices[:, :2].max(axis=0) > high[:2]).all()
    assert faces.shape == (2, 3)
    position, look_at = overview(shape)
    np.testing.assert_allclose(look_at, (low + high) / 2)
    assert position[2] > high[2] and position[1] < look_at[1]
