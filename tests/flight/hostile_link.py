"""A UDP relay between the executor and the simulated vehicle that spoils the vehicle's side.

The executor sends to :attr:`HostileLink.url`; the relay passes its datagrams to the
vehicle and the vehicle's back, and on the way back it can add garbage datagrams
(random bytes, some starting with MAVLink 2's magic), flood the executor with valid
MAVLink from the vehicle's own ids, drop every COMMAND_ACK, or slip in one
LOCAL_POSITION_NED whose position is NaN. What it did is counted in :attr:`sent`.
"""

from __future__ import annotations

import math
import os
import random
import select
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Any

from flight.mavlink.connection import mavutil

MAVLINK2_MAGIC = 0xFD
COMMAND_ACK_ID = 77


@dataclass
class Spoil:
    """What the relay does to the vehicle's side (times in seconds after the first datagram)."""

    garbage_hz: float = 0.0
    flood_from_s: float | None = None
    drop_acks: bool = False
    nan_position_at_s: float | None = None


@dataclass
class Counts:
    relayed: int = 0
    garbage: int = 0
    acks_dropped: int = 0
    nan_positions: int = 0
    errors: list[str] = field(default_factory=list)


def _message_id(datagram: bytes) -> int | None:
    if len(datagram) >= 10 and datagram[0] == MAVLINK2_MAGIC:
        return int.from_bytes(datagram[7:10], "little")
    if len(datagram) >= 6 and datagram[0] == 0xFE:
        return datagram[5]
    return None


class HostileLink:
    """The relay on a free loopback port, in a thread of its own; a context manager."""

    def __init__(self, vehicle_port: int, spoil: Spoil, system_id: int = 1) -> None:
        self.vehicle = ("127.0.0.1", vehicle_port)
        self.spoil = spoil
        self.sent = Counts()
        self.to_executor = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.to_executor.bind(("127.0.0.1", 0))
        self.to_vehicle = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.to_vehicle.bind(("127.0.0.1", 0))
        self.url = f"udpout:127.0.0.1:{self.to_executor.getsockname()[1]}"
        self.executor: tuple[str, int] | None = None
        self.encoder = mavutil().mavlink.MAVLink(None, srcSystem=system_id, srcComponent=1)
        self.random = random.Random(38)
        self.stopping = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.flooder = threading.Thread(target=self._flood, daemon=True)

    def __enter__(self) -> HostileLink:
        self.thread.start()
        self.flooder.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        self.stopping.set()
        self.thread.join(5)
        self.flooder.join(5)
        self.to_executor.close()
        self.to_vehicle.close()

    def _run(self) -> None:
        started: float | None = None
        next_garbage = 0.0
        while not self.stopping.is_set():
            ready, _, _ = select.select([self.to_executor, self.to_vehicle], [], [], 0.005)
            for sock in ready:
                data, sender = sock.recvfrom(65536)
                if sock is self.to_executor:
                    self.executor = sender
                    self.to_vehicle.sendto(data, self.vehicle)
                    started = started or time.monotonic()
                else:
                    self._back(data)
            if started is None or self.executor is None:
                continue
            now = time.monotonic() - started
            if self.spoil.garbage_hz and now >= next_garbage:
                next_garbage = now + 1.0 / self.spoil.garbage_hz
                self._send(self._garbage())
                self.sent.garbage += 1
            nan_at = self.spoil.nan_position_at_s
            if nan_at is not None and now >= nan_at and not self.sent.nan_positions:
                nan = math.nan
                msg = self.encoder.local_position_ned_encode(0, nan, nan, nan, 0.0, 0.0, 0.0)
                self._send(msg.pack(self.encoder))
                self.sent.nan_positions += 1

    def _back(self, data: bytes) -> None:
        if self.spoil.drop_acks and _message_id(data) == COMMAND_ACK_ID:
            self.sent.acks_dropped += 1
            return
        self._send(data)
        self.sent.relayed += 1

    def _send(self, data: bytes) -> None:
        if self.executor is not None:
            try:
                self.to_executor.sendto(data, self.executor)
            except OSError as exc:  # The executor's socket gone: the flight is over.
                self.sent.errors.append(str(exc))

    def _garbage(self) -> bytes:
        size = self.random.randint(1, 300)
        body = os.urandom(size)
        if self.random.random() < 0.5:  # A header that promises a frame, then noise.
            body = bytes([MAVLINK2_MAGIC, self.random.randint(0, 255), 0, 0, 0, 1, 1]) + body
        return body

    def _flood(self) -> None:
        """Valid messages from the vehicle's own ids (the executor's filter keeps them),
        STATUSTEXT and SYSTEM_TIME, as fast as a process of its own sends them."""
        begin = self.spoil.flood_from_s
        if begin is None:
            return
        while not self.stopping.is_set() and self.executor is None:
            time.sleep(0.01)
        if self.stopping.wait(begin) or self.executor is None:
            return
        frames = [
            self.encoder.statustext_encode(6, b"flood" * 10).pack(self.encoder),
            self.encoder.system_time_encode(0, 0).pack(self.encoder),
        ]
        host, port = self.executor
        script = (
            "import socket, sys\n"
            "s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)\n"
            "frames = [bytes.fromhex(h) for h in sys.argv[3:]]\n"
            "while True:\n"
            "    for f in frames:\n"
            "        try: s.sendto(f, (sys.argv[1], int(sys.argv[2])))\n"
            "        except OSError: pass\n"
        )
        flooder = subprocess.Popen(
            [sys.executable, "-c", script, host, str(port), *(f.hex() for f in frames)]
        )
        try:
            self.stopping.wait()
        finally:
            flooder.kill()
            flooder.wait()
