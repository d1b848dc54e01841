"""Per-sample draws of the uncertainty model: the parameters, winds and noises of each flight.

Everything random is drawn here, up front, from one seeded numpy Generator, in
a fixed order, but for the navigation noise: the same seed gives the same flights,
and one sample of a :class:`Draws` (:meth:`Draws.take`) flies alone exactly as it
flies among the others (the loop baseline of bench/risk/bench_risk.py relies on it).

The navigation noise (6 normals per closed-loop step per sample, 540 k of a default
pump plan's 660 k) comes from a stream of its own, a child of the Generator's seed
(:data:`NOISE_STREAM`), drawn step-major: a plan's M+1 rows are the first M+1 rows of
that stream whatever else was drawn, so :data:`NOISE_BANK` keeps them per seed and
sample count and every plan of the same seed (the default 1, the conventional drop's
assessment beside the plan's) reads them instead of drawing them again. A cached read
is the same numbers as a fresh draw (tests/planner/risk/test_draws.py).

Distributions: Gaussian with the model's sigmas, relative ones around 1
(clipped so that no draw is unphysical); the release delay is the mean
latency plus Gaussian jitter, never negative. The mean-wind error is a speed
error along the planned wind and a bearing error; when the planned wind is
weaker than the speed error (a calm plan) its bearing means nothing, and the
error is ``|N(0, sigma)|`` from a uniform bearing instead. The error is
parallel to the terrain, as the wind is (DESIGN.md), so it has the vertical
component r . dw.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from planner.airspace.wind_profile import wind_at
from planner.model.environment import terrain_gradient, wind_velocity
from planner.report.manoeuvre import Manoeuvre
from planner.risk.uncertainty import Uncertainty
from planner.sim.dryden import KNOT_STEP_S, gust_knots
from planner.sim.grid import RECOVERY_LIMIT_S, StepGrid
from planner.sim.profile_air import wind_scale

NAVIGATION_CHANNELS = ("p_x", "v_x", "p_z", "v_z", "p_y", "v_y")


@dataclass(frozen=True)
class Draws:
    """One plan's sampled flights; the last axis of every array is the sample.

    Attributes
    ----------
    thrust_scale, drag_k, pitch_gain : (S,) the airframe (-, kg/m, 1/s).
    vehicle_mass, payload_mass : (S,) m_UAV and m_pyld (kg).
    release_delay : (S,) from the release command to the payload leaving (s).
    wind_error : (3, S) the mean-wind error along, across, vertical (m/s).
    knot_times : (K,) the gust knots (s); gusts : (3, K, S) u, v, w at them (m/s).
    position_bias : (3, S) per-flight navigation offset along, across, vertical (m).
    navigation_noise : (6, M+1, S) white noise of the estimate at each step
        (:data:`NAVIGATION_CHANNELS`); (6, 0, S) when not drawn (open loop).
    wind_scale, wind_rotation : (S,) with a wind profile, each flight's scale of the
        profile's speed and turn of its direction (rad, clockwise); the same draws as the
        uniform wind's speed and bearing errors (:mod:`planner.sim.profile_air`), whose
        ``wind_error`` is then zero. Empty without a profile.
    """

    thrust_scale: np.ndarray
    drag_k: np.ndarray
    pitch_gain: np.ndarray
    vehicle_mass: np.ndarray
    payload_mass: np.ndarray
    release_delay: np.ndarray
    wind_error: np.ndarray
    knot_times: np.ndarray
    gusts: np.ndarray
    position_bias: np.ndarray
    navigation_noise: np.ndarray
    wind_scale: np.ndarray = field(default_factory=lambda: np.zeros(0))
    wind_rotation: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def samples(self) -> int:
        return len(self.thrust_scale)

    def take(self, index: np.ndarray | slice | int) -> Draws:
        """The draws of some samples (an int keeps a sample axis of one)."""
        if isinstance(index, int):
            index = slice(index, index + 1)
        return dataclasses.replace(
            self,
            **{
                f.name: getattr(self, f.name)[..., index]
                for f in dataclasses.fields(self)
                if f.name != "knot_times"
            },
        )


def draw(
    plan: Manoeuvre,
    grid: StepGrid,
    uncertainty: Uncertainty,
    samples: int,
    rng: np.random.Generator,
    navigation: bool = True,
) -> Draws:
    """``samples`` flights of ``plan`` under ``uncertainty``; ``navigation`` draws the
    closed loop's estimate noise too (the open loop needs none)."""
    u, s = uncertainty, samples
    vehicle = plan.scenario.vehicle
    latency, jitter = _release_timing(plan, u)
    thrust = np.clip(1.0 + u.thrust_scale_sigma * rng.standard_normal(s), 0.5, 1.5)
    drag_k = vehicle.drag_k_kg_per_m * np.maximum(
        1.0 + u.drag_k_sigma * rng.standard_normal(s), 0.2
    )
    pitch = vehicle.pitch_gain_per_s * np.maximum(
        1.0 + u.pitch_gain_sigma * rng.standard_normal(s), 0.25
    )
    m_uav = np.maximum(vehicle.mass_kg + u.vehicle_mass_sigma_kg * rng.standard_normal(s), 0.1)
    m_pyld = np.maximum(
        plan.scenario.payload.mass_kg + u.payload_mass_sigma_kg * rng.standard_normal(s), 0.0
    )
    delay = np.maximum(latency + jitter * rng.standard_normal(s), 0.0)
    wind_error, scale, rotation = _wind_error(plan, grid, u, rng, s)
    knot_times = np.arange(0.0, grid.final_time + RECOVERY_LIMIT_S + KNOT_STEP_S, KNOT_STEP_S)
    airspeed, height = _nominal_air(plan, knot_times)
    gusts = gust_knots(
        knot_times,
        airspeed,
        height,
        _wind_20ft(plan, u),
        rng.standard_normal((3, len(knot_times), s)),
        rng.standard_normal((2, s)),
    )
    bias = rng.standard_normal((3, s)) * np.array(
        [[u.position_bias_m], [u.position_bias_m], [u.altitude_bias_m]]
    )
    rows = grid.steps + 1 if navigation else 0
    sigma = np.array([u.position_noise_m, u.velocity_noise_mps] * 3)[:, None, None]
    noise = np.empty((6, rows, s))  # C order: the layout the compiled loop reads
    np.multiply(sigma, navigation_normals(rng, s, rows).transpose(1, 0, 2), out=noise)
    return Draws(
        thrust,
        drag_k,
        pitch,
        m_uav,
        m_pyld,
        delay,
        wind_error,
        knot_times,
        gusts,
        bias,
        noise,
        scale,
        rotation,
    )


