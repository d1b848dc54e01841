"""The re-flight's step maths: one interval of the planned controls flown by fine RK4 steps.

:func:`flight_step` is the CasADi function of one interval (16 RK4 steps in the truth
model of :mod:`planner.model.airframe`, the release model integrated as its ODE, the
wind uniform or a profile's); :mod:`planner.compiled.flights` caches it as C and chains
it over a plan's intervals. The maths lives apart from that caching so that the
compiled steps' key (:data:`planner.compiled.codegen.FLIGHT_MODULES`) changes only when
what they compute does: an edit of the cache's code alone moved the key and left every
plan's re-flight on CasADi's VM until the libraries were compiled again (bench/README.md,
issue 39).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np

from planner.airspace.wind_profile import profile_size, profile_wind
from planner.model.airframe import (
    FlownVehicle,
    planar_derivative,
    thrust_response,
    timed_rk4_step,
)
from planner.model.dynamics import drag_forces, plane_air, vertical_drag
from planner.model.environment import in_plane
from planner.model.release import ReleaseModel, release_model_class

TOLERANCE = 1e-10
SAMPLES_PER_INTERVAL = 4
FINE_STEPS = 4
"""RK4 steps between two samples: 16 per shooting interval, against the plan's one."""
INTEGRATORS: dict[str, tuple[str, dict[str, Any]]] = {
    # The reference the tests hold "rk" to: variable order and step, tight tolerances.
    "cvodes": (
        "cvodes",
        {
            "abstol": TOLERANCE,
            "reltol": TOLERANCE,
            "linear_multistep_method": "adams",
            "nonlinear_solver_iteration": "functional",
            "max_num_steps": 20000,
        },
    ),
}

# Per-interval inputs of every flight function, in order; the release model's
# own parameters follow (:func:`_inputs`). ``thrust`` is the total thrust commanded (N);
# the last five are the truth model's (:class:`planner.model.airframe.FlownVehicle`).
_BASE_INPUTS = (
    "theta_ref",
    "thrust",
    "dt",
    "releasing",
    "drop",
    "m_uav",
    "k_drag",
    "k_theta",
    "wind_along",
    "wind_vertical",
    "wind_across",
    "drag_vector",
    "motor_time_constant_s",
    "authority_thrust_n",
    "pitch_rate_max",
)
STATE_ROWS = 7
"""z = (X, payload aboard, the motors' actual thrust)."""


PROFILE_INPUTS = (
    "heading_e",
    "heading_n",
    "grad_e",
    "grad_n",
    "ground_0",
    "ground_slope",
    "reference_e",
    "reference_n",
)
"""With a wind profile, after the release model's parameters: x_T and the terrain's gradient
r (the wind is parallel to the terrain, eq. 2's w), and the ground under the interval,
``ground_0 + ground_slope p_x`` (the plane's exactly; a DEM's line fitted over the
interval's planned p_x), that the height above it gives the wind, and a law's wind at
its reference height (east, north); then the profile's numbers (``profile_0``...)."""


def flight_inputs(release: type[ReleaseModel], wind_profile: str = "") -> tuple[str, ...]:
    """The inputs q of the flight function of ``release`` (and of a wind profile's
    model, planner.airspace.wind_profile ``profile_kind``), in order."""
    if not wind_profile:
        return _BASE_INPUTS + release.parameters
    values = tuple(f"profile_{i}" for i in range(profile_size(wind_profile)))
    return _BASE_INPUTS + release.parameters + PROFILE_INPUTS + values


def _flight_wind(par: dict[str, Any], wind_profile: str) -> Callable[[list], tuple[Any, Any, Any]]:
    """x -> the wind (along, across, vertical) at state x: the inputs' uniform wind, or the
    profile's at x's height above the interval's ground."""
    uniform = (par["wind_along"], par["wind_across"], par["wind_vertical"])
    if not wind_profile:
        return lambda x: uniform
    values = [par[f"profile_{i}"] for i in range(profile_size(wind_profile))]
    heading, gradient = (par["heading_e"], par["heading_n"]), (par["grad_e"], par["grad_n"])

    def wind(x: list) -> tuple[Any, Any, Any]:
        height = x[2] - par["ground_0"] - par["ground_slope"] * x[0]
        reference = (par["reference_e"], par["reference_n"])
        plane = in_plane(profile_wind(wind_profile, values, reference, height), gradient, heading)
        return (plane.wind_along, plane.wind_across, plane.wind_vertical)

    return wind


