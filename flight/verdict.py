"""Go or no-go: one word for an operator, from the plan's own figures and its request's
thresholds.

:func:`verdict` reads the plan as JSON only (``schemas.Plan``): its status, the risk's
closed loop (ground contact, CEP90), the verification's stuck-payload flight, the
flight-stack limits and ``request.verdict``'s thresholds (``schemas.VerdictSettings``).
Every check gives one line naming the figure, its value and the threshold; the plan is
a go when every check passes. A figure the plan does not carry fails its check: a
verdict is never made on what was not measured.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import schemas

Check = tuple[bool, str]
"""(passed, the line an operator reads)."""


def verdict(plan: Mapping[str, Any]) -> dict[str, Any]:
    """``{"go", "reasons"}`` of ``plan`` under ``plan["request"]["verdict"]`` (the defaults
    of ``schemas.VerdictSettings`` for a request without one)."""
    request = plan.get("request") or {}
    settings = schemas.VerdictSettings.model_validate(request.get("verdict") or {})
    if plan.get("status") != "optimal":
        words = f"no plan: {plan.get('status')} ({plan.get('reason')})"
        return {"go": False, "reasons": [words]}
    checks: list[Callable[[Mapping[str, Any], schemas.VerdictSettings], Check | None]] = [
        _ground_contact,
        _stuck_payload,
        _flight_stack,
        _cep90,
    ]
    results = [r for r in (check(plan, settings) for check in checks) if r is not None]
    failed = [words for passed, words in results if not passed]
    passed = [words for ok, words in results if ok]
    return {"go": not failed, "reasons": failed + passed}


def of_plan(plan: Mapping[str, Any]) -> dict[str, Any]:
    """The plan's own verdict, or (a plan finished before verdicts) worked out now."""
    return dict(plan.get("verdict") or verdict(plan))


def comment_line(plan: Mapping[str, Any]) -> str:
    """The verdict as a file's leading ``#`` comment: ``# firedrop verdict: GO | ...``."""
    result = of_plan(plan)
    word = "GO" if result["go"] else "NO-GO"
    return f"# firedrop verdict: {word} | " + " | ".join(result["reasons"]) + "\n"


def _percent(share: float) -> str:
    return f"{100.0 * share:.2g} %"


def _ground_contact(plan: Mapping[str, Any], settings: schemas.VerdictSettings) -> Check:
    limit = settings.max_ground_contact_probability
    risk = plan.get("risk")
    if not risk:
        return False, (
            f"ground contact: not assessed ({_why_no_risk(plan)}); the verdict needs the "
            f"closed loop's probability at most {_percent(limit)}"
        )
    loop = risk["closed_loop"]
    probability = loop["ground_contact_probability"]
    upper = float(probability["ci95"][1])
    contacts = round(float(probability["estimate"]) * int(risk["samples"]))
    figure = (
        f"ground contact: up to {_percent(upper)} (95 % upper bound; {contacts} of "
        f"{risk['samples']} closed-loop flights)"
    )
    if upper <= limit:
        return True, f"{figure}, within the {_percent(limit)} allowed"
    return False, (
        f"{figure}, above the {_percent(limit)} allowed (verdict.max_ground_contact_probability):"
        " more samples, a risk bound (safety.max_ground_contact_probability) or a higher "
        "start would help"
    )


def _why_no_risk(plan: Mapping[str, Any]) -> str:
    for left_out in plan.get("omitted") or []:
        if left_out.get("part") == "risk":
            return str(left_out.get("reason"))
    return "risk.samples = 0"


def _stuck_payload(plan: Mapping[str, Any], settings: schemas.VerdictSettings) -> Check:
    request = plan.get("request") or {}
    failsafe = (request.get("safety") or {}).get("failsafe") == "stuck_payload"
    required = settings.require_stuck_payload_survival
    required = failsafe if required is None else required
    check = plan.get("verification")
    if not check:
        return (not required), "stuck payload: not verified (the plan has no verification)"
    failure = check["release_failure"]
    if check["survives_release_failure"]:
        return True, (
            f"stuck payload: the vehicle keeps {failure['min_clearance_m']:.1f} m above the "
            f"terrain{' (survival required)' if required else ''}"
        )
    hit = (
        f"stuck payload: the vehicle hits the terrain at {failure['impact_speed_mps']:.1f} m/s, "
        f"{failure['impact_time_s']:.1f} s into the flight"
    )
    if required:
        why = "safety.failsafe = stuck_payload" if failsafe else "verdict"
        return False, f"{hit}; survival is required ({why})"
    return True, (
        f"{hit} (survival not required: plan with safety.failsafe = stuck_payload to survive it)"
    )


def _flight_stack(plan: Mapping[str, Any], settings: schemas.VerdictSettings) -> Check | None:
    stack = settings.require_flight_stack
    if stack is None:
        return None
    name = {"px4": "PX4", "ardupilot": "ArduPilot"}[stack]
    limits = (plan.get("flight_stack_limits") or {}).get(stack)
    if not limits:
        return False, f"{name}: no flight-stack limits (the plan has no trajectory)"
    rows = [r for r in limits["parameters"] if r["caps_setpoints"] and not r["within_range"]]
    if rows:
        words = "; ".join(_beyond_range(r) for r in rows)
        return False, f"{name}: {words} (verdict.require_flight_stack)"
    changed = [r["name"] for r in limits["parameters"] if not r["default_suffices"]]
    if not changed:
        return True, f"{name}: flies on its defaults ({limits['release']})"
    export = f"{stack}_params" if stack == "px4" else "ardupilot_params"
    return True, (
        f"{name}: flies with {len(changed)} parameters set ({', '.join(changed)}; the "
        f"{export} export)"
    )


def _beyond_range(row: Mapping[str, Any]) -> str:
    if row.get("bound") == "floor":
        return (
            f"{row['name']} would have to be at most {row['needed']:g} {row['unit']}, below "
            f"its range ({row['range_min']:g})"
        )
    return (
        f"{row['name']} must be {row['needed']:g} {row['unit']}, beyond its range "
        f"({row['range_max']:g})"
    )


def _cep90(plan: Mapping[str, Any], settings: schemas.VerdictSettings) -> Check | None:
    limit = settings.max_cep90_m
    if limit is None:
        return None
    risk = plan.get("risk")
    if not risk:
        return False, f"CEP90: not assessed ({_why_no_risk(plan)}); at most {limit:g} m asked"
    cep90 = float(risk["closed_loop"]["cep90_m"])
    if cep90 <= limit:
        return True, f"CEP90: {cep90:.1f} m (closed loop), within the {limit:g} m allowed"
    return False, (
        f"CEP90: {cep90:.1f} m (closed loop), above the {limit:g} m allowed (verdict.max_cep90_m)"
    )
