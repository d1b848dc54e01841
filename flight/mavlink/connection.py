"""A MAVLink 2 connection in pymavlink's URL form, with settable, valid system and component ids.

pymavlink picks the wire protocol when its dialect is loaded: ``MAVLINK20`` in
the environment selects MAVLink 2 (``pymavlink/mavutil.py`` ``set_dialect``),
so :func:`mavutil` sets it and loads the ``ardupilotmega`` dialect (a superset
of ``common`` that also holds ArduPilot's EKF_STATUS_REPORT) before any
connection is made. Every message sent then has MAVLink 2 framing (magic 0xFD).
"""

from __future__ import annotations

import os
import re
from typing import Any

URL_FORMS = (
    "udpin:HOST:PORT, udpout:HOST:PORT, udp:HOST:PORT, tcp:HOST:PORT, tcpin:HOST:PORT, /dev/..."
)
_NETWORK = re.compile(r"^(udpin|udpout|udp|udpbcast|tcp|tcpin):([^:]+):(\d{1,5})$")
_SERIAL = re.compile(r"^(/dev/\S+|COM\d+)(,\d+)?$")

MAV_COMP_ID_ALL = 0
"""Component 0 addresses every component: never a sender's id (MAVLink's MAV_COMPONENT)."""


class LinkError(ValueError):
    """A connection that cannot be opened or used: the words say what to change."""


def mavutil() -> Any:
    """pymavlink's ``mavutil`` with MAVLink 2 framing and the ``ardupilotmega`` dialect."""
    os.environ["MAVLINK20"] = "1"
    from pymavlink import mavutil as loaded

    if loaded.mavlink.WIRE_PROTOCOL_VERSION != "2.0" or loaded.current_dialect != "ardupilotmega":
        loaded.set_dialect("ardupilotmega")
    return loaded


def check_url(url: str) -> str:
    """``url`` if it is one of pymavlink's connection forms, else a :class:`LinkError`."""
    match = _NETWORK.match(url)
    if match:
        if not 1 <= int(match.group(3)) <= 65535:
            raise LinkError(f"{url!r}: the port must be 1-65535")
        return url
    if _SERIAL.match(url):
        return url
    raise LinkError(f"{url!r} is not a MAVLink connection URL; use one of {URL_FORMS}")


def check_ids(system_id: int, component_id: int) -> None:
    """MAVLink ids are 1-255; component 0 is the broadcast address, never a sender."""
    if not 1 <= system_id <= 255:
        raise LinkError(f"system id {system_id} is outside 1-255")
    if not 1 <= component_id <= 255:
        raise LinkError(
            f"component id {component_id} is outside 1-255 (0 is MAV_COMP_ID_ALL, the "
            "broadcast address): use 191 (onboard computer) or 190 (ground station)"
        )


def connect(url: str, system_id: int, component_id: int) -> Any:
    """An open pymavlink connection that sends as ``system_id``/``component_id``."""
    check_url(url)
    check_ids(system_id, component_id)
    mu = mavutil()
    try:
        connection = mu.mavlink_connection(
            url,
            source_system=system_id,
            source_component=component_id,
            dialect="ardupilotmega",
            autoreconnect=False,
        )
    except OSError as exc:
        raise LinkError(f"cannot open {url}: {exc.strerror or exc}") from None
    connection.mav.WIRE_PROTOCOL_VERSION = "2.0"
    return connection
