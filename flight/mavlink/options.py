"""How the executor flies: rates, tolerances, bounds, ids, and where it writes."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

MAV_TYPE_GCS = 6
MAV_TYPE_ONBOARD_CONTROLLER = 18
MAV_COMP_ID_MISSIONPLANNER = 190
MAV_COMP_ID_ONBOARD_COMPUTER = 191
ROLES = {
    "onboard": (MAV_TYPE_ONBOARD_CONTROLLER, MAV_COMP_ID_ONBOARD_COMPUTER),
    "gcs": (MAV_TYPE_GCS, MAV_COMP_ID_MISSIONPLANNER),
}
MIN_RATE_HZ, MAX_RATE_HZ = 20.0, 50.0


@dataclass
class FlyOptions:
    """Every knob of a flight; the defaults are the command line's.

    rate_hz: setpoints per second (20-50). replan_hz: the most re-plans per second up to
    the release (0: none); replan_error_m: a re-plan only when the vehicle is this far off
    the plan (0: at every chance; on a plan it tracks, re-planning churns: each new plan
    starts from a state its eq. 6 pitch model did not fly). heartbeat_hz: the executor's
    own HEARTBEAT (at least 1).
    start_tolerance_m: how far from the plan's start the vehicle may be. max_tracking_error_m:
    the abort bound on |flown - planned|. link_timeout_s: silence from the vehicle that is
    a lost link. connect_timeout_s: how long to wait for the vehicle's first heartbeat and
    its origin, position and parameters. prestream_s: setpoints before the mode switch.
    hold_s: the hold that ends every flight. climb_mps: the abort's climb rate.
    feedforward_lead_s: how far ahead of the plan's clock its acceleration feed-forward is
    sent: the stack turns an acceleration into a tilt and the tilt follows with a lag, so
    the tilt the plan flies at t is asked a little before t (bench/README.md, "Flying
    against the simulated vehicle": 0.05-0.15 s flies the default dive, 0 and 0.2 s
    do not, on the simulated PX4).
    open_loop: fly the plan as it is (no re-plans, the release on the plan's clock).
    replan_in_process: solve the re-plans in this process, between two setpoints (else in
    a child process, :class:`flight.executor.replanning.ReplanWorker`).
    """

    stack: str = "px4"
    role: str = "onboard"
    system_id: int | None = None
    component_id: int | None = None
    rate_hz: float = 50.0
    replan_hz: float = 5.0
    replan_error_m: float = 2.0
    replan_in_process: bool = False
    heartbeat_hz: float = 2.0
    start_tolerance_m: float = 3.0
    max_tracking_error_m: float = 8.0
    link_timeout_s: float = 0.3
    connect_timeout_s: float = 10.0
    prestream_s: float = 1.0
    hold_s: float = 2.0
    climb_mps: float = 2.0
    feedforward_lead_s: float = 0.1
    open_loop: bool = False
    tlog: Path | None = None

    def ids(self, vehicle_system: int | None) -> tuple[int, int]:
        """(system, component) this executor sends as: an onboard computer shares the
        vehicle's system id, a ground station is 255."""
        default_system = (vehicle_system or 1) if self.role == "onboard" else 255
        system = default_system if self.system_id is None else self.system_id
        component = ROLES[self.role][1] if self.component_id is None else self.component_id
        return system, component

    def check(self) -> None:
        if not MIN_RATE_HZ <= self.rate_hz <= MAX_RATE_HZ:
            raise ValueError(
                f"rate {self.rate_hz:g} Hz is outside {MIN_RATE_HZ:g}-{MAX_RATE_HZ:g} Hz"
            )
        if self.heartbeat_hz < 1.0:
            raise ValueError(f"heartbeat {self.heartbeat_hz:g} Hz: MAVLink asks for 1 Hz or more")
        if not 0.0 <= self.feedforward_lead_s <= 0.5:
            raise ValueError(f"feed-forward lead {self.feedforward_lead_s:g} s is outside 0-0.5 s")
        if self.role not in ROLES:
            raise ValueError(f"role {self.role!r}: use onboard or gcs")
