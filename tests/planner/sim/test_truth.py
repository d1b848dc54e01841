"""The truth model's parts against their closed forms, and with every part off the plan's own
model (planner/model/airframe.py, planner/sim/truth.py)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.model.airframe import (
    NO_RATE_LIMIT,
    FlownVehicle,
    TruthModel,
    authority,
    pitch_rate,
    thrust_response,
)
from planner.model.constants import GRAVITY_MPS2
from planner.model.dynamics import drag_forces, state_derivative
from planner.model.vehicle import Vehicle
from planner.sim.plane import Air, Airframe, Command
from planner.sim.truth import derivative, initial_state, step

OFF = FlownVehicle(0.0, 0.0, 0.0, NO_RATE_LIMIT)
"""Every part off, eq. 13's per-axis drag: the planning model."""


def _fly(flown, z, command, seconds, dt, mass=3.87, k=0.17, k_theta=4.0, wind=(0.0, 0.0, 0.0)):
    n = z.shape[1]
    airframe = Airframe(np.full(n, k), np.full(n, k_theta), np.ones(n))
    air = Air(*(np.full(n, w) for w in wind))
    for _ in range(round(seconds / dt)):
        z = step(z, dt, command, airframe, np.full(n, 1.0 / mass), air, flown)
    return z


def _command(theta_ref, thrust, n=1):
    return Command(np.full(n, theta_ref), np.full(n, thrust), np.zeros(n))


@settings(max_examples=30, deadline=None)
@given(
    start=st.floats(0.0, 50.0),
    command=st.floats(0.0, 50.0),
    tau=st.floats(0.005, 0.2),
    # Not below 1 us: _fly flies round(seconds / dt) steps of at least 1 ns, none for less.
    seconds=st.just(0.0) | st.floats(1e-6, 1.0),
)
def test_the_motors_follow_their_command_by_the_first_order_lag(start, command, tau, seconds):
    exact = command + (start - command) * math.exp(-seconds / tau)
    assert thrust_response(start, command, seconds, tau, ops=np) == pytest.approx(exact)
    # One long step or ten short ones: the lag is integrated exactly, whatever the step.
    flown = FlownVehicle(0.0, tau, 0.0, NO_RATE_LIMIT)
    z = initial_state(np.zeros(5), 0.0, start, 1)
    once = _fly(flown, z, _command(0.0, command), seconds, max(seconds, 1e-9))
    tenth = _fly(flown, z, _command(0.0, command), seconds, max(seconds / 10, 1e-9))
    assert once[8, 0] == pytest.approx(exact, abs=1e-9)
    assert tenth[8, 0] == pytest.approx(exact, abs=1e-9)


def test_no_lag_gives_the_command_at_once():
    assert thrust_response(5.0, 30.0, 0.0, 0.0, ops=np) == 30.0
    z = _fly(OFF, initial_state(np.zeros(5), 0.0, 5.0, 1), _command(0.0, 30.0), 0.02, 0.02)
    assert z[8, 0] == 30.0


def test_the_pitch_rate_saturates_at_its_limit_then_closes_as_eq_6():
    # From level to theta_ref = 1.4 rad at K_theta = 4: eq. 6 asks 5.6 rad/s, the limit
    # gives 3.84 rad/s (220 deg/s) until K_theta (theta_ref - theta) falls below it.
    k_theta, limit, target = 4.0, math.radians(220.0), 1.4
    flown = FlownVehicle(0.0, 0.0, 0.0, limit)
    saturated_until = (target - limit / k_theta) / limit
    z = initial_state(np.zeros(5), 0.0, 40.0, 1)
    z = _fly(flown, z, _command(target, 40.0), 0.1, 0.001)
    assert z[4, 0] == pytest.approx(limit * 0.1, rel=1e-6)  # on the limit: a ramp
    z = _fly(flown, z, _command(target, 40.0), 0.4 - 0.1, 0.001)
    # Past the saturation, eq. 6's exponential from theta_ref - limit / K_theta.
    after = 0.4 - saturated_until
    expected = target - (limit / k_theta) * math.exp(-k_theta * after)
    assert z[4, 0] == pytest.approx(expected, abs=1e-6)


@pytest.mark.parametrize("share", [0.0, 0.25, 0.5, 1.0, 2.0])
def test_attitude_authority_fades_linearly_below_its_thrust(share):
    # F_a = 0.12 x 51 N: at F = share F_a the pitch rate is min(share, 1) of eq. 6's.
    f_a = 0.12 * 51.0
    got = pitch_rate(0.3, 0.0, 4.0, NO_RATE_LIMIT, authority(share * f_a, f_a, ops=np), ops=np)
    assert got == pytest.approx(min(share, 1.0) * 4.0 * 0.3)
    # Off (F_a = 0): full authority, even at no thrust.
    assert authority(0.0, 0.0, ops=np) == 1.0


