"""``firedrop sortie FILE.json``: plan a sortie here (a process pool) or on the service.

Prints a progress bar on stderr while the drops are planned, then one line per drop
and the totals; ``--out-dir`` writes the sortie, every drop's plan and each vehicle's
QGC ``.plan`` there.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import httpx


def progress_bar(done: int, total: int, width: int = 30) -> None:
    filled = int(width * done / max(total, 1))
    bar = "#" * filled + "." * (width - filled)
    end = "\n" if done >= total else ""
    print(f"\rplanning drops [{bar}] {done}/{total}", end=end, file=sys.stderr, flush=True)


def _on_server(args: argparse.Namespace, body: dict[str, Any]) -> tuple[dict, dict]:
    headers = {"X-API-Key": args.api_key} if args.api_key else {}
    with httpx.Client(base_url=args.server, headers=headers, timeout=30) as http:
        answer = http.post("/v1/sorties", json=body, params={"deadline_s": args.deadline})
        if answer.status_code != 202:
            raise SystemExit(f"firedrop: the service refused the sortie: {answer.text}")
        location = answer.headers["Location"]
        while True:
            polled = http.get(location)
            if polled.status_code == 200:
                sortie = polled.json()
                break
            if polled.status_code != 202:
                raise SystemExit(f"firedrop: the sortie failed: {polled.text}")
            job = polled.json()
            progress_bar(job["drops_done"], job["drops_total"])
            time.sleep(0.5)
        progress_bar(len(sortie["drops"]), len(sortie["drops"]))
        plans = {}
        for drop in sortie["drops"]:
            if drop["plan_id"]:
                plans[drop["plan_id"]] = http.get(f"/v1/plans/{drop['plan_id']}").json()
    return sortie, plans


def _summary(sortie: dict[str, Any]) -> str:
    lines = []
    for d in sortie["drops"]:
        when = f"release at {d['release_s']:.0f} s" if d.get("release_s") is not None else ""
        why = f" ({d['reason']})" if d.get("reason") else ""
        lines.append(
            f"drop {d['index']:>3} {d['vehicle']:<12} trip {d['trip']:<3} "
            f"{d['along_m']:7.1f} m along  {d['status']:<13} {when}{why}"
        )
    lines.append(
        f"{sortie['status']}: {sortie['covered_m']:.0f} m of {sortie['line_length_m']:.0f} m "
        f"in {sortie['duration_s']:.0f} s = {sortie['rate_m_per_h']:.0f} m/h; exposure "
        f"{sortie['exposure_s']:.1f} s; limited by {sortie['limits']['words']}"
    )
    return "\n".join(lines)


def _write(out_dir: Path, sortie: dict[str, Any], plans: dict[str, dict]) -> None:
    from sortie.missions import MissionError, sortie_mission_file

    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "sortie.json").write_text(json.dumps(sortie, indent=1))
    for plan_id, plan in plans.items():
        (out_dir / f"plan-{plan_id}.json").write_text(json.dumps(plan))
    for vehicle in sortie["request"]["vehicles"]:
        try:
            name, text = sortie_mission_file(sortie, plans, vehicle["name"], "qgc")
        except MissionError as exc:
            print(f"firedrop: no mission for {vehicle['name']}: {exc}", file=sys.stderr)
            continue
        (out_dir / name).write_text(text)


def run(args: argparse.Namespace, validated: Any) -> int:
    import schemas

    request = validated(schemas.SortieRequest, args.file)
    if request is None:
        return 2
    if args.server:
        sortie, plans = _on_server(args, request.model_dump(mode="json"))
    else:
        from sortie import SortieInputError, plan_sortie

        try:
            sortie, plans = plan_sortie(
                request, workers=args.workers, max_wall_s=args.deadline, progress=progress_bar
            )
        except SortieInputError as exc:
            print(f"firedrop: {args.file}: {exc.loc}: {exc.message}", file=sys.stderr)
            return 2
    print(_summary(sortie))
    if args.out_dir:
        _write(args.out_dir, sortie, plans)
        print(f"wrote {args.out_dir}/sortie.json, {len(plans)} plans and the missions")
    return 0 if sortie["status"] == "complete" else 1
