"""The simulated vehicle's loop: the socket, the clock, the physics and the log.

One thread: it reads every message that has arrived, steps the vehicle
(:mod:`.dynamics`, :mod:`.controller`) at ``physics_dt_s`` up to the wall clock,
sends what is due (:mod:`.telemetry`) and sleeps on the socket until the next
thing to do. The log, on the simulator's own clock (seconds since it started),
holds what an executor's tests assert: every heartbeat and setpoint it
received, each command and its answers, mode changes, faults, the payload's
release and landing, and the flown track.
"""

from __future__ import annotations

import json
import math
import select
import signal
import time
from pathlib import Path
from typing import Any

import numpy as np

from flight.mavlink.connection import mavutil
from flight.mavlink.modes import MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, MAV_MODE_FLAG_SAFETY_ARMED, PX4
from flight.simulator import telemetry as tm
from flight.simulator.autopilot import (
    MAV_RESULT_ACCEPTED,
    MAV_RESULT_FAILED,
    MAV_RESULT_IN_PROGRESS,
    MAV_RESULT_TEMPORARILY_REJECTED,
    MAV_RESULT_UNSUPPORTED,
    Autopilot,
    setpoint_of,
)
from flight.simulator.config import INTEGER_PARAMETERS, SimConfig
from flight.simulator.controller import PositionController
from flight.simulator.dynamics import Airframe, VehicleModel, euler_angles, step
from flight.simulator.payload import GRIPPER_ACTION_RELEASE, Payload

MAV_CMD_DO_SET_MODE = 176
MAV_CMD_DO_GRIPPER = 211
MAV_CMD_SET_MESSAGE_INTERVAL = 511
MAV_CMD_REQUEST_MESSAGE = 512
MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES = 520
MAV_PARAM_TYPE_INT32 = 6
MAV_PARAM_TYPE_REAL32 = 9
TRACK_INTERVAL_S = 0.02


