"""What a simulated vehicle is: its stack, airframe, EKF origin, start, parameters and faults.

Plain dataclasses that travel as JSON (the simulator runs as its own process).
Parameter defaults are the stacks' own (PX4 v1.15, ArduPilot Copter 4.5; see
:mod:`flight.stacks.limits` for the sources); :func:`dive_ready` sets what a
plan needs, beyond a stack's documented range if the plan needs it (a stock
vehicle refuses such values: the executor's limit check says so).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from flight.mavlink.modes import PX4

PX4_DEFAULTS: dict[str, float] = {
    "MPC_TILTMAX_AIR": 45.0,
    "MPC_XY_VEL_MAX": 12.0,
    "MPC_Z_VEL_MAX_UP": 3.0,
    "MPC_Z_VEL_MAX_DN": 1.5,
    "MPC_ACC_HOR_MAX": 5.0,
    "MPC_JERK_MAX": 8.0,
    "MPC_THR_MIN": 0.12,
    "MPC_THR_MAX": 1.0,
    "MPC_THR_XY_MARG": 0.3,
    "MC_PITCHRATE_MAX": 220.0,
    "PD_GRIPPER_EN": 0,
    "PD_GRIPPER_TO": 3.0,
    "COM_OF_LOSS_T": 1.0,
}
"""PX4 v1.15 defaults (``multicopter_position_control_limits_params.yaml``,
``multicopter_position_control_params.yaml`` MPC_THR_XY_MARG, ``mc_att_control_params.c``
MC_PITCHRATE_MAX (stored, not flown: the plan keeps below it),
``payload_deliverer/module.yaml``, ``commander/commander_params.yaml``)."""

ARDUPILOT_DEFAULTS: dict[str, float] = {
    "ANGLE_MAX": 3000,
    "WPNAV_SPEED": 1000.0,
    "WPNAV_SPEED_UP": 250.0,
    "WPNAV_SPEED_DN": 150.0,
    "WPNAV_ACCEL": 250.0,
    "WPNAV_ACCEL_Z": 100.0,
    "PSC_JERK_XY": 5.0,
    "PSC_JERK_Z": 5.0,
    "PSC_ANGLE_MAX": 0.0,
    "GRIP_ENABLE": 0,
    "GUID_TIMEOUT": 3.0,
    "MOT_SPIN_MIN": 0.15,
    "ATC_RATE_P_MAX": 0.0,
    "ATC_THR_MIX_MAX": 0.5,
}
"""ArduPilot Copter 4.5 defaults (``ArduCopter/Parameters.cpp``, ``AC_WPNav.cpp``,
``AC_PosControl.cpp``, ``AP_Gripper``, ``AP_Motors_Class.cpp`` MOT_SPIN_MIN,
``AC_AttitudeControl.cpp`` ATC_RATE_P_MAX and ``AC_AttitudeControl_Multi.cpp``
ATC_THR_MIX_MAX: stored, not flown)."""

INTEGER_PARAMETERS = {"PD_GRIPPER_EN", "GRIP_ENABLE", "ANGLE_MAX"}


@dataclass
class Gust:
    """A (1 - cos) gust: ``peak_mps`` from ``from_bearing_deg``, ``start_s`` after the mode
    switch, over ``duration_s``."""

    peak_mps: float = 4.0
    from_bearing_deg: float = 0.0
    start_s: float = 1.0
    duration_s: float = 1.0


@dataclass
class Faults:
    """What goes wrong; times are seconds after the vehicle entered the executor's mode.

    refuse_mode: DO_SET_MODE to OFFBOARD/GUIDED refused. ack_delay_s: every COMMAND_ACK
    late by this. drop_gripper_acks: the first N DO_GRIPPER ACKs never sent (-1: none
    ever). stuck_gripper: the gripper opens but the payload stays. downlink_loss_s: from
    then on the vehicle sends nothing. uplink_loss_s: from then on it hears nothing.
    estimator_fault_s: from then on the estimator reports a GPS glitch, no absolute
    position. gust: one gust.
    """

    refuse_mode: bool = False
    ack_delay_s: float = 0.0
    drop_gripper_acks: int = 0
    stuck_gripper: bool = False
    downlink_loss_s: float | None = None
    uplink_loss_s: float | None = None
    estimator_fault_s: float | None = None
    gust: Gust | None = None


@dataclass
class SimConfig:
    """One simulated vehicle (JSON: :meth:`load`, :meth:`dump`)."""

    stack: str = PX4
    url: str = "udpin:127.0.0.1:14540"
    system_id: int = 1
    component_id: int = 1
    origin_lat_deg: float = 47.0
    origin_lon_deg: float = 8.0
    origin_alt_amsl_m: float = 400.0
    start_ned_m: list[float] = field(default_factory=lambda: [0.0, 0.0, -25.0])
    ground_down_m: float = 0.0
    yaw_deg: float = 0.0
    mode: str = ""
    vehicle_mass_kg: float = 3.02
    payload_mass_kg: float = 0.85
    max_thrust_n: float = 51.0
    drag_k_kg_per_m: float = 0.17
    pitch_gain_per_s: float = 4.0
    gripper_latency_s: float = 0.02
    wind_speed_mps: float = 0.0
    wind_from_bearing_deg: float = 0.0
    telemetry_hz: float = 50.0
    physics_dt_s: float = 0.002
    max_run_s: float = 120.0
    params: dict[str, float] = field(default_factory=dict)
    faults: Faults = field(default_factory=Faults)
    log_path: str = ""

    def parameters(self) -> dict[str, float]:
        """The stack's defaults with :attr:`params` over them."""
        base = PX4_DEFAULTS if self.stack == PX4 else ARDUPILOT_DEFAULTS
        return {**base, **self.params}

    def dump(self, path: Path | str) -> None:
        Path(path).write_text(json.dumps(asdict(self), indent=1))

    @classmethod
    def load(cls, path: Path | str) -> SimConfig:
        data = json.loads(Path(path).read_text())
        faults = dict(data.pop("faults", None) or {})
        gust = faults.pop("gust", None)
        known = {f.name for f in fields(cls)}
        config = cls(**{k: v for k, v in data.items() if k in known})
        config.faults = Faults(**faults, gust=Gust(**gust) if gust else None)
        return config


