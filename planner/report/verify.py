"""Every plan re-flown before anyone flies it.

The planned controls (held over each interval, as planned) are flown again by
an independent fine-step integrator with the release model integrated as the
ODE it is (its :meth:`~planner.model.release.ReleaseModel.flight_rate` and
:meth:`~planner.model.release.ReleaseModel.flight_drops`): the mass step of
eq. 8, the constant flow of eq. 9, and eq. 11 in the mass itself (not the sqrt
substitution of the compiled problem). From that
flight come the payload's impact on the terrain plane and its miss distance,
the minimum clearance and the peak speed.

Then the release-failure check: the same controls with the payload stuck
(full mass to the end), followed by the best a tracker could do (level
attitude, full thrust) until the fall is stopped. The paper's 7th test
crashed in exactly this case. A plan with the stuck-payload branch
(``safety.failsafe = "stuck_payload"``) is checked on that branch instead:
its approach, then from t_rel the branch's own controls, the whole payload
aboard, then level at full thrust.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from planner.compiled import codegen
from planner.compiled.buffered import BufferedFunction
from planner.model.ballistics import landing_along_plane
from planner.model.dynamics import rk4_step, state_derivative
from planner.model.release import RELEASE_MODELS, ReleaseModel, release_model_class
from planner.report.manoeuvre import Manoeuvre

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
DESCRIPTIONS = {
    "rk": f"RK4, {FINE_STEPS * SAMPLES_PER_INTERVAL} steps per shooting interval",
    "cvodes": f"SUNDIALS CVODES, Adams, abstol = reltol = {TOLERANCE:g}",
}
FAILURE_STEP_S = 0.5
FAILURE_STEPS = 30
"""After the plan, the stuck vehicle flies level at full thrust for up to 15 s."""
PATH_STEP_S = 0.05

# Per-interval inputs of every flight function, in order; the release model's
# own parameters follow (:func:`_inputs`).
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
)


def _inputs(release: type[ReleaseModel]) -> tuple[str, ...]:
    """The inputs q of the flight function of ``release``, in order."""
    return _BASE_INPUTS + release.parameters


def _flight_ode(release: type[ReleaseModel]) -> tuple[ca.SX, ca.SX, ca.SX]:
    """(z, q, dz/ds): the flight over one interval in time normalised to it, s in [0, 1]."""
    inputs = _inputs(release)
    z = ca.SX.sym("z", 6)
    q = ca.SX.sym("q", len(inputs))
    par = {name: q[i] for i, name in enumerate(inputs)}
    x = [z[i] for i in range(5)]
    payload = ca.fmax(z[5], 0.0)
    mass = par["m_uav"] + payload
    dx = state_derivative(
        x,
        par["theta_ref"],
        par["thrust"],
        mass,
        par["k_drag"],
        par["k_theta"],
        par["wind_along"],
        par["wind_vertical"],
    )
    rate = release.flight_rate(par, x, par["thrust"], mass, payload)
    dm = -ca.if_else(z[5] > 1e-12, par["releasing"] * rate, 0.0)
    return z, q, ca.vertcat(*dx, dm) * par["dt"]


def _flight_step(release_model: str, method: str) -> ca.Function:
    """One interval: (z, q) -> (z at its end, z at the samples); z = (X, payload mass)."""
    release = release_model_class(release_model)
    z, q, ode = _flight_ode(release)
    # A mass step (eq. 8) drops a share of the payload at the start of its interval.
    drop = q[_BASE_INPUTS.index("drop")]
    if method == "rk":
        # Plain SX RK4 steps rather than CasADi's "rk" integrator: the same
        # arithmetic, and it can be generated as C (planner.compiled.codegen).
        rhs = ca.Function("rhs", [z, q], [ode])
        state = [*(z[i] for i in range(5)), z[5] * (1.0 - drop)]
        h = 1.0 / (SAMPLES_PER_INTERVAL * FINE_STEPS)
        samples = []
        for _ in range(SAMPLES_PER_INTERVAL):
            for _ in range(FINE_STEPS):
                state = rk4_step(lambda v: ca.vertsplit(rhs(ca.vertcat(*v), q)), state, h)
            samples.append(ca.vertcat(*state))
        out = ca.horzcat(*samples)
        return ca.Function(_key(release_model), [z, q], [out[:, -1], out])
    grid = list(np.linspace(0.0, 1.0, SAMPLES_PER_INTERVAL + 1)[1:])
    plugin, options = INTEGRATORS[method]
    integrator = ca.integrator(
        f"flight_{release_model}", plugin, {"x": z, "p": q, "ode": ode}, 0.0, grid, options
    )
    Z = ca.MX.sym("z", 6)
    Q = ca.MX.sym("q", len(_inputs(release)))
    dropped = ca.vertcat(Z[:5], Z[5] * (1.0 - Q[_BASE_INPUTS.index("drop")]))
    flown = integrator(x0=dropped, p=Q)["xf"]
    return ca.Function("flight_step", [Z, Q], [flown[:, -1], flown])


class Flights:
    """Re-flight functions, one per (release model, intervals); build once.

    ``method`` is ``"rk"`` (fixed fine RK4 steps, cheap and deterministic: the
    default) or a key of :data:`INTEGRATORS`. The ``"rk"`` step runs as C when
    :meth:`compile` has cached it (about ten times faster than CasADi's VM).
    """

    def __init__(self, method: str = "rk") -> None:
        self.method = method
        self.description = DESCRIPTIONS[method]
        self._steps: dict[str, ca.Function] = {}
        self._chains: dict[tuple[str, int], BufferedFunction] = {}
        self._on_vm: set[str] = set()  # release models whose step runs on CasADi's VM
        self._watch = codegen.LibraryWatch()

    def step(self, release_model: str) -> ca.Function:
        if release_model not in self._steps:
            library = codegen.cached_library(_key(release_model)) if self.method == "rk" else None
            if library is not None:
                step = ca.external(_key(release_model), str(library))
            else:
                step = _flight_step(release_model, self.method)
                self._on_vm.add(release_model)
            self._steps[release_model] = step
        return self._steps[release_model]

    def chain(self, release_model: str, intervals: int) -> BufferedFunction:
        """(z0, q (inputs x intervals)) -> (z at each interval's end, z at every sample)."""
        if self._watch.changed():
            self._adopt_compiled()
        key = (release_model, intervals)
        if key not in self._chains:
            chain = self.step(release_model).mapaccum("flight", intervals)
            self._chains[key] = BufferedFunction(chain)
        return self._chains[key]

    def _adopt_compiled(self) -> None:
        """Drop the VM steps (and their chains) whose C has been cached since: a background
        compile; they are rebuilt on the library at their next use."""
        if self.method != "rk":
            return
        for model in [m for m in self._on_vm if codegen.cached_library(_key(m)) is not None]:
            self._on_vm.discard(model)
            del self._steps[model]
            for key in [k for k in self._chains if k[0] == model]:
                del self._chains[key]

    @property
    def compiled(self) -> bool:
        """Whether every built-in release model's step is cached as C."""
        return all(codegen.cached_library(_key(m)) is not None for m in RELEASE_MODELS)

    def compile(self) -> None:
        """Generate the ``"rk"`` steps as C, compile and cache them, and use them."""
        for model in RELEASE_MODELS:
            codegen.compile_function(_flight_step(model, "rk"), _key(model))
        self._steps.clear()
        self._chains.clear()
        self._on_vm.clear()


def _key(release_model: str) -> str:
    """The cache key of a release model's compiled flight step (its function's name)."""
    return f"flight_{release_model}"


@dataclass
class Flight:
    """A re-flown trajectory at the samples: times, states (n, 5), payload aboard (n,)."""

    times: np.ndarray
    states: np.ndarray
    payload: np.ndarray


@dataclass(frozen=True)
class Verification:
    integrator: str
    impact_px: float
    miss_distance_m: float
    centroid_px: float
    centroid_miss_m: float
    min_clearance_m: float
    min_clearance_px_pz: tuple[float, float]
    min_clearance_time_s: float
    peak_speed_mps: float
    peak_horizontal_speed_mps: float
    max_state_error_m: float
    failure_hits_terrain: bool
    failure_impact_px_pz: tuple[float, float] | None
    failure_impact_time_s: float | None
    failure_impact_speed_mps: float | None
    failure_min_clearance_m: float
    failure_path: np.ndarray  # (n, 2): p_x, p_z


def fly(plan: Manoeuvre, flights: Flights, payload_stuck: bool) -> Flight:
    """Fly the planned controls from the planned start with the real release model."""
    scenario = plan.scenario
    vehicle, payload = scenario.vehicle, scenario.payload
    release = payload.release
    n = plan.intervals
    steps = np.diff(plan.node_times)
    inputs = _inputs(type(release))
    q = np.zeros((len(inputs), n + (FAILURE_STEPS if payload_stuck else 0)))
    row = {name: i for i, name in enumerate(inputs)}
    q[row["theta_ref"], :n] = plan.controls[:, 0]
    q[row["thrust"], :n] = plan.controls[:, 1] * plan.thrust_limit
    q[row["dt"], :n] = steps
    if not payload_stuck:
        # The release starts at t_rel and outflow goes on while fluid is left.
        q[row["releasing"], plan.release_node : n] = 1.0
        for offset, share in release.flight_drops(plan.shape.release):
            q[row["drop"], plan.release_node + offset] = share
    if payload_stuck:
        # The tracker's best effort after the plan: level attitude, full thrust.
        q[row["theta_ref"], n:] = 0.0
        q[row["thrust"], n:] = plan.thrust_limit
        q[row["dt"], n:] = FAILURE_STEP_S
    q[row["m_uav"]] = vehicle.mass_kg
    q[row["k_drag"]] = vehicle.drag_k_kg_per_m
    q[row["k_theta"]] = vehicle.pitch_gain_per_s
    q[row["wind_along"]] = plan.plane.wind_along
    q[row["wind_vertical"]] = plan.plane.wind_vertical
    for name, value in release.parameter_values().items():
        q[row[name]] = value

    chain = flights.chain(release.model, q.shape[1])
    z0 = np.array([*plan.states[0], payload.mass_kg])
    _, grid = chain(z0, q)
    fractions = np.linspace(0.0, 1.0, SAMPLES_PER_INTERVAL + 1)[1:]
    starts = np.concatenate([[0.0], np.cumsum(q[row["dt"]])[:-1]])
    times = (starts[:, None] + q[row["dt"]][:, None] * fractions[None, :]).ravel()
    return Flight(
        times=np.concatenate([[0.0], times]),
        states=np.vstack([plan.states[0], grid[:5].T]),
        payload=np.concatenate([[payload.mass_kg], grid[5]]),
    )


def verify(plan: Manoeuvre, flights: Flights) -> Verification:
    """Re-fly ``plan`` and report the figures of :class:`Verification`."""
    rise = plan.plane.rise
    flight = fly(plan, flights, payload_stuck=False)
    clearance = flight.states[:, 2] - flight.states[:, 0] * rise
    i_min = int(np.argmin(clearance))
    speed = np.hypot(flight.states[:, 1], flight.states[:, 3])

    # Plan against re-flight at the nodes (every SAMPLES_PER_INTERVAL-th sample).
    at_nodes = flight.states[::SAMPLES_PER_INTERVAL]
    gaps = np.hypot(at_nodes[:, 0] - plan.states[:, 0], at_nodes[:, 2] - plan.states[:, 2])

    # Landing of the parcel released at t_rel, and of the fluid as it leaves.
    k0 = plan.release_node * SAMPLES_PER_INTERVAL
    px, vx, pz, vz, _ = flight.states[k0]
    first = float(landing_along_plane(px, vx, pz, vz, rise))
    if plan.shape.release == 0:
        centroid = first
    else:
        lost = -np.diff(flight.payload)
        mid = 0.5 * (flight.states[1:] + flight.states[:-1])
        lands = np.array([landing_along_plane(m[0], m[1], m[2], m[3], rise) for m in mid[lost > 0]])
        centroid = float(np.dot(lost[lost > 0], lands) / lost[lost > 0].sum())
    aimed = centroid if plan.scenario.payload.release.aim == "centroid" else first
    stretch = math.sqrt(1.0 + rise * rise)  # distances along the terrain plane

    # A failsafe plan's stuck payload flies the branch planned for it.
    failure = _release_failure(plan.failsafe or plan, flights)
    return Verification(
        integrator=flights.description,
        impact_px=aimed,
        miss_distance_m=abs(aimed) * stretch,
        centroid_px=centroid,
        centroid_miss_m=abs(centroid) * stretch,
        min_clearance_m=float(clearance[i_min]),
        min_clearance_px_pz=(float(flight.states[i_min, 0]), float(flight.states[i_min, 2])),
        min_clearance_time_s=float(flight.times[i_min]),
        peak_speed_mps=float(speed.max()),
        peak_horizontal_speed_mps=float(np.abs(flight.states[:, 1]).max()),
        max_state_error_m=float(gaps.max()),
        **failure,
    )


def _release_failure(stuck_plan: Manoeuvre, flights: Flights) -> dict[str, Any]:
    """The ``failure_*`` figures of :class:`Verification`: ``stuck_plan``'s controls flown
    with the payload aboard to the end, then level at full thrust until the fall stops
    (climbing above the terrain after the plan) or the vehicle hits the terrain."""
    rise = stuck_plan.plane.rise
    stuck = fly(stuck_plan, flights, payload_stuck=True)
    s_clear = stuck.states[:, 2] - stuck.states[:, 0] * rise
    end = len(stuck.times)
    after_plan = stuck.times >= stuck_plan.final_time - 1e-9
    recovered = np.nonzero(after_plan & (stuck.states[:, 3] >= 0.0) & (s_clear > 0.0))[0]
    if recovered.size:
        end = int(recovered[0]) + 1
    below = np.nonzero(s_clear[:end] < 0.0)[0]
    impact = impact_time = impact_speed = None
    if below.size:
        i = int(below[0])
        a = s_clear[i - 1] / (s_clear[i - 1] - s_clear[i])  # where the clearance crosses zero
        point = stuck.states[i - 1] + a * (stuck.states[i] - stuck.states[i - 1])
        impact = (float(point[0]), float(point[2]))
        impact_time = float(stuck.times[i - 1] + a * (stuck.times[i] - stuck.times[i - 1]))
        impact_speed = float(math.hypot(point[1], point[3]))
        path_end = impact_time
    else:
        path_end = float(stuck.times[end - 1])
    path_times = np.append(np.arange(0.0, path_end, PATH_STEP_S), path_end)
    path = np.column_stack(
        [
            np.interp(path_times, stuck.times, stuck.states[:, 0]),
            np.interp(path_times, stuck.times, stuck.states[:, 2]),
        ]
    )
    if impact is not None:
        path[-1] = impact
    return {
        "failure_hits_terrain": impact is not None,
        "failure_impact_px_pz": impact,
        "failure_impact_time_s": impact_time,
        "failure_impact_speed_mps": impact_speed,
        "failure_min_clearance_m": float(s_clear[:end].min())
        if impact is None
        else float(s_clear[: below[0] + 1].min()),
        "failure_path": path,
    }
