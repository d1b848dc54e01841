"""The closed-loop drop executor: a plan flown over MAVLink on PX4 (OFFBOARD) or ArduPilot (GUIDED).

In order: hear the vehicle (:mod:`.link`); place the plan in its frame from the
target's WGS84 position and the EKF origin (:mod:`.frames`); check it
(:mod:`.preflight`), refusing with the reasons; stream the start as setpoints,
then switch mode with MAV_CMD_DO_SET_MODE and wait for its COMMAND_ACK; fly the
plan's position, velocity and acceleration at ``rate_hz``, re-planning from the
measured state up to the release (:mod:`.replanning`); release on the predicted
impact with the mechanism's latency led (:mod:`.release`), confirmed by
COMMAND_ACK and resent on no answer (:mod:`.commands`); check that the payload
left (:mod:`.payload_check`) and fly the plan's failsafe branch if it did not
(else level at full thrust until climbing). Any abort (tracking error, lost
link, the estimator, the vehicle leaving the mode, the operator) brakes and
climbs; every flight ends with a hold and hands back the mode it found.
Nothing blocks the loop but the re-plans (milliseconds, warm).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from flight.executor.operator import OperatorAbort
from flight.executor.payload_check import StuckDetector
from flight.executor.preflight import check_parameters, check_vehicle, needed_parameters
from flight.executor.release import ReleaseTrigger, aim_along, landing_enu, latency_of
from flight.executor.replanning import Replanner, ReplanWorker
from flight.executor.report import ABORTED, FLOWN, FlightReport
from flight.mavlink.commands import MAV_RESULT_ACCEPTED, MAV_RESULT_IN_PROGRESS, CommandTracker
from flight.mavlink.commands import MAV_RESULT_TEMPORARILY_REJECTED as TEMPORARILY_REJECTED
from flight.mavlink.frames import (
    LocalFrame,
    PlacementError,
    Plane,
    enu_to_ned,
    ned_to_enu,
    target_ned_m,
)
from flight.mavlink.link import Link
from flight.mavlink.modes import stack_modes
from flight.mavlink.options import FlyOptions
from flight.mavlink.reference import (
    PlanReference,
    Setpoint,
    brake_and_climb,
    hold_setpoint,
    level_full_climb,
)

MAV_CMD_DO_SET_MODE = 176
MAV_CMD_DO_GRIPPER = 211
HEARTBEAT = 0
STREAMS = {32: "LOCAL_POSITION_NED", 30: "ATTITUDE", 74: "VFR_HUD"}
SLOW_STREAMS = {245: 1.0, 230: 2.0, 193: 2.0}
ORIGIN_MESSAGES = (49, 242)
GRIPPER_RETRY_S, GRIPPER_RETRIES = 0.15, 3
CONFIRMING = (MAV_RESULT_ACCEPTED, MAV_RESULT_IN_PROGRESS)
BRAKE_MAX_S = 3.0
LOW_THRUST = 0.1


class Refused(Exception):
    """The flight does not start: each reason in words."""

    def __init__(self, reasons: list[str]) -> None:
        super().__init__("; ".join(reasons))
        self.reasons = reasons


def plan_problems(plan: dict[str, Any]) -> list[str]:
    """What makes ``plan`` unflyable before any vehicle is asked (empty: nothing)."""
    problems = []
    if plan.get("status") != "optimal":
        problems.append(
            f"the plan is {plan.get('status')!r}, not optimal "
            f"({plan.get('reason') or 'no reason'}): only an optimal plan is flown"
        )
    if len(plan.get("trajectory") or []) < 2 or plan.get("heading_deg") is None:
        problems.append("the plan has no trajectory or heading to fly")
    if not (plan.get("request") or {}).get("target"):
        problems.append(
            "the plan has no request.target (WGS84): it cannot be placed in the vehicle's frame;"
            " plan again with target.lat_deg and target.lon_deg"
        )
    if not plan.get("release"):
        problems.append("the plan has no release")
    return problems


class Executor:
    """One flight of ``plan`` through ``url``; :meth:`run` returns its report."""

    def __init__(
        self,
        plan: dict[str, Any],
        url: str,
        options: FlyOptions,
        replanner: Replanner | ReplanWorker | None = None,
        operator: OperatorAbort | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        options.check()
        problems = plan_problems(plan)
        if problems:
            raise Refused(problems)
        if not plan.get("flight_stack_limits"):
            from flight.finish import finish

            plan = finish(plan)
        self.plan, self.options, self.clock = plan, options, clock
        self.modes = stack_modes(options.stack)
        self.replanner = replanner if not options.open_loop else None
        self.operator = operator or OperatorAbort()
        self.tick_s = 1.0 / options.rate_hz
        self.report = FlightReport(plan.get("id"), options.stack, url)
        self.report.closed_loop = not options.open_loop
        self.report.tlog = str(options.tlog) if options.tlog else None
        self.reference = PlanReference(plan, lead_s=options.feedforward_lead_s)
        self.failsafe = _failsafe_reference(plan, options.feedforward_lead_s)
        self.plane = Plane.of_plan(plan)
        self.latency = latency_of(plan)
        self.trigger = ReleaseTrigger(self.plane, aim_along(plan, self.plane), self.latency)
        self.link = Link(url, options, clock)
        self.report.ids = {"system": self.link.system_id, "component": self.link.component_id}
        self.commands: CommandTracker | None = None
        self.frame: LocalFrame | None = None
        self.engaged = False
        self.tracked_at: float | None = None
        self.ref_t0 = 0.0
        self.t_start = 0.0
        self.release_cmd: Any = None
        self.detector: StuckDetector | None = None
        self.recovering = False
        self.recovery_climbing_since: float | None = None

    # --- the whole flight ------------------------------------------------------------

    def run(self) -> FlightReport:
        try:
            if self.replanner is not None:
                self.replanner.begin_warm(self.plan)
            self._connect()
            self._preflight()
            self._warm_replanner()
            if self._engage():
                self._fly()
            self._end()
        except Refused as exc:
            self.report.reasons += exc.reasons
        finally:
            self._close()
        return self.report

    def _warm_replanner(self) -> None:
        """The re-planner warm before the mode switch; the link kept alive meanwhile."""
        if self.replanner is None:
            return
        done: list[bool] = []
        failed: list[str] = []

        def wait() -> None:
            try:
                self.replanner.end_warm()  # type: ignore[union-attr]
            except RuntimeError as exc:
                failed.append(str(exc))
            finally:
                done.append(True)

        waiter = threading.Thread(target=wait, daemon=True)
        waiter.start()
        self._loop(lambda now: bool(done), math.inf)
        waiter.join()
        if failed:
            raise Refused(failed)

    def _loop(self, step: Callable[[float], bool], until: float) -> bool:
        """Tick ``step(now)`` at the stream rate until it returns True (then True) or the
        clock passes ``until`` (then False); the link is pumped every tick."""
        while True:
            started = self.clock()
            self.link.pump(budget_s=self.tick_s / 2)
            if self.commands is not None:
                self.commands.tick(started)
            self._keep_flown()
            if step(started):
                return True
            if started >= until:
                return False
            time.sleep(max(0.0, self.tick_s - (self.clock() - started)))

    def _connect(self) -> None:
        state, url = self.link.state, self.report.url
        deadline = self.clock() + self.options.connect_timeout_s
        if not self._loop(lambda now: state.system_id is not None, deadline):
            raise Refused(
                [
                    f"no HEARTBEAT from an autopilot at {url} within "
                    f"{self.options.connect_timeout_s:g} s: is the vehicle there, and the URL's "
                    "direction right (udpout: sends to it, udpin: listens for it)?"
                ]
            )
        self.commands = CommandTracker(self.link.connection, *self.link.target)
        self.link.on_ack = self.commands.on_ack
        names = [r["name"] for r in needed_parameters(self.plan, self.options.stack)]
        asked = [-math.inf]

        def ready(now: float) -> bool:
            if now - asked[0] >= 0.5:
                asked[0] = now
                self._ask(names)
            # EXTENDED_SYS_STATE too (1 Hz): the checks ask whether the vehicle is flying, and
            # one lost on a noisy link must not refuse a vehicle that is.
            have = [state.origin, state.sample, state.attitude, state.custom_mode]
            have.append(state.landed_state)
            return all(v is not None for v in have) and all(n in state.params for n in names)

        if not self._loop(ready, deadline):
            missing = _missing(state, names)
            raise Refused([f"the vehicle at {url} did not send {', '.join(missing)} in time"])

    def _ask(self, names: list[str]) -> None:
        state = self.link.state
        for message_id in STREAMS:
            self.link.set_interval(message_id, self.options.rate_hz)
        for message_id, hz in SLOW_STREAMS.items():
            self.link.set_interval(message_id, hz)
        if state.origin is None:
            for message_id in ORIGIN_MESSAGES:
                self.link.request_message(message_id)
        for name in names:
            if name not in state.params:
                self.link.request_param(name)

    def _preflight(self) -> None:
        state = self.link.state
        assert state.origin is not None
        origin = state.origin
        self.report.origin = {**origin.__dict__, "source": state.origin_source}
        try:
            self.frame = LocalFrame(target_ned_m(self.plan["request"]["target"], origin))
        except PlacementError as exc:
            raise Refused([str(exc)]) from None
        self.report.target_ned_m = [round(float(v), 4) for v in self.frame.target_ned]
        start = self.frame.to_local(self.reference.position[0])
        checks = check_vehicle(state, self.modes, start, self.options.start_tolerance_m)
        check_parameters(self.plan, state, self.options.stack, checks)
        self.report.checks_passed, self.report.warnings = checks.passed, checks.warnings
        self.report.mode_found = self.modes.name(state.custom_mode or 0)
        if state.nonfinite is not None:
            checks.refusals.append(
                f"the vehicle sent a {state.nonfinite}: check its estimator before a flight"
            )
        if checks.refusals:
            raise Refused(checks.refusals)

    def _engage(self) -> bool:
        """Stream the start, then DO_SET_MODE; True once the vehicle is in the flight mode."""
        assert self.frame is not None and self.commands is not None
        start = hold_setpoint(
            self.frame.to_local(self.reference.position[0]), self.reference.yaw_rad
        )
        began = self.clock()
        self._loop(lambda now: self._send(start) and False, began + self.options.prestream_s)
        self.report.prestream_s = round(self.clock() - began, 3)
        mode = self.modes.flight_mode
        params = self.modes.set_mode_params(mode)
        cmd = self.commands.send(self.clock(), MAV_CMD_DO_SET_MODE, params, 1.0, 2)
        wanted = self.modes.custom_mode(mode)

        asked = [False]

        def switched(now: float) -> bool:
            self._send(start)
            if cmd.result == MAV_RESULT_ACCEPTED and not asked[0]:
                asked[0] = True
                self.link.request_message(HEARTBEAT)  # the new mode now, not in up to 1 s
            return cmd.done and (
                cmd.result != MAV_RESULT_ACCEPTED or self.link.state.custom_mode == wanted
            )

        self._loop(switched, self.clock() + 4.0)
        self.report.mode_command = cmd.to_dict()
        if cmd.result != MAV_RESULT_ACCEPTED or self.link.state.custom_mode != wanted:
            self.report.abort(
                0.0,
                f"DO_SET_MODE {mode} answered {cmd.result_name()} and the vehicle is in "
                f"{self.modes.name(self.link.state.custom_mode or 0)}: nothing flown",
            )
            return False
        self.engaged, self.report.mode_flown = True, mode
        return True

    def _send(self, sp: Setpoint) -> bool:
        self.link.send_setpoint(sp)
        return True

    # --- flying the plan -------------------------------------------------------------

    def _fly(self) -> None:
        self.t_start = self.ref_t0 = self.clock()
        self._loop(self._fly_tick, math.inf)
        if self.report.outcome != ABORTED:
            self.report.outcome = FLOWN

    def _fly_tick(self, now: float) -> bool:
        """One tick of the manoeuvre; True when it is over (flown, or aborted)."""
        assert self.frame is not None
        plan_t, flight_s = now - self.ref_t0, now - self.t_start
        reason = self._abort_reason(now, plan_t)
        if reason is not None:
            self.report.abort(flight_s, reason)
            return True
        self._maybe_replan(now, flight_s, plan_t)
        self._release_step(now, plan_t)
        self._payload_step(now, plan_t)
        if self.recovering:
            return self._recovery_tick(now)
        sp = self.reference.setpoint(plan_t, self.frame)
        self._send(sp)
        self._track(flight_s, sp)
        return plan_t >= self.reference.end_time

    def _abort_reason(self, now: float, plan_t: float) -> str | None:
        state, o = self.link.state, self.options
        silent = now - (state.last_heard or now)
        flooded = now - (self.link.flooded_since or now)
        if flooded > o.link_timeout_s:  # Before the silence a flood may cause.
            return (
                f"link flooded: more arrived than the executor reads at {o.rate_hz:g} Hz for "
                f"{flooded:.2f} s ({self.link.received} messages so far); the vehicle's "
                "telemetry cannot be told in time"
            )
        if silent > o.link_timeout_s:
            return f"link lost: nothing from the vehicle for {silent:.2f} s"
        stale = now - (state.sample.at if state.sample is not None else now)
        if stale > o.link_timeout_s:
            return (
                f"no LOCAL_POSITION_NED for {stale:.2f} s while other messages arrive: the "
                "vehicle's position is not known"
            )
        if state.nonfinite is not None:
            return f"the vehicle sent a {state.nonfinite}: its estimate is not to fly on"
        if state.custom_mode != self.modes.custom_mode(self.modes.flight_mode):
            now_in = self.modes.name(state.custom_mode or 0)
            return f"the vehicle left {self.modes.flight_mode} for {now_in}"
        if state.estimator_healthy() is False:
            return f"estimator fault (flags 0x{state.estimator_flags:x})"
        operator = self.operator.reason()
        if operator is not None:
            return operator
        # The position heard against what the vehicle was told then: its age (up to the
        # link timeout above) is no tracking error; at speed it was metres of one.
        sample = state.sample
        sent = self.link.sent_at(sample.at) if sample is not None else None
        if sample is not None and sent is not None and not self.recovering:
            error = float(np.linalg.norm(sample.position - sent.position))
            if sent.type_mask == 2048 and error > o.max_tracking_error_m:
                behind = (
                    " (the link is flooded: the position read is late)"
                    if (self.link.flooded_since is not None)
                    else ""
                )
                return f"tracking error {error:.1f} m beyond {o.max_tracking_error_m:g} m{behind}"
        return None

    def _maybe_replan(self, now: float, flight_s: float, plan_t: float) -> None:
        if self.replanner is None:
            return
        ready = self.replanner.poll()
        self.report.replans = [r.to_dict() for r in self.replanner.history]
        if ready is not None and self.release_cmd is None:
            new_plan, measured_at = ready
            self.reference = PlanReference(new_plan, lead_s=self.options.feedforward_lead_s)
            self.failsafe = _failsafe_reference(new_plan, self.options.feedforward_lead_s)
            self.trigger.aim = aim_along(new_plan, self.plane)
            self.ref_t0 = measured_at
            adopted = [round(now - self.t_start, 4), round(measured_at - self.t_start, 4)]
            self.report.adopted.append(adopted)
        sample, sent = self.link.state.sample, self.link.last_sent
        if sample is None or sent is None or self.release_cmd is not None:
            return
        off = float(np.linalg.norm(sample.position - sent.position))
        if off < self.options.replan_error_m:
            return
        if self.replanner.due(flight_s, now - self.ref_t0, self.reference.release_time):
            self.replanner.submit(
                flight_s, self._measured(sample, sample.at - self.ref_t0), sample.at
            )

    def _measured(self, sample: Any, plan_t: float) -> dict[str, Any]:
        """The vehicle's state as a re-plan takes it: ENU about the target, eq. 6's pitch.

        With (nearly) no thrust the attitude says nothing of the path (a thrust vector of
        nothing has no direction, and the vehicle's controller points it where it likes):
        below ``LOW_THRUST`` of full the plan's own pitch then stands for the measured one.
        """
        assert self.frame is not None
        state = self.link.state
        up, thrust = state.thrust_direction(), state.thrust_fraction
        if up is None or thrust is None or thrust < LOW_THRUST:
            pitch = self.reference.pitch_rad(plan_t)
        else:
            pitch = self.plane.pitch_rad(ned_to_enu(up))
        return {
            "position_m": [float(v) for v in self.frame.to_plan(sample.position)],
            "velocity_mps": [float(v) for v in ned_to_enu(sample.velocity)],
            "pitch_rad": float(np.clip(pitch, -1.5707, 1.5707)),
        }

    def _keep_flown(self) -> None:
        """The flown track, ENU about the target, from the manoeuvre's start to the hand-back."""
        sample = self.link.state.sample
        if not self.engaged or self.frame is None or sample is None:
            return
        position, velocity = self.frame.to_plan(sample.position), ned_to_enu(sample.velocity)
        self.report.add_flown(sample.at - self.t_start, position, velocity)

    def _track(self, flight_s: float, sp: Setpoint) -> None:
        """Planned against flown, for each new LOCAL_POSITION_NED (a stale one is no figure)."""
        sample = self.link.state.sample
        if sample is not None and sample.at != self.tracked_at:
            self.tracked_at = sample.at
            row = [flight_s, *sp.position, *sample.position]
            self.report.track.append([round(float(v), 4) for v in row])

    # --- the release and the payload -------------------------------------------------

    def _release_step(self, now: float, plan_t: float) -> None:
        if self.release_cmd is not None:
            self._confirm()
            return
        sample = self.link.state.sample
        if sample is None:
            return
        if self.options.open_loop:
            if plan_t >= self.reference.release_time - self.latency:
                self._fire(now, plan_t, sample, "plan clock (open loop)")
            return
        assert self.frame is not None
        p, v = self.frame.to_plan(sample.position), ned_to_enu(sample.velocity)
        a = self.reference.state(plan_t)[2]
        wait = self.trigger.update(plan_t, self.reference.release_time, p, v, a, now - sample.at)
        if wait is not None and wait <= self.tick_s:
            if wait > 0:
                time.sleep(wait)
            self._fire(
                self.clock(), plan_t + wait, sample, self.trigger.reason or "predicted impact"
            )

    def _fire(self, now: float, plan_t: float, sample: Any, why: str) -> None:
        """DO_GRIPPER release now; the led state and its predicted landing go in the report."""
        assert self.commands is not None and self.frame is not None
        self.release_cmd = self.commands.send(
            now, MAV_CMD_DO_GRIPPER, (1.0, 0.0), GRIPPER_RETRY_S, GRIPPER_RETRIES
        )
        lead = self.latency + (now - sample.at)
        a = self.reference.state(plan_t)[2]
        p, v = self.trigger.led(
            self.frame.to_plan(sample.position), ned_to_enu(sample.velocity), a, lead
        )
        landing = landing_enu(self.plane, p, v)
        r = self.report.release
        r.plan_time_s, r.flight_time_s = round(plan_t, 4), round(now - self.t_start, 4)
        r.trigger, r.latency_led_s = why, round(lead, 4)
        r.position_m, r.velocity_mps = _rounded(p), _rounded(v)
        r.predicted_landing_m = _rounded(landing)
        r.predicted_miss_m = round(float(np.linalg.norm(landing[:2])), 4)
        loaded = self.reference.mass_kg(0.0)
        expected = loaded - self.reference.mass_kg(plan_t + self.latency + 0.2)
        wind = enu_to_ned(_wind_enu(self.plan))
        vehicle = self.plan["request"]["vehicle"]
        self.detector = StuckDetector(
            float(vehicle["max_thrust_n"]),
            float(vehicle["drag_k_kg_per_m"]),
            wind,
            loaded,
            now + self.latency + 0.03,
            max(expected, 1e-3),
        )

    def _confirm(self) -> None:
        cmd, r = self.release_cmd, self.report.release
        r.command = cmd.to_dict()
        results = [result for _, result in cmd.answers]
        retried = len(cmd.sent_at) > 1
        r.confirmed = any(
            x in CONFIRMING or (x == TEMPORARILY_REJECTED and retried) for x in results
        )
        if cmd.done and not r.confirmed and not self.recovering and cmd.answers:
            self._payload_stuck(f"the gripper refused the release ({cmd.result_name()})")

    def _payload_step(self, now: float, plan_t: float) -> None:
        if self.detector is None or self.detector.verdict is not None:
            return
        up = self.link.state.thrust_direction()
        verdict = self.detector.update(self.link.state.samples, up, now)
        self.report.release.mass_estimates_kg = [round(m, 3) for _, m in self.detector.estimates]
        if verdict is None:
            return
        self.report.release.payload = verdict
        if verdict == "stuck" and not self.recovering:
            self._payload_stuck("the thrust against the acceleration says the payload is aboard")

    def _payload_stuck(self, why: str) -> None:
        self.report.release.payload = "stuck"
        if self.failsafe is not None:
            self.reference = self.failsafe
            self.report.failsafe = f"{why}: flying the plan's failsafe branch"
        else:
            self.recovering = True
            self.report.failsafe = f"{why}: no failsafe branch; level at full thrust, then hold"

    def _recovery_tick(self, now: float) -> bool:
        sample = self.link.state.sample
        self._send(level_full_climb(self.reference.yaw_rad))
        if sample is None or sample.velocity[2] > -0.5:
            self.recovery_climbing_since = None
            return False
        self.recovery_climbing_since = self.recovery_climbing_since or now
        return now - self.recovery_climbing_since >= 0.5

    # --- the end -------------------------------------------------------------------

    def _end(self) -> None:
        """Brake (and climb after an abort), hold, hand back the mode found."""
        if not self.engaged:
            return
        yaw, state = self.reference.yaw_rad, self.link.state
        climb = self.options.climb_mps if self.report.outcome == ABORTED else 0.0
        brake = brake_and_climb(climb, yaw)

        def stopped(now: float) -> bool:
            self._send(brake)
            v = state.sample.velocity if state.sample is not None else np.zeros(3)
            return bool(math.hypot(v[0], v[1]) < 1.0 and v[2] <= 0.2 - climb * 0.5)

        self._loop(stopped, self.clock() + BRAKE_MAX_S)
        here = state.sample.position if state.sample is not None else self.frame.target_ned  # type: ignore[union-attr]
        hold = hold_setpoint(here, yaw)
        self._loop(lambda now: self._send(hold) and False, self.clock() + self.options.hold_s)
        self._hand_back(hold)

    def _hand_back(self, hold: Setpoint) -> None:
        assert self.commands is not None
        state, found = self.link.state, self.report.mode_found or self.modes.hold_mode
        if state.custom_mode != self.modes.custom_mode(self.modes.flight_mode):
            self.report.mode_handed_back = self.modes.name(state.custom_mode or 0)
            return
        back = found if found != self.modes.flight_mode else self.modes.hold_mode
        cmd = self.commands.send(
            self.clock(), MAV_CMD_DO_SET_MODE, self.modes.set_mode_params(back), 0.5, 3
        )
        wanted = self.modes.custom_mode(back)
        self._loop(lambda now: self._send(hold) and state.custom_mode == wanted, self.clock() + 2.5)
        self.report.mode_handed_back = self.modes.name(state.custom_mode or 0)
        if state.custom_mode != wanted:
            self.report.warnings.append(f"handing back {back}: {cmd.result_name()}")

    def _close(self) -> None:
        link, report = self.link, self.report
        beats = link.heartbeats_sent
        if len(beats) > 1:
            report.heartbeat_hz = round((len(beats) - 1) / (beats[-1] - beats[0]), 3)
        report.heartbeats_sent, report.setpoints_sent = len(beats), link.setpoints_sent
        report.tracking()
        if self.replanner is not None:
            report.replans = [r.to_dict() for r in self.replanner.history]
        link.close()


def _failsafe_reference(plan: dict[str, Any], lead_s: float) -> PlanReference | None:
    if len(plan.get("failsafe_trajectory") or []) < 2:
        return None
    return PlanReference(plan, "failsafe_trajectory", lead_s)


def _wind_enu(plan: dict[str, Any]) -> np.ndarray:
    wind = ((plan.get("request") or {}).get("environment") or {}).get("wind") or {}
    b = math.radians(float(wind.get("from_bearing_deg", 0.0)))
    return -float(wind.get("speed_mps", 0.0)) * np.array([math.sin(b), math.cos(b), 0.0])


def _missing(state: Any, names: list[str]) -> list[str]:
    out = []
    for label, value in (
        ("GPS_GLOBAL_ORIGIN or HOME_POSITION", state.origin),
        ("LOCAL_POSITION_NED", state.sample),
        ("ATTITUDE", state.attitude),
        ("HEARTBEAT with its mode", state.custom_mode),
        ("EXTENDED_SYS_STATE", state.landed_state),
    ):
        if value is None:
            out.append(label)
    absent = [n for n in names if n not in state.params]
    if absent:
        out.append("PARAM_VALUE of " + ", ".join(absent))
    return out


def _rounded(v: Any) -> list[float]:
    return [round(float(x), 4) for x in v]
