"""``compile-solvers --site`` and ``--wind-profile``: the problems a plan over a DEM (or in a
wind profile) solves, compiled before it asks.

Without them such a plan solves on CasADi's VM (2-3x slower) for as long as the service
runs. The check is against what planning over a real GeoTIFF builds, not against the
shape list itself: every DEM problem the planner then uses must find its library.
"""

from __future__ import annotations

from dem_files import LAT0, LON0, ridge, site_tiff

from planner import Planner
from planner.compiled import codegen
from planner.compiled.compile_all import missing_problems
from planner.compiled.flights import Flights, flight_key
from planner.compiled.problems import ProblemCache
from planner.model.release import RELEASE_MODELS
from planner.model.scenario import Nodes
from planner.terrain.dem import read_dem

NODES = Nodes(8, 2, 8)
MODELS = ("immediate",)


def test_the_site_problems_are_those_a_plan_over_a_dem_solves(tmp_path, monkeypatch):
    monkeypatch.setenv("FIREDROP_SOLVER_CACHE", str(tmp_path))
    # The re-flight steps from the machine's cache, if compiled there: not what is tested.
    for flight in codegen.library_path("flight_immediate").parent.glob("flight_*.so"):
        (tmp_path / flight.name).symlink_to(flight)
    plain = {shape.key for shape, _ in missing_problems(NODES, False, MODELS)}
    site = missing_problems(NODES, False, MODELS, site=True)
    added = [(shape, sweep) for shape, sweep in site if shape.key not in plain]
    assert added, "--site adds no problem"
    assert all(shape.terrain_samples > 0 and not shape.heading_free for shape, _ in added)
    cache = ProblemCache({}, max_shapes=2)
    for shape, sweep in added:
        cache.get(shape, sweep).compile()
    # Compiled: the site's problems are no longer missing (the plain ones may be).
    still = {shape.key for shape, _ in missing_problems(NODES, False, MODELS, site=True)}
    assert still <= plain

    dem = read_dem(site_tiff(ridge, half_m=250.0, step_m=5.0), vertical_datum="egm96")
    request = {
        "payload": {"mass_kg": 0.85},
        "target": {"lat_deg": LAT0, "lon_deg": LON0},
        "environment": {"terrain": {"dem_id": "ridge"}},
        "nodes": {"approach": NODES.approach, "release": NODES.release, "recovery": NODES.recovery},
        "risk": {"samples": 0},
        "conventional": {"enabled": False},
    }
    planner = Planner(helper=False, library=False)
    result = planner.plan(request, max_wall_s=30.0, dems={"ridge": dem})
    assert result.status == "optimal", result.reason
    built = planner.problems.items()
    over_dem = [problem for (shape, _), problem in built if shape.terrain_samples]
    assert over_dem, "the plan over the DEM built no DEM problem"
    assert all(problem.library is not None for problem in over_dem), [
        problem.key for problem in over_dem if problem.library is None
    ]
    assert {problem.key for problem in over_dem} <= {shape.key for shape, _ in added}


def test_the_wind_profile_problems_are_those_a_plan_in_that_profile_solves(tmp_path, monkeypatch):
    # Nothing compiled here (an empty cache): what a power-law plan builds is compared with
    # what --wind-profile power_law would compile, problems and re-flight steps.
    monkeypatch.setenv("FIREDROP_SOLVER_CACHE", str(tmp_path))
    plain = {shape.key for shape, _ in missing_problems(NODES, False, MODELS)}
    listed = missing_problems(NODES, False, MODELS, profiles=("power_law",))
    added = {shape.key for shape, _ in listed} - plain
    assert added and all(key.endswith("_windpower_law") for key in added)
    request = {
        "payload": {"mass_kg": 0.85},
        "environment": {
            "wind": {
                "speed_mps": 3.0,
                "from_bearing_deg": 200.0,
                "profile": {"model": "power_law", "exponent": 0.2},
            }
        },
        "nodes": {"approach": NODES.approach, "release": NODES.release, "recovery": NODES.recovery},
        "risk": {"samples": 0},
        "conventional": {"enabled": False},
    }
    planner = Planner(helper=False, library=False)
    result = planner.plan(request, max_wall_s=30.0)
    assert result.status == "optimal", result.reason
    built = {shape.key for (shape, _), _ in planner.problems.items()}
    assert built and built <= added, built - added
    flights = Flights()
    assert not flights.compiled_in("power_law")
    assert {flight_key(m, "power_law") for m in RELEASE_MODELS} == {
        f"flight_{m}_windpower_law" for m in RELEASE_MODELS
    }
    assert planner._flights._on_vm == {("immediate", "power_law")}
