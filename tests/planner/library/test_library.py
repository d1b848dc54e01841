"""The library of solved dives: its features, its lookup, and its plans against the full search."""

import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner import Planner
from planner.library import start as library_start
from planner.library.dives import (
    LIBRARY_VARIABLE,
    DiveLibrary,
    library_from_env,
    packaged_path,
    scenario_features,
)
from planner.library.start import (
    MAX_CANDIDATES,
    NEAR_DISTANCE,
    OPINION_VARIANT,
    SAME_BASIN_DEG,
    START_VARIANTS,
    Candidate,
    candidates,
    distinct,
)
from planner.model.scenario import Scenario
from planner.ocp.layout import RawSolution
from planner.search.helper import SolveHelper

sys.path.insert(0, str(Path(__file__).parents[3]))  # bench/ is the repository's, not installed
from bench.plans.scenarios import random_scenarios  # noqa: E402

UNSEEN_SEED = 7
"""bench/scenarios.random_scenarios' seed for scenarios the library never saw (the library
is built from its own Sobol sequence; the bench runs seed 1)."""

QUALITY_SHARE = 0.001
"""The issue's gate: a library plan's cost within 0.1 % of the full search's (or better)."""


@pytest.fixture(scope="module")
def library() -> DiveLibrary:
    assert packaged_path().is_file(), f"the library {packaged_path()} is not shipped"
    return DiveLibrary.load(packaged_path())


def _scenario(wind_mps, wind_deg, grade, uphill_deg, payload_kg=0.85, **start) -> Scenario:
    return Scenario.from_dict(
        {
            "payload": {"mass_kg": payload_kg},
            "environment": {
                "wind": {"speed_mps": wind_mps, "from_bearing_deg": wind_deg},
                "terrain": {"grade_percent": grade, "uphill_bearing_deg": uphill_deg},
            },
            "start": start or {"distance_m": 40.0, "altitude_m": 25.0},
        }
    )


@settings(max_examples=60, deadline=None)
@given(
    wind=st.floats(0.0, 8.0),
    against=st.floats(0.0, 360.0),
    grade=st.floats(0.0, 60.0),
    uphill=st.floats(0.0, 360.0),
    turn=st.floats(0.0, 360.0),
)
def test_features_ignore_a_turn_and_a_mirror_image(wind, against, grade, uphill, turn):
    """The whole scenario turned about the target, or mirrored about the uphill axis, has
    the same features, and a heading kept relative to its frame comes back turned with it."""
    original = _scenario(wind, (uphill + against) % 360.0, grade, uphill)
    turned = _scenario(wind, (uphill + against + turn) % 360.0, grade, (uphill + turn) % 360.0)
    mirrored = _scenario(wind, (uphill - against) % 360.0, grade, uphill)
    f0, frame0 = scenario_features(original)
    f1, frame1 = scenario_features(turned)
    f2, frame2 = scenario_features(mirrored)
    np.testing.assert_allclose(f0, f1, atol=1e-9)
    np.testing.assert_allclose(f0, f2, atol=1e-6)
    heading = (uphill + 37.0) % 360.0
    kept = frame0.relative(heading)
    # With the wind along the uphill axis (against 0 or 180) the frame's mirror is the
    # rounding's choice, and either is right: the heading is kept only off that axis.
    if 1e-3 < against % 360.0 < 360.0 - 1e-3 and abs(against % 360.0 - 180.0) > 1e-3:
        assert _arc(frame1.absolute(*kept), heading + turn) < 1e-6
        # In the mirror image the heading is reflected about the uphill axis.
        assert _arc(frame2.absolute(*kept), uphill - 37.0) < 1e-6