def _flight_rhs(
    release: type[ReleaseModel], q: ca.SX, wind_profile: str = ""
) -> Callable[[list, Any], list]:
    """(z without the thrust, the thrust) -> dz/ds: the truth model's flight over one
    interval in time normalised to it (s in [0, 1]), the release model as its ODE."""
    par = {name: q[i] for i, name in enumerate(flight_inputs(release, wind_profile))}
    flown = FlownVehicle(
        par["drag_vector"],
        par["motor_time_constant_s"],
        par["authority_thrust_n"],
        par["pitch_rate_max"],
    )
    wind_of = _flight_wind(par, wind_profile)

    def rhs(z: list, thrust: Any) -> list:
        x = z[:5]
        wind = wind_of(x)
        payload = ca.fmax(z[5], 0.0)
        mass = par["m_uav"] + payload
        k, k_theta = par["k_drag"], par["k_theta"]
        dx = planar_derivative(x, par["theta_ref"], thrust, mass, k, k_theta, wind, flown)
        # Eq. 11's felt gravity: the in-plane thrust of the truth model and its drag.
        drag_y = drag_forces(k, plane_air(x[1], x[3], *wind), flown.drag_vector)[1]
        in_plane = ca.sqrt(ca.fmax(thrust * thrust - drag_y * drag_y, 0.0))
        drag_z = vertical_drag(k, x, *wind, flown.drag_vector)
        rate = release.flight_rate({**par, "drag_vertical": drag_z}, x, in_plane, mass, payload)
        dm = -ca.if_else(z[5] > 1e-12, par["releasing"] * rate, 0.0)
        return [d * par["dt"] for d in [*dx, dm]]

    return rhs


def _interval_start(z: ca.SX, q: ca.SX) -> list:
    """z at the interval's start: a mass step (eq. 8) drops its share of the payload, and
    with no motor lag the thrust is the command at once."""
    command, tau = q[_BASE_INPUTS.index("thrust")], q[_BASE_INPUTS.index("motor_time_constant_s")]
    drop = q[_BASE_INPUTS.index("drop")]
    thrust = ca.if_else(tau > 0.0, z[6], command)
    return [*(z[i] for i in range(5)), z[5] * (1.0 - drop), thrust]


def flight_step(release_model: str, method: str, wind_profile: str = "") -> ca.Function:
    """One interval: (z, q) -> (z at its end, z at the samples)."""
    release = release_model_class(release_model)
    z = ca.SX.sym("z", STATE_ROWS)
    q = ca.SX.sym("q", len(flight_inputs(release, wind_profile)))
    rhs = _flight_rhs(release, q, wind_profile)
    command = q[_BASE_INPUTS.index("thrust")]
    tau, dt = q[_BASE_INPUTS.index("motor_time_constant_s")], q[_BASE_INPUTS.index("dt")]
    if method == "rk":
        # Plain SX RK4 steps rather than CasADi's "rk" integrator: the same arithmetic,
        # and it can be generated as C (planner.compiled.codegen). The motor's thrust is
        # its lag's exact solution over each step, so a step longer than tau stays exact.
        state = _interval_start(z, q)
        h = 1.0 / (SAMPLES_PER_INTERVAL * FINE_STEPS)
        samples = []
        for _ in range(SAMPLES_PER_INTERVAL):
            for _ in range(FINE_STEPS):
                start = state[6]

                def timed(v, s, start=start):
                    return rhs(v, thrust_response(start, command, s * dt, tau))

                state = [*timed_rk4_step(timed, state[:6], h), state[6]]
                state[6] = thrust_response(start, command, h * dt, tau)
            samples.append(ca.vertcat(*state))
        out = ca.horzcat(*samples)
        return ca.Function(flight_key(release_model, wind_profile), [z, q], [out[:, -1], out])
    grid = list(np.linspace(0.0, 1.0, SAMPLES_PER_INTERVAL + 1)[1:])
    plugin, options = INTEGRATORS[method]
    lag = ca.if_else(tau > 0.0, (command - z[6]) / ca.fmax(tau, 1e-12), 0.0) * dt
    ode = ca.vertcat(*rhs([z[i] for i in range(6)], z[6]), lag)
    integrator = ca.integrator(
        f"flight_{release_model}", plugin, {"x": z, "p": q, "ode": ode}, 0.0, grid, options
    )
    Z = ca.MX.sym("z", STATE_ROWS)
    Q = ca.MX.sym("q", len(flight_inputs(release, wind_profile)))
    start = ca.Function("start", [z, q], [ca.vertcat(*_interval_start(z, q))])
    flown = integrator(x0=start(Z, Q), p=Q)["xf"]
    return ca.Function("flight_step", [Z, Q], [flown[:, -1], flown])


def flight_key(release_model: str, wind_profile: str = "") -> str:
    """The cache key of a release model's compiled flight step (its function's name), in a
    wind profile of model ``wind_profile`` ("": the uniform wind)."""
    return f"flight_{release_model}" + (f"_wind{wind_profile}" if wind_profile else "")
