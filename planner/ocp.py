"""The multi-stage drop OCP of eqs. 12-17, built once and solved many times.

Direct multiple shooting with one RK4 step per interval (eq. 16). Three
stages, approach -> release -> recovery, each with its own free duration
tau_a = N_a dt_a (dt_a >= 1 ms); the immediate model has no release stage.
Decision variables, in order:

    X[0..N] (p_x, v_x, p_z, v_z, theta)   states at the nodes
    U[0..N-1] (theta_ref, u)               controls, held over each interval
    tau                                     stage durations
    t_ff                                    fall time of the aimed payload
    s[0..N_rel]                             sqrt of the payload left (bucket only)
    x_T = (east, north)                     heading (free heading only)

u in [0, 1] scales the thrust left in the plane after the crosswind (eq. 7),
so the thrust bound stays a plain box whatever the heading. Every scenario
value (vehicle, payload, wind, terrain, start, weights, clearance, heading)
is a parameter: a problem is compiled once per :class:`ProblemShape` and
then serves any scenario of that shape.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from planner import codegen
from planner.ballistics import landing_along_plane
from planner.buffered import BufferedFunction, BufferedSolver
from planner.constants import GRAVITY_MPS2
from planner.dynamics import drag, felt_gravity, rk4_step, state_derivative
from planner.environment import in_plane, in_plane_thrust_limit
from planner.release import bucket_sqrt_rate
from planner.solver_options import DEFAULT_IPOPT, WARM_IPOPT

N_STATES = 5
N_CONTROLS = 2
MIN_STEP_S = 1e-3
"""Smallest shooting step: the paper's lower bound on dt_a (section III-B)."""
MAX_STEP_S = 1.0
PITCH_LIMIT_RAD = math.pi / 2

PARAMETERS = (
    "m_uav",
    "m_pyld",
    "f_usable",
    "k_drag",
    "k_theta",
    "wind_e",
    "wind_n",
    "grad_e",
    "grad_n",
    "px0",
    "vx0",
    "pz0",
    "vz0",
    "theta0",
    "theta0_is_equilibrium",
    "h_min",
    "w_t",
    "w_pz",
    "w_vx",
    "aim_centroid",
    "flow",
    "hole_area",
    "base_area",
    "rho_f",
    "heading_e",
    "heading_n",
    "window_a_e",
    "window_a_n",
    "window_b_e",
    "window_b_n",
)
"""Names of the parameter vector p, in order (see :func:`pack_parameters`)."""


def pack_parameters(values: dict[str, float]) -> np.ndarray:
    """Parameter vector from a name -> value mapping; unknown names are an error."""
    unknown = set(values) - set(PARAMETERS)
    if unknown:
        raise KeyError(f"unknown OCP parameters {sorted(unknown)}")
    return np.array([float(values.get(name, 0.0)) for name in PARAMETERS])


@dataclass(frozen=True)
class ProblemShape:
    """What a compiled problem is built for; everything else is a parameter."""

    release_model: str  # "immediate", "pump" or "bucket"
    approach: int
    release: int  # N_rel; 0 for "immediate"
    recovery: int
    heading_free: bool

    @property
    def intervals(self) -> int:
        return self.approach + self.release + self.recovery

    @property
    def stages(self) -> tuple[tuple[str, int], ...]:
        """(name, intervals) of the stages that have length."""
        stages = [("approach", self.approach)]
        if self.release:
            stages.append(("release", self.release))
        stages.append(("recovery", self.recovery))
        return tuple(stages)

    @property
    def release_node(self) -> int:
        """k_rel = N_app."""
        return self.approach


@dataclass
class Layout:
    """Where each block of decision variables sits in the flat vector."""

    blocks: dict[str, tuple[int, tuple[int, ...]]] = field(default_factory=dict)
    size: int = 0

    def add(self, name: str, *shape: int) -> None:
        self.blocks[name] = (self.size, shape)
        self.size += int(np.prod(shape))

    def slice(self, name: str) -> slice:
        start, shape = self.blocks[name]
        return slice(start, start + int(np.prod(shape)))

    def unpack(self, w: np.ndarray) -> dict[str, np.ndarray]:
        w = np.asarray(w, dtype=float).ravel()
        return {
            name: w[self.slice(name)].reshape(shape) for name, (_, shape) in self.blocks.items()
        }

    def pack(self, parts: dict[str, np.ndarray]) -> np.ndarray:
        w = np.zeros(self.size)
        for name, (_, shape) in self.blocks.items():
            w[self.slice(name)] = np.broadcast_to(
                np.asarray(parts[name], dtype=float), shape
            ).ravel()
        return w