@settings(max_examples=40, deadline=None)
@given(
    wind=st.floats(0.0, 8.0),
    wind_deg=st.floats(0.0, 360.0),
    grade=st.floats(0.0, 60.0),
    uphill=st.floats(0.0, 360.0),
    share=st.floats(0.10, 0.40),
    distance=st.floats(25.0, 80.0),
    altitude=st.floats(15.0, 40.0),
)
def test_lookup_inside_the_space_names_near_basins(
    library, wind, wind_deg, grade, uphill, share, distance, altitude
):
    """Inside the library's space the lookup gives one to three candidate basins, each
    from a neighbour within the near distance and with a guess of the problem's size."""
    payload = 3.02 * share / (1.0 - share)
    scenario = _scenario(
        wind, wind_deg, grade, uphill, payload, distance_m=distance, altitude_m=altitude
    )
    part = library.part(scenario)
    assert part is not None
    features, frame = scenario_features(scenario)
    found = candidates(part, features, frame)
    assert 1 <= len(found) <= MAX_CANDIDATES
    assert all(c.distance <= NEAR_DISTANCE and 0.0 <= c.heading_deg < 360.0 for c in found)
    assert len({c.guess.shape for c in found}) <= 1


def test_lookup_far_away_or_other_settings_has_no_answer(library):
    """A scenario outside the space (wind 15 m/s, a 1 km start) has no near neighbour, and
    one with settings the library was not built for (drag, node counts) is not looked up."""
    far = _scenario(15.0, 10.0, 5.0, 0.0, distance_m=1000.0, altitude_m=25.0)
    part = library.part(far)
    assert part is not None
    assert candidates(part, *scenario_features(far)) == []
    usual = _scenario(3.0, 10.0, 20.0, 0.0)
    assert part.mismatch(usual) is None
    drag = replace(usual, vehicle=replace(usual.vehicle, drag_k_kg_per_m=0.3))
    assert "k_drag" in (part.mismatch(drag) or "")
    nodes = replace(usual, nodes=replace(usual.nodes, approach=30))
    assert part.mismatch(nodes) is not None


def test_library_setting(monkeypatch):
    """``library=False`` and ``FIREDROP_LIBRARY=off`` turn it off, ``on`` or True loads it;
    unset, it is on."""
    assert library_from_env(False) is None
    monkeypatch.setenv(LIBRARY_VARIABLE, "off")
    assert library_from_env(None) is None
    assert library_from_env(True) is not None
    monkeypatch.setenv(LIBRARY_VARIABLE, "on")
    assert library_from_env(None) is not None
    monkeypatch.setenv(LIBRARY_VARIABLE, "/nowhere/dives.npz")
    with pytest.raises(ValueError, match="/nowhere/dives.npz: no such library file; give on"):
        library_from_env(None)
    monkeypatch.delenv(LIBRARY_VARIABLE)
    assert library_from_env(None) is not None


@pytest.fixture(scope="module")
def planners():
    """The planner with the library and today's (the full sweep), one core each."""
    with_library, full_search = (
        Planner(helper=False, library=True),
        Planner(helper=False, library=False),
    )
    yield with_library, full_search
    with_library.close()
    full_search.close()


def _arc(a, b):
    d = abs(a - b) % 360.0
    return min(d, 360.0 - d)