def _release_timing(plan: Manoeuvre, u: Uncertainty) -> tuple[float, float]:
    """(latency, jitter) of the plan's release: its actuator's, the pump's start or the
    gripper's (the immediate release's magnet; the bucket's valve is taken alike)."""
    if plan.scenario.payload.release.actuator == "pump":
        return u.pump_start_latency_s, u.pump_start_jitter_s
    return u.gripper_latency_s, u.gripper_jitter_s


def _wind_error(
    plan: Manoeuvre, grid: StepGrid, u: Uncertainty, rng: np.random.Generator, s: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(3, S): the true mean wind minus the planned one, along, across, vertical; with a
    profile zero, and the profile's (S,) scale and turn instead (empty without one)."""
    wind = plan.scenario.environment.wind
    speed_error = u.wind_speed_error_sigma_mps * rng.standard_normal(s)
    bearing_error = np.radians(u.wind_bearing_error_sigma_deg) * rng.standard_normal(s)
    uniform = rng.uniform(0.0, 2.0 * math.pi, s)
    if grid.wind is not None:
        scale = wind_scale(grid.wind, speed_error, u.wind_speed_error_sigma_mps)
        return np.zeros((3, s)), scale, bearing_error
    planned = np.array(wind_velocity(wind))
    if wind.speed_mps < u.wind_speed_error_sigma_mps:
        true = np.abs(speed_error) * -np.array([np.sin(uniform), np.cos(uniform)])
        true = true + planned[:, None]
    else:
        bearing = math.radians(wind.from_bearing_deg) + bearing_error
        true = -(wind.speed_mps + speed_error) * np.array([np.sin(bearing), np.cos(bearing)])
    error = true - planned[:, None]
    east, north = plan.heading_xy
    r_e, r_n = terrain_gradient(plan.scenario.environment.terrain)
    in_plane = np.array(
        [
            error[0] * east + error[1] * north,
            -error[0] * north + error[1] * east,
            error[0] * r_e + error[1] * r_n,
        ]
    )
    return in_plane, np.zeros(0), np.zeros(0)


TWENTY_FEET_M = 6.096
"""The Dryden model's reference height (20 ft)."""


def _wind_20ft(plan: Manoeuvre, u: Uncertainty) -> float:
    """W20 of the Dryden model: as set, or the planned wind with the calm floor."""
    if u.turbulence_wind_20ft_mps is not None:
        return u.turbulence_wind_20ft_mps
    wind = plan.scenario.environment.wind
    if wind.profile is not None:  # the profile's own wind at 20 ft
        return max(float(np.hypot(*wind_at(wind, TWENTY_FEET_M))), u.calm_wind_20ft_mps)
    return max(wind.speed_mps, u.calm_wind_20ft_mps)


def _nominal_air(plan: Manoeuvre, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The plan's airspeed (m/s) and clearance (m) at ``times``, held after t_f."""
    x = plan.states
    plane = plan.air_at(x[:, 0], x[:, 2])
    airspeed = np.hypot(x[:, 1] - plane.wind_along, x[:, 3] - plane.wind_vertical)
    height = x[:, 2] - plan.ground.height_m(x[:, 0])
    return (
        np.interp(times, plan.node_times, airspeed),
        np.interp(times, plan.node_times, height),
    )


NOISE_STREAM = 0x4E4F4953
"""The navigation noise's stream: the child of the draws' SeedSequence with this spawn key
appended (a key no ``SeedSequence.spawn`` of a few children gives)."""
NOISE_BANK_BYTES = 48 * 2**20
"""The most :data:`NOISE_BANK` holds: a default plan's bank is ~5 MB (200 rows of 500
samples); 5000 samples of a long plan (~50 MB) are drawn afresh each time instead."""


class NoiseBank:
    """Standard normals of the navigation noise, (rows, 6, S), per seed and sample count S.

    Rows are drawn step-major from the seed's noise stream and only ever appended, so the
    first ``rows`` are the same numbers however many were drawn before (numpy's Generator
    fills an array in order: two draws of n and m give the draw of n + m). The least
    recently used banks go first past :data:`NOISE_BANK_BYTES`; a lock keeps threads'
    plans from growing one bank twice.
    """

    def __init__(self, budget_bytes: int = NOISE_BANK_BYTES) -> None:
        self.budget_bytes = budget_bytes
        self._lock = threading.Lock()
        self._banks: OrderedDict[tuple, tuple[np.random.Generator, np.ndarray]] = OrderedDict()

    def normals(self, seed: np.random.SeedSequence, samples: int, rows: int) -> np.ndarray:
        """The first ``rows`` rows (rows, 6, samples) of ``seed``'s noise stream, read-only."""
        key, entropy = _key(seed, samples), seed.entropy
        with self._lock:
            stream, bank = self._banks.pop(key, (None, None))
            if stream is None or bank is None:
                child = np.random.SeedSequence(
                    entropy, spawn_key=(*seed.spawn_key, NOISE_STREAM), pool_size=seed.pool_size
                )
                stream, bank = np.random.default_rng(child), np.empty((0, 6, samples))
            if len(bank) < rows:
                more = stream.standard_normal((rows - len(bank), 6, samples))
                bank = np.concatenate([bank, more])
            bank.flags.writeable = False  # shared by every plan of the seed
            if bank.nbytes <= self.budget_bytes:
                self._banks[key] = (stream, bank)
                self._evict()
            return bank[:rows]

    def held(self, seed: np.random.SeedSequence, samples: int) -> int:
        """The rows held of ``seed``'s bank of ``samples`` (0: none)."""
        with self._lock:
            entry = self._banks.get(_key(seed, samples))
            return 0 if entry is None else len(entry[1])

    def clear(self) -> None:
        with self._lock:
            self._banks.clear()

    def _evict(self) -> None:
        while sum(b.nbytes for _, b in self._banks.values()) > self.budget_bytes:
            self._banks.popitem(last=False)


def _key(seed: np.random.SeedSequence, samples: int) -> tuple:
    entropy = seed.entropy
    hashable = tuple(entropy) if isinstance(entropy, list | tuple | np.ndarray) else entropy
    return (hashable, tuple(seed.spawn_key), seed.pool_size, samples)


NOISE_BANK = NoiseBank()
"""The process's banks (module state: every planner of the process shares them)."""


def navigation_normals(rng: np.random.Generator, samples: int, rows: int) -> np.ndarray:
    """(rows, 6, samples) standard normals of the navigation noise of ``rng``'s seed (its
    SeedSequence; where it has none, drawn from ``rng`` itself, step-major alike)."""
    seed = getattr(rng.bit_generator, "seed_seq", None)
    if not isinstance(seed, np.random.SeedSequence):
        return rng.standard_normal((rows, 6, samples))
    return NOISE_BANK.normals(seed, samples, rows)