def dive_ready(plan: dict[str, Any], stack: str, margin: float = 1.2) -> dict[str, float]:
    """Parameters with which ``stack`` flies ``plan`` uncapped: each limit the plan's need
    times ``margin`` (at least the default; within the documented range where that holds
    the need), the gripper enabled; the thrust floor as low as the plan needs (with
    airmode)."""
    limits = plan["flight_stack_limits"][stack]
    out: dict[str, float] = {}
    for row in limits["parameters"]:
        name = row["name"]
        if name in ("GRIP_ENABLE", "PD_GRIPPER_EN"):
            out[name] = 1
        elif name == "ATC_THR_MIX_MAX":
            out[name] = row["default"]  # the mixer's share, not a floor on the thrust
        elif row.get("bound") == "floor":
            # As low as the plan needs: MPC_THR_MIN's own description allows 0 with airmode
            # (MC_AIRMODE keeps the torque authority), below its documented 0.05.
            out[name] = min(row["default"], row["needed"])
        elif row["caps_setpoints"] and name != "PSC_ANGLE_MAX":
            value = row["needed"] * margin
            top = row.get("range_max")
            if top is not None and top >= row["needed"]:
                value = min(value, top)
            out[name] = max(row["default"], round(value, 3))
    out["GRIP_ENABLE" if stack != PX4 else "PD_GRIPPER_EN"] = 1
    return out


def for_plan(
    plan: dict[str, Any],
    stack: str,
    url: str,
    origin_offset_m: tuple[float, float, float] = (-70.0, -70.0, -3.0),
    ready: bool = True,
) -> SimConfig:
    """A vehicle hovering at ``plan``'s start, its EKF origin ``origin_offset_m`` (north,
    east, up) from the target (the default about 100 m away and 3 m below it), the ground
    level through the target, the plan's airframe and wind, ``dive_ready`` parameters."""
    import pymap3d

    from flight.mavlink.frames import LocalFrame, Origin, target_amsl_m

    target = plan["request"]["target"]
    amsl = target_amsl_m(target)
    n, e, u = origin_offset_m
    lat, lon, alt = pymap3d.ned2geodetic(
        n, e, -u, float(target["lat_deg"]), float(target["lon_deg"]), amsl
    )
    origin = Origin(float(lat), float(lon), float(alt))
    from flight.mavlink.frames import target_ned_m

    frame = LocalFrame(target_ned_m(target, origin))
    start = frame.to_local(plan["trajectory"][0]["position_m"])
    vehicle = plan["request"]["vehicle"]
    wind = plan["request"]["environment"]["wind"]
    return SimConfig(
        stack=stack,
        url=url,
        origin_lat_deg=origin.lat_deg,
        origin_lon_deg=origin.lon_deg,
        origin_alt_amsl_m=origin.alt_amsl_m,
        start_ned_m=[float(v) for v in start],
        ground_down_m=float(frame.target_ned[2]),
        yaw_deg=float(plan["heading_deg"]),
        vehicle_mass_kg=float(vehicle["mass_kg"]),
        payload_mass_kg=float(plan["request"]["payload"]["mass_kg"]),
        max_thrust_n=float(vehicle["max_thrust_n"]),
        drag_k_kg_per_m=float(vehicle["drag_k_kg_per_m"]),
        pitch_gain_per_s=float(vehicle["pitch_gain_per_s"]),
        wind_speed_mps=float(wind["speed_mps"]),
        wind_from_bearing_deg=float(wind["from_bearing_deg"]),
        params=dive_ready(plan, stack) if ready else {},
    )