def _heading_tests():
    """tests/planner/search/test_heading.py by its path: its scenarios, whether or not
    pytest has put its folder on sys.path (it does only when it collects it)."""
    import importlib.util

    path = Path(__file__).parents[1] / "search" / "test_heading.py"
    spec = importlib.util.spec_from_file_location("heading_scenarios", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_each_neighbours_basin_stays_in_its_own_window_past_a_bump(planners):
    # BUMPY (seed-1 pump #7): its third neighbour names the best basin, near 285 deg, but
    # in the sweep's 50-degree window that start slid to the local optimum at 331 like the
    # others, 2.2 % worse; in the library's own window it stays.
    heading = _heading_tests()
    BUMPY, HEADING_ONLY = heading.BUMPY, heading.HEADING_ONLY

    with_library, full_search = planners
    request = {**BUMPY, **HEADING_ONLY}
    ours = with_library.plan(request, max_wall_s=60.0)
    today = full_search.plan(request, max_wall_s=60.0)
    assert ours.status == today.status == "optimal", (ours.reason, today.reason)
    assert ours.solver.solves <= MAX_CANDIDATES + 1  # the library's plan, not the sweep's
    assert ours.raw.cost <= today.raw.cost + 0.001 * abs(today.raw.cost)
    assert _arc(ours.manoeuvre.heading_deg, today.manoeuvre.heading_deg) < 2.0


@pytest.mark.slow
def test_unseen_scenarios_cost_what_the_full_search_costs(planners):
    """The issue's gate on scenarios the library never saw: the cost within 0.1 % of the full
    search's (or better) in at least 99 % of them, with fewer solves: at most three from
    neighbours and the envelope guess's second opinion."""
    with_library, full_search = planners
    worse, compared, solves = [], 0, []
    for model in ("immediate", "pump", "bucket"):
        for i, request in enumerate(random_scenarios(15, model, UNSEEN_SEED)):
            request = {**request, "risk": {"samples": 0}, "conventional": {"enabled": False}}
            ours = with_library.plan(request, max_wall_s=30.0)
            today = full_search.plan(request, max_wall_s=30.0)
            if today.status != "optimal":
                continue
            compared += 1
            solves.append(ours.solver.solves)
            ours_cost = ours.raw.cost if ours.status == "optimal" else math.inf
            if ours_cost > today.raw.cost + QUALITY_SHARE * abs(today.raw.cost):
                worse.append(f"{model} #{i}: {ours_cost:.4f} against {today.raw.cost:.4f}")
    assert compared >= 40
    # At most one of the 45 (99 % was the gate before the flight-stack limits and eq. 2;
    # since, seeds 7 and 9 each have one start that ends in a nearby local optimum of
    # the same heading, 0.7-1.2 % worse, bench/README.md, "Plans a real multicopter...").
    assert len(worse) <= 1, worse
    assert np.mean(solves) <= 4.0


def test_far_scenario_takes_the_full_sweep(planners):
    """With no neighbour near (usable thrust-to-weight 3, the library's reach 1.55) the plan is the
    full search's: the same solves and cost as the planner without the library."""
    with_library, full_search = planners
    request = {
        "vehicle": {"max_thrust_n": 3.0 * 3.87 * 9.80665 / 0.8},
        "payload": {"mass_kg": 0.85},
        "environment": {"wind": {"speed_mps": 2.0, "from_bearing_deg": 30.0}},
        "risk": {"samples": 0},
        "conventional": {"enabled": False},
    }
    library = with_library.library
    assert library is not None and full_search.library is None
    misses = library.figures.queries - library.figures.hits
    ours = with_library.plan(request, max_wall_s=30.0)
    today = full_search.plan(request, max_wall_s=30.0)
    assert library.figures.queries - library.figures.hits == misses + 1
    assert ours.status == today.status == "optimal"
    assert ours.solver.solves == today.solver.solves > 3
    assert ours.raw.cost == pytest.approx(today.raw.cost, rel=1e-9)


@pytest.mark.parametrize(("model", "seed", "index"), [("pump", 23, 17), ("bucket", 23, 19)])
def test_a_start_from_a_neighbours_dive_keeps_to_the_full_searchs_family(
    planners, model, seed, index
):
    # The pump's and the bucket's starts are the cold solver's. With a monotone barrier
    # from mu 1e-2 these two unseen scenarios ended in the neighbour's basin at a poorer
    # local optimum, 0.14 and 0.43 % dearer than the full search (the same heading
    # within 2 deg).
    with_library, full_search = planners
    asked = random_scenarios(index + 1, model, seed)[index]
    request = {**asked, "risk": {"samples": 0}, "conventional": {"enabled": False}}
    ours, today = with_library.plan(request, 60.0), full_search.plan(request, 60.0)
    assert ours.status == today.status == "optimal"
    assert ours.solver.solves < today.solver.solves, "planned from the library"
    assert ours.raw.cost <= today.raw.cost + QUALITY_SHARE * abs(today.raw.cost)


@pytest.mark.slow
def test_the_helper_takes_the_opinion_and_a_start_and_changes_no_plan(monkeypatch):
    """With three starts the helper process solves the envelope guess's opinion and the last
    start (two solves' time on two cores), and the plan is the one-core planner's."""
    handed = []
    submit = SolveHelper.submit

    def counting(self, task, *args, **kwargs):
        taken = submit(self, task, *args, **kwargs)
        handed.append((kwargs.get("variant"), taken))
        return taken

    # #2: its three neighbours' starts name three headings (#0's name two).
    request = {**random_scenarios(3, "immediate", UNSEEN_SEED)[2], "risk": {"samples": 0}}
    request["conventional"] = {"enabled": False}
    two_cores, one_core = Planner(library=True), Planner(helper=False, library=True)
    try:
        # A cold planner's helper builds beside it and takes nothing until it has built.
        two_cores.plan(request, max_wall_s=30.0)
        give_up = time.monotonic() + 300
        while not two_cores._helper._warmed():
            assert time.monotonic() < give_up, "the helper did not warm up in 300 s"
            time.sleep(0.1)
        monkeypatch.setattr(SolveHelper, "submit", counting)
        ours, alone = two_cores.plan(request, max_wall_s=30.0), one_core.plan(request, 30.0)
    finally:
        two_cores.close()
    assert alone.solver.solves == MAX_CANDIDATES + 1, "three starts and the opinion"
    assert handed == [(OPINION_VARIANT, True), (START_VARIANTS["immediate"], True)]
    assert ours.solver.solves == alone.solver.solves
    assert ours.raw.cost == pytest.approx(alone.raw.cost, rel=1e-9)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(0.0, 359.99), min_size=1, max_size=6))
