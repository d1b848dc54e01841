"""A flight of a plan: the executor's post-flight report as the service keeps it.

``FlightReport`` is what ``firedrop fly`` writes after a flight (``flight/executor/report.py``,
``firedrop-flight-report/1``) and posts to ``POST /v1/plans/{plan_id}/flights``: the outcome
and its reasons, the release and its predicted landing, the re-plans and aborts, and the
flown track at :data:`FLOWN_HZ` (ENU about the target, as the plan's own trajectory). The
file's 50 Hz planned-against-flown ``track`` stays in the file. Every list is bounded, so a
report is at most a few hundred kilobytes.
"""

from datetime import datetime
from typing import Annotated, Literal

from pydantic import ConfigDict, Field

from schemas.core.base import Output, Strict, Vec3

FLIGHT_REPORT_FORMAT: Literal["firedrop-flight-report/1"] = "firedrop-flight-report/1"

FLOWN_HZ = 10.0
"""The flown track's rate: a 10 s dive is 100 samples, enough to draw it to a decimetre."""

MAX_FLOWN_SAMPLES = 1200
"""At most this many flown samples (two minutes at :data:`FLOWN_HZ`; the executor thins a
longer flight to fit): a report stays well within the service's body cap."""

MAX_REPORT_ITEMS = 600
"""At most this many re-plans, adopted re-plans, mass estimates or command sends."""

MAX_REPORT_LINES = 100
"""At most this many reasons, warnings or checks."""

Line = Annotated[str, Field(max_length=2000)]
Lines = Annotated[list[Line], Field(max_length=MAX_REPORT_LINES)]
Name = Annotated[str, Field(max_length=200)]


class FlownSample(Strict):
    """The vehicle where the executor saw it (LOCAL_POSITION_NED), in the plan's frame."""

    t_s: float = Field(ge=-3600.0, le=3600.0, description="Seconds since the manoeuvre began")
    position_m: Vec3 = Field(description="ENU metres from the target on the ground")
    velocity_mps: Vec3 = Field(description="ENU velocity over the ground, m/s")


class FlightCommand(Strict):
    """One MAVLink command and how the vehicle answered it."""

    command: int = Field(ge=0, le=65535, description="MAV_CMD number (176 DO_SET_MODE, ...)")
    params: list[float] = Field(max_length=7, description="param1-param7 as sent")
    sent_at: list[float] = Field(
        max_length=MAX_REPORT_ITEMS, description="The executor's clock at each send, s"
    )
    answers: list[Annotated[list[float | Name], Field(min_length=2, max_length=2)]] = Field(
        max_length=MAX_REPORT_ITEMS,
        description="Each COMMAND_ACK: [the executor's clock, s; MAV_RESULT name]",
    )


class FlightOrigin(Strict):
    """The vehicle's EKF origin, which its LOCAL_NED is about."""

    lat_deg: float = Field(ge=-90.0, le=90.0, description="WGS84 latitude, degrees north")
    lon_deg: float = Field(ge=-180.0, le=180.0, description="WGS84 longitude, degrees east")
    alt_amsl_m: float = Field(description="Altitude above mean sea level, m")
    source: Name | None = Field(None, description="GPS_GLOBAL_ORIGIN or HOME_POSITION")


class FlightRelease(Strict):
    """When and where the release command went out, how it was answered, where it lands."""

    plan_time_s: float | None = Field(None, description="The plan's time of the release, s")
    flight_time_s: float | None = Field(None, description="Seconds since the manoeuvre began")
    trigger: Line = Field("", description="What fired it: predicted impact, the plan clock")
    latency_led_s: float = Field(
        0.0, ge=0.0, description="The mechanism's latency and the telemetry's age, led, s"
    )
    position_m: Vec3 | None = Field(None, description="The led release point, ENU m")
    velocity_mps: Vec3 | None = Field(None, description="The led release velocity, ENU m/s")
    predicted_landing_m: Vec3 | None = Field(
        None, description="Where the payload lands, ideal ballistics from the led state, ENU m"
    )
    predicted_miss_m: float | None = Field(
        None, ge=0.0, description="Horizontal distance of that landing from the target, m"
    )
    command: FlightCommand | None = Field(None, description="The DO_GRIPPER command")
    confirmed: bool = Field(False, description="Whether the vehicle confirmed the release")
    payload: Literal["released", "stuck"] | None = Field(
        None, description="Whether the payload left (from the thrust against the acceleration)"
    )
    mass_estimates_kg: list[float] = Field(
        default_factory=list,
        max_length=MAX_REPORT_ITEMS,
        description="The vehicle's mass from Newton after the release, kg",
    )


class FlightReplan(Strict):
    """One re-plan: when (flight time), from what, and what came of it."""

    at_s: float = Field(description="Seconds since the manoeuvre began")
    position_m: Vec3 = Field(description="The measured position it started from, ENU m")
    velocity_mps: Vec3 = Field(description="The measured velocity, ENU m/s")
    pitch_rad: float = Field(description="The pitch in the plane T it started from, rad")
    status: Name = Field(description="The re-plan's status (optimal, ..., error)")
    solve_ms: float = Field(ge=0.0, description="Its solve time, ms")
    release_time_s: float | None = Field(None, description="The new plan's release time, s")
    reason: Line | None = Field(None, description="Why it was not flown, if it was not")


class FlightAbort(Strict):
    at_s: float = Field(description="Seconds since the manoeuvre began")
    reason: Line = Field(description="Why, in words")