def layout_of(shape: ProblemShape) -> Layout:
    """The decision variables of a problem of ``shape``, in order (module docstring)."""
    layout = Layout()
    layout.add("X", shape.intervals + 1, N_STATES)
    layout.add("U", shape.intervals, N_CONTROLS)
    layout.add("tau", len(shape.stages))
    layout.add("t_ff", 1)
    if shape.release_model == "bucket":
        layout.add("s", shape.release + 1)
    if shape.heading_free:
        layout.add("heading", 2)  # last, so a free-heading solution starts as a fixed one
    return layout


class PlaneVehicle:
    """Eq. 13 in the plane T of one heading, on CasADi symbols, and its F of eq. 16.

    ``par`` maps parameter names to symbols; ``heading`` is x_T, the decision
    variables of a free heading or the parameters of a fixed one.
    """

    def __init__(self, par: dict[str, Any], heading: tuple[Any, Any]) -> None:
        self.par = par
        self.plane = in_plane(
            (par["wind_e"], par["wind_n"]), (par["grad_e"], par["grad_n"]), heading
        )
        self.thrust_max = in_plane_thrust_limit(
            par["f_usable"], par["k_drag"], self.plane.wind_across
        )
        self.m_loaded = par["m_uav"] + par["m_pyld"]

    def rhs(self, z: list, mass: Any, u: list) -> list:
        par, plane = self.par, self.plane
        return state_derivative(
            z,
            u[0],
            u[1] * self.thrust_max,
            mass,
            par["k_drag"],
            par["k_theta"],
            plane.wind_along,
            plane.wind_vertical,
        )

    def step(self, stage: str, model: str, x: list, u: list, dt: Any, j: Any, s: Any = None):
        """X[k+1] = F(X[k], U[k]) over interval ``j`` of ``stage`` (eq. 16, masses of eq. 17).

        The bucket's release intervals also return s[j+1], last.
        """
        par = self.par
        if stage == "approach":
            return rk4_step(lambda z: self.rhs(z, self.m_loaded, u), x, dt)
        if stage == "recovery":
            return rk4_step(lambda z: self.rhs(z, par["m_uav"], u), x, dt)
        if model == "pump":
            # Augmented with the mass, dm/dt = -flow (eq. 9); RK4 is exact for it.
            mass0 = self.m_loaded - par["flow"] * dt * j
            augmented = rk4_step(
                lambda z: self.rhs(z[:5], z[5], u) + [-par["flow"]], [*x, mass0], dt
            )
            return augmented[:5]

        def bucket_rhs(z):
            mass = par["m_uav"] + z[5] * z[5]
            g_f = felt_gravity(
                z[:5], u[1] * self.thrust_max, mass, par["k_drag"], self.plane.wind_vertical
            )
            rate = bucket_sqrt_rate(par["hole_area"], par["base_area"], par["rho_f"], g_f)
            return self.rhs(z[:5], mass, u) + [-rate]

        return rk4_step(bucket_rhs, [*x, s], dt)


@dataclass(frozen=True)
class ShootingInterval:
    """One interval of eq. 16: the variables its step F reads, the rows of g it closes."""

    stage: str
    count: int  # intervals in its stage
    j: int  # its index within the stage
    variables: tuple[int, ...]  # in w, in the order of :func:`interval_step`'s z
    rows: tuple[int, ...]  # in g, in the order of F's outputs
    following: tuple[int, ...]  # in w: X[k+1][, s[j+1]], what each row sets equal to F


def interval_variables(layout: Layout, stage_index: int, k: int, j: int) -> tuple[int, ...]:
    """Where z = (X[k], U[k], tau of the stage[, s[j]][, x_T]) of interval k sits in w."""
    x, u = layout.slice("X").start + N_STATES * k, layout.slice("U").start + N_CONTROLS * k
    z = [
        *range(x, x + N_STATES),
        *range(u, u + N_CONTROLS),
        layout.slice("tau").start + stage_index,
    ]
    if "s" in layout.blocks and stage_index == 1:  # the bucket's release stage
        z.append(layout.slice("s").start + j)
    if "heading" in layout.blocks:
        z += [layout.slice("heading").start, layout.slice("heading").start + 1]
    return tuple(z)


