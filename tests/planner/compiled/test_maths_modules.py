"""The compiled libraries' cache keys hash every module their maths is made of.

A module whose code builds the NLP (or the re-flight step) but is missing from
``codegen.MATHS_MODULES`` (``FLIGHT_MODULES``) can change what a library should compute
without changing its key: the cache then loads the old maths. These tests build the
problems with every optional part (the failsafe branch, the envelope, the keep-out, a
DEM profile, wind profiles, obstacles, a free heading) and the re-flight
steps under a profiler, and name each planner module whose code ran but is not hashed.
"""

import sys
from pathlib import Path

import casadi as ca
import pytest

import planner
from planner.compiled import codegen
from planner.compiled.flight_step import flight_step
from planner.ocp import blocks
from planner.ocp.layout import ProblemShape
from planner.ocp.problem import DropProblem

PLANNER_DIR = Path(planner.__file__).parent

SHAPES = (
    ProblemShape(
        "bucket",
        2,
        2,
        2,
        False,
        failsafe=True,
        keep_out=True,
        terrain_samples=8,
        wind_profile="power_law",
        obstacle_polygons=1,
        obstacle_segments=1,
    ),
    ProblemShape("immediate", 2, 0, 2, True, envelope=True, wind_profile="layers2"),
)


def _modules_run(build) -> set[str]:
    """The planner/ modules (relative paths) whose functions ``build()`` calls."""
    seen: set[str] = set()
    root = f"{PLANNER_DIR}/"

    def profile(frame, event, arg):
        name = frame.f_code.co_filename
        if name.startswith(root):
            seen.add(name[len(root) :])

    previous = sys.getprofile()
    sys.setprofile(profile)
    try:
        build()
    finally:
        sys.setprofile(previous)
    return seen


def _build_problems() -> None:
    for shape in SHAPES:
        problem = DropProblem(shape)
        vm = ca.nlpsol("probe", "ipopt", problem.nlp, {"print_time": False})
        blocks.blocked_functions(problem, vm)


def _build_flights() -> None:
    for model in ("immediate", "pump", "bucket"):
        for profile in ("", "power_law"):
            flight_step(model, "rk", profile)


@pytest.mark.parametrize("modules", [codegen.MATHS_MODULES, codegen.FLIGHT_MODULES])
def test_every_hashed_module_exists(modules):
    missing = [name for name in modules if not (PLANNER_DIR / name).is_file()]
    assert not missing, f"hashed modules that do not exist under planner/: {missing}"


def test_the_problems_key_hashes_every_module_that_builds_them():
    ran = _modules_run(_build_problems)
    assert "ocp/problem.py" in ran  # the profiler saw the build
    unhashed = sorted(ran - set(codegen.MATHS_MODULES))
    assert not unhashed, (
        f"{unhashed} build the NLP but are not in codegen.MATHS_MODULES: a change to them "
        "would load stale compiled problems; add them"
    )


def test_the_re_flights_key_hashes_every_module_that_builds_it():
    ran = _modules_run(_build_flights)
    assert "compiled/flight_step.py" in ran
    unhashed = sorted(ran - set(codegen.FLIGHT_MODULES))
    assert not unhashed, (
        f"{unhashed} build the re-flight step but are not in codegen.FLIGHT_MODULES: a "
        "change to them would load stale compiled steps; add them"
    )


def test_the_re_flights_cache_code_is_not_in_its_key():
    # Editing how steps are cached and chained must not orphan every compiled step.
    assert "compiled/flights.py" not in codegen.FLIGHT_MODULES
