"""The executor's side of the link: its heartbeat, what it hears, what it sends, the tlog.

One object over a pymavlink connection: :meth:`pump` reads everything that has
arrived into the :class:`VehicleState` (and COMMAND_ACKs into the command
tracker), sends the executor's HEARTBEAT when due (``heartbeat_hz``, MAV_TYPE
ONBOARD_CONTROLLER or GCS, MAV_AUTOPILOT_INVALID, MAVLink 2), and writes both
directions to the tlog. Nothing here blocks.
"""

from __future__ import annotations

import math
import select
import socket
import time
from collections import deque
from collections.abc import Callable
from typing import Any

from flight.mavlink.connection import connect
from flight.mavlink.options import ROLES, FlyOptions
from flight.mavlink.reference import Setpoint
from flight.mavlink.tlog import Tlog
from flight.mavlink.vehicle_state import VehicleState

SENT_KEPT = 256
"""Setpoints kept with their times: a few seconds at the executor's rate, more than the
link timeout that makes a position too old to judge."""

MAV_AUTOPILOT_INVALID = 8
MAV_STATE_ACTIVE = 4
MAV_FRAME_LOCAL_NED = 1
VEHICLE_COMPONENT = 1
FLOOD_GAP_S = 0.1
"""Reads that caught up for this long end a flood; a shorter lull (a flood's bursts) does not."""
"""MAV_COMP_ID_AUTOPILOT1: the component an autopilot's heartbeat comes from."""


MAVLINK_MIN_FRAME = 8
"""The parser's first need: MAVLink 1's header (6 bytes) and its CRC (pymavlink's start)."""


