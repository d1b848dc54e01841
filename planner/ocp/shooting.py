"""The shooting step F of eq. 16: eq. 13 in the plane T, one RK4 step per interval.

The NLP (:mod:`planner.ocp.problem`), its blocked derivatives
(:mod:`planner.ocp.blocks`) and the approach roll-out of re-plans all step
with the same :class:`PlaneVehicle`, so they are one expression.
u in [0, 1] scales the thrust left in the plane after the crosswind (eq. 7),
so the thrust bound stays a plain box whatever the heading and drag model.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca

from planner.airspace.wind_profile import profile_wind
from planner.model.dynamics import (
    crosswind_drag_force,
    felt_gravity,
    rk4_step,
    state_derivative,
    vertical_drag,
)
from planner.model.environment import InPlane, in_plane
from planner.model.release import ReleaseModel
from planner.ocp.layout import N_CONTROLS, N_STATES, Layout, ProblemShape
from planner.ocp.parameters import OcpParameters

FAILSAFE_STAGE = "failsafe"
"""The stage name of the stuck-payload branch's intervals."""
FLOOR_SMOOTHING_N2 = 1e-3
FLOOR_OFFSET_N2 = 1e-6
"""N^2: the smooth positive part of f_min^2 - D^2, and what is added under its root so that
the root's slope stays finite where the crosswind alone holds the floor (the plan's least
thrust then lies at most 0.03 N above the floor, never below it)."""


class PlaneVehicle:
    """Eq. 13 (or eq. 2) in the plane T of one heading, on CasADi symbols, and its F of
    eq. 16.

    ``par`` holds the problem's parameter symbols; ``heading`` is x_T, the decision
    variables of a free heading or the parameters of a fixed one; ``release``
    the release model, whose class steps the release stage. The drag is eq. 13's per
    axis or eq. 2's vector form as ``par.drag_vector`` says; with eq. 2 the crosswind drag
    the roll holds grows with the airspeed, so the in-plane thrust limit of eq. 7 is a
    function of the state.
    """

    def __init__(
        self,
        par: OcpParameters[Any],
        heading: tuple[Any, Any],
        release: type[ReleaseModel],
        wind_profile: str = "",
    ) -> None:
        self.par = par
        self.release = release
        self.heading = heading
        self.wind_profile = wind_profile
        self.plane = in_plane((par.wind_e, par.wind_n), (par.grad_e, par.grad_n), heading)
        self.m_loaded = par.m_uav + par.m_pyld

    def ground(self, px: Any) -> Any:
        """The terrain's height under p_x in plane T: the plane's ``p_x (x_T . r)`` of
        eq. 18, or a DEM's profile h(p_x)."""
        if self.par.terrain is None:
            return px * self.plane.rise
        return self.par.terrain.height_m(px)

    def plane_at(self, z: Sequence) -> InPlane:
        """The wind in plane T at state ``z``: the uniform wind (the very expressions of a
        profile-less problem), or the profile's (``ProblemShape.wind_profile``) at the
        state's height above the ground, p_z - h(p_x), parallel to the terrain as the
        uniform wind is (eq. 2's w)."""
        if not self.wind_profile:
            return self.plane
        par = self.par
        height = z[2] - self.ground(z[0])
        wind = profile_wind(self.wind_profile, par.wind_profile, (par.wind_e, par.wind_n), height)
        return in_plane(wind, (par.grad_e, par.grad_n), self.heading)

    def _drag_args(self, z: Sequence) -> tuple:
        plane = self.plane_at(z)
        return (plane.wind_along, plane.wind_across, plane.wind_vertical, self.par.drag_vector)

    def crosswind_drag(self, z: list) -> Any:
        """D = ||f_D across||, the crosswind drag the roll holds (eq. 7) at state ``z``."""
        return crosswind_drag_force(self.par.k_drag, z[1], z[3], *self._drag_args(z))

    def thrust_max(self, z: list) -> Any:
        """c = sqrt(f^2 - D^2), the in-plane thrust limit of eq. 7 at state ``z``."""
        drag = self.crosswind_drag(z)
        usable = self.par.f_usable
        return ca.sqrt(ca.fmax(usable * usable - drag * drag, 1e-9))

    def rhs(self, z: list, mass: Any, u: list) -> list:
        par, plane = self.par, self.plane_at(z)
        return state_derivative(
            z,
            u[0],
            u[1] * self.thrust_max(z),
            mass,
            par.k_drag,
            par.k_theta,
            plane.wind_along,
            plane.wind_vertical,
            wind_across=plane.wind_across,
            vector=par.drag_vector,
        )

    def thrust_floor_share(self, z: list) -> Any:
        """The least u that keeps the total thrust sqrt((u c)^2 + D^2) of eq. 7 at the floor
        f_min in every state: sqrt(max(f_min^2 - D_0^2, 0)) / c_0 at the calm state's
        crosswind drag D_0 (no airspeed but the crosswind's, the least D of any state) and
        its in-plane limit c_0 (a smooth max: a crosswind drag above the floor needs no
        in-plane thrust to keep it). With that u, (u c)^2 + D^2 - f_min^2 grows with D, so
        it holds between the nodes too, where the airspeed, and with eq. 2 D, changes
        (with a profile, the calm state is at the node's height)."""
        plane = self.plane_at(z)
        calm = [z[0], plane.wind_along, z[2], plane.wind_vertical, z[4]]
        excess = self.par.f_min * self.par.f_min - self.crosswind_drag(calm) ** 2
        smooth = FLOOR_SMOOTHING_N2 * FLOOR_SMOOTHING_N2
        positive = 0.5 * (excess + ca.sqrt(excess * excess + smooth))
        return ca.sqrt(positive + FLOOR_OFFSET_N2) / self.thrust_max(calm)

    def felt_gravity(self, z: list, u: list, mass: Any) -> Any:
        """g + dv_z/dt at state ``z[:5]`` under control ``u`` (eq. 11's felt gravity)."""
        x = z[:5]
        drag_z = vertical_drag(self.par.k_drag, x, *self._drag_args(x))
        return felt_gravity(x, u[1] * self.thrust_max(x), mass, drag_z)

    def step(self, stage: str, x: list, u: list, dt: Any, j: Any, variables: Sequence = ()):
        """X[k+1] = F(X[k], U[k]) over interval ``j`` of ``stage`` (eq. 16, masses of eq. 17).

        The release stage is the release model's (:meth:`ReleaseModel.stage_step`):
        ``variables`` are its node variables at node j, and F returns them at
        node j + 1 after the states. The stuck-payload branch (``"failsafe"``)
        flies loaded, as the approach does: the payload never left.
        """
        par = self.par
        if stage in ("approach", FAILSAFE_STAGE):
            return rk4_step(lambda z: self.rhs(z, self.m_loaded, u), x, dt)
        if stage == "recovery":
            return rk4_step(lambda z: self.rhs(z, par.m_uav, u), x, dt)
        return self.release.stage_step(self, x, u, dt, j, variables)


