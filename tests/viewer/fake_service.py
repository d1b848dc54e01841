"""A fake planning service for the viewer's tests, and a free port.

``FakeService`` has the interface the viewer uses of
firedrop.client.FiredropClient (``viewer.panels.planning.PlanningService``): it records
its calls and answers with made-up plans or a given problem. ``EnvelopeHttpService``
is the one route a viewer asks at start-up, over real HTTP, for a viewer run as a
process (``python -m viewer``).
"""

from __future__ import annotations

import socket
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

from made_up_plans import make_plan

import schemas
from firedrop.client import PlanningError


class FakeService:
    """Records plan and replan calls; answers with made-up plans or a given problem."""

    base_url = "http://fake-service:8000"

    def __init__(self) -> None:
        self.calls: list[tuple[str, object]] = []
        self.export_refusal: PlanningError | None = None
        self.refuse_with: PlanningError | None = None
        self.replan_refusal: PlanningError | None = None
        self.terrain_refusal: PlanningError | None = None
        self.terrains: dict[str, tuple[schemas.TerrainInfo, bytes]] = {}
        """The DEMs uploaded, by id: their metadata and file, as the service keeps them."""
        self.infeasible = False
        self.reason = "no path clears the terrain"
        self.flights: dict[str, list[schemas.Flight]] = {}
        """Each plan's flights, newest first, for ``list_flights`` and ``get_flight``."""
        self.solvers: list[schemas.SolverProgress] = []
        """What ``readyz`` reports of the compile, one after another (the last stays)."""

    def _answer(self, request, replanned_from=None):
        if self.refuse_with is not None:
            raise self.refuse_with
        n = len([call for call in self.calls if call[0] in ("plan", "replan")]) - 1
        plan = make_plan(plan_id=f"fake{n}", heading_deg=10.0 * n)
        plan = plan.model_copy(update={"request": request, "replanned_from": replanned_from})
        if self.infeasible:
            plan = plan.model_copy(
                update={
                    "status": "infeasible",
                    "reason": self.reason,
                    "trajectory": [],
                    "heading_deg": None,
                }
            )
        return plan

    def plan(self, request, deadline_s=5.0):
        self.calls.append(("plan", request))
        return self._answer(request)

    def list_flights(self, plan_id, limit=20, cursor=None):
        """Flights of ``plan_id`` from :attr:`flights` (newest first), as the service lists them."""
        items = [
            schemas.FlightSummary(
                id=f.id,
                plan_id=f.plan_id,
                created_at=f.created_at,
                outcome=f.report.outcome,
                stack=f.report.stack,
                predicted_miss_m=f.report.release.predicted_miss_m,
                flown_samples=len(f.report.flown),
            )
            for f in self.flights.get(plan_id, [])
        ]
        return schemas.FlightPage(items=items[:limit])

    def get_flight(self, plan_id, flight_id):
        return next(f for f in self.flights[plan_id] if f.id == flight_id)

    def upload_terrain(self, tiff, vertical_datum=None, name=None):
        """Store nothing; answer as the service would, from the planner's reader."""
        import uuid
        from datetime import UTC, datetime

        from planner.terrain.dem import describe_dem, read_dem

        self.calls.append(("upload_terrain", (len(tiff), vertical_datum, name)))
        if self.terrain_refusal is not None:
            raise self.terrain_refusal
        from planner.terrain.errors import DemError

        try:
            summary = describe_dem(read_dem(tiff, vertical_datum=vertical_datum))
        except DemError as exc:  # as server/api/routes/terrains.py words it
            raise PlanningError(
                422,
                schemas.Problem(
                    title="DEM not accepted",
                    status=422,
                    detail=str(exc),
                    errors=[schemas.FieldError(loc=exc.loc, message=exc.message)],
                ),
            ) from None
        upload = {"id": uuid.uuid4().hex, "created_at": datetime.now(UTC), "name": name}
        info = schemas.TerrainInfo.model_validate({**summary, **upload, "file_bytes": len(tiff)})
        self.terrains[info.id] = (info, tiff)
        return info

    def _stored_terrain(self, terrain_id):
        if terrain_id not in self.terrains:
            problem = schemas.Problem(title="Not found", status=404, detail="no such DEM")
            raise PlanningError(404, problem)
        return self.terrains[terrain_id]

    def terrain(self, terrain_id):
        self.calls.append(("terrain", terrain_id))
        return self._stored_terrain(terrain_id)[0]

    def terrain_file(self, terrain_id):
        self.calls.append(("terrain_file", terrain_id))
        return self._stored_terrain(terrain_id)[1]

    def envelope(self, request):
        self.calls.append(("envelope", request))
        return make_plan().envelope

    def readyz(self):
        solvers = self.solvers.pop(0) if len(self.solvers) > 1 else next(iter(self.solvers), None)
        return schemas.Readiness(
            ready=True,
            workers_ready=1,
            workers=[],
            queue_depth=0,
            queue_limit=8,
            store="ok",
            detail="",
            solvers=solvers,
        )

    def replan(self, plan_id, request, deadline_s=5.0):
        self.calls.append(("replan", (plan_id, request)))
        if self.replan_refusal is not None:
            raise self.replan_refusal
        return self._answer(schemas.PlanRequest(payload=schemas.Payload(mass_kg=0.85)), plan_id)

    def trajectory(self, plan_id, format="json"):
        self.calls.append(("trajectory", (plan_id, format)))
        if self.export_refusal is not None:
            raise self.export_refusal
        return f"export of {plan_id} as {format}\n"

    def planning_calls(self) -> list[tuple[str, object]]:
        """The plan and replan calls, without the envelope look-ups and the exports."""
        return [
            (kind, args)
            for kind, args in self.calls
            if kind not in ("envelope", "trajectory", "readyz", "terrain", "terrain_file")
        ]


def problem(status: int, title: str, detail: str) -> PlanningError:
    return PlanningError(status, schemas.Problem(title=title, status=status, detail=detail))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class EnvelopeHttpService:
    """The envelope route of the service over real HTTP, on a free port, for a viewer
    started as a process: ``POST /v1/envelope`` answers the made-up plan's envelope, and
    each call's ``X-API-Key`` is recorded; any other route is a 404 problem."""

    def __init__(self) -> None:
        self.api_keys: list[str | None] = []
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self._server = ThreadingHTTPServer(("127.0.0.1", self.port), self._handler())
        self._thread = threading.Thread(target=self._server.serve_forever, daemon=True)

    def _handler(self) -> type[BaseHTTPRequestHandler]:
        service = self

        class Handler(BaseHTTPRequestHandler):
            def do_POST(self) -> None:
                self.rfile.read(int(self.headers.get("Content-Length", 0)))
                if self.path != "/v1/envelope":
                    problem = schemas.Problem(title="Not Found", status=404, detail=self.path)
                    self._send(404, "application/problem+json", problem.model_dump_json())
                    return
                service.api_keys.append(self.headers.get("X-API-Key"))
                self._send(200, "application/json", make_plan().envelope.model_dump_json())

            def _send(self, status: int, content_type: str, body: str) -> None:
                data = body.encode()
                self.send_response(status)
                self.send_header("Content-Type", content_type)
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                self.wfile.write(data)

            def log_message(self, format: str, *args: object) -> None:
                pass  # The test reads the viewer's log, not this one.

        return Handler

    def __enter__(self) -> EnvelopeHttpService:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._server.shutdown()
        self._server.server_close()