def interval_following(layout: Layout, k: int, j: int, bucket: bool) -> tuple[int, ...]:
    """Where X[k+1] (and s[j+1] in the bucket's release) of interval k sit in w."""
    x = layout.slice("X").start + N_STATES * (k + 1)
    s = (layout.slice("s").start + j + 1,) if bucket else ()
    return (*range(x, x + N_STATES), *s)


def interval_step(shape: ProblemShape, stage: str, count: int, z, j, p) -> list:
    """F of eq. 16 for one interval of ``stage`` from its own variables ``z``
    (:func:`interval_variables`), the interval's index ``j`` and the parameters ``p``."""
    par = {name: p[i] for i, name in enumerate(PARAMETERS)}
    heading = (z[-2], z[-1]) if shape.heading_free else (par["heading_e"], par["heading_n"])
    x, u = [z[i] for i in range(N_STATES)], [z[5], z[6]]
    s = z[8] if stage == "release" and shape.release_model == "bucket" else None
    return PlaneVehicle(par, heading).step(stage, shape.release_model, x, u, z[7] / count, j, s)


@dataclass
class RawSolution:
    """What IPOPT returned, unpacked by block."""

    shape: ProblemShape
    success: bool
    return_status: str
    iterations: int
    wall_s: float
    cost: float
    w: np.ndarray
    lam_w: np.ndarray
    lam_g: np.ndarray
    parts: dict[str, np.ndarray]
    violations: dict[str, float]