class FlightReport(Strict):
    """The executor's post-flight report (``firedrop fly --report``, without its 50 Hz track)."""

    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "format": FLIGHT_REPORT_FORMAT,
                    "plan_id": "5b1e0c6f2d9a4c3e8f7a6b5c4d3e2f1a",
                    "stack": "px4",
                    "url": "udpout:127.0.0.1:14540",
                    "outcome": "flown",
                    "release": {
                        "plan_time_s": 4.21,
                        "flight_time_s": 4.21,
                        "trigger": "predicted impact",
                        "latency_led_s": 0.021,
                        "predicted_landing_m": [0.05, 0.12, 0.0],
                        "predicted_miss_m": 0.13,
                        "confirmed": True,
                        "payload": "released",
                    },
                    "flown": [
                        {
                            "t_s": 0.0,
                            "position_m": [-40.0, 0.0, 25.0],
                            "velocity_mps": [0.0, 0.0, 0.0],
                        },
                        {
                            "t_s": 0.1,
                            "position_m": [-39.98, 0.0, 25.0],
                            "velocity_mps": [0.4, 0.0, -0.05],
                        },
                    ],
                }
            ]
        }
    )

    format: Literal["firedrop-flight-report/1"] = Field(
        FLIGHT_REPORT_FORMAT, description="The report's format and version"
    )
    plan_id: Annotated[str, Field(max_length=64)] | None = Field(
        None, description="The plan flown; when given, the plan the report is posted to"
    )
    stack: Literal["px4", "ardupilot"] = Field(description="The autopilot flown")
    url: Line = Field(description="The MAVLink connection, in pymavlink's form")
    outcome: Literal["flown", "aborted", "refused"] = Field(
        description="flown; aborted (after a brake, a hold and the mode handed back); refused "
        "before anything moved"
    )
    reasons: Lines = Field(default_factory=list, description="Why it aborted or was refused")
    warnings: Lines = Field(default_factory=list, description="What the checks warned of")
    checks_passed: Lines = Field(default_factory=list, description="The checks passed")
    ids: dict[Name, int] = Field(
        default_factory=dict, max_length=8, description="The MAVLink system and component ids"
    )
    origin: FlightOrigin | None = Field(None, description="The vehicle's EKF origin")
    target_ned_m: Vec3 | None = Field(
        None, description="The target in the vehicle's LOCAL_NED, m (about its EKF origin)"
    )
    mode_found: Name | None = Field(None, description="The mode the vehicle was in")
    mode_flown: Name | None = Field(None, description="The mode it flew the plan in")
    mode_handed_back: Name | None = Field(None, description="The mode it was left in")
    mode_command: FlightCommand | None = Field(None, description="The DO_SET_MODE command")
    prestream_s: float = Field(0.0, ge=0.0, description="Setpoints streamed before the mode, s")
    closed_loop: bool = Field(True, description="Re-plans and the predicted-impact release")
    release: FlightRelease = Field(
        default_factory=FlightRelease, description="The release and its predicted landing"
    )
    failsafe: Line | None = Field(None, description="The failsafe flown, if one was")
    replans: list[FlightReplan] = Field(
        default_factory=list, max_length=MAX_REPORT_ITEMS, description="Every re-plan asked for"
    )
    adopted: list[Annotated[list[float], Field(min_length=2, max_length=2)]] = Field(
        default_factory=list,
        max_length=MAX_REPORT_ITEMS,
        description="Each re-plan flown: [flight time it took over, s; of its state, s]",
    )
    aborts: list[FlightAbort] = Field(
        default_factory=list, max_length=MAX_REPORT_LINES, description="Every abort"
    )
    tracking_error_max_m: float | None = Field(
        None, ge=0.0, description="The largest distance between setpoint and vehicle, m"
    )
    tracking_error_rms_m: float | None = Field(
        None, ge=0.0, description="Its root mean square over the flight, m"
    )
    heartbeat_hz: float | None = Field(None, ge=0.0, description="Heartbeats sent per second")
    heartbeats_sent: int = Field(0, ge=0, description="Heartbeats sent")
    setpoints_sent: int = Field(0, ge=0, description="Setpoints sent")
    setpoint_hz: float | None = Field(None, ge=0.0, description="Setpoints sent per second")
    tlog: Line | None = Field(None, description="Where the executor wrote its telemetry log")
    flown_hz: float = Field(
        FLOWN_HZ, gt=0.0, le=100.0, description="The flown track's rate, samples per second"
    )
    flown: list[FlownSample] = Field(
        default_factory=list,
        max_length=MAX_FLOWN_SAMPLES,
        description=f"The flown track, oldest first, at most {MAX_FLOWN_SAMPLES} samples",
    )


class FlightSummary(Output):
    """A stored flight as a listing shows it."""

    id: str = Field(description="The flight's id")
    plan_id: str = Field(description="The plan flown")
    created_at: datetime = Field(description="When the service stored the report (UTC)")
    outcome: Literal["flown", "aborted", "refused"] = Field(description="The flight's outcome")
    stack: Literal["px4", "ardupilot"] = Field(description="The autopilot flown")
    predicted_miss_m: float | None = Field(
        description="The payload's predicted landing from the target, m; None without a release"
    )
    flown_samples: int = Field(description="Samples of the flown track")


class Flight(Output):
    """A stored flight: ``GET /v1/plans/{plan_id}/flights/{flight_id}``."""

    id: str = Field(description="The flight's id")
    plan_id: str = Field(description="The plan flown")
    created_at: datetime = Field(description="When the service stored the report (UTC)")
    report: FlightReport = Field(description="The executor's report as posted")


class FlightPage(Output):
    """One page of a plan's flights, newest first."""

    items: list[FlightSummary] = Field(description="The flights of this page")
    next_cursor: str | None = Field(
        None, description="Pass as ?cursor= for the next (older) page; None on the last page"
    )
