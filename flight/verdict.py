"""Go or no-go: one word for an operator, from the plan's own figures and its request's
thresholds.

:func:`verdict` reads the plan as JSON only (``schemas.Plan``): its status, the risk's
closed loop (ground contact, CEP90), the verification's stuck-payload flight, the
flight-stack limits and ``request.verdict``'s thresholds (``schemas.VerdictSettings``).
Every check gives one reason (``schemas.VerdictReason``): whether it passed, the figure
judged, its value and threshold, and a line naming them in words; the plan is a go when
every check passes. A figure the plan does not carry fails its check: a
verdict is never made on what was not measured.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import schemas

Check = dict[str, Any]
"""One reason: ``{"passed", "figure", "value", "threshold", "words"}`` (schemas.VerdictReason)."""


def _reason(passed: bool, figure: str, value: Any, threshold: Any, words: str) -> Check:
    return {
        "passed": passed,
        "figure": figure,
        "value": value,
        "threshold": threshold,
        "words": words,
    }


def verdict(plan: Mapping[str, Any]) -> dict[str, Any]:
    """``{"go", "reasons"}`` of ``plan`` under ``plan["request"]["verdict"]`` (the defaults
    of ``schemas.VerdictSettings`` for a request without one)."""
    request = plan.get("request") or {}
    settings = schemas.VerdictSettings.model_validate(request.get("verdict") or {})
    if plan.get("status") != "optimal":
        words = f"no plan: {plan.get('status')} ({plan.get('reason')})"
        return {
            "go": False,
            "reasons": [_reason(False, "status", plan.get("status"), "optimal", words)],
        }
    checks: list[Callable[[Mapping[str, Any], schemas.VerdictSettings], Check | None]] = [
        _ground_contact,
        _stuck_payload,
        _flight_stack,
        _cep90,
    ]
    results = [r for r in (check(plan, settings) for check in checks) if r is not None]
    failed = [r for r in results if not r["passed"]]
    passed = [r for r in results if r["passed"]]
    return {"go": not failed, "reasons": failed + passed}


def of_plan(plan: Mapping[str, Any]) -> dict[str, Any]:
    """The plan's own verdict, or (a plan finished before verdicts) worked out now."""
    return dict(plan.get("verdict") or verdict(plan))


def comment_line(plan: Mapping[str, Any]) -> str:
    """The verdict as a file's leading ``#`` comment: ``# firedrop verdict: GO | ...``."""
    result = of_plan(plan)
    word = "GO" if result["go"] else "NO-GO"
    return (
        f"# firedrop verdict: {word} | " + " | ".join(r["words"] for r in result["reasons"]) + "\n"
    )


def _percent(share: float) -> str:
    return f"{100.0 * share:.2g} %"


def _ground_contact(plan: Mapping[str, Any], settings: schemas.VerdictSettings) -> Check:
    limit = settings.max_ground_contact_probability
    figure = "risk.closed_loop.ground_contact_probability.ci95[1]"
    risk = plan.get("risk")
    if not risk:
        return _reason(
            False,
            figure,
            None,
            limit,
            f"ground contact: not assessed ({_why_no_risk(plan)}); the verdict needs the "
            f"closed loop's probability at most {_percent(limit)}",
        )
    loop = risk["closed_loop"]
    probability = loop["ground_contact_probability"]
    upper = float(probability["ci95"][1])
    contacts = round(float(probability["estimate"]) * int(risk["samples"]))
    words = (
        f"ground contact: up to {_percent(upper)} (95 % upper bound; {contacts} of "
        f"{risk['samples']} closed-loop flights)"
    )
    if upper <= limit:
        return _reason(True, figure, upper, limit, f"{words}, within the {_percent(limit)} allowed")
    return _reason(
        False,
        figure,
        upper,
        limit,
        f"{words}, above the {_percent(limit)} allowed (verdict.max_ground_contact_probability):"
        " more samples, a risk bound (safety.max_ground_contact_probability) or a higher "
        "start would help",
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
    figure, wanted = "verification.survives_release_failure", (True if required else None)
    check = plan.get("verification")
    if not check:
        words = "stuck payload: not verified (the plan has no verification)"
        return _reason(not required, figure, None, wanted, words)
    failure = check["release_failure"]
    if check["survives_release_failure"]:
        words = (
            f"stuck payload: the vehicle keeps {failure['min_clearance_m']:.1f} m above the "
            f"terrain{' (survival required)' if required else ''}"
        )
        return _reason(True, figure, True, wanted, words)
    hit = (
        f"stuck payload: the vehicle hits the terrain at {failure['impact_speed_mps']:.1f} m/s, "
        f"{failure['impact_time_s']:.1f} s into the flight"
    )
    if required:
        why = "safety.failsafe = stuck_payload" if failsafe else "verdict"
        return _reason(False, figure, False, wanted, f"{hit}; survival is required ({why})")
    words = (
        f"{hit} (survival not required: plan with safety.failsafe = stuck_payload to survive it)"
    )
    return _reason(True, figure, False, wanted, words)


def _flight_stack(plan: Mapping[str, Any], settings: schemas.VerdictSettings) -> Check | None:
    stack = settings.require_flight_stack
    if stack is None:
        return None
    name = {"px4": "PX4", "ardupilot": "ArduPilot"}[stack]
    figure = f"flight_stack_limits.{stack}.settable"
    limits = (plan.get("flight_stack_limits") or {}).get(stack)
    if not limits:
        words = f"{name}: no flight-stack limits (the plan has no trajectory)"
        return _reason(False, figure, None, True, words)
    rows = [r for r in limits["parameters"] if r["caps_setpoints"] and not r["within_range"]]
    if rows:
        words = "; ".join(_beyond_range(r) for r in rows)
        return _reason(
            False, figure, False, True, f"{name}: {words} (verdict.require_flight_stack)"
        )
    changed = [r["name"] for r in limits["parameters"] if not r["default_suffices"]]
    if not changed:
        return _reason(
            True, figure, True, True, f"{name}: flies on its defaults ({limits['release']})"
        )
    export = f"{stack}_params" if stack == "px4" else "ardupilot_params"
    words = (
        f"{name}: flies with {len(changed)} parameters set ({', '.join(changed)}; the "
        f"{export} export)"
    )
    return _reason(True, figure, True, True, words)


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
    figure = "risk.closed_loop.cep90_m"
    risk = plan.get("risk")
    if not risk:
        words = f"CEP90: not assessed ({_why_no_risk(plan)}); at most {limit:g} m asked"
        return _reason(False, figure, None, limit, words)
    cep90 = float(risk["closed_loop"]["cep90_m"])
    if cep90 <= limit:
        words = f"CEP90: {cep90:.1f} m (closed loop), within the {limit:g} m allowed"
        return _reason(True, figure, cep90, limit, words)
    words = (
        f"CEP90: {cep90:.1f} m (closed loop), above the {limit:g} m allowed (verdict.max_cep90_m)"
    )
    return _reason(False, figure, cep90, limit, words)