class DropProblem:
    """The NLP of eq. 16 for one :class:`ProblemShape`, compiled once.

    Parameters
    ----------
    shape
        Release model, node counts and heading mode.
    ipopt
        IPOPT options on top of :data:`DEFAULT_IPOPT`.
    variants
        Further solvers of the same NLP by name, each with its options on top of
        ``ipopt`` (built on first use). ``"warm"`` (:data:`WARM_IPOPT` and these
        options) is the warm-start solver of re-plans and continuation.
    """

    def __init__(
        self,
        shape: ProblemShape,
        ipopt: dict[str, Any] | None = None,
        variants: dict[str, dict[str, Any]] | None = None,
    ) -> None:
        started = time.perf_counter()
        self.shape = shape
        self.layout = lay = layout_of(shape)
        n = shape.intervals

        w = ca.SX.sym("w", lay.size)
        p = ca.SX.sym("p", len(PARAMETERS))
        par = {name: p[i] for i, name in enumerate(PARAMETERS)}
        blocks = {name: w[lay.slice(name)] for name in lay.blocks}
        X = ca.reshape(blocks["X"], N_STATES, n + 1)  # column k is X[k]
        U = ca.reshape(blocks["U"], N_CONTROLS, n)
        X = [[X[i, k] for i in range(N_STATES)] for k in range(n + 1)]
        U = [[U[i, k] for i in range(N_CONTROLS)] for k in range(n)]
        tau = blocks["tau"]
        t_ff = blocks["t_ff"][0]

        if shape.heading_free:
            heading = (blocks["heading"][0], blocks["heading"][1])
        else:
            heading = (par["heading_e"], par["heading_n"])
        vehicle = PlaneVehicle(par, heading)
        plane, k, m_loaded = vehicle.plane, par["k_drag"], vehicle.m_loaded

        g_blocks: dict[str, list] = {
            "start": [],
            "dynamics": [],
            "ballistic": [],
            "clearance": [],
            "heading": [],
        }

        # Start: the given state; theta may instead be the trim for the start
        # velocity in this wind, which depends on the (free) heading.
        trim = ca.atan2(
            drag(k, par["vx0"], plane.wind_along),
            m_loaded * GRAVITY_MPS2 + drag(k, par["vz0"], plane.wind_vertical),
        )
        theta0 = (
            par["theta0_is_equilibrium"] * trim + (1 - par["theta0_is_equilibrium"]) * par["theta0"]
        )
        g_blocks["start"] += [
            X[0][0] - par["px0"],
            X[0][1] - par["vx0"],
            X[0][2] - par["pz0"],
            X[0][3] - par["vz0"],
            X[0][4] - theta0,
        ]

        # Dynamics, stage by stage (eq. 16 with the masses of eq. 17).
        node = 0
        step_of_stage = {}
        intervals = []  # (stage, count, j, variables, rows within the dynamics block, following)
        dynamics = g_blocks["dynamics"]
        for index, (name, count) in enumerate(shape.stages):
            dt = tau[index] / count
            step_of_stage[name] = dt
            for j in range(count):
                kk = node + j
                bucket = name == "release" and shape.release_model == "bucket"
                s_j = blocks["s"][j] if bucket else None
                nxt = vehicle.step(name, shape.release_model, X[kk], U[kk], dt, j, s_j)
                rows = list(range(len(dynamics), len(dynamics) + len(nxt)))
                if bucket:
                    dynamics.append(blocks["s"][j + 1] - nxt[5])
                    rows = rows[1:] + rows[:1]  # g has s_j+1 first, F returns it last
                dynamics += [a - b for a, b in zip(X[kk + 1], nxt[:5], strict=True)]
                variables = interval_variables(lay, index, kk, j)
                following = interval_following(lay, kk, j, bucket)
                intervals.append((name, count, j, variables, rows, following))
            node += count

        # Ballistic constraint G: the aimed parcel reaches the target.
        k_rel = shape.release_node
        px, vx, pz, vz, _ = X[k_rel]
        first_x = px + vx * t_ff
        if shape.release_model == "immediate":
            aimed_x = first_x
        else:
            centroid = self._centroid_expr(X, blocks, par, plane.rise, step_of_stage)
            aimed_x = (1 - par["aim_centroid"]) * first_x + par["aim_centroid"] * centroid
        g_blocks["ballistic"] += [aimed_x, pz + vz * t_ff - 0.5 * GRAVITY_MPS2 * t_ff * t_ff]

        # Clearance H (eq. 18) at every node: h = p_z - p_x (x_T . r) >= h_min.
        g_blocks["clearance"] += [
            X[kk][2] - X[kk][0] * plane.rise - par["h_min"] for kk in range(n + 1)
        ]

        if shape.heading_free:
            he, hn = heading
            g_blocks["heading"] += [
                he * he + hn * hn - 1.0,
                par["window_a_e"] * he + par["window_a_n"] * hn,
                par["window_b_e"] * he + par["window_b_n"] * hn,
            ]

        # Cost (15).
        t_f = ca.sum1(tau)
        cost = par["w_t"] * t_f + par["w_pz"] * pz - par["w_vx"] * vx

        lbg, ubg, self.g_slices = [], [], {}
        rows = []
        for name, exprs in g_blocks.items():
            start = len(rows)
            rows += exprs
            self.g_slices[name] = slice(start, len(rows))
            if name in ("clearance",):
                lbg += [0.0] * len(exprs)
                ubg += [np.inf] * len(exprs)
            elif name == "heading" and exprs:
                lbg += [0.0, 0.0, 0.0]
                ubg += [0.0, np.inf, np.inf]
            else:
                lbg += [0.0] * len(exprs)
                ubg += [0.0] * len(exprs)
        self.lbg = np.array(lbg)
        self.ubg = np.array(ubg)
        # Where each constraint group starts, for one reduceat over all of g.
        groups = [(name, sl) for name, sl in self.g_slices.items() if sl.stop > sl.start]
        self._group_names = [name for name, _ in groups]
        self._group_starts = np.array([sl.start for _, sl in groups], dtype=np.intp)
        self._bounds: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
        g = ca.vertcat(*rows)
        self.n_constraints = g.numel()

        first = self.g_slices["dynamics"].start
        self.intervals = [
            ShootingInterval(name, count, j, variables, tuple(first + r for r in rows), following)
            for name, count, j, variables, rows, following in intervals
        ]
        if not shape.heading_free:
            self.approach_rollout = BufferedFunction(self._build_rollout(p, vehicle))
        self._ipopt = {**DEFAULT_IPOPT, **(ipopt or {})}
        variants = dict(variants or {})
        variants["warm"] = {**WARM_IPOPT, **variants.get("warm", {})}
        self._variant_options = {k: {**self._ipopt, **v} for k, v in variants.items()}
        self._nlp = {"x": w, "p": p, "f": cost, "g": g}
        self.library = codegen.cached_library(self.key)
        # The solvers as called, by variant (None: the cold one), each with its buffers.
        self._solvers: dict[str | None, BufferedSolver] = {
            None: BufferedSolver(self._nlpsol(self._ipopt))
        }
        self.build_s = time.perf_counter() - started

    def _build_rollout(self, p, vehicle: PlaneVehicle) -> ca.Function:
        """(x0, U_app, tau_app, p) -> X_app: the approach flown by eq. 16 from x0.

        Re-planning starts from the previous controls flown from the current
        state, so that the guess meets the dynamics exactly.
        """
        n = self.shape.approach
        x0 = ca.SX.sym("x0", N_STATES)
        controls = ca.SX.sym("U", N_CONTROLS, n)
        tau = ca.SX.sym("tau")
        x = [x0[i] for i in range(N_STATES)]
        states = [ca.vertcat(*x)]
        for j in range(n):
            u = [controls[0, j], controls[1, j]]
            x = vehicle.step("approach", self.shape.release_model, x, u, tau / n, j)
            states.append(ca.vertcat(*x))
        return ca.Function("approach_rollout", [x0, controls, tau, p], [ca.horzcat(*states)])

    def _centroid_expr(self, X, blocks, par, rise, steps):
        """Mass-weighted mean landing point along x_T of the parcels of the release stage.

        Each interval's parcel (the mass lost over it) lands midway between the
        landing points of parcels released at its two ends.
        """
        shape = self.shape
        start = shape.release_node
        m_p = par["m_pyld"]

        def remaining(j):
            if shape.release_model == "pump":
                return m_p - par["flow"] * steps["release"] * j
            return blocks["s"][j] * blocks["s"][j]

        def lands(kk):
            px, vx, pz, vz, _ = X[kk]
            return landing_along_plane(px, vx, pz, vz, rise)

        total = 0
        for j in range(shape.release):
            parcel = remaining(j) - remaining(j + 1)
            total += parcel * 0.5 * (lands(start + j) + lands(start + j + 1))
        return total / m_p

    @property
    def key(self) -> str:
        """A file-name-safe name of this problem's shape (for the compiled-solver cache)."""
        s = self.shape
        heading = "free" if s.heading_free else "fixed"
        return f"drop_{s.release_model}_{s.approach}_{s.release}_{s.recovery}_{heading}"

    def _nlpsol(self, ipopt: dict[str, Any]) -> ca.Function:
        """IPOPT on the compiled library when the cache has it, else on CasADi's VM."""
        # lam_p (the parameters' multipliers) is not used: its extra evaluation of the
        # Lagrangian's gradient costs 2 % of a short solve.
        options = {"ipopt": ipopt, "print_time": False, "error_on_fail": False, "calc_lam_p": False}
        name = f"drop_{self.shape.release_model}"
        if self.library is not None:
            return ca.nlpsol(name, "ipopt", str(self.library), options)
        return ca.nlpsol(name, "ipopt", self._nlp, options)

    def compile(self) -> None:
        """Compile this problem's NLP to C, cache it, and use it from now on.

        The library's constraints, Jacobian and Hessian come from :mod:`planner.blocks`.
        """
        from planner import blocks  # it builds on this module

        options = {"print_time": False, "calc_lam_p": False}
        vm = ca.nlpsol(f"drop_{self.shape.release_model}", "ipopt", self._nlp, options)
        self.library = codegen.compile_library(vm, self.key, blocks.blocked_functions(self, vm))
        self._solvers = {None: BufferedSolver(self._nlpsol(self._ipopt))}

    @property
    def solver(self) -> ca.Function:
        """The cold solver (IPOPT with this problem's options)."""
        return self._solvers[None].function

    def variant(self, name: str) -> ca.Function:
        """The solver ``name`` of ``variants`` (same NLP, other options), built on first use."""
        return self._buffered_solver(name).function

    def _buffered_solver(self, variant: str | None) -> BufferedSolver:
        if variant not in self._solvers:
            started = time.perf_counter()
            function = self._nlpsol(self._variant_options[variant])
            self._solvers[variant] = BufferedSolver(function)
            self.build_s += time.perf_counter() - started
        return self._solvers[variant]

    @property
    def warm_solver(self) -> ca.Function:
        """The same NLP with IPOPT's warm-start options, built on first use."""
        return self.variant("warm")

    # -- solving ---------------------------------------------------------

    def bounds(self, values: dict[str, float], fixed_tau: dict[str, float] | None = None):
        """Numeric variable bounds (lbx, ubx) for one scenario."""
        lay, shape = self.layout, self.shape
        lo = {name: np.full(s, -np.inf) for name, (_, s) in lay.blocks.items()}
        hi = {name: np.full(s, np.inf) for name, (_, s) in lay.blocks.items()}
        lo["X"][:, 4], hi["X"][:, 4] = -PITCH_LIMIT_RAD, PITCH_LIMIT_RAD
        # Terminal box: past the target, moving forward, climbing.
        lo["X"][-1, 0] = 0.0
        lo["X"][-1, 1] = 0.0
        lo["X"][-1, 3] = 0.0
        lo["U"][:, 0], hi["U"][:, 0] = -PITCH_LIMIT_RAD, PITCH_LIMIT_RAD
        lo["U"][:, 1], hi["U"][:, 1] = 0.0, 1.0
        for index, (name, count) in enumerate(shape.stages):
            lo["tau"][index] = count * MIN_STEP_S
            hi["tau"][index] = count * MAX_STEP_S
            if fixed_tau and name in fixed_tau:
                lo["tau"][index] = hi["tau"][index] = fixed_tau[name]
        lo["t_ff"][:], hi["t_ff"][:] = 0.0, 30.0
        if "s" in lay.blocks:
            lo["s"][:], hi["s"][:] = 0.0, math.sqrt(values["m_pyld"])
            lo["s"][0] = hi["s"][0] = math.sqrt(values["m_pyld"])
            lo["s"][-1] = hi["s"][-1] = 0.0
        if "heading" in lay.blocks:
            # Looser than the unit circle: a bound active with ||x_T|| = 1 would be degenerate.
            lo["heading"][:], hi["heading"][:] = -1.5, 1.5
        return lay.pack(lo), lay.pack(hi)

    def solve(
        self,
        values: dict[str, float],
        guess: np.ndarray,
        *,
        fixed_tau: dict[str, float] | None = None,
        lam_w: np.ndarray | None = None,
        lam_g: np.ndarray | None = None,
        variant: str | None = None,
    ) -> RawSolution:
        """Solve for one scenario from an initial guess (and optional multipliers).

        ``variant`` names a solver of ``variants`` instead of the cold one:
        ``"warm"`` trusts the guess and the multipliers.
        """
        p = pack_parameters(values)
        # The bounds depend on the scenario only through the payload and fixed durations.
        key = (values["m_pyld"], tuple(sorted((fixed_tau or {}).items())))
        if key not in self._bounds:
            self._bounds = {key: self.bounds(values, fixed_tau)}  # the last one only
        lbx, ubx = self._bounds[key]
        solver = self._buffered_solver(variant)
        started = time.perf_counter()
        out, stats = solver(
            x0=np.clip(guess, lbx, ubx),
            p=p,
            lbx=lbx,
            ubx=ubx,
            lbg=self.lbg,
            ubg=self.ubg,
            lam_x0=lam_w,
            lam_g0=lam_g,
        )
        wall = time.perf_counter() - started
        w, g = out["x"], out["g"]
        # The largest violation of each constraint group, and of the variable bounds.
        outside = np.maximum(np.maximum(self.lbg - g, g - self.ubg), 0.0)
        worst = np.maximum.reduceat(outside, self._group_starts) if g.size else []
        violations = {name: float(v) for name, v in zip(self._group_names, worst, strict=True)}
        bound_gap = np.maximum(np.maximum(lbx - w, 0.0), np.maximum(w - ubx, 0.0))
        violations["bounds"] = float(np.max(bound_gap)) if bound_gap.size else 0.0
        return RawSolution(
            shape=self.shape,
            success=bool(stats.get("success", False)),
            return_status=str(stats.get("return_status", "unknown")),
            iterations=int(stats.get("iter_count", 0)),
            wall_s=wall,
            cost=float(out["f"][0]),
            w=w,
            lam_w=out["lam_x"],
            lam_g=out["lam_g"],
            parts=self.layout.unpack(w),
            violations=violations,
        )