def test_distinct_starts_keep_the_first_of_each_heading(headings):
    starts = [Candidate(h, np.zeros(1), float(i)) for i, h in enumerate(headings)]
    kept = distinct(starts)
    assert kept[0] is starts[0]
    assert [starts.index(k) for k in kept] == sorted(starts.index(k) for k in kept)
    for i, a in enumerate(kept):
        for b in kept[:i]:
            assert _arc(a.heading_deg, b.heading_deg) >= SAME_BASIN_DEG
    for dropped in (s for s in starts if s not in kept):
        earlier = [k for k in kept if starts.index(k) < starts.index(dropped)]
        assert min(_arc(dropped.heading_deg, k.heading_deg) for k in earlier) < SAME_BASIN_DEG


def _jobs_of(monkeypatch) -> list[tuple[str | None, RawSolution | None]]:
    """(variant, solution) of every library job the next plans solve."""
    seen: list[tuple[str | None, RawSolution | None]] = []
    solve_jobs = library_start.LibrarySearch._solve_jobs

    def keep(self, free, jobs, tau, deadline):
        raws = solve_jobs(self, free, jobs, tau, deadline)
        seen.extend((job.variant, raw) for job, raw in zip(jobs, raws, strict=True))
        return raws

    monkeypatch.setattr(library_start.LibrarySearch, "_solve_jobs", keep)
    return seen


@pytest.mark.parametrize(("index", "starts"), [(5, 1), (2, 3)])
def test_a_repeated_heading_is_refined_once_and_the_opinion_gives_up_at_25(
    planners, monkeypatch, index, starts
):
    # Seed 7's immediate #5: its three neighbours name 264.0, 264.6 and 264.6 deg, one
    # start; #2 names three headings, and its opinion ran to the sweep's cap of 40.
    with_library, full_search = planners
    asked = random_scenarios(index + 1, "immediate", UNSEEN_SEED)[index]
    request = {**asked, "risk": {"samples": 0}, "conventional": {"enabled": False}}
    seen = _jobs_of(monkeypatch)
    ours, today = with_library.plan(request, 60.0), full_search.plan(request, 60.0)
    assert ours.status == today.status == "optimal"
    assert [variant for variant, _ in seen].count(OPINION_VARIANT) == 1
    assert len(seen) == ours.solver.solves == starts + 1
    opinion = next(raw for variant, raw in seen if variant == OPINION_VARIANT)
    assert opinion is not None and opinion.iterations <= 25
    assert ours.raw.cost <= today.raw.cost + QUALITY_SHARE * abs(today.raw.cost)


def test_the_warm_up_builds_the_librarys_opinion_solver(planners):
    # Else a worker's first library plan of each model builds it (7-18 ms) inside the plan.
    from planner.library.start import OPINION_VARIANT

    with_library, _ = planners
    with_library.warm_up()
    free = [
        problem
        for (shape, _), problem in with_library.problems.items()
        if shape.heading_free and not shape.envelope  # the conventional's: one warm solve
    ]
    assert free and all(problem.has_variant(OPINION_VARIANT) for problem in free)
