"""The post-flight report: planned against flown, the release, the predicted landing, each re-plan
and abort, the mode found and handed back, and the link's own figures. JSON.

:meth:`FlightReport.to_dict` is the file (``firedrop fly --report``); :meth:`FlightReport.posted`
the same without the 50 Hz ``track``, as ``schemas.FlightReport`` takes it for the service.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from schemas import FLOWN_HZ, MAX_FLOWN_SAMPLES

FLOWN, ABORTED, REFUSED = "flown", "aborted", "refused"


@dataclass
class ReleaseRecord:
    """When and where the release command went out, how it was answered, where it lands."""

    plan_time_s: float | None = None
    flight_time_s: float | None = None
    trigger: str = ""
    latency_led_s: float = 0.0
    position_m: list[float] | None = None
    velocity_mps: list[float] | None = None
    predicted_landing_m: list[float] | None = None
    predicted_miss_m: float | None = None
    command: dict[str, Any] | None = None
    confirmed: bool = False
    payload: str | None = None
    mass_estimates_kg: list[float] = field(default_factory=list)


@dataclass
class FlightReport:
    """Everything one run of the executor did; :meth:`write` puts it in a file."""

    plan_id: str | None
    stack: str
    url: str
    outcome: str = REFUSED
    reasons: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    checks_passed: list[str] = field(default_factory=list)
    ids: dict[str, int] = field(default_factory=dict)
    origin: dict[str, Any] | None = None
    target_ned_m: list[float] | None = None
    mode_found: str | None = None
    mode_flown: str | None = None
    mode_handed_back: str | None = None
    mode_command: dict[str, Any] | None = None
    prestream_s: float = 0.0
    closed_loop: bool = True
    release: ReleaseRecord = field(default_factory=ReleaseRecord)
    failsafe: str | None = None
    replans: list[dict[str, Any]] = field(default_factory=list)
    adopted: list[list[float]] = field(default_factory=list)
    """Each re-plan flown: [flight time it took over, flight time of the state it is from]."""
    aborts: list[dict[str, Any]] = field(default_factory=list)
    track: list[list[float]] = field(default_factory=list)
    flown: list[dict[str, Any]] = field(default_factory=list)
    """The vehicle at :data:`schemas.FLOWN_HZ`: ``t_s`` since the manoeuvre began, ENU
    ``position_m`` about the target and ``velocity_mps``, from the start to the hand-back."""
    tracking_error_max_m: float | None = None
    tracking_error_rms_m: float | None = None
    heartbeat_hz: float | None = None
    heartbeats_sent: int = 0
    setpoints_sent: int = 0
    setpoint_hz: float | None = None
    tlog: str | None = None

    def add_flown(self, t_s: float, position_enu: Any, velocity_enu: Any) -> bool:
        """Keep the vehicle's state at ``t_s`` if it is a :data:`FLOWN_HZ` tick after the last."""
        if self.flown and t_s - self.flown[-1]["t_s"] < 0.95 / FLOWN_HZ:
            return False
        self.flown.append(
            {
                "t_s": round(float(t_s), 4),
                "position_m": [round(float(v), 4) for v in position_enu],
                "velocity_mps": [round(float(v), 4) for v in velocity_enu],
            }
        )
        return True

    def abort(self, flight_s: float, reason: str) -> None:
        self.aborts.append({"at_s": round(flight_s, 4), "reason": reason})
        self.reasons.append(reason)
        self.outcome = ABORTED

    def tracking(self) -> None:
        """The error figures of :attr:`track` (rows t, planned NED, flown NED)."""
        if not self.track:
            return
        rows = np.array(self.track, dtype=float)
        error = np.linalg.norm(rows[:, 4:7] - rows[:, 1:4], axis=1)
        self.tracking_error_max_m = round(float(error.max()), 4)
        self.tracking_error_rms_m = round(float(np.sqrt(np.mean(error**2))), 4)

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["format"] = "firedrop-flight-report/1"
        out["flown_hz"] = FLOWN_HZ
        out["track_columns"] = [
            "flight_s",
            "planned_n",
            "planned_e",
            "planned_d",
            "flown_n",
            "flown_e",
            "flown_d",
        ]
        return out

    def posted(self) -> dict[str, Any]:
        """The report as the service takes it (``schemas.FlightReport``): no 50 Hz track, and
        the flown track thinned to at most :data:`schemas.MAX_FLOWN_SAMPLES`."""
        out = self.to_dict()
        del out["track"], out["track_columns"]
        stride = max(1, -(-len(self.flown) // MAX_FLOWN_SAMPLES))
        out["flown"] = self.flown[::stride]
        out["flown_hz"] = FLOWN_HZ / stride
        return out

    def write(self, path: Path | str) -> None:
        Path(path).write_text(json.dumps(self.to_dict(), indent=1))
