"""The OpenAPI ``200`` of the trajectory export: each format's media type and an example.

A client (or a fuzzer checking ``Content-Type``) reads from the document which
media type each ``format`` answers in; the examples are the first lines of real
exports of a small plan (a target at 50 N 14 E, relative heights).
"""

from __future__ import annotations

import json
from typing import Any

EXAMPLES = {
    "json": '{"samples": [{"t_s": 0.0, "stage": "approach", "position_m": [-40.0, 0.0, 25.0], '
    '"velocity_mps": [0.0, 0.0, 0.0], "pitch_rad": 0.0, "pitch_ref_rad": 1.570796, '
    '"thrust_n": 17.514545, "mass_kg": 3.87, "event": null}], "geodetic": false, "geoid": null}',
    "csv": "t_s,stage,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,pitch_rad,pitch_ref_rad,thrust_n,mass_kg,"
    "event\n0.0,approach,-40.0,-0.0,25.0,0.0,0.0,-0.0,-0.0,1.570796,17.514545,3.87,\n",
    "mrs": "-40.0,-0.0,25.0,0.0\n-39.97001,-0.0,24.887166,0.0\n",
    "px4": "t_s,n_m,e_m,d_m,vn_mps,ve_mps,vd_mps,yaw_rad,thrust_n,event\n"
    "0.0,-0.0,-40.0,-25.0,0.0,0.0,0.0,1.570796,17.514545,\n",
    "qgc": '{"fileType": "Plan", "groundStation": "firedrop", "version": 1, '
    '"mission": {"items": [], "firmwareType": 12, "vehicleType": 13}}',
    "px4_setpoints": "timestamp_us,stage,event,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,ax_mps2,ay_mps2,"
    "az_mps2,jerk_x_mps3,jerk_y_mps3,jerk_z_mps3,yaw_rad,yawspeed_radps,type_mask\n"
    "0,approach,,-0.0,-40.0,-25.0,0.0,0.0,0.0,0.0,0.276589,5.291987,nan,nan,nan,1.570796,0.0,0\n",
    "ardupilot_guided": "time_boot_ms,stage,event,coordinate_frame,type_mask,x,y,z,vx,vy,vz,"
    "afx,afy,afz,yaw,yaw_rate\n"
    "0.0,approach,,1,0,-0.0,-40.0,-25.0,0.0,0.0,0.0,0.0,0.276589,5.291987,1.570796,0.0\n",
    "px4_params": "# firedrop plan 3f2c...: parameters for PX4 v1.15, Offboard "
    "(TrajectorySetpoint)\n# Vehicle-Id Component-Id Name Value Type\n"
    "1\t1\tMPC_TILTMAX_AIR\t89.000000\t9\n",
    "ardupilot_params": "# firedrop plan 3f2c...: parameters for ArduPilot Copter 4.5, GUIDED "
    "(SET_POSITION_TARGET_LOCAL_NED)\nANGLE_MAX,8000\n",
    "mrs_meta": '{"dt_s": 0.2, "samples": 24, "events": [{"event": "release", "time_s": 2.31, '
    '"sample": 11.55}]}',
    "ardupilot_waypoints": "QGC WPL 110\n"
    "0\t1\t0\t16\t0\t0\t0\t0\t49.999999999\t13.999442113\t254.219\t1\n"
    "1\t0\t3\t22\t0\t0\t0\t90\t49.999999999\t13.999442113\t25\t1\n",
}
"""The first lines of each format's export (``format=<key>``)."""


def export_content(media_types: dict[str, str]) -> dict[str, Any]:
    """The ``content`` of the export's 200: per media type (without its charset), the
    formats that answer in it, each with its example."""
    content: dict[str, Any] = {}
    for format, media_type in media_types.items():
        bare = media_type.split(";")[0].strip()
        json_like = bare == "application/json"
        entry = content.setdefault(
            bare, {"schema": {"type": "object"} if json_like else {"type": "string"}}
        )
        example = EXAMPLES[format]
        entry.setdefault("examples", {})[format] = {
            "summary": f"format={format}",
            "value": json.loads(example) if json_like else example,
        }
    return content


def export_description(media_types: dict[str, str]) -> str:
    """The 200's description: which formats answer in which media type."""
    groups: dict[str, list[str]] = {}
    for format, media_type in media_types.items():
        groups.setdefault(media_type.split(";")[0].strip(), []).append(format)
    listed = "; ".join(f"{media} ({', '.join(formats)})" for media, formats in groups.items())
    return f"The export, in its format's media type (UTF-8): {listed}"
