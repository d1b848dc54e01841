"""A telemetry log (``.tlog``) of both directions, as MAVProxy and QGroundControl write it.

Each record is a big-endian uint64 of microseconds since the Unix epoch followed
by the MAVLink packet as it went over the wire: pymavlink's ``mavlogfile`` reads it
back (``mavutil.mavlink_connection(path)``), and so do MAVExplorer and QGC.
"""

from __future__ import annotations

import struct
import time
from pathlib import Path
from typing import Any, BinaryIO


class Tlog:
    """Appends every message sent and received on a pymavlink connection."""

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)
        self._file: BinaryIO | None = self.path.open("wb")
        self.records = 0

    def write(self, msg: Any) -> None:
        if self._file is None or msg.get_type() == "BAD_DATA":
            return
        self._file.write(struct.pack(">Q", int(time.time() * 1e6)) + bytes(msg.get_msgbuf()))
        self.records += 1

    def attach(self, connection: Any) -> None:
        """Log what ``connection`` sends (its send callback); received messages are
        written by whoever reads them (:meth:`write`)."""
        connection.mav.set_send_callback(lambda msg: self.write(msg))

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