def test_eq_2_drag_is_the_vector_form_and_eq_13_the_per_axis_one():
    air = [10.0, -3.0, -4.0]  # along, across, vertical airspeed
    speed = math.sqrt(sum(a * a for a in air))
    vector = drag_forces(0.17, air, 1.0, ops=np)
    per_axis = drag_forces(0.17, air, 0.0, ops=np)
    for a, d_vector, d_axis in zip(air, vector, per_axis, strict=True):
        assert d_vector == pytest.approx(0.17 * speed * a, rel=1e-6)
        assert d_axis == pytest.approx(0.17 * a * abs(a))
    # A body falling in still air reaches the same terminal speed in both: sqrt(m g / k).
    z = initial_state(np.zeros(5), 0.0, 0.0, 1)
    flown = FlownVehicle(1.0, 0.0, 0.0, NO_RATE_LIMIT)
    z = _fly(flown, z, _command(0.0, 0.0), 20.0, 0.01, mass=3.0)
    assert -z[3, 0] == pytest.approx(math.sqrt(3.0 * GRAVITY_MPS2 / 0.17), rel=1e-3)


@settings(max_examples=20, deadline=None)
@given(
    vx=st.floats(-15.0, 15.0),
    vz=st.floats(-10.0, 10.0),
    theta=st.floats(-1.5, 1.5),
    theta_ref=st.floats(-1.5, 1.5),
    thrust=st.floats(0.0, 45.0),
    wind_along=st.floats(-6.0, 6.0),
    wind_vertical=st.floats(-1.0, 1.0),
)
def test_with_every_part_off_a_step_is_the_plans_own(
    vx, vz, theta, theta_ref, thrust, wind_along, wind_vertical
):
    # No crosswind, no roll: the truth step is one RK4 step of eq. 13 with eq. 6.
    x = [0.0, vx, 10.0, vz, theta]
    z = initial_state(np.array(x), 0.0, thrust, 1)
    flown = _fly(
        OFF, z, _command(theta_ref, thrust), 0.05, 0.05, wind=(wind_along, 0, wind_vertical)
    )

    def rhs(s):
        return np.array(
            state_derivative(
                list(s), theta_ref, thrust, 3.87, 0.17, 4.0, wind_along, wind_vertical, np
            )
        )

    s = np.array(x)
    k1 = rhs(s)
    k2 = rhs(s + 0.025 * k1)
    k3 = rhs(s + 0.025 * k2)
    k4 = rhs(s + 0.05 * k3)
    expected = s + 0.05 / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(flown[:5, 0], expected, rtol=1e-12, atol=1e-12)


def test_the_planning_model_is_the_truth_model_with_every_part_off():
    vehicle = Vehicle(drag_model="per_axis")
    assert FlownVehicle.of(TruthModel.planning(vehicle), vehicle) == OFF
    default = FlownVehicle.of(TruthModel(), vehicle)
    assert default.drag_vector == 1.0
    assert default.motor_time_constant_s == 0.025
    assert default.authority_thrust_n == pytest.approx(0.12 * 51.0)
    assert default.pitch_rate_max == pytest.approx(math.radians(220.0))


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    vector=st.sampled_from([0.0, 1.0, 0.5]),
    authority_thrust=st.sampled_from([0.0, 9.0]),
)
def test_the_monte_carlos_derivative_is_the_airframes_equations_to_the_bit(
    seed, vector, authority_thrust
):
    # truth.derivative takes shortcuts for eq. 2 and eq. 13 and a plain F_a: the very
    # numbers of the general drag_forces and authority (the Monte Carlo's figures and
    # their seeds stay as they were).
    rng = np.random.default_rng(seed)
    n = 7
    z = rng.normal(0.0, 5.0, (9, n))
    thrust = rng.uniform(0.0, 60.0, n)
    command = Command(rng.normal(0.0, 0.5, n), rng.uniform(0.0, 60.0, n), rng.normal(0.0, 3.0, n))
    airframe = Airframe(
        rng.uniform(0.1, 0.3, n), rng.uniform(3.0, 5.0, n), rng.uniform(0.9, 1.1, n)
    )
    air = Air(*rng.normal(0.0, 4.0, (3, n)))
    inverse_mass = rng.uniform(0.2, 0.3, n)
    flown = FlownVehicle(vector, 0.05, authority_thrust, 2.0)
    got = derivative(z, thrust, command, airframe, inverse_mass, air, flown)
    _, vx, _, vz, theta, _, vy, f_y = z[:8]
    airspeed = [vx - air.along, vy - air.across, vz - air.vertical]
    drag_x, drag_y, drag_z = drag_forces(airframe.drag_k, airspeed, vector, ops=np)
    in_plane = np.sqrt(np.maximum(thrust * thrust - f_y * f_y, 0.0))
    share = authority(thrust, authority_thrust, ops=np)
    gain = airframe.pitch_gain
    expected = np.array(
        [
            vx,
            (in_plane * np.sin(theta) - drag_x) * inverse_mass,
            vz,
            (in_plane * np.cos(theta) - drag_z) * inverse_mass - GRAVITY_MPS2,
            pitch_rate(command.theta_ref, theta, gain, 2.0, share, ops=np),
            vy,
            (f_y - drag_y) * inverse_mass,
            share * gain * (airframe.thrust_scale * command.lateral_force - f_y),
        ]
    )
    assert np.array_equal(got, expected)