class Simulator:
    """One vehicle behind ``config.url``; :meth:`run` until stopped or ``max_run_s``."""

    def __init__(self, config: SimConfig, model: VehicleModel = step) -> None:
        self.config, self.model = config, model
        mu = mavutil()
        self.link = mu.mavlink_connection(
            config.url, source_system=config.system_id, source_component=config.component_id
        )
        self.mav = self.link.mav
        self.autopilot = Autopilot(config)
        self.telemetry = tm.Telemetry(self.autopilot.modes, config.telemetry_hz)
        self.payload = Payload(
            config.payload_mass_kg, config.gripper_latency_s, config.faults.stuck_gripper
        )
        self.airframe = Airframe(
            config.drag_k_kg_per_m, config.pitch_gain_per_s, config.max_thrust_n
        )
        self.controller = PositionController(self.airframe, self.mass_kg)
        self.x = np.zeros(8)
        self.x[:3] = config.start_ned_m
        self.yaw = math.radians(config.yaw_deg)
        self.thrust_n = self.mass_kg * 9.80665
        self.started = time.monotonic()
        self.sim_time = 0.0
        self.stopping = False
        self.pending_acks: list[tuple[float, int, int, int, int, int]] = []
        self.gripper_acks_dropped = 0
        self.log: dict[str, Any] = {
            "config": {"stack": config.stack, "url": config.url},
            "events": [],
            "heartbeats": [],
            "setpoints": [],
            "commands": [],
            "acks": [],
            "track": [],
        }
        self._next_track = 0.0
        self._fault_logged: set[str] = set()

    @property
    def mass_kg(self) -> float:
        return self.config.vehicle_mass_kg + self.payload.aboard_kg

    def now(self) -> float:
        return time.monotonic() - self.started

    def event(self, kind: str, **data: Any) -> None:
        self.log["events"].append({"t": round(self.now(), 6), "kind": kind, **data})

    def fault_active(self, name: str) -> bool:
        """Whether the fault at ``faults.<name>`` (seconds after the flight mode) has begun."""
        at = getattr(self.config.faults, name)
        entered = self.autopilot.flight_mode_entered
        if at is None or entered is None or self.now() < entered + at:
            return False
        if name not in self._fault_logged:
            self._fault_logged.add(name)
            self.event("fault", name=name, onset=entered + at)
        return True

    def run(self) -> dict[str, Any]:
        signal.signal(signal.SIGTERM, lambda *_: setattr(self, "stopping", True))
        self.event("start", mode=self.autopilot.mode, start_ned=list(self.config.start_ned_m))
        print("simulator ready", flush=True)
        while not self.stopping and self.now() < self.config.max_run_s:
            self._receive()
            self._physics()
            self._send_due()
            self._wait()
        self.event("stop")
        self._write_log()
        return self.log

    def _wait(self) -> None:
        wake = min(self.sim_time + self.config.physics_dt_s, self.telemetry.next_time())
        timeout = max(0.0, min(wake - self.now(), 0.01))
        fd = self.link.port.fileno()
        select.select([fd], [], [], timeout)

    def _receive(self) -> None:
        while True:
            msg = self.link.recv_msg()
            if msg is None:
                return
            if msg.get_type() == "BAD_DATA" or self.fault_active("uplink_loss_s"):
                continue
            handler = getattr(self, "_on_" + msg.get_type().lower(), None)
            if handler is not None:
                handler(msg)

    # --- what arrives -------------------------------------------------------------------

    def _on_heartbeat(self, msg: Any) -> None:
        mavlink2 = msg.get_msgbuf()[0] == 0xFD
        self.log["heartbeats"].append(
            [
                round(self.now(), 6),
                msg.get_srcSystem(),
                msg.get_srcComponent(),
                msg.type,
                msg.autopilot,
                mavlink2,
            ]
        )

    def _on_set_position_target_local_ned(self, msg: Any) -> None:
        fields = (msg.x, msg.y, msg.z, msg.vx, msg.vy, msg.vz, msg.afx, msg.afy, msg.afz, msg.yaw)
        sp = setpoint_of(msg.type_mask, fields)
        taken = self.autopilot.on_setpoint(self.now(), sp)
        self.log["setpoints"].append(
            [
                round(self.now(), 6),
                msg.type_mask,
                *(round(float(f), 4) for f in fields[:9]),
                self.autopilot.mode,
                taken,
            ]
        )
        if sp.yaw_rad is not None and taken:
            self.yaw = sp.yaw_rad

    def _on_command_long(self, msg: Any) -> None:
        params = (
            msg.param1,
            msg.param2,
            msg.param3,
            msg.param4,
            msg.param5,
            msg.param6,
            msg.param7,
        )
        self._command(msg, msg.command, params, msg.confirmation)

    def _on_command_int(self, msg: Any) -> None:
        params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y, msg.z)
        self._command(msg, msg.command, params, 0)

    def _command(self, msg: Any, command: int, params: tuple, confirmation: int) -> None:
        self.log["commands"].append(
            [
                round(self.now(), 6),
                command,
                [round(float(p), 4) for p in params],
                confirmation,
                msg.get_srcSystem(),
                msg.get_srcComponent(),
            ]
        )
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if command == MAV_CMD_DO_SET_MODE:
            self._set_mode(params, src)
        elif command == MAV_CMD_DO_GRIPPER:
            self._gripper(params, src)
        elif command == MAV_CMD_SET_MESSAGE_INTERVAL:
            ok = self.telemetry.set_interval(int(params[0]), float(params[1]))
            self._ack(command, MAV_RESULT_ACCEPTED if ok else MAV_RESULT_FAILED, src)
        elif command == MAV_CMD_REQUEST_MESSAGE:
            ok = self.telemetry.send(self.mav, int(params[0]), self._view())
            self._ack(command, MAV_RESULT_ACCEPTED if ok else MAV_RESULT_FAILED, src)
        elif command == MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            self.telemetry.send(self.mav, tm.AUTOPILOT_VERSION, self._view())
            self._ack(command, MAV_RESULT_ACCEPTED, src)
        else:
            self._ack(command, MAV_RESULT_UNSUPPORTED, src)

    def _set_mode(self, params: tuple, src: tuple[int, int]) -> None:
        name = self.autopilot.modes.mode_of_command(*params[:3])
        before = self.autopilot.mode
        result = self.autopilot.request_mode(self.now(), name, self.x)
        if self.autopilot.mode != before:
            self.event("mode", mode=self.autopilot.mode, was=before, by="command")
        else:
            self.event("mode_request", mode=name, result=result)
        self._ack(MAV_CMD_DO_SET_MODE, result, src)

    def _gripper(self, params: tuple, src: tuple[int, int]) -> None:
        """DO_GRIPPER as PX4's payload_deliverer or ArduPilot's AP_Gripper answers it."""
        px4 = self.config.stack == PX4
        enabled = self.autopilot.params["PD_GRIPPER_EN" if px4 else "GRIP_ENABLE"]
        release = int(round(params[1])) == GRIPPER_ACTION_RELEASE
        if not enabled or not release:
            self._ack(MAV_CMD_DO_GRIPPER, MAV_RESULT_FAILED, src, gripper=True)
            return
        now, opened = self.now(), self.payload.opened_at
        if not px4:
            self.payload.open(now)
            self._ack(MAV_CMD_DO_GRIPPER, MAV_RESULT_ACCEPTED, src, gripper=True)
        elif opened is not None and now < opened + float(self.autopilot.params["PD_GRIPPER_TO"]):
            self._ack(MAV_CMD_DO_GRIPPER, MAV_RESULT_TEMPORARILY_REJECTED, src, gripper=True)
        elif opened is not None:
            self._ack(MAV_CMD_DO_GRIPPER, MAV_RESULT_ACCEPTED, src, gripper=True)
        else:
            self.payload.open(now)
            self._ack(MAV_CMD_DO_GRIPPER, MAV_RESULT_IN_PROGRESS, src, gripper=True)
            timeout = float(self.autopilot.params["PD_GRIPPER_TO"])
            self._ack(MAV_CMD_DO_GRIPPER, MAV_RESULT_ACCEPTED, src, gripper=True, after=timeout)
        self.event("gripper", opened_at=self.payload.opened_at)

    def _ack(
        self,
        command: int,
        result: int,
        src: tuple[int, int],
        gripper: bool = False,
        after: float = 0.0,
    ) -> None:
        if gripper and self._drop_gripper_ack():
            self.log["acks"].append([round(self.now(), 6), command, result, "dropped"])
            return
        at = self.now() + after + self.config.faults.ack_delay_s
        progress = 255 if result == MAV_RESULT_IN_PROGRESS else 0
        self.pending_acks.append((at, command, result, progress, src[0], src[1]))

    def _drop_gripper_ack(self) -> bool:
        drop = self.config.faults.drop_gripper_acks
        if drop < 0 or self.gripper_acks_dropped < drop:
            self.gripper_acks_dropped += 1
            return True
        return False

    def _on_param_request_read(self, msg: Any) -> None:
        names = list(self.autopilot.params)
        name = (
            msg.param_id
            if msg.param_index < 0
            else (names + [""])[min(msg.param_index, len(names))]
        )
        if name in self.autopilot.params:
            self._send_param(name, names.index(name), len(names))

    def _on_param_request_list(self, msg: Any) -> None:
        names = list(self.autopilot.params)
        for i, name in enumerate(names):
            self._send_param(name, i, len(names))

    def _send_param(self, name: str, index: int, count: int) -> None:
        """PARAM_VALUE; PX4 copies integers bytewise into the float, ArduPilot casts them
        (PX4 ``mavlink_parameters.cpp``; MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_*)."""
        value = self.autopilot.params[name]
        if name in INTEGER_PARAMETERS:
            kind, number = MAV_PARAM_TYPE_INT32, int(value)
            if self.config.stack == PX4:
                encoded = float(np.frombuffer(np.int32(number).tobytes(), dtype=np.float32)[0])
            else:
                encoded = float(number)
        else:
            kind, encoded = MAV_PARAM_TYPE_REAL32, float(value)
        if self.fault_active("downlink_loss_s"):
            return
        self.mav.param_value_send(name.encode(), encoded, kind, count, index)

    # --- the vehicle ----------------------------------------------------------------

    def _physics(self) -> None:
        dt = self.config.physics_dt_s
        wall = self.now()
        while self.sim_time + dt <= wall:
            self._step(dt)
            self.sim_time += dt

    def _step(self, dt: float) -> None:
        now = self.sim_time
        sp, failsafe = self.autopilot.active(now, self.x)
        if failsafe is not None:
            before = self.autopilot.mode
            self.autopilot.enter(now, failsafe, self.x)
            self.event("mode", mode=failsafe, was=before, by="failsafe")
        command = self.controller.command(sp, self.x, self.autopilot.limits(), self.mass_kg, dt)
        self.thrust_n = command.thrust_n
        self.x = self.model(self.x, command, dt, self.mass_kg, self._wind(now), self.airframe)
        if self.payload.update(now, self.x, self.config.ground_down_m):
            self.event(
                "payload_released",
                state=self.payload.release_state,
                landing_ned=self.payload.landing_ned,
                landing_time=self.payload.landing_time,
            )
        if now >= self._next_track:
            self._next_track = now + TRACK_INTERVAL_S
            self.log["track"].append(
                [
                    round(now, 4),
                    *(round(float(v), 4) for v in self.x[:6]),
                    round(self.mass_kg, 4),
                    round(self.thrust_n, 3),
                    self.autopilot.mode,
                ]
            )

    def _wind(self, now: float) -> np.ndarray:
        c = self.config
        b = math.radians(c.wind_from_bearing_deg)
        wind = -c.wind_speed_mps * np.array([math.cos(b), math.sin(b), 0.0])
        gust, entered = c.faults.gust, self.autopilot.flight_mode_entered
        if gust is not None and entered is not None:
            s = (now - entered - gust.start_s) / gust.duration_s
            if 0.0 <= s <= 1.0:
                g = math.radians(gust.from_bearing_deg)
                speed = 0.5 * gust.peak_mps * (1.0 - math.cos(2.0 * math.pi * s))
                wind = wind - speed * np.array([math.cos(g), math.sin(g), 0.0])
                if "gust" not in self._fault_logged:
                    self._fault_logged.add("gust")
                    self.event("fault", name="gust", onset=entered + gust.start_s)
        return wind

    # --- what leaves -----------------------------------------------------------------

    def _view(self) -> tm.View:
        roll, pitch = euler_angles(self.x[6:8], self.yaw)
        base = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MAV_MODE_FLAG_SAFETY_ARMED | 16 | 8
        c = self.config
        return tm.View(
            time_s=self.now(),
            x=self.x.copy(),
            yaw_rad=self.yaw,
            roll_rad=roll,
            pitch_rad=pitch,
            custom_mode=self.autopilot.modes.custom_mode(self.autopilot.mode),
            base_mode=base,
            thrust_fraction=self.thrust_n / c.max_thrust_n,
            estimator_ok=not self.fault_active("estimator_fault_s"),
            origin=(c.origin_lat_deg, c.origin_lon_deg, c.origin_alt_amsl_m),
        )

    def _send_due(self) -> None:
        if self.fault_active("downlink_loss_s"):
            self.pending_acks = []
            return
        now = self.now()
        ready = [a for a in self.pending_acks if a[0] <= now]
        self.pending_acks = [a for a in self.pending_acks if a[0] > now]
        for _, command, result, progress, system, component in ready:
            self.mav.command_ack_send(command, result, progress, 0, system, component)
            self.log["acks"].append([round(now, 6), command, result, "sent"])
        due = self.telemetry.due(now)
        if due and self.link.mav is not None and self._peer_known():
            view = self._view()
            for msg_id in due:
                self.telemetry.send(self.mav, msg_id, view)

    def _peer_known(self) -> bool:
        """udpin learns where to send from the first packet; until then nothing leaves."""
        return not self.config.url.startswith("udpin:") or bool(getattr(self.link, "clients", True))

    def _write_log(self) -> None:
        p = self.payload
        self.log["payload"] = {
            "opened_at": p.opened_at,
            "left_at": p.left_at,
            "release_state": p.release_state,
            "landing_ned": p.landing_ned,
            "landing_time": p.landing_time,
        }
        self.log["flight_mode_entered"] = self.autopilot.flight_mode_entered
        if self.config.log_path:
            Path(self.config.log_path).write_text(json.dumps(self.log))
