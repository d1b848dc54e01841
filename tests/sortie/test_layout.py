"""Targets along the held side, checked with maths of the test's own (equirectangular
metres, no pymap3d); the refusals of a line that cannot be held."""

from __future__ import annotations

import math

import pytest
from sortie_cases import fire_line_request, local, lonlat

import schemas
from sortie import SortieInputError, lay_out


def _layout(**overrides):
    return lay_out(schemas.SortieRequest.model_validate(fire_line_request(**overrides)))


def _project(point, a, b):
    """(arc along a-b, signed offset: + left of a->b) of a point."""
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    length = math.hypot(dx, dy)
    tx, ty = dx / length, dy / length
    px, py = point[0] - ax, point[1] - ay
    return px * tx + py * ty, tx * py - ty * px


@pytest.mark.parametrize("side, sign", [("right", -1.0), ("left", 1.0)])
def test_targets_are_spaced_as_asked_on_the_held_side(side, sign):
    layout = _layout(hold_side=side, spacing_m=75.0, offset_m=12.0)
    a, b = local(*lonlat(0, 0)[::-1]), local(*lonlat(299.5, 0)[::-1])
    placed = [_project(local(d.target.lat_deg, d.target.lon_deg), a, b) for d in layout.drops]
    alongs = [p[0] for p in placed]
    assert len(placed) == math.ceil(299.5 / 75.0)
    assert all(abs(y - sign * 12.0) < 0.05 for _, y in placed)
    assert all(abs((q - p) - 75.0) < 0.05 for p, q in zip(alongs, alongs[1:], strict=False))
    # The run is centred on the line.
    assert abs(alongs[0] - (299.5 - alongs[-1])) < 0.05


def test_a_bent_line_keeps_each_target_off_its_own_segment():
    line = {"type": "LineString", "coordinates": [lonlat(0, 0), lonlat(200, 0), lonlat(200, 200)]}
    layout = _layout(fire_line=line, spacing_m=50.0, offset_m=5.0, hold_side="left")
    for drop in layout.drops:
        x, y = local(drop.target.lat_deg, drop.target.lon_deg)
        if drop.target.along_m < 200.0:
            assert abs(y - 5.0) < 0.05  # North of the first leg (east-bound: left is north).
        else:
            assert abs(x - 195.0) < 0.05  # West of the second leg (north-bound: left is west).


def test_heading_rules_follow_the_leg_in():
    layout = _layout()
    for drop in layout.drops:
        bx, by = local(*reversed(lonlat(150.0, -400.0)))
        tx, ty = local(drop.target.lat_deg, drop.target.lon_deg)
        leg_in = math.degrees(math.atan2(tx - bx, ty - by)) % 360.0
        assert abs((drop.approach_bearing_deg - leg_in + 180) % 360 - 180) < 0.1
        sector = drop.request.constraints.heading_sector_deg
        assert sector is not None
        assert abs((sector.min_deg - (leg_in - 45.0) + 180) % 360 - 180) < 0.1


def test_a_gradual_release_is_laid_along_the_line():
    request = fire_line_request()
    for vehicle in request["vehicles"]:
        vehicle["payload"] = {"mass_kg": 0.85, "release": {"model": "pump"}}
    layout = lay_out(schemas.SortieRequest.model_validate(request))
    for drop in layout.drops:
        assert (
            drop.request.constraints.heading_deg in (90.0, 270.0)
            or abs((drop.request.constraints.heading_deg or 0) % 180 - 90) < 0.01
        )


@pytest.mark.parametrize(
    "overrides, loc",
    [
        (
            {"fire_line": {"type": "LineString", "coordinates": [lonlat(0, 0), lonlat(0, 0)]}},
            "fire_line.coordinates",
        ),
        (
            {
                "fire_line": {
                    "type": "Polygon",
                    "coordinates": [
                        [
                            lonlat(0, 0),
                            lonlat(100, 100),
                            lonlat(100, 0),
                            lonlat(0, 100),
                            lonlat(0, 0),
                        ]
                    ],
                }
            },
            "fire_line.coordinates",
        ),
        (
            {
                "spacing_m": 1.0,
                "fire_line": {"type": "LineString", "coordinates": [lonlat(0, 0), lonlat(900, 0)]},
            },
            "spacing_m",
        ),
    ],
)
def test_lines_that_cannot_be_held_are_refused_by_name(overrides, loc):
    with pytest.raises(SortieInputError) as refused:
        _layout(**overrides)
    assert refused.value.loc == loc
    assert refused.value.message


def test_a_base_too_far_for_the_endurance_is_refused_with_the_trip_it_needs():
    request = fire_line_request()
    for vehicle in request["vehicles"]:
        vehicle["endurance_s"] = 60.0
    with pytest.raises(SortieInputError) as refused:
        lay_out(schemas.SortieRequest.model_validate(request))
    error = refused.value
    assert error.loc == "vehicles" and error.value == 60.0 and error.limit > 60.0
    assert "endurance_s" in error.message and "base" in error.message
