"""What a scenario becomes for the OCP: its problem shape and its parameter values."""

from __future__ import annotations

from planner.airspace.wind_profile import profile_kind, profile_values
from planner.model.environment import terrain_gradient, unit_vector, wind_velocity
from planner.model.fire_zone import zone_of
from planner.model.release import release_intervals
from planner.model.scenario import Nodes, Scenario
from planner.ocp.layout import ProblemShape
from planner.ocp.parameters import OcpParameters
from planner.terrain.site import PROFILE_SAMPLES


def sweep_nodes(nodes: Nodes) -> Nodes:
    """Mesh of the heading sweep: half the requested nodes (at least 12/3/12). It ranks the
    basins as the full mesh does; coarser meshes (10 approach nodes) do not."""
    return Nodes(
        approach=max(nodes.approach // 2, min(nodes.approach, 12)),
        release=max(nodes.release // 2, min(nodes.release, 3)),
        recovery=max(nodes.recovery // 2, min(nodes.recovery, 12)),
    )


def shape_for(scenario: Scenario, nodes: Nodes, heading_free: bool) -> ProblemShape:
    """The problem shape of ``scenario`` on mesh ``nodes``: with the stuck-payload branch
    when its safety asks for it (``safety.failsafe = "stuck_payload"``), the envelope
    bounds of eqs. 3-5 for the conventional drop (``scenario.within_envelope``) and the
    plume keep-out when the fire zone asks for it (``fire_zone.keep_out``); over a DEM
    (``scenario.site``) a fixed heading's problem carries the ground's profile; a wind
    profile's model is the shape's too (its numbers are parameters)."""
    release = scenario.payload.release
    return ProblemShape(
        release_model=release.model,
        approach=nodes.approach,
        release=release_intervals(release, nodes.release),
        recovery=nodes.recovery,
        heading_free=heading_free,
        failsafe=scenario.safety.stuck_payload,
        envelope=scenario.within_envelope,
        keep_out=scenario.fire_zone.keep_out,
        terrain_samples=0 if scenario.site is None or heading_free else PROFILE_SAMPLES,
        wind_profile=profile_kind(scenario.environment.wind.profile),
        obstacle_polygons=obstacle_slots(scenario, heading_free)[0],
        obstacle_segments=obstacle_slots(scenario, heading_free)[1],
    )


def obstacle_slots(scenario: Scenario, heading_free: bool) -> tuple[int, int]:
    """(polygons, segments): the obstacles a fixed heading's problem carries
    (``scenario.airspace``)."""
    if scenario.airspace is None or heading_free:
        return 0, 0
    polygons, segments = scenario.airspace.slots(scenario.start.distance_m)
    return polygons, segments


def scenario_values(
    scenario: Scenario,
    heading_xy: tuple[float, float] | None = None,
    window_deg: tuple[float, float] | None = None,
    start_state: tuple[float, ...] | None = None,
) -> OcpParameters[float]:
    """The parameters of the compiled problem for one scenario (:class:`OcpParameters`):
    at the fixed heading ``heading_xy``, or for a free heading in ``window_deg``, from the
    scenario's start or from a measured ``start_state``; over a DEM a fixed heading's
    ground profile (:meth:`planner.terrain.site.Site.profile`)."""
    v, p, s = scenario.vehicle, scenario.payload, scenario.start
    we, wn = wind_velocity(scenario.environment.wind)
    ge, gn = terrain_gradient(scenario.environment.terrain)
    zone = zone_of(scenario)
    heading_e, heading_n = heading_xy if heading_xy is not None else (0.0, 0.0)
    window = window_normals(*window_deg) if window_deg is not None else (0.0, 0.0, 0.0, 0.0)
    values = OcpParameters(
        m_uav=v.mass_kg,
        m_pyld=p.mass_kg,
        f_usable=v.usable_thrust_n,
        k_drag=v.drag_k_kg_per_m,
        k_theta=v.pitch_gain_per_s,
        wind_e=we,
        wind_n=wn,
        grad_e=ge,
        grad_n=gn,
        px0=-s.distance_m,
        vx0=s.speed_mps,
        pz0=s.altitude_m,
        vz0=0.0,
        theta0=0.0,
        theta0_is_equilibrium=1.0,
        h_min=scenario.constraints.min_clearance_m,
        w_t=scenario.weights.time,
        w_pz=scenario.weights.release_altitude,
        w_vx=scenario.weights.release_speed,
        aim_centroid=1.0 if p.release.aim == "centroid" else 0.0,
        heading_e=heading_e,
        heading_n=heading_n,
        window_a_e=window[0],
        window_a_n=window[1],
        window_b_e=window[2],
        window_b_n=window[3],
        zone_radius=zone.radius_m,
        plume_height=zone.plume_height_m,
        f_min=v.min_thrust_n,
        pitch_rate_max=v.max_pitch_rate_rad_s,
        drag_vector=1.0 if v.drag_model == "vector" else 0.0,
        release=p.release.parameter_values(),
        terrain=None
        if scenario.site is None or heading_xy is None
        else scenario.site.profile(heading_xy, s.distance_m),
        wind_profile=profile_values(scenario.environment.wind.profile),
        airspace=None
        if scenario.airspace is None or heading_xy is None
        else scenario.airspace.corridor(heading_xy, s.distance_m),
    )
    return values if start_state is None else values.with_start(start_state)


def window_normals(lo_deg: float, hi_deg: float) -> tuple[float, float, float, float]:
    """Normals n_a, n_b (east, north each) with n . x_T >= 0 for x_T clockwise of lo and
    anticlockwise of hi: a free heading's window."""
    ae, an = unit_vector(lo_deg)
    be, bn = unit_vector(hi_deg)
    # Rotating lo by +90 degrees (clockwise on the compass) and hi by -90 degrees.
    return an, -ae, -bn, be


def fixed_durations(scenario: Scenario) -> dict[str, float] | None:
    """Stage durations the release model fixes (the pump's m_pyld / flow, eq. 9), or None."""
    duration = scenario.payload.release.fixed_duration_s(scenario.payload.mass_kg)
    return None if duration is None else {"release": duration}
