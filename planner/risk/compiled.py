"""The Monte Carlo's step loop compiled: :func:`fly_steps` does what the numpy loop of
:mod:`planner.risk.simulate` does, for every column over a range of steps in one call
(:func:`planner.sim.kernel.fly_columns`; this module packs a ``Run`` into its arrays and
back; ``run`` and ``tracking`` are that module's ``Run`` and ``Tracking``, typed ``Any``
here so that the import runs one way only).

:func:`covers` is the one place that says when it applies: the terrain plane, the uniform
wind, no obstacles, and the truth model's numbers plain numbers. Everything else flies
the numpy reference, which stays the definition.
"""

from __future__ import annotations

import math
import os
import time
from typing import Any

import numpy as np

from planner.risk.draws import NOISE_BANK
from planner.risk.recovery import Tail
from planner.sim.grid import RECOVERY_LIMIT_S, RECOVERY_STEP_S, StepGrid
from planner.sim.tracker import TrackerWeights, riccati_compiled
from schemas import DEFAULT_RISK_SAMPLES

ENGINE_ENV = "FIREDROP_MC_ENGINE"
"""Set to ``numpy`` to fly every Monte Carlo with the numpy reference (default: compiled
where :func:`covers` says so)."""


def _kernels() -> Any:
    """planner.sim.kernel, imported at the first Monte Carlo: numba's import (~0.16 s) is
    then not part of every ``import planner`` (the CLI, the service's start)."""
    from planner.sim import kernel

    return kernel


def covers(grid: StepGrid) -> bool:
    """Whether the compiled loop flies ``grid``: terrain plane, uniform wind, no obstacles,
    plain-number truth model, and not switched off by ``FIREDROP_MC_ENGINE=numpy``."""
    flown = grid.flown
    plain = all(
        isinstance(v, float | int)
        for v in (
            flown.drag_vector,
            flown.motor_time_constant_s,
            flown.authority_thrust_n,
            flown.pitch_rate_max,
        )
    )
    return (
        plain and grid.ground is None and grid.wind is None and not grid.obstacles and engine_on()
    )


def engine_on() -> bool:
    """Whether compiled code may run at all (``FIREDROP_MC_ENGINE`` not ``numpy``): the
    step loop where :func:`covers` says so, the tracker's Riccati sweep always."""
    return os.environ.get(ENGINE_ENV, "compiled") != "numpy"


def fly_steps(run: Any, steps: range, tracking: Any, path: list | None, gusts: np.ndarray) -> None:
    """Steps ``steps`` of ``run`` (as :func:`planner.risk.simulate._fly_steps`), compiled;
    ``gusts`` (M, 3, samples) at the steps' starts."""
    if steps.step != 1:
        raise ValueError(f"the compiled loop flies consecutive steps, not step {steps.step}")
    k0, k1 = steps.start, max(steps.stop, steps.start)
    if k1 == k0:
        return
    grid, cols, law = run.grid, run.cols, run.law
    n = cols.count
    zs = np.ascontiguousarray(np.stack([run.z, run.z_prev]), dtype=float)
    book = np.vstack(
        [run.min_clearance, run.aboard, run.parcels, run.prediction, run.release_time]
    ).astype(float)
    caught = np.ascontiguousarray(run.caught, dtype=float)
    clear_out = np.empty((k1 - k0, n))
    path_out = np.empty((k1 - k0 if path is not None else 0, 9, n))
    work = np.empty((16, n))  # the kernel's scratch: it allocates nothing itself
    kernel: Any = _kernels().fly_columns  # numba's Dispatcher types no arguments
    kernel(k0, k1, *_grid_arrays(grid), _scalars(grid, tracking), _flown(grid),
         np.asarray(cols.sample, dtype=np.int64), np.asarray(cols.trigger, dtype=np.int64),
         _column_arrays(grid, cols, law), np.ascontiguousarray(gusts, dtype=float),
         *_tracking_arrays(cols, tracking), law.gradual, *_law_arrays(law),
         zs, caught, book, clear_out, path_out, path is not None, work)  # fmt: skip
    run.z, run.z_prev, run.caught = zs[0], zs[1], caught
    run.min_clearance, run.aboard, run.parcels = book[0], book[1], book[2:5]
    run.prediction, run.release_time = book[5], book[6]
    run.clearances.extend(clear_out)
    if path is not None:
        path.extend(path_out)


def level_off(grid: StepGrid, cols: Any, z: np.ndarray, aboard: np.ndarray, least: np.ndarray):
    """:func:`planner.risk.recovery.level_off` compiled (where :func:`covers` the grid):
    every column after t_f until it is safe or touches the terrain."""
    steps = math.floor(RECOVERY_LIMIT_S / RECOVERY_STEP_S + 1e-9)
    starts = [grid.final_time]
    for _ in range(steps):  # the reference's clock: t += step, in this order
        starts.append(starts[-1] + RECOVERY_STEP_S)
    scal = np.array(
        [grid.plane.rise, grid.side_slope, grid.levelling_thrust, grid.lateral_force[-1]]
        + [RECOVERY_STEP_S],
        dtype=float,
    )
    least = np.array(least, dtype=float)
    out = np.empty((steps, cols.count))
    touched = np.empty(cols.count, dtype=bool)
    kernel: Any = _kernels().level_off_columns
    used = kernel(
        np.ascontiguousarray(z, dtype=float), _vector(cols.vehicle_mass + aboard), least, scal,
        _flown(grid), np.asarray(cols.sample, dtype=np.int64), _column_arrays(grid, cols, None),
        _vector(cols.draws.knot_times), np.ascontiguousarray(cols.draws.gusts, dtype=float),
        _vector(starts[:-1]), out, touched,
    )  # fmt: skip
    return Tail(least, touched, np.array(starts[1 : used + 1]), out[:used])