class Link:
    """The executor's MAVLink connection to one vehicle."""

    def __init__(
        self, url: str, options: FlyOptions, clock: Callable[[], float] = time.monotonic
    ) -> None:
        self.system_id, self.component_id = options.ids(None)
        self.connection = connect(url, self.system_id, self.component_id)
        self.mav_type = ROLES[options.role][0]
        self.heartbeat_interval = 1.0 / options.heartbeat_hz
        self.clock = clock
        self.state = VehicleState()
        self.tlog = Tlog(options.tlog) if options.tlog else None
        if self.tlog is not None:
            self.tlog.attach(self.connection)
        self.on_ack: Callable[[Any, float], None] | None = None
        self.heartbeats_sent: list[float] = []
        self.setpoints_sent = 0
        self.last_sent: Setpoint | None = None
        self.sent: deque[tuple[float, Setpoint]] = deque(maxlen=SENT_KEPT)
        """The last setpoints sent, with when (the clock's time), oldest first."""
        self.started = clock()
        self.received = 0
        self.flooded_since: float | None = None
        self.behind_at = -math.inf

    @property
    def target(self) -> tuple[int, int]:
        return self.state.system_id or 1, self.state.component_id or VEHICLE_COMPONENT

    def pump(self, budget_s: float = math.inf) -> None:
        """Read what has arrived, for at most ``budget_s`` (the rest waits for the next
        call, so that a flood cannot stop the executor's loop), send the heartbeat when due.
        :attr:`flooded_since` is when reads began to run out of budget, None once a call
        has read everything and none ran out for :data:`FLOOD_GAP_S`."""
        now = self.clock()
        if not self.heartbeats_sent or now - self.heartbeats_sent[-1] >= self.heartbeat_interval:
            self.connection.mav.heartbeat_send(
                self.mav_type, MAV_AUTOPILOT_INVALID, 0, 0, MAV_STATE_ACTIVE
            )
            self.heartbeats_sent.append(now)
        while True:
            if self.clock() - now > budget_s:
                if self.flooded_since is None or now - self.behind_at > FLOOD_GAP_S:
                    self.flooded_since = now
                self.behind_at = now
                return
            msg = self.connection.recv_msg()
            if msg is None and self._udp_socket() is not None:
                self._drop_partial_frame()
                if self._datagram_waiting():
                    continue  # A datagram with no whole message in it (noise): read on.
            if msg is None:
                if now - self.behind_at > FLOOD_GAP_S:
                    self.flooded_since = None
                return
            self.received += 1
            kind = msg.get_type()
            if kind == "BAD_DATA":
                continue
            if self.tlog is not None:
                self.tlog.write(msg)
            self._adopt(msg, kind)
            self.state.update(msg, now)
            if kind == "COMMAND_ACK" and self.on_ack is not None and self._from_vehicle(msg):
                self.on_ack(msg, now)

    def _datagram_waiting(self) -> bool:
        """Whether a UDP link's socket has another datagram: pymavlink's UDP ``recv_msg``
        reads one datagram a call and answers None when it held no whole message, so
        noise on the link would otherwise end each read early and let a backlog grow."""
        port = self._udp_socket()
        if port is None:
            return False  # A serial link's recv_msg reads on until no byte is left.
        readable, _, _ = select.select([port], [], [], 0.0)
        return bool(readable)

    def _udp_socket(self) -> socket.socket | None:
        port = getattr(self.connection, "port", None)
        return port if isinstance(port, socket.socket) else None

    def _drop_partial_frame(self) -> None:
        """Forget a frame a UDP datagram began and did not finish: MAVLink over UDP sends
        whole frames, so its bytes are noise, and kept they would swallow the next
        datagram's messages into a frame that fails its CRC (a heartbeat lost)."""
        mav = self.connection.mav
        if mav.buf_len() > 0:
            mav.buf, mav.buf_index = bytearray(), 0
            mav.expected_length = MAVLINK_MIN_FRAME

    def _adopt(self, msg: Any, kind: str) -> None:
        """The first autopilot heartbeat names the vehicle (its system and component)."""
        if kind != "HEARTBEAT" or self.state.system_id is not None:
            return
        if msg.autopilot == MAV_AUTOPILOT_INVALID or msg.type in (6, 18):
            return
        self.state.system_id, self.state.component_id = msg.get_srcSystem(), msg.get_srcComponent()
        self.state.autopilot = int(msg.autopilot)

    def _from_vehicle(self, msg: Any) -> bool:
        return msg.get_srcSystem() == self.state.system_id

    def send_setpoint(self, sp: Setpoint) -> None:
        """One SET_POSITION_TARGET_LOCAL_NED (MAV_FRAME_LOCAL_NED)."""
        boot_ms = int((self.clock() - self.started) * 1e3) & 0xFFFFFFFF
        self.connection.mav.set_position_target_local_ned_send(
            boot_ms, *self.target, MAV_FRAME_LOCAL_NED, sp.type_mask, *sp.fields()
        )
        self.setpoints_sent += 1
        self.last_sent = sp
        self.sent.append((self.clock(), sp))

    def sent_at(self, t: float) -> Setpoint | None:
        """The setpoint the vehicle was given at time ``t``: the last one sent by then (None
        before any kept). A position heard at ``t`` is judged against it, not against the
        newest, which has moved on by the age of what was heard."""
        for when, sp in reversed(self.sent):
            if when <= t:
                return sp
        return None

    def request_message(self, message_id: int) -> None:
        """MAV_CMD_REQUEST_MESSAGE (512), unacknowledged here: the message itself answers."""
        self.connection.mav.command_long_send(*self.target, 512, 0, message_id, 0, 0, 0, 0, 0, 0)

    def set_interval(self, message_id: int, hz: float) -> None:
        """MAV_CMD_SET_MESSAGE_INTERVAL (511): the vehicle streams ``message_id`` at ``hz``."""
        interval_us = 1e6 / hz
        self.connection.mav.command_long_send(
            *self.target, 511, 0, message_id, interval_us, 0, 0, 0, 0, 0
        )

    def request_param(self, name: str) -> None:
        self.connection.mav.param_request_read_send(*self.target, name.encode(), -1)

    def close(self) -> None:
        if self.tlog is not None:
            self.tlog.close()
        self.connection.close()
