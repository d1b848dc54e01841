"""The NLP's vector layout: parameters, problem shapes, decision variables, solutions.

Direct multiple shooting with one RK4 step per interval (eq. 16). Three
stages, approach -> release -> recovery, each with its own free duration
tau_a = N_a dt_a (dt_a >= 1 ms); the immediate model has no release stage.
Decision variables, in order:

    X[0..N] (p_x, v_x, p_z, v_z, theta)   states at the nodes
    U[0..N-1] (theta_ref, u)               controls, held over each interval
    tau                                     stage durations
    t_ff                                    fall time of the aimed payload
    release node variables [0..N_rel]       the release model's own (the bucket's s)
    XF[1..N_F], UF[0..N_F-1], tau_F         the stuck-payload branch (failsafe only)
    x_T = (east, north)                     heading (free heading only)

The stuck-payload branch (``ProblemShape.failsafe``) starts at the release
node X[k_rel] itself (its node 0 is no variable of its own), carries the whole
payload over N_F = N_rel + N_rec intervals of its own free duration tau_F, and
keeps eq. 18 at every node. Its blocks come before the heading, so a fixed
heading's vector is still the start of a free heading's.

Two flags add constraint rows and no variables: ``envelope`` (the conventional
drop of the paper's introduction: pitch within theta_nd of eq. 3 and speed
within v_nd of eq. 4 at every node) and ``keep_out`` (the nodes from the
release on outside the fire zone's plume cylinder, ``zone_radius`` and
``plume_height``). Without them the NLP is the one before them.

``terrain_samples`` (fixed heading only) puts a DEM's ground along the heading in
p, a cubic spline h(p_x) of that many coefficients
(:func:`planner.terrain.spline.profile_function`): eq. 18 and the terminal rows
then keep clear of h(p_x) instead of the plane. Without it the NLP is the plane's.
``obstacle_polygons`` and ``obstacle_segments`` (fixed heading only) put that many
polygons' distance profiles and power-line segments in p
(:mod:`planner.airspace.corridor`), kept clear of by a margin on every interval
(:mod:`planner.ocp.obstacle_rows`).

Every scenario value (vehicle, payload, wind, terrain, start, weights,
clearance, heading, the release model's own) is a parameter: a problem is
built once per :class:`ProblemShape` and then serves any scenario of that
shape. The parameter vector p is declared in :mod:`planner.ocp.parameters`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from planner.model.release import ReleaseModel, release_model_class

N_STATES = 5
N_CONTROLS = 2
PITCH_LIMIT_RAD = math.pi / 2


@dataclass(frozen=True)
class ProblemShape:
    """What a compiled problem is built for; everything else is a parameter."""

    release_model: str  # the release model's name (planner.model.release)
    approach: int
    release: int  # N_rel; 0 for a model whose release is a mass step (eq. 8)
    recovery: int
    heading_free: bool
    failsafe: bool = False  # the stuck-payload branch (docs/design.md)
    envelope: bool = False  # the conventional drop: inside the safe envelope of eqs. 3-5
    keep_out: bool = False  # the release and recovery nodes outside the plume cylinder
    terrain_samples: int = (
        0  # a DEM's ground profile h(p_x) of this many coefficients; 0: the plane
    )
    wind_profile: str = ""  # the wind's profile model (wind_profile.profile_kind); "": uniform
    obstacle_polygons: int = 0  # polygons (prisms, no-fly zones) kept clear of (fixed heading)
    obstacle_segments: int = 0  # power-line segments kept clear of (fixed heading)

    @property
    def key(self) -> str:
        """A file-name-safe name of this shape (the compiled-solver cache's key)."""
        heading = "free" if self.heading_free else "fixed"
        flags = "_failsafe" if self.failsafe else ""
        flags += "_envelope" if self.envelope else ""
        flags += "_keepout" if self.keep_out else ""
        flags += f"_dem{self.terrain_samples}" if self.terrain_samples else ""
        flags += f"_wind{self.wind_profile}" if self.wind_profile else ""
        if self.obstacle_polygons or self.obstacle_segments:
            flags += f"_obs{self.obstacle_polygons}x{self.obstacle_segments}"
        return (
            f"drop_{self.release_model}_{self.approach}_{self.release}_{self.recovery}"
            f"_{heading}{flags}"
        )

    @property
    def failsafe_intervals(self) -> int:
        """N_F: the branch has as many intervals as the nominal plan after k_rel (0 without)."""
        return self.release + self.recovery if self.failsafe else 0

    @property
    def release_class(self) -> type[ReleaseModel]:
        """The class of the release model: its OCP parameters, variables and step."""
        return release_model_class(self.release_model)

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


SolverKey = tuple[ProblemShape, bool, str | None]
"""One IPOPT solver of a planner's problems: (shape, sweep mesh, variant; None: the cold one)."""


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
    for name in shape.release_class.node_variables:
        layout.add(name, shape.release + 1)
    if shape.failsafe:
        layout.add("XF", shape.failsafe_intervals, N_STATES)  # branch nodes 1..N_F
        layout.add("UF", shape.failsafe_intervals, N_CONTROLS)
        layout.add("tau_F", 1)
    if shape.heading_free:
        layout.add("heading", 2)  # last, so a free-heading solution starts as a fixed one
    return layout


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
