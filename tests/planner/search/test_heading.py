"""The heading: Fig. 7 behaviour, the global optimum, fixed headings and sectors."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.model.environment import unit_vector
from planner.ocp.values import window_normals
from planner.search.heading import (
    VERTEX_MIN_OFFSET_DEG,
    WINDOW_HALF_WIDTH_DEG,
    in_sector,
    sweep_vertex,
    window,
)

# Start 40 m above the target: on a 50 % slope the start then clears the terrain
# at every heading (at 25 m, a downhill run would start 5 m above the slope, and
# the best run turns away from it).
HIGH_START = {"distance_m": 40.0, "altitude_m": 40.0}
WIND_135 = {"speed_mps": 3.0, "from_bearing_deg": 135.0}
SLOPE_NORTH = {"grade_percent": 50.0, "uphill_bearing_deg": 0.0}
HEADING_ONLY = {"risk": {"samples": 0}, "conventional": {"enabled": False}}
PAPER_DRAG = {"drag_model": "per_axis"}
"""The paper's planning model, eq. 13's drag per axis."""
PLANNING_TRUTH = {
    "drag": "vector",
    "motor_time_constant_s": 0.0,
    "authority_thrust_fraction": 0.0,
    "pitch_rate_limit": False,
}
"""The default plan's own model as the re-flight's: its verification checks the plan."""
"""These tests read the heading and the cost: no Monte Carlo, no conventional drop (each
would be most of a plan's time, and the dense sweeps plan 10-36 times)."""


def _plan(planner, environment, **sections):
    request = {
        "payload": {"mass_kg": 0.85},
        "environment": environment,
        "start": HIGH_START,
        **HEADING_ONLY,
    }
    request.update(sections)
    plan = planner.plan(request).to_dict()
    assert plan["status"] == "optimal", plan["reason"]
    return plan


def _arc(a, b):
    """Smallest angle between two bearings."""
    d = abs(a - b) % 360.0
    return min(d, 360.0 - d)


def test_wind_alone_runs_downwind(planner):
    plan = _plan(planner, {"wind": WIND_135})
    assert _arc(plan["heading_deg"], 315.0) <= 10.0


def test_slope_alone_runs_downhill(planner):
    # Fig. 7 of the paper, in its planning model (eq. 13). With eq. 2's vector drag the
    # best run on this slope turns about 60 degrees away from downhill (bench/README.md).
    plan = _plan(planner, {"terrain": SLOPE_NORTH}, vehicle=PAPER_DRAG)
    assert _arc(plan["heading_deg"], 180.0) <= 10.0


@pytest.mark.parametrize("wind_speed", [1.5, 3.0])
def test_wind_and_slope_together_run_in_between(planner, wind_speed):
    plan = _plan(planner, {"wind": {**WIND_135, "speed_mps": wind_speed}, "terrain": SLOPE_NORTH})
    heading = plan["heading_deg"]
    assert 180.0 < heading < 315.0  # between downhill and downwind


def test_strong_wind_blowing_uphill_turns_the_run_uphill(planner):
    plan = _plan(
        planner,
        {
            "wind": {"speed_mps": 7.0, "from_bearing_deg": 180.0},
            "terrain": {"grade_percent": 20.0, "uphill_bearing_deg": 0.0},
        },
    )
    assert _arc(plan["heading_deg"], 0.0) <= 10.0


@pytest.mark.parametrize(
    "environment",
    [
        {"wind": WIND_135, "terrain": SLOPE_NORTH},
        {
            "wind": {"speed_mps": 5.0, "from_bearing_deg": 20.0},
            "terrain": {"grade_percent": 30.0, "uphill_bearing_deg": 250.0},
        },
    ],
)
def test_global_heading_beats_a_dense_sweep(planner, environment):
    best = _plan(planner, environment)
    sweep = []
    for heading in range(0, 360, 10):
        fixed = planner.plan(
            {
                "payload": {"mass_kg": 0.85},
                "environment": environment,
                "start": HIGH_START,
                "constraints": {"heading_deg": float(heading)},
                **HEADING_ONLY,
            }
        ).to_dict()
        if fixed["status"] == "optimal":
            sweep.append(fixed["cost"]["total"])
    assert len(sweep) > 20
    best_swept = min(sweep)
    assert best["cost"]["total"] <= best_swept + 0.01 * abs(best_swept)


def test_fixed_heading_is_kept(planner):
    plan = _plan(planner, {"wind": WIND_135}, constraints={"heading_deg": 100.0})
    assert plan["heading_deg"] == pytest.approx(100.0)
    samples = plan["trajectory"]
    # Every position lies in the vertical plane through the target at 100 degrees.
    e, n = unit_vector(100.0)
    for s in samples:
        x, y, _ = s["position_m"]
        assert abs(x * n - y * e) < 1e-9


def test_sector_keeps_the_heading_inside(planner):
    # Downwind (315) lies outside [200, 260]: the best allowed is the edge nearest to it.
    plan = _plan(
        planner,
        {"wind": WIND_135},
        constraints={"heading_sector_deg": {"min_deg": 200.0, "max_deg": 260.0}},
    )
    assert 200.0 - 0.5 <= plan["heading_deg"] <= 260.0 + 0.5
    assert _arc(plan["heading_deg"], 260.0) <= 5.0


def test_sector_through_north(planner):
    plan = _plan(
        planner,
        {"wind": {"speed_mps": 4.0, "from_bearing_deg": 180.0}},
        constraints={"heading_sector_deg": {"min_deg": 330.0, "max_deg": 30.0}},
    )
    assert in_sector(plan["heading_deg"], (330.0, 30.0), slack_deg=0.5)
    assert _arc(plan["heading_deg"], 0.0) <= 10.0  # downwind lies inside the sector


def test_window_normals_admit_the_inside_only():
    ae, an, be, bn = window_normals(350.0, 40.0)
    for heading, inside in [
        (0.0, True),
        (20.0, True),
        (355.0, True),
        (90.0, False),
        (300.0, False),
    ]:
        e, n = unit_vector(heading)
        a = ae * e + an * n
        b = be * e + bn * n
        assert (a >= 0 and b >= 0) == inside


def test_refinement_window_stays_in_the_sector():
    hw = WINDOW_HALF_WIDTH_DEG
    assert window(210.0, (200.0, 260.0)) == (max(200.0, 210.0 - hw), min(260.0, 210.0 + hw))
    assert window(250.0, (100.0, 255.0)) == (250.0 - hw, 255.0)
    assert window(0.0, None) == (360.0 - hw, hw)


def test_a_narrow_flyable_range_between_sweep_headings_is_found(planner):
    # On a 60 % slope with a low start, only runs within a few tens of degrees of
    # uphill start above the terrain; the sweep must find that range and plan in it.
    from planner.model.feasibility import heading_problem
    from planner.model.scenario import Scenario
    from planner.search.heading import sweep_candidates

    request = {
        "payload": {"mass_kg": 0.85},
        "start": {"distance_m": 60.0, "altitude_m": 5.0},
        "environment": {"terrain": {"grade_percent": 60.0, "uphill_bearing_deg": 0.0}},
    }
    scenario = Scenario.from_dict(request)
    candidates = sweep_candidates(scenario, None)
    assert candidates and all(heading_problem(scenario, h) is None for h in candidates)
    flyable = [h for h in range(0, 360) if heading_problem(scenario, float(h)) is None]
    assert len(flyable) < 360
    plan = planner.plan(request).to_dict()
    assert plan["status"] == "optimal", plan["reason"]
    assert heading_problem(scenario, plan["heading_deg"]) is None


def test_sweep_walk_visits_every_heading_once_continuing_from_a_visited_neighbour():
    from planner.model.scenario import Scenario
    from planner.search.heading import sweep_headings, sweep_walk

    scenario = Scenario.from_dict(
        {
            "payload": {"mass_kg": 0.85},
            "environment": {"wind": {"speed_mps": 5.0, "from_bearing_deg": 90.0}},
        }
    )
    for sector in (None, (30.0, 200.0)):
        headings = sweep_headings(sector)
        start, ahead, back = sweep_walk(scenario, headings, circular=sector is None)
        assert sorted([start] + [i for i, _ in ahead + back]) == list(range(len(headings)))
        for walk in (ahead, back):
            seen = {start}  # each walk continues from the start or its own last heading
            for i, j in walk:
                assert j in seen and min(abs(i - j), len(headings) - abs(i - j)) == 1
                seen.add(i)
        if sector is None:
            assert abs(len(ahead) - len(back)) <= 1  # half round the circle each


def test_sweep_walk_starts_across_the_wind_or_with_it_not_into_it():
    from planner.model.scenario import Scenario
    from planner.search.heading import sweep_headings, sweep_walk

    # Wind from the east blows towards 270: a run to 90 faces 5 m/s of headwind.
    scenario = Scenario.from_dict(
        {
            "payload": {"mass_kg": 0.85},
            "environment": {"wind": {"speed_mps": 5.0, "from_bearing_deg": 90.0}},
        }
    )
    headings = sweep_headings(None)
    start = headings[sweep_walk(scenario, headings, circular=True)[0]]
    e, _ = unit_vector(start)
    tailwind = -5.0 * e
    assert 0.0 <= tailwind <= 5.0 * 0.75  # across the wind, or nearly: never into it


@pytest.mark.parametrize("search", ["sweep_planner", "planner"], ids=["sweep", "library"])
def test_a_spent_deadline_cuts_the_search_short_but_still_plans(search, request):
    # With no time left the sweep stops after its first solved heading and the
    # refinement runs once, without the envelope guess's second opinion; the library's
    # starts stop at the first one accepted (its opinion runs beside it on the helper).
    planner = request.getfixturevalue(search)
    environment = {"wind": WIND_135, "terrain": SLOPE_NORTH}
    full = _plan(planner, environment)
    hurried = planner.plan(
        {
            "payload": {"mass_kg": 0.85},
            "environment": environment,
            "start": HIGH_START,
            "truth_model": PLANNING_TRUTH,
        },
        max_wall_s=0.0,
    ).to_dict()
    assert hurried["status"] == "optimal", hurried["reason"]
    tried = hurried["solver"]["headings_tried_deg"]
    if search == "sweep_planner":
        assert len(tried) == 1
    else:
        # The library's starts in their order, up to the first whose answer lies in its
        # window (here the second: the first neighbour's basin ends at its window's edge),
        # and what the helper had already taken.
        assert tried == full["solver"]["headings_tried_deg"][: len(tried)]
    if search == "sweep_planner":
        assert hurried["solver"]["solves"] < full["solver"]["solves"]
    else:  # the library's four solves are already few: at most as many
        assert hurried["solver"]["solves"] <= full["solver"]["solves"]
    assert hurried["verification"]["miss_distance_m"] < 0.5


@settings(max_examples=200)
@given(
    step=st.sampled_from([30.0, 45.0, 60.0]),
    i=st.integers(0, 5),
    offset_share=st.floats(-0.45, 0.45),
    curvature=st.floats(1e-4, 1.0),
    base=st.floats(-20.0, 20.0),
)
def test_sweep_vertex_is_the_vertex_of_the_parabola_through_three_points(
    step, i, offset_share, curvature, base
):
    headings = [k * step for k in range(int(360 / step))]
    vertex = (headings[i] + offset_share * step) % 360.0

    def cost(h):  # a parabola in the angle from the vertex
        d = (h - vertex + 180.0) % 360.0 - 180.0
        return base + curvature * d * d

    costs = [cost(h) for h in headings]
    found = sweep_vertex(headings, costs, i, circular=True)
    if abs(offset_share * step) < VERTEX_MIN_OFFSET_DEG:
        assert found is None  # too close to the grid point to be worth a start
    else:
        assert found is not None and _arc(found, vertex) < 1e-6


def test_sweep_vertex_needs_both_neighbours_and_a_minimum():
    headings = [k * 45.0 for k in range(8)]
    costs = [1.0, 3.0, 9.0, 9.0, 9.0, 9.0, 9.0, 1.5]
    unsolved = [1.0, 3.0, 9.0, 9.0, 9.0, 9.0, 9.0, None]
    slope = [1.0, 2.0, 3.0, 9.0, 9.0, 9.0, 9.0, 0.0]
    assert sweep_vertex(headings, unsolved, 0, circular=True) is None
    assert sweep_vertex(headings, slope, 0, circular=True) is None  # no minimum between
    assert sweep_vertex(headings, costs, 0, circular=False) is None  # the end of a sector
    # Around the circle the first point's neighbours are the last and the second:
    # the vertex lies on the side of the lower one, 315 degrees.
    found = sweep_vertex(headings, costs, 0, circular=True)
    assert found is not None and 315.0 < found < 360.0


# Seed 1 pump #7 of bench/plans/scenarios.py: a small bump in the cost at 320-330 degrees
# kept the refinement from the sweep's 315 in a local optimum at 331, 2 % above the
# best heading near 285.
BUMPY = {
    "vehicle": {"mass_kg": 3.02, "max_thrust_n": 77.25, "drag_k_kg_per_m": 0.17},
    "payload": {"mass_kg": 1.945, "release": {"model": "pump", "flow_kg_per_s": 2.0}},
    "environment": {
        "wind": {"speed_mps": 0.58, "from_bearing_deg": 144.15},
        "terrain": {"grade_percent": 48.54, "uphill_bearing_deg": 21.17},
    },
    "start": {"distance_m": 64.34, "altitude_m": 34.91},
    "constraints": {"min_clearance_m": 3.0},
}


def test_the_global_heading_is_found_past_a_bump_in_the_cost(planner):
    # The search's quality, not its deadline: a loaded machine cut the 5 s default short.
    free = planner.plan({**BUMPY, **HEADING_ONLY}, max_wall_s=60.0).to_dict()
    assert free["status"] == "optimal", free["reason"]
    fixed = []
    for heading in range(260, 360, 10):  # the dense sweep's side of the circle
        constraints = {**BUMPY["constraints"], "heading_deg": float(heading)}
        plan = planner.plan({**BUMPY, **HEADING_ONLY, "constraints": constraints}).to_dict()
        if plan["status"] == "optimal":
            fixed.append(plan["cost"]["total"])
    best = min(fixed)
    assert free["cost"]["total"] <= best + 0.01 * abs(best)


@pytest.mark.parametrize(
    ("library", "max_wall_s"), [(False, 5.0), (True, 1.5)], ids=["sweep", "library"]
)
def test_a_cold_planners_first_plan_is_the_plan_it_gives_once_warm(library, max_wall_s):
    # Its first plan builds every solver it uses (seconds on CasADi's VM): the builds are
    # not the search's time. Counted, the 5 s default swept 5 of 8 headings and planned
    # 275 deg at a cost of -0.23 instead of the downwind 315 deg at -0.83. The library's
    # starts (under 0.3 s once built) stop past the deadline at the first one accepted:
    # counting their builds, a cold planner refined 2 of 3 basins within up to 2 s.
    from planner import Planner

    cold = Planner(library=library)
    request = {
        "payload": {"mass_kg": 0.85},
        "environment": {"wind": WIND_135},
        "start": HIGH_START,
        **HEADING_ONLY,
    }
    try:
        first, again = (cold.plan(request, max_wall_s).to_dict() for _ in range(2))
    finally:
        cold.close()
    assert first["status"] == again["status"] == "optimal", first["reason"]
    assert first["heading_deg"] == pytest.approx(again["heading_deg"], abs=0.5)
    assert first["cost"]["total"] == pytest.approx(again["cost"]["total"], rel=1e-3)
    assert len(first["solver"]["headings_tried_deg"]) == len(again["solver"]["headings_tried_deg"])
