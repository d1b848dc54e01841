"""Plan a sortie on this machine: its independent drops in parallel in a process pool.

Each worker process holds one ``planner.Planner`` (without its helper process: the
pool's processes are the parallelism) and plans the drops it is handed; every plan is
finished (``flight.finish``: the flight-stack limits and the verdict) as the service
finishes one. A drop the planner refuses is reported with the refusal as its reason.
"""

from __future__ import annotations

import os
import time
import uuid
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

import schemas
from sortie.layout import Layout, lay_out
from sortie.timeline import DropOutcome, assemble

_planner: Any = None


def _start_worker() -> None:
    global _planner
    from planner import Planner

    _planner = Planner(helper=False)


def _plan_one(request_json: dict[str, Any], max_wall_s: float) -> tuple[dict | None, str | None]:
    from flight.finish import finish
    from planner import ScenarioError

    if _planner is None:
        _start_worker()
    try:
        result = _planner.plan(request_json, max_wall_s=max_wall_s)
    except ScenarioError as exc:
        return None, str(exc)
    return finish(result.to_dict()), None


def outcome_of(plan_id: str, plan: dict[str, Any] | None, error: str | None) -> DropOutcome:
    if plan is None:
        return DropOutcome(plan_id, None, "failed", error or "not planned")
    plan["id"] = plan_id
    return DropOutcome(plan_id, plan, plan["status"], plan.get("reason"))


def plan_sortie(
    request: schemas.SortieRequest,
    workers: int | None = None,
    max_wall_s: float = 10.0,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """The sortie (a dict valid for ``schemas.Sortie``) and its drops' plans by plan id.

    Raises ``SortieInputError`` for a request that cannot be laid out.
    """
    started = time.perf_counter()
    layout = lay_out(request)
    outcomes = plan_drops(layout, workers, max_wall_s, progress)
    total_ms = (time.perf_counter() - started) * 1e3
    sortie = assemble(layout, outcomes, {"total_ms": total_ms})
    sortie["id"] = uuid.uuid4().hex
    plans = {o.plan_id: o.plan for o in outcomes.values() if o.plan and o.plan_id}
    return sortie, plans


def plan_drops(
    layout: Layout,
    workers: int | None = None,
    max_wall_s: float = 10.0,
    progress: Callable[[int, int], None] | None = None,
) -> dict[int, DropOutcome]:
    """Every drop's outcome by index, the drops planned in ``workers`` processes."""
    count = len(layout.drops)
    workers = max(1, min(workers or os.cpu_count() or 1, count))
    ids = [uuid.uuid4().hex for _ in range(count)]
    requests = [d.request.model_dump(mode="json") for d in layout.drops]
    outcomes: dict[int, DropOutcome] = {}
    if progress:
        progress(0, count)
    if workers == 1:
        for j, body in enumerate(requests):
            outcomes[j] = outcome_of(ids[j], *_plan_one(body, max_wall_s))
            if progress:
                progress(len(outcomes), count)
        return outcomes
    with ProcessPoolExecutor(workers, initializer=_start_worker) as pool:
        futures = {pool.submit(_plan_one, body, max_wall_s): j for j, body in enumerate(requests)}
        for future in as_completed(futures):
            j = futures[future]
            outcomes[j] = outcome_of(ids[j], *future.result())
            if progress:
                progress(len(outcomes), count)
    return outcomes
