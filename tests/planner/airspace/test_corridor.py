"""The obstacles along a heading as the OCP's parameters: each polygon's distance spline is
never above shapely's signed distance where a row can read it and close to it at the
edge, the parameters fill p as declared, and too many obstacles near a path are refused."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.airspace.corridor import MAX_POLYGONS, AirspaceParameters, airspace_of
from planner.airspace.distance_profile import OBSTACLE_SAMPLES, PROFILE_CAP_M
from planner.airspace.obstacles import Prism, SiteObstacles
from planner.terrain.errors import ObstacleError
from planner.terrain.site import profile_range

MARGIN = 2.0
DISTANCE = 40.0


def _airspace(*polygons, top=10.0):
    prisms = tuple(Prism(f"p{i}", polygon, top) for i, polygon in enumerate(polygons))
    names = tuple(p.name for p in prisms)
    return airspace_of(SiteObstacles(prisms, (), (), names), ["obstacle"] * len(prisms), MARGIN)


def _signed(polygon, east, north) -> np.ndarray:
    points = shapely.points(east, north)
    distance = shapely.distance(polygon.boundary, points)
    return np.where(shapely.contains(polygon, points), -distance, distance)


@settings(max_examples=60, deadline=None)
@given(
    centre=st.tuples(st.floats(-30, 30), st.floats(-50, 50)),
    size=st.tuples(st.floats(2, 30), st.floats(2, 30)),
    turn=st.floats(0, 180),
    notch=st.booleans(),
    heading=st.floats(0, 360),
)
def test_a_distance_spline_is_never_above_the_exact_distance(centre, size, turn, notch, heading):
    w, h = size
    corners = [(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)]
    if notch:  # an L: a concave corner
        corners = [
            (-w / 2, -h / 2),
            (w / 2, -h / 2),
            (w / 2, 0),
            (0, 0),
            (0, h / 2),
            (-w / 2, h / 2),
        ]
    c, s = math.cos(math.radians(turn)), math.sin(math.radians(turn))
    ring = [(centre[0] + c * x - s * y, centre[1] + s * x + c * y) for x, y in corners]
    polygon = shapely.Polygon(ring)
    if polygon.distance(shapely.Point(0, 0)) < 2.5:
        return  # at the target: refused before it gets here
    air = _airspace(polygon)
    he, hn = math.sin(math.radians(heading)), math.cos(math.radians(heading))
    (profile,) = air.corridor((he, hn), DISTANCE).profiles
    lo, hi = profile_range(DISTANCE)
    px = np.linspace(lo, hi, 4001)
    exact = _signed(polygon, px * he, px * hn)
    spline = np.asarray(profile.height_m(px))
    # Where a row can bind (from half the margin out) never above it; nearer, every point
    # is refused as it must be; inside, only its sign counts (below the top any negative
    # value refuses a node, above it the height over the top is the distance).
    read = (exact >= 0.5 * MARGIN) & (exact < MARGIN + PROFILE_CAP_M - 0.5)
    assert np.all(spline[read] <= exact[read] + 1e-9)
    assert np.all(spline[exact < MARGIN] < MARGIN)
    assert np.all(spline[exact < 0.0] < 0.0)
    assert np.all(spline <= MARGIN + PROFILE_CAP_M + 1e-9)
    # Close at the edge, where rows bind: 32 coefficients over the stretch, lowered where
    # they ring about a kink (a line along an edge, past a corner) cost decimetres at worst.
    edge = np.abs(exact) < 0.5 * MARGIN
    if edge.any():
        assert np.max(exact[edge] - spline[edge]) < 0.5


def test_parameters_fill_p_as_declared():
    import casadi as ca

    air = _airspace(shapely.box(-20, -24, 20, -18), shapely.box(20, -30, 40, -10))
    values = air.corridor((0.0, 1.0), DISTANCE)
    packed = values.pack()
    assert packed.size == AirspaceParameters.size(2, 0)
    symbols = AirspaceParameters.symbols(ca.SX.sym("p", packed.size), 2, 0)
    f = ca.Function("f", [ca.vertcat(*[symbols.margin_m, *symbols.tops_m])], [0])
    assert f.numel_in() == 3 and float(packed[0]) == MARGIN
    assert len(values.profiles) == 2 and values.profiles[0].samples == OBSTACLE_SAMPLES
    assert values.tops_m == (10.0, 10.0)


def test_an_obstacle_beyond_any_path_enters_no_problem():
    air = _airspace(shapely.box(-20, -24, 20, -18), shapely.box(900, 900, 950, 950))
    assert air.slots(DISTANCE) == (1, 0)


def test_too_many_obstacles_near_a_path_are_refused_by_name():
    # Nine sheds along the approach, each 3 m off the line.
    sheds = [shapely.box(3, -5 - 4 * i, 5, -3 - 4 * i) for i in range(MAX_POLYGONS + 1)]
    air = _airspace(*sheds)
    assert air.slots(DISTANCE) == (MAX_POLYGONS, 0)
    with pytest.raises(ObstacleError) as caught:
        air.corridor((0.0, 1.0), DISTANCE)
    assert caught.value.loc == "environment.obstacles"
    assert "one obstacle too many" in caught.value.message and "merge" in caught.value.message


def test_a_heading_with_too_many_obstacles_near_its_line_is_refused():
    sheds = [shapely.box(3, -5 - 4 * i, 5, -3 - 4 * i) for i in range(MAX_POLYGONS + 1)]
    air = _airspace(*sheds)
    loc, message, _, limit = air.heading_problem(0.0, DISTANCE, 25.0)
    assert loc == "environment.obstacles" and limit == MAX_POLYGONS
    assert "9 polygons come within" in message and "merge" in message
    # From the east the sheds stand beside the target, not along the line.
    assert air.heading_problem(270.0, DISTANCE, 25.0) is None


@settings(max_examples=20, deadline=None)
@given(
    samples=st.sampled_from([4, 9, OBSTACLE_SAMPLES]),
    seed=st.integers(0, 2**31),
    origin=st.floats(-50, 50),
    step=st.floats(0.1, 5.0),
)
def test_the_sx_spline_is_scipys(samples, seed, origin, step):
    import casadi as ca

    from planner.airspace.profile_sx import SxProfile
    from planner.terrain.spline import ProfileParameters

    c = np.random.default_rng(seed).normal(size=samples)
    p = ca.SX.sym("p", samples + 2)
    px = ca.SX.sym("px")
    (height,) = SxProfile(ProfileParameters.symbols(p, samples)).heights([px])
    f = ca.Function("f", [px, p], [height])
    xs = np.linspace(origin - 3.0 * step, origin + (samples + 2) * step, 301)  # and outside
    got = np.array(f.map(len(xs))(xs[None, :], np.r_[origin, step, c])).ravel()
    want = np.asarray(ProfileParameters(origin, step, c).height_m(xs))
    np.testing.assert_allclose(got, want, atol=1e-10 * (1.0 + np.abs(want).max()))