def _grid_arrays(grid: StepGrid) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    u = np.vstack([grid.theta_ref, grid.thrust_in_plane, grid.lateral_force]).astype(float)
    return _vector(grid.times), _vector(grid.dt), u


def _vector(values: Any) -> np.ndarray:
    """A contiguous float64 array: the one layout the kernel is compiled for."""
    return np.ascontiguousarray(values, dtype=float)


def _scalars(grid: StepGrid, tracking: Any) -> np.ndarray:
    """rise, side slope, t_rel, aim, the tracker's thrust limit, floor, k_p, k_d."""
    aim = limit = kp = kd = 0.0
    if tracking is not None:
        aim, limit = tracking.aim_px, tracking.thrust_limit
        kp, kd = tracking.gains.lateral_kp, tracking.gains.lateral_kd
    values = (grid.plane.rise, grid.side_slope, grid.release_time, aim, limit, grid.min_thrust)
    return np.array([*values, kp, kd], dtype=float)


def _flown(grid: StepGrid) -> tuple[float, float, float, float]:
    f = grid.flown
    return (
        float(f.drag_vector),
        float(f.motor_time_constant_s),
        float(f.authority_thrust_n),
        float(f.pitch_rate_max),
    )


def _column_arrays(grid: StepGrid, cols: Any, law: Any) -> np.ndarray:
    """(13, C): the uniform wind + its error (3), k, K_theta, thrust scale, vehicle and
    payload mass, release delay, the outflow's time scale (floored), the bias (3)."""
    p, e = grid.plane, cols.wind_error
    wind = [p.wind_along + e[0], p.wind_across + e[1], p.wind_vertical + e[2]]
    a = cols.airframe
    scale = (
        np.maximum(law.time_scale(cols.payload_mass, law.planned_payload_kg), 1e-12)
        if law is not None and law.gradual
        else np.ones(cols.count)
    )
    rows = [*wind, a.drag_k, a.pitch_gain, a.thrust_scale, cols.vehicle_mass]
    rows += [cols.payload_mass, cols.release_delay, scale, *cols.bias]
    return np.vstack(np.broadcast_arrays(*rows)).astype(float)


def _tracking_arrays(cols: Any, tracking: Any) -> tuple:
    """The estimate's noise (6, M+1, S) and (nominal, nominal_u, gains, nominal_mass);
    placeholders of the same types for the open loop (one compiled signature)."""
    if tracking is None:
        track = (np.zeros((1, 5)), np.zeros((2, 1)), np.zeros((1, 2, 5)), np.zeros(1))
        return np.zeros((6, 1, 1)), track, False
    noise = np.ascontiguousarray(cols.draws.navigation_noise, dtype=float)
    track = (
        np.ascontiguousarray(tracking.nominal, dtype=float),
        np.ascontiguousarray(tracking.nominal_u, dtype=float),
        np.ascontiguousarray(tracking.gains.in_plane, dtype=float),
        np.ascontiguousarray(tracking.nominal_mass, dtype=float),
    )
    return noise, track, True


def _law_arrays(law: Any) -> tuple[np.ndarray, np.ndarray]:
    return _vector(law.elapsed_s), _vector(law.share_left)


WARM_NOISE_ROWS = 200
"""Steps + 1 of the closed loop's grid the warm-up draws noise for: a default plan's 121-181
(later plans extend the bank as they need)."""
DEFAULT_SEED = 1
"""schemas.RiskSettings' default seed."""


def warm_up() -> float:
    """Compile (or load from the cache) the kernels for the types every flight passes, with
    one column over one step, and draw the default seed's navigation noise
    (:data:`WARM_NOISE_ROWS` rows of schemas.DEFAULT_RISK_SAMPLES); returns the seconds it
    took (the service's first plan then does not pay it)."""
    started = time.perf_counter()
    NOISE_BANK.normals(np.random.SeedSequence(DEFAULT_SEED), DEFAULT_RISK_SAMPLES, WARM_NOISE_ROWS)
    one, (_, track, _) = np.ones(1), _tracking_arrays(None, None)
    kernel: Any = _kernels().fly_columns
    kernel(0, 1, np.array([0.0, 0.1]), np.array([0.1]), np.ones((3, 1)), np.ones(8),
           (1.0, 0.025, 1.0, 1.0), np.zeros(1, np.int64), np.ones(1, np.int64), np.ones((13, 1)),
           np.zeros((1, 3, 1)), np.zeros((6, 1, 1)), track, True, True, one, one,
           np.ones((2, 9, 1)), np.full((6, 1), np.nan), np.ones((7, 1)), np.empty((1, 1)),
           np.empty((1, 9, 1)), True, np.empty((16, 1)))  # fmt: skip
    tail: Any = _kernels().level_off_columns
    tail(np.ones((9, 1)), np.ones(1), np.ones(1), np.ones(5), (1.0, 0.025, 1.0, 1.0),
         np.zeros(1, np.int64), np.ones((13, 1)), np.array([0.0, 1.0]), np.zeros((3, 2, 1)),
         np.zeros(1), np.empty((1, 1)), np.empty(1, dtype=bool))  # fmt: skip
    riccati_compiled(np.eye(5)[None], np.ones((1, 5, 2)), np.ones(1), TrackerWeights())
    return time.perf_counter() - started
