"""The multi-stage drop OCP of eqs. 12-18 as one NLP, for one problem shape.

:class:`DropProblem` reads like the paper: one method per group of equations
(start, dynamics 16-17, ballistic aim G, clearance 18, the stuck-payload
branch, heading, cost 15), each returning its constraint rows, assembled in
that order into g with their bounds. It holds CasADi symbols and plain
numbers only; the solvers that call it (compiled library or CasADi's VM,
buffers, IPOPT options) live in :mod:`planner.compiled.solvers`.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from planner.model.ballistics import landing_along_plane
from planner.model.constants import GRAVITY_MPS2, MAX_STEP_S, MIN_STEP_S
from planner.model.dynamics import drag_forces, plane_air
from planner.ocp.layout import (
    N_CONTROLS,
    N_STATES,
    PITCH_LIMIT_RAD,
    ProblemShape,
    layout_of,
)
from planner.ocp.obstacle_rows import obstacle_rows
from planner.ocp.parameters import OcpParameters
from planner.ocp.shooting import (
    FAILSAFE_STAGE,
    PlaneVehicle,
    ShootingInterval,
    failsafe_interval_following,
    failsafe_interval_variables,
    interval_following,
    interval_symbols,
    interval_variables,
    stage_variables,
)

EQUALITY = "equality"
INEQUALITY = "inequality"
UNIT_BOX = "unit_box"
"""Rows within [-1, 1]: a rate scaled by its limit."""
CONSTRAINT_GROUPS = (
    "start",
    "dynamics",
    "ballistic",
    "clearance",
    "failsafe_dynamics",
    "failsafe_clearance",
    "envelope",
    "keep_out",
    "thrust_floor",
    "pitch_rate",
    "obstacles",
    "heading",
)
"""The rows of g, in order (the failsafe, envelope and keep-out groups are empty without
their flags; the flight stack's two come last before the heading's, so a fixed heading's
rows are still the start of a free heading's)."""
FAILSAFE_DURATION_WEIGHT = 1e-3
"""s^-1: the tiny cost of the branch's duration tau_F, which eq. 15 leaves free."""
KEEP_OUT_EDGE_M = 0.25
"""m: the width s of the keep-out's smooth step in the horizontal distance."""
KEEP_OUT_OFFSET = 5.0
"""The step's centre lies this many widths outside the radius: at the radius itself it
asks for 99.3 % of the plume height (the step is conservative by 1.25 m outward)."""
TERMINAL_RISE_EPS = 1e-3
"""The smooth max(x_T . r, 0) of the terminal row's terrain rise."""
GROUND_SLOPE_HALF_M = 0.5
"""m: the half-width of the central difference that gives a DEM profile's slope."""
KEEP_OUT_ABS_EPS_M2 = 1e-4
"""m^2: |p_x| is taken as sqrt(p_x^2 + eps), smooth through the target's vertical."""


class DropProblem:
    """The NLP of eq. 16 for one :class:`ProblemShape`: variables, constraints, cost.

    Attributes
    ----------
    nlp
        ``{"x": w, "p": p, "f": J, "g": g}`` for ``casadi.nlpsol``.
    lbg, ubg
        Bounds of g.
    g_slices
        Rows of each constraint group in g.
    intervals
        One :class:`ShootingInterval` per interval of eq. 16, for the blocked
        derivatives of :mod:`planner.ocp.blocks`.
    """

    def __init__(self, shape: ProblemShape) -> None:
        self.shape = shape
        self.layout = lay = layout_of(shape)
        self.release = shape.release_class
        self.parameter_names = OcpParameters.names(shape)
        self.w = ca.SX.sym("w", lay.size)
        self.p = ca.SX.sym("p", len(self.parameter_names))
        self.par = OcpParameters.symbols(self.p, shape)
        self.blocks = {name: self.w[lay.slice(name)] for name in lay.blocks}
        n = shape.intervals
        X = ca.reshape(self.blocks["X"], N_STATES, n + 1)  # column k is X[k]
        U = ca.reshape(self.blocks["U"], N_CONTROLS, n)
        self.X = [[X[i, k] for i in range(N_STATES)] for k in range(n + 1)]
        self.U = [[U[i, k] for i in range(N_CONTROLS)] for k in range(n)]
        if shape.heading_free:
            self.heading = (self.blocks["heading"][0], self.blocks["heading"][1])
        else:
            self.heading = (self.par.heading_e, self.par.heading_n)
        self.vehicle = PlaneVehicle(self.par, self.heading, self.release, shape.wind_profile)
        self.step_of_stage: dict[str, Any] = {}
        self._steps: dict[tuple[str, int], ca.Function] = {}
        self.intervals: list[ShootingInterval] = []
        self._interval_groups: list[str] = []  # the group whose rows each interval closes

        groups: dict[str, tuple[str | None, list]] = {
            "start": (EQUALITY, self.start_rows()),
            "dynamics": (EQUALITY, self.dynamics_rows()),
            "ballistic": (EQUALITY, self.ballistic_rows()),
            "clearance": (INEQUALITY, self.clearance_rows()),
        }
        branch_dynamics, branch_clearance = self.failsafe_rows()
        groups["failsafe_dynamics"] = (EQUALITY, branch_dynamics)
        groups["failsafe_clearance"] = (INEQUALITY, branch_clearance)
        groups["envelope"] = (INEQUALITY, self.envelope_rows())
        groups["keep_out"] = (INEQUALITY, self.keep_out_rows())
        thrust_floor, pitch_rate = self.flight_stack_rows()
        groups["thrust_floor"] = (INEQUALITY, thrust_floor)
        groups["pitch_rate"] = (UNIT_BOX, pitch_rate)
        groups["obstacles"] = (INEQUALITY, self.obstacle_rows())
        groups["heading"] = (None, self.heading_rows())
        g = self._assemble(groups)
        self.nlp = {"x": self.w, "p": self.p, "f": self.cost(), "g": g}

    # -- the equations -----------------------------------------------------

    def step(self, stage: str, count: int, j: int, z: list) -> list:
        """F of eq. 16 over interval ``j`` of ``stage`` (``count`` intervals) from its
        variables ``z`` (:func:`interval_variables`' order): X[k+1] and the release
        model's node variables at j + 1.

        Each stage's F is one CasADi function of (z, j, p), called per interval: CasADi
        expands the call in C++, where stepping the symbols in Python for every interval
        took half of a problem's build on the VM (bench/README.md, "Building a problem").
        """
        key = (stage, count)
        if key not in self._steps:
            symbols = interval_symbols(self.shape, stage, count, len(z), self.p.numel())
            self._steps[key] = ca.Function(f"F_{stage}", list(symbols[:3]), [symbols[3]])
        out = self._steps[key](ca.vertcat(*z), j, self.p)
        return [out[i] for i in range(out.numel())]

    def start_rows(self) -> list:
        """X[0] is the given state; theta may instead be the trim for the start
        velocity in this wind, which depends on the (free) heading."""
        par, x0 = self.par, self.X[0]
        plane = self.vehicle.plane_at([par.px0, par.vx0, par.pz0, par.vz0, par.theta0])
        air = plane_air(par.vx0, par.vz0, plane.wind_along, plane.wind_across, plane.wind_vertical)
        drag_x, _, drag_z = drag_forces(par.k_drag, air, par.drag_vector)
        trim = ca.atan2(drag_x, self.vehicle.m_loaded * GRAVITY_MPS2 + drag_z)
        is_trim = par.theta0_is_equilibrium
        theta0 = is_trim * trim + (1 - is_trim) * par.theta0
        return [
            x0[0] - par.px0,
            x0[1] - par.vx0,
            x0[2] - par.pz0,
            x0[3] - par.vz0,
            x0[4] - theta0,
        ]

    def dynamics_rows(self) -> list:
        """X[k+1] = F(X[k], U[k]), stage by stage (eq. 16 with the masses of eq. 17).

        Also records each interval's variables and rows (:attr:`intervals`, rows
        relative to this group until :meth:`_assemble` offsets them).
        """
        shape, tau = self.shape, self.blocks["tau"]
        rows: list = []
        node = 0
        for index, (name, count) in enumerate(shape.stages):
            dt = tau[index] / count
            self.step_of_stage[name] = dt
            extra = stage_variables(shape, name)  # the release model's node variables
            for j in range(count):
                k = node + j
                variables = interval_variables(self.layout, index, k, j, extra)
                nxt = self.step(name, count, j, [self.w[i] for i in variables])
                closes = list(range(len(rows), len(rows) + len(nxt)))
                rows += [self.blocks[v][j + 1] - nxt[N_STATES + i] for i, v in enumerate(extra)]
                # g has the node variables at j + 1 first, F returns them last.
                closes = closes[len(extra) :] + closes[: len(extra)]
                rows += [a - b for a, b in zip(self.X[k + 1], nxt[:N_STATES], strict=True)]
                self.intervals.append(
                    ShootingInterval(
                        name,
                        count,
                        j,
                        variables,
                        tuple(closes),
                        interval_following(self.layout, k, j, extra),
                    )
                )
                self._interval_groups.append("dynamics")
            node += count
        return rows

    def failsafe_rows(self) -> tuple[list, list]:
        """The stuck-payload branch: (its dynamics rows, its clearance and terminal rows).

        From the release state X[k_rel] the vehicle still carries the whole payload
        (no mass step of eq. 8, no outflow of eqs. 9-11): XF[j+1] = F(XF[j], UF[j])
        (eq. 16 at the loaded mass of eq. 17), with its own controls UF and duration
        tau_F, and H of eq. 18 at every branch node. Its terminal box: climbing
        (v_z >= 0, a bound), the clearance not shrinking (v_z - v_x (x_T . r) >= 0)
        and a pitch at which full thrust holds the loaded weight
        (f cos theta >= m g, |theta| <= theta_nd of eq. 3), so that levelling off
        afterwards only climbs. Both lists are empty without the branch.
        """
        shape = self.shape
        if not shape.failsafe:
            return [], []
        n = shape.failsafe_intervals
        nodes, _ = self.branch_nodes()
        dt = self.blocks["tau_F"][0] / n
        self.step_of_stage[FAILSAFE_STAGE] = dt
        dynamics: list = []
        for j in range(n):
            variables = failsafe_interval_variables(self.layout, shape, j)
            nxt = self.step(FAILSAFE_STAGE, n, j, [self.w[i] for i in variables])
            closes = tuple(range(len(dynamics), len(dynamics) + N_STATES))
            dynamics += [a - b for a, b in zip(nodes[j + 1], nxt, strict=True)]
            self.intervals.append(
                ShootingInterval(
                    FAILSAFE_STAGE,
                    n,
                    j,
                    variables,
                    closes,
                    failsafe_interval_following(self.layout, j),
                )
            )
            self._interval_groups.append("failsafe_dynamics")
        h_min = self.par.h_min
        clearance = [x[2] - self.ground(x[0]) - h_min for x in nodes[1:]]
        px, vx, _, vz, theta = nodes[-1]
        rise = self.ground_rise(px)
        weight = self.vehicle.m_loaded * GRAVITY_MPS2
        terminal = [vz - vx * rise, self.vehicle.thrust_max(nodes[-1]) * ca.cos(theta) - weight]
        return dynamics, clearance + terminal

    def branch_nodes(self) -> tuple[list[list], list[list]]:
        """The stuck-payload branch's nodes (X[k_rel], then XF) and controls UF, as lists of
        symbols (empty without the branch)."""
        shape = self.shape
        if not shape.failsafe:
            return [], []
        n = shape.failsafe_intervals
        XF = ca.reshape(self.blocks["XF"], N_STATES, n)
        UF = ca.reshape(self.blocks["UF"], N_CONTROLS, n)
        nodes = [self.X[shape.release_node]]
        nodes += [[XF[i, j] for i in range(N_STATES)] for j in range(n)]
        return nodes, [[UF[i, j] for i in range(N_CONTROLS)] for j in range(n)]

    def flight_stack_rows(self) -> tuple[list, list]:
        """The flight stack's limits at the start node of every interval, the plan's and the
        stuck-payload branch's: (thrust floor rows, pitch-rate rows).

        - Thrust floor: the total thrust sqrt((u c)^2 + D^2) of eq. 7 at least f_min, as
          ``u - u_floor >= 0`` (:meth:`PlaneVehicle.thrust_floor_share`, the share at the
          least crosswind drag any state can have): the share u is held over the interval
          and the bound holds at every state, so the row holds all of it.
        - Pitch rate: |K_theta (theta_ref - theta)| of eq. 6 at most the limit, as
          ``K_theta (theta_ref - theta) / rate_max`` in [-1, 1]. With theta_ref held,
          theta moves towards it and the rate only shrinks over the interval: its start
          is its largest.
        """
        pairs = list(zip(self.X[:-1], self.U, strict=True))
        branch_nodes, branch_controls = self.branch_nodes()
        pairs += list(zip(branch_nodes[:-1], branch_controls, strict=True))
        par, vehicle = self.par, self.vehicle
        floor = [u[1] - vehicle.thrust_floor_share(x) for x, u in pairs]
        rate = [par.k_theta * (u[0] - x[4]) / par.pitch_rate_max for x, u in pairs]
        return floor, rate

    def ballistic_rows(self) -> list:
        """G: the aimed parcel, released at k_rel, reaches the target after t_ff (eq. 14)."""
        par, t_ff = self.par, self.blocks["t_ff"][0]
        px, vx, pz, vz, _ = self.X[self.shape.release_node]
        first_x = px + vx * t_ff
        if self.shape.release == 0:  # a mass step (eq. 8): the one parcel is the first
            aimed_x = first_x
        else:
            aim = par.aim_centroid
            aimed_x = (1 - aim) * first_x + aim * self.centroid()
        return [aimed_x, pz + vz * t_ff - 0.5 * GRAVITY_MPS2 * t_ff * t_ff]

    def centroid(self) -> Any:
        """Mass-weighted mean landing point along x_T of the parcels of the release stage.

        Each interval's parcel (the mass lost over it) lands midway between the
        landing points of parcels released at its two ends; the release model says
        how much is left at each node.
        """
        # Over a DEM the parcels land on the tangent of its profile at the target (the
        # report measures them on the raster itself).
        shape, par, rise = self.shape, self.par, self.ground_rise(0.0)
        start, m_p = shape.release_node, par.m_pyld
        variables = {name: self.blocks[name] for name in self.release.node_variables}

        def remaining(j):
            return self.release.payload_left(par, self.step_of_stage["release"], variables, j)

        def lands(k):
            px, vx, pz, vz, _ = self.X[k]
            return landing_along_plane(px, vx, pz, vz, rise)

        total = 0
        for j in range(shape.release):
            parcel = remaining(j) - remaining(j + 1)
            total += parcel * 0.5 * (lands(start + j) + lands(start + j + 1))
        return total / m_p

    def clearance_rows(self) -> list:
        """H (eq. 18) at every node: h = p_z - p_x (x_T . r) - h_min >= 0; and at t_f
        climbing with the clearance not shrinking, v_z >= 0 and h' = v_z - v_x (x_T . r) >=
        0, so that levelling off after the plan does not fly into rising terrain.

        As one row, ``v_z - v_x max(x_T . r, 0) >= 0``: with v_x >= 0 at t_f (a bound) the
        two are the same (uphill h' >= 0 gives v_z >= 0, downhill v_z >= 0 gives h' >= 0),
        and two rows that coincide on level ground would make the active set degenerate
        (the re-plan's Newton steps could not solve it). The max is smooth (within 5e-4 of
        x_T . r where the heading runs along the contour).

        Over a DEM the plane's ``p_x (x_T . r)`` is its profile h(p_x) and x_T . r its
        slope under the last node (:meth:`ground`, :meth:`ground_rise`)."""
        h_min = self.par.h_min
        px, vx, _, vz, _ = self.X[-1]
        rise = self.ground_rise(px)
        uphill = 0.5 * (rise + ca.sqrt(rise * rise + TERMINAL_RISE_EPS**2))
        return [x[2] - self.ground(x[0]) - h_min for x in self.X] + [vz - vx * uphill]

    def ground(self, px: Any) -> Any:
        """The terrain's height under p_x in plane T: the plane's ``p_x (x_T . r)`` of eq. 18,
        or a DEM's profile h(p_x) (``ProblemShape.terrain_samples``)."""
        if self.par.terrain is None:
            return px * self.vehicle.plane.rise
        return self.par.terrain.height_m(px)

    def ground_rise(self, px: Any) -> Any:
        """dh/dp_x under p_x: the plane's x_T . r, or the DEM profile's slope (a central
        difference over :data:`GROUND_SLOPE_HALF_M` either side, smooth like the spline)."""
        if self.par.terrain is None:
            return self.vehicle.plane.rise
        half = GROUND_SLOPE_HALF_M
        return (self.ground(px + half) - self.ground(px - half)) / (2.0 * half)

    def envelope_rows(self) -> list:
        """The conventional drop's speed bound at every node: v_x^2 + v_z^2 <= v_nd^2, as
        ``1 - (v_x^2 + v_z^2) / v_nd^2 >= 0`` (scaled to 1), with v_nd of eq. 4 at the loaded
        mass: ``v_nd^2 = f sin(theta_nd) / k``, ``cos(theta_nd) = m g / f`` (eq. 3). A path
        constraint on the speed, not a box on each component: boxes would let the speed
        reach sqrt(2) v_nd in a diagonal dive. The pitch bound |theta| <= theta_nd is a box
        (:meth:`bounds`). Empty without ``ProblemShape.envelope``."""
        if not self.shape.envelope:
            return []
        f, k = self.par.f_usable, self.par.k_drag
        cos_nd = self.vehicle.m_loaded * GRAVITY_MPS2 / f
        v_nd_squared = f * ca.sqrt(ca.fmax(1.0 - cos_nd * cos_nd, 1e-9)) / k
        return [1.0 - (x[1] * x[1] + x[3] * x[3]) / v_nd_squared for x in self.X]

    def keep_out_rows(self) -> list:
        """The fire zone's keep-out: every node from the release on (k >= k_rel) outside the
        plume cylinder (horizontal distance |p_x| < R and height above the terrain
        h = p_z - p_x (x_T . r) < H is inside), smoothly:

            (h - H) / H + sigma((|p_x| - R - 5 s) / s) >= 0,

        sigma the logistic step, s = 0.25 m and |p_x| = sqrt(p_x^2 + eps). Over the zone
        (sigma ~ 0) the node must be above the plume; well outside it (sigma ~ 1) the row
        asks h >= 0, which eq. 18 already holds. The disjunction "outside OR above" has
        no smooth exact form; this one is smooth for IPOPT, and conservative (the step is
        centred 1.25 m outside the radius). Empty without ``ProblemShape.keep_out``."""
        if not self.shape.keep_out:
            return []
        radius, height = self.par.zone_radius, self.par.plume_height
        s = KEEP_OUT_EDGE_M
        rows = []
        for x in self.X[self.shape.release_node :]:
            distance = ca.sqrt(x[0] * x[0] + KEEP_OUT_ABS_EPS_M2)
            step = 1.0 / (1.0 + ca.exp(-(distance - radius - KEEP_OUT_OFFSET * s) / s))
            rows.append((x[2] - self.ground(x[0]) - height) / height + step)
        return rows

    def obstacle_rows(self) -> list:
        """The request's obstacles kept clear of by their margin on every interval of the
        plan and of the stuck-payload branch (:mod:`planner.ocp.obstacle_rows`); empty
        without them."""
        rows = obstacle_rows(self.par.airspace, self.heading, self.X)
        branch, _ = self.branch_nodes()
        return rows + obstacle_rows(self.par.airspace, self.heading, branch)

    def heading_rows(self) -> list:
        """A free heading is a unit vector inside the window of its two half-planes."""
        if not self.shape.heading_free:
            return []
        par, (he, hn) = self.par, self.heading
        return [
            he * he + hn * hn - 1.0,
            par.window_a_e * he + par.window_a_n * hn,
            par.window_b_e * he + par.window_b_n * hn,
        ]

    def cost(self) -> Any:
        """J = w_t t_f + w_pz p_z(t_rel) - w_vx v_x(t_rel) (eq. 15)."""
        par = self.par
        _, vx, pz, _, _ = self.X[self.shape.release_node]
        t_f = ca.sum1(self.blocks["tau"])
        cost = par.w_t * t_f + par.w_pz * pz - par.w_vx * vx
        if self.shape.failsafe:
            # Eq. 15 leaves the branch's duration free; a tiny price makes it unique.
            cost = cost + FAILSAFE_DURATION_WEIGHT * self.blocks["tau_F"][0]
        return cost

    # -- assembly and bounds -------------------------------------------------

    def _assemble(self, groups: dict[str, tuple[str | None, list]]) -> Any:
        """g from the groups in order, with lbg/ubg, :attr:`g_slices` and the intervals' rows."""
        lbg: list[float] = []
        ubg: list[float] = []
        rows: list = []
        self.g_slices: dict[str, slice] = {}
        for name, (kind, exprs) in groups.items():
            start = len(rows)
            rows += exprs
            self.g_slices[name] = slice(start, len(rows))
            lbg += [-1.0 if kind == UNIT_BOX else 0.0] * len(exprs)
            if kind == INEQUALITY:
                ubg += [np.inf] * len(exprs)
            elif kind is None and exprs:  # the heading: |x_T| = 1, inside both half-planes
                ubg += [0.0, np.inf, np.inf]
            elif kind == UNIT_BOX:
                ubg += [1.0] * len(exprs)
            else:
                ubg += [0.0] * len(exprs)
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        self.intervals = [
            ShootingInterval(
                i.stage,
                i.count,
                i.j,
                i.variables,
                tuple(self.g_slices[group].start + r for r in i.rows),
                i.following,
            )
            for i, group in zip(self.intervals, self._interval_groups, strict=True)
        ]
        # Where each non-empty group starts, for one reduceat over all of g.
        nonempty = [(name, sl) for name, sl in self.g_slices.items() if sl.stop > sl.start]
        self._group_names = [name for name, _ in nonempty]
        self._group_starts = np.array([sl.start for _, sl in nonempty], dtype=np.intp)
        g = ca.vertcat(*rows)
        self.n_constraints = g.numel()
        return g

    def bounds(self, values: OcpParameters[float], fixed_tau: dict[str, float] | None = None):
        """Numeric variable bounds (lbx, ubx) for one scenario."""
        lay, shape = self.layout, self.shape
        lo = {name: np.full(s, -np.inf) for name, (_, s) in lay.blocks.items()}
        hi = {name: np.full(s, np.inf) for name, (_, s) in lay.blocks.items()}
        lo["X"][:, 4], hi["X"][:, 4] = -PITCH_LIMIT_RAD, PITCH_LIMIT_RAD
        # Terminal box: past the target, moving forward (climbing: a clearance row).
        lo["X"][-1, 0] = 0.0
        lo["X"][-1, 1] = 0.0
        lo["U"][:, 0], hi["U"][:, 0] = -PITCH_LIMIT_RAD, PITCH_LIMIT_RAD
        lo["U"][:, 1], hi["U"][:, 1] = 0.0, 1.0
        for index, (name, count) in enumerate(shape.stages):
            lo["tau"][index] = count * MIN_STEP_S
            hi["tau"][index] = count * MAX_STEP_S
            if fixed_tau and name in fixed_tau:
                lo["tau"][index] = hi["tau"][index] = fixed_tau[name]
        lo["t_ff"][:], hi["t_ff"][:] = 0.0, 30.0
        if shape.envelope:
            # The conventional drop's pitch, |theta| <= theta_nd (eq. 3), and its reference.
            theta_nd = envelope_pitch_rad(values)
            lo["X"][:, 4], hi["X"][:, 4] = -theta_nd, theta_nd
            lo["U"][:, 0], hi["U"][:, 0] = -theta_nd, theta_nd
        if shape.failsafe:
            # The branch's controls and pitch as the plan's; it ends climbing.
            lo["XF"][:, 4], hi["XF"][:, 4] = -PITCH_LIMIT_RAD, PITCH_LIMIT_RAD
            lo["XF"][-1, 3] = 0.0
            lo["UF"][:, 0], hi["UF"][:, 0] = -PITCH_LIMIT_RAD, PITCH_LIMIT_RAD
            lo["UF"][:, 1], hi["UF"][:, 1] = 0.0, 1.0
            lo["tau_F"][:] = shape.failsafe_intervals * MIN_STEP_S
            hi["tau_F"][:] = shape.failsafe_intervals * MAX_STEP_S
        for name, (low, high) in self.release.variable_bounds(values, shape.release).items():
            lo[name][:], hi[name][:] = low, high
        if "heading" in lay.blocks:
            # Looser than the unit circle: a bound active with ||x_T|| = 1 would be degenerate.
            lo["heading"][:], hi["heading"][:] = -1.5, 1.5
        return lay.pack(lo), lay.pack(hi)

    def violations(self, w, g, lbx, ubx) -> dict[str, float]:
        """The largest violation of each constraint group, and of the variable bounds."""
        outside = np.maximum(np.maximum(self.lbg - g, g - self.ubg), 0.0)
        worst = np.maximum.reduceat(outside, self._group_starts) if g.size else np.zeros(0)
        violations = {name: float(v) for name, v in zip(self._group_names, worst, strict=True)}
        bound_gap = np.maximum(np.maximum(lbx - w, 0.0), np.maximum(w - ubx, 0.0))
        violations["bounds"] = float(np.max(bound_gap)) if bound_gap.size else 0.0
        return violations

    def approach_rollout(self) -> ca.Function:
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
            x = self.step("approach", n, j, [*x, controls[0, j], controls[1, j], tau])
            states.append(ca.vertcat(*x))
        return ca.Function("approach_rollout", [x0, controls, tau, self.p], [ca.horzcat(*states)])

    @property
    def key(self) -> str:
        """A file-name-safe name of this problem's shape (for the compiled-solver cache)."""
        return self.shape.key


def envelope_pitch_rad(values: OcpParameters[float]) -> float:
    """theta_nd = arccos(m g / f) of eq. 3 at the loaded mass, from the parameter values
    (0 when the usable thrust cannot hold the loaded weight)."""
    weight = (values.m_uav + values.m_pyld) * GRAVITY_MPS2
    return float(np.arccos(min(1.0, weight / values.f_usable)))