@dataclass(frozen=True)
class ShootingInterval:
    """One interval of eq. 16: the variables its step F reads, the rows of g it closes."""

    stage: str
    count: int  # intervals in its stage
    j: int  # its index within the stage
    variables: tuple[int, ...]  # in w, in the order of :func:`interval_step`'s z
    rows: tuple[int, ...]  # in g, in the order of F's outputs
    following: tuple[int, ...]  # in w: X[k+1][, s[j+1]], what each row sets equal to F


def stage_variables(shape: ProblemShape, stage: str) -> tuple[str, ...]:
    """The release model's node variables if ``stage`` is the release stage, else none."""
    return shape.release_class.node_variables if stage == "release" else ()


def interval_variables(
    layout: Layout, stage_index: int, k: int, j: int, node_variables: Sequence[str] = ()
) -> tuple[int, ...]:
    """Where z = (X[k], U[k], tau of the stage[, node variables at j][, x_T]) of interval k
    sits in w (``node_variables``: :func:`stage_variables` of its stage)."""
    x, u = layout.slice("X").start + N_STATES * k, layout.slice("U").start + N_CONTROLS * k
    z = [
        *range(x, x + N_STATES),
        *range(u, u + N_CONTROLS),
        layout.slice("tau").start + stage_index,
    ]
    z += [layout.slice(name).start + j for name in node_variables]
    if "heading" in layout.blocks:
        z += [layout.slice("heading").start, layout.slice("heading").start + 1]
    return tuple(z)


def interval_following(
    layout: Layout, k: int, j: int, node_variables: Sequence[str] = ()
) -> tuple[int, ...]:
    """Where X[k+1] (and the node variables at j + 1 in the release stage) of interval k
    sit in w."""
    x = layout.slice("X").start + N_STATES * (k + 1)
    following = tuple(layout.slice(name).start + j + 1 for name in node_variables)
    return (*range(x, x + N_STATES), *following)


def failsafe_interval_variables(layout: Layout, shape: ProblemShape, j: int) -> tuple[int, ...]:
    """Where z = (XF[j], UF[j], tau_F[, x_T]) of branch interval ``j`` sits in w, in the
    order of :func:`interval_variables` (branch node 0 is the release node X[k_rel])."""
    if j == 0:
        x = layout.slice("X").start + N_STATES * shape.release_node
    else:
        x = layout.slice("XF").start + N_STATES * (j - 1)
    u = layout.slice("UF").start + N_CONTROLS * j
    z = [*range(x, x + N_STATES), *range(u, u + N_CONTROLS), layout.slice("tau_F").start]
    if "heading" in layout.blocks:
        z += [layout.slice("heading").start, layout.slice("heading").start + 1]
    return tuple(z)


def failsafe_interval_following(layout: Layout, j: int) -> tuple[int, ...]:
    """Where branch node j + 1 (XF's row j) of branch interval ``j`` sits in w."""
    x = layout.slice("XF").start + N_STATES * j
    return tuple(range(x, x + N_STATES))


def interval_step(shape: ProblemShape, stage: str, count: int, z, j, p) -> list:
    """F of eq. 16 for one interval of ``stage`` from its own variables ``z``
    (:func:`interval_variables`), the interval's index ``j`` and the parameters ``p``."""
    par = OcpParameters.symbols(p, shape)
    heading = (z[-2], z[-1]) if shape.heading_free else (par.heading_e, par.heading_n)
    x, u = [z[i] for i in range(N_STATES)], [z[5], z[6]]
    first = N_STATES + N_CONTROLS + 1  # the node variables follow X[k], U[k] and tau
    variables = [z[first + i] for i in range(len(stage_variables(shape, stage)))]
    vehicle = PlaneVehicle(par, heading, shape.release_class, shape.wind_profile)
    return vehicle.step(stage, x, u, z[7] / count, j, variables)


def interval_symbols(shape: ProblemShape, stage: str, count: int, size: int, parameters: int):
    """F of eq. 16 for one interval of ``stage`` on fresh symbols: (z, j, p, F's rows as one
    column), z of ``size`` in :func:`interval_variables`' order and p of ``parameters``;
    the problem calls it per interval, its blocked derivatives differentiate it."""
    z = ca.SX.sym("z", size)
    j = ca.SX.sym("j")
    p = ca.SX.sym("p", parameters)
    return z, j, p, ca.vertcat(*interval_step(shape, stage, count, z, j, p))
