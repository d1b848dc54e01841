"""A plan's safety in words: the fire zone, the exposure against the conventional drop,
the stuck-payload branch and the risk bound.

Rows of (label, value), as :mod:`viewer.text.summary` lays out the rest, so the
browser test can read them back against the plan the API returns. The
exposure ratio is the service's ``exposure_ratio``: the conventional drop's
time in the zone over this plan's (above 1, the aggressive dive spends less
time in the heat: the paper's claim, quantified for this scenario).
"""

from __future__ import annotations

import schemas
from viewer.text.risk import omission, percent


def _metres(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f} m"


def exposure_text(exposure: schemas.Exposure | None) -> str:
    """Time inside the zone's cylinder, lowest height over the zone, peak speed inside."""
    if exposure is None:
        return "-"
    if not exposure.entered:
        return "never enters the zone"
    peak = "-" if exposure.peak_speed_mps is None else f"{exposure.peak_speed_mps:.1f} m/s"
    return (
        f"{exposure.time_in_zone_s:.2f} s inside, lowest {_metres(exposure.lowest_height_m)} "
        f"over it, peak {peak}"
    )


def fire_zone_text(plan: schemas.Plan) -> str:
    """The zone the exposure was measured against, and where its radius came from."""
    exposure = plan.exposure
    if exposure is None:
        return "-"
    asked = plan.request.fire_zone
    source = "set" if asked.radius_m is not None else "default: footprint + 5 m"
    keep_out = "; keep-out: the release and recovery stay out" if asked.keep_out else ""
    return (
        f"radius {_metres(exposure.radius_m)} ({source}), plume {_metres(exposure.plume_height_m)}"
        f"{keep_out}"
    )


def conventional_text(plan: schemas.Plan) -> str:
    """The conventional drop's exposure, or why there is none."""
    c = plan.conventional
    left_out = omission(plan, "conventional")
    if c is None and left_out is not None:
        return f"left out: {left_out}"
    if c is None:
        if plan.replanned_from is not None:
            return "not planned (a re-plan does not plan it; press Plan)"
        return "not planned (request.conventional.enabled is false)"
    if c.status != "optimal":
        return f"none ({c.status}" + (f": {c.reason})" if c.reason else ")")
    return exposure_text(c.exposure)


def ratio_text(plan: schemas.Plan) -> str:
    """The exposure ratio in words: which drop spends less time in the heat, by how much."""
    ratio = plan.exposure_ratio
    if ratio is None:
        if plan.exposure is not None and not plan.exposure.entered:
            return "- (this plan never enters the zone)"
        return "- (no conventional drop to compare)"
    if ratio > 1.0:
        verdict = "the dive spends less time in the zone"
    elif ratio < 1.0:
        verdict = "the conventional drop spends less time in the zone"
    else:
        verdict = "the same time in the zone"
    return f"{ratio:.2f} (conventional / this plan): {verdict}"


def failsafe_text(plan: schemas.Plan) -> str:
    """Whether the plan carries the stuck-payload branch, and the re-flight's verdict."""
    if plan.request.safety.failsafe != "stuck_payload":
        return "off (the release failure is only checked)"
    if plan.failsafe_trajectory is None:
        return "asked, but the plan carries no branch"
    v = plan.verification
    if v is None:
        return "branch planned, not verified"
    if v.survives_release_failure:
        clearance = v.release_failure.min_clearance_m
        return f"branch planned; survives the re-flight ({_metres(clearance)} clear)"
    return "branch planned; ⚠ crashes in the re-flight"


def risk_bound_text(plan: schemas.Plan) -> str:
    """The risk bound's outcome: met or not, the upper bound reached, the back-off used."""
    bound = plan.request.safety.max_ground_contact_probability
    report = plan.safety
    if bound is None:
        return "off"
    if report is None:
        return f"P(contact) <= {bound:g} asked; no report"
    confidence = f"{100.0 * report.confidence:.0f} % upper bound"
    reached = "-" if report.reached is None else percent(report.reached)
    last = report.rounds[-1] if report.rounds else None
    backoff = (
        ""
        if last is None
        else f"; clearance +{last.clearance_backoff_m:.1f} m, thrust reserve "
        f"{100.0 * last.thrust_reserve:.0f} %"
    )
    verdict = "met" if report.met else "⚠ not met"
    return (
        f"{verdict}: {reached} ({confidence}) against {bound:g} after {len(report.rounds)} "
        f"rounds{backoff}"
    )


def safety_rows(plan: schemas.Plan) -> list[tuple[str, str]]:
    """The summary's safety rows, in reading order."""
    return [
        ("Fire zone", fire_zone_text(plan)),
        ("Exposure", exposure_text(plan.exposure)),
        ("Conventional drop", conventional_text(plan)),
        ("Exposure ratio", ratio_text(plan)),
        ("Stuck-payload failsafe", failsafe_text(plan)),
        ("Risk bound", risk_bound_text(plan)),
    ]
