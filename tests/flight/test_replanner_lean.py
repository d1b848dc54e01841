"""The executor's in-process re-plans (flight/executor/replanning.py): what the loop adopts
is the full re-plan's setpoints, and a re-plan chains from the last one."""

import numpy as np

from flight.executor.replanning import Replanner
from flight.mavlink.reference import PlanReference


def _state(plan: dict, seconds: float) -> dict:
    sample = min(plan["trajectory"], key=lambda s: abs(s["t_s"] - seconds))
    return {k: sample[k] for k in ("position_m", "velocity_mps", "pitch_rad")}


def test_the_adopted_plan_flies_the_full_replans_setpoints(planner, stuck_plan):
    replanner = Replanner(planner, rate_hz=20.0)
    # As warm() leaves it (without warm_up's other problems): a re-plan from the plan's start.
    warmed = planner.replan(stuck_plan, {"state": _state(stuck_plan, 0.0)}, max_wall_s=5.0)
    replanner.previous = warmed
    state = _state(stuck_plan, 0.4)
    adopted, record = replanner.solve(1.0, state)
    assert adopted is not None and record.status == "optimal" and record.reason is None
    full = planner.replan(warmed, {"state": state}, max_wall_s=replanner.max_wall_s).to_dict()
    assert record.release_time_s == full["release"]["time_s"]
    for key in ("trajectory", "failsafe_trajectory"):
        ours, theirs = PlanReference(adopted, key, 0.1), PlanReference(full, key, 0.1)
        for t in np.linspace(0.0, ours.end_time, 23):
            for a, b in zip(ours.state(t), theirs.state(t), strict=True):
                assert np.array_equal(a, b)
            assert ours.mass_kg(t) == theirs.mass_kg(t) and ours.pitch_rad(t) == theirs.pitch_rad(t)
    assert adopted["heading_deg"] == full["heading_deg"]
    assert adopted["release"] == full["release"]
    # The next re-plan starts from this one, as the loop's does.
    again, record = replanner.solve(1.2, _state(adopted, 0.2))
    assert again is not None and record.status == "optimal"
    assert again["replanned_from"] == adopted["replanned_from"]
