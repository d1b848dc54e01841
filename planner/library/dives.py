"""The library of solved dives: nearest neighbours give a cold plan's heading basins and guesses.

A batch job (:mod:`planner.build_library`) plans a space-filling set of
scenarios with the full heading search and keeps, per release model and for
the conventional drop's envelope problem apart, each scenario's features and
each refined basin: its heading, its cost J (eq. 15) and its solution on the
requested mesh (the free-heading problem's vector without x_T, float16).

The features are invariant under a rotation of the whole scenario about the
target's vertical axis, and under its mirror image about the uphill axis: the
wind speed, the grade, the wind's bearing relative to the uphill bearing
(folded onto [0, 180] degrees), the payload share, the usable
thrust-to-weight ratio and the start's distance and altitude. A basin's
heading is kept relative to the uphill bearing and to the wind's, in the
scenario's own mirror sense; a query takes it in the frame of whichever of
the two is the stronger in its own scenario (relative to the library's
ranges), as the other may be too weak to define a direction.

Everything else (vehicle mass, drag, K_theta of eq. 6, clearance of eq. 18,
weights of eq. 15, start speed, the release model's own parameters, the node
counts and the problem's flags) must equal the library's; otherwise the
lookup says why not and the planner sweeps.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from planner.model.constants import GRAVITY_MPS2
from planner.model.scenario import Scenario
from planner.ocp.values import scenario_values, shape_for

LIBRARY_VERSION = 1
LIBRARY_FILE = f"dive_library_v{LIBRARY_VERSION}.npz"
LIBRARY_VARIABLE = "FIREDROP_LIBRARY"
"""Unset, ``on`` (or ``1``, ``true``, ``yes``) turns the library on (the default), a path
loads that file; ``off`` (or ``0``, ``false``, ``no``) leaves it off."""

FEATURE_NAMES = (
    "wind",
    "grade",
    "wind_along_slope",
    "wind_across_slope",
    "payload_share",
    "thrust_to_weight",
    "distance",
    "altitude",
)
WIND_SCALE_MPS = 8.0
GRADE_SCALE_PERCENT = 60.0
SHARE_SCALE = 0.30
THRUST_TO_WEIGHT_SCALE = 0.45
DISTANCE_SCALE_M = 55.0
ALTITUDE_SCALE_M = 25.0
"""The spans of the scenario space (bench/scenarios.random_scenarios): a unit step in each
normalised feature is the whole span of that quantity."""

VARYING_VALUES = frozenset(
    {"m_pyld", "f_usable", "wind_e", "wind_n", "grad_e", "grad_n", "px0", "pz0"}
    # The plume's cylinder is in the NLP only with the keep-out flag, which the shape
    # key compares; its radius follows the payload's footprint.
    | {"zone_radius", "plume_height"}
    # The thrust floor is a share of the motors' maximum, as f_usable is: the features
    # describe it through the thrust-to-weight, and the share itself is compared.
    | {"f_min"}
)
"""The OCP parameters the features describe (or the shape leaves out); every other one
must be the library's own."""


@dataclass(frozen=True)
class Frame:
    """How a scenario sits: ``mirror`` (+1 or -1, the sense in which headings are read)
    and the two reference bearings, uphill and wind-from, in degrees."""

    mirror: float
    uphill_deg: float
    wind_deg: float
    wind_dominant: bool

    def relative(self, heading_deg: float) -> tuple[float, float]:
        """``heading_deg`` relative to the uphill and to the wind bearing, mirrored."""
        return (
            (self.mirror * (heading_deg - self.uphill_deg)) % 360.0,
            (self.mirror * (heading_deg - self.wind_deg)) % 360.0,
        )

    def absolute(self, uphill_rel_deg: float, wind_rel_deg: float) -> float:
        """The compass heading of a basin kept as :meth:`relative`, in this scenario's
        dominant frame."""
        if self.wind_dominant:
            return (self.wind_deg + self.mirror * wind_rel_deg) % 360.0
        return (self.uphill_deg + self.mirror * uphill_rel_deg) % 360.0


def scenario_features(scenario: Scenario) -> tuple[np.ndarray, Frame]:
    """The normalised features (:data:`FEATURE_NAMES`) of ``scenario`` and its frame."""
    wind, terrain = scenario.environment.wind, scenario.environment.terrain
    m_uav, m_pyld = scenario.vehicle.mass_kg, scenario.payload.mass_kg
    w = wind.speed_mps / WIND_SCALE_MPS
    g = terrain.grade_percent / GRADE_SCALE_PERCENT
    relative = (wind.from_bearing_deg - terrain.uphill_bearing_deg) % 360.0
    mirror = 1.0 if relative <= 180.0 else -1.0
    phi = math.radians(relative if mirror > 0 else 360.0 - relative)
    # The wind's direction against the slope matters only as far as both are there.
    both = math.sqrt(w * g)
    share = m_pyld / (m_uav + m_pyld)
    thrust_to_weight = scenario.vehicle.usable_thrust_n / ((m_uav + m_pyld) * GRAVITY_MPS2)
    features = np.array(
        [
            w,
            g,
            both * math.cos(phi),
            both * math.sin(phi),
            share / SHARE_SCALE,
            thrust_to_weight / THRUST_TO_WEIGHT_SCALE,
            scenario.start.distance_m / DISTANCE_SCALE_M,
            scenario.start.altitude_m / ALTITUDE_SCALE_M,
        ]
    )
    frame = Frame(mirror, terrain.uphill_bearing_deg, wind.from_bearing_deg, w > g)
    return features, frame


def library_key(scenario: Scenario) -> str:
    """The sub-library of a scenario: its release model, and the envelope problem's apart."""
    model = scenario.payload.release.model
    return f"{model}_envelope" if scenario.within_envelope else model


def fixed_values(scenario: Scenario) -> dict[str, float]:
    """The OCP parameters the features do not describe (they must match the library's)."""
    values = scenario_values(scenario).named()
    fixed = {k: v for k, v in values.items() if k not in VARYING_VALUES}
    fixed["min_thrust_fraction"] = scenario.vehicle.min_thrust_fraction
    return fixed


@dataclass(frozen=True)
class Basin:
    """One refined basin of one library scenario."""

    scenario: int  # row of the library's scenarios
    uphill_rel_deg: float
    wind_rel_deg: float
    cost: float
    guess: np.ndarray  # the free-heading solution without x_T (float16)


@dataclass(frozen=True)
class Neighbour:
    """A library scenario near the query: its distance and its basins, best first."""

    distance: float
    features: np.ndarray
    basins: list[Basin]


class SubLibrary:
    """The solved dives of one release model (and problem: plain or envelope)."""

    def __init__(self, arrays: dict[str, np.ndarray], meta: dict) -> None:
        self.features = np.asarray(arrays["features"], dtype=float)  # (n, 8)
        self.basin_scenario = np.asarray(arrays["basin_scenario"], dtype=int)  # (b,)
        self.basin_heading = np.asarray(arrays["basin_heading"], dtype=float)  # (b, 2)
        self.basin_cost = np.asarray(arrays["basin_cost"], dtype=float)  # (b,)
        self.basin_guess = np.asarray(arrays["basin_guess"])  # (b, len) float16
        self.shape_key: str = meta["shape"]
        self.fixed: dict[str, float] = meta["fixed"]
        self._by_scenario: dict[int, list[int]] = {}
        order = np.argsort(self.basin_cost, kind="stable")
        for b in order:
            self._by_scenario.setdefault(int(self.basin_scenario[b]), []).append(int(b))

    def __len__(self) -> int:
        return len(self.features)

    def mismatch(self, scenario: Scenario) -> str | None:
        """Why the library does not describe ``scenario`` (None: it does)."""
        shape = shape_for(scenario, scenario.nodes, True)
        if shape.key != self.shape_key:
            return f"problem {shape.key} is not the library's {self.shape_key}"
        values = fixed_values(scenario)
        for name, kept in self.fixed.items():
            if not math.isclose(values.get(name, math.nan), kept, rel_tol=1e-9, abs_tol=1e-12):
                return f"{name} = {values.get(name)} is not the library's {kept}"
        return None

    def nearest(self, features: np.ndarray, count: int) -> list[Neighbour]:
        """The ``count`` library scenarios nearest to ``features``, nearest first."""
        if not len(self.features):
            return []
        distance = np.linalg.norm(self.features - features, axis=1)
        rows = np.argsort(distance, kind="stable")[:count]
        return [Neighbour(float(distance[r]), self.features[r], self._basins(int(r))) for r in rows]

    def _basins(self, row: int) -> list[Basin]:
        return [
            Basin(
                row,
                float(self.basin_heading[b, 0]),
                float(self.basin_heading[b, 1]),
                float(self.basin_cost[b]),
                self.basin_guess[b],
            )
            for b in self._by_scenario.get(row, [])
        ]


class DiveLibrary:
    """The sub-libraries of one data file, by :func:`library_key`."""

    def __init__(self, parts: dict[str, SubLibrary], meta: dict) -> None:
        self.parts = parts
        self.meta = meta

    @classmethod
    def load(cls, path: str | Path) -> DiveLibrary:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            if meta.get("version") != LIBRARY_VERSION:
                raise ValueError(
                    f"{path}: library version {meta.get('version')}, "
                    f"this planner reads {LIBRARY_VERSION}"
                )
            parts = {}
            for key, sub_meta in meta["parts"].items():
                arrays = {name: data[f"{key}/{name}"] for name in ARRAY_NAMES}
                parts[key] = SubLibrary(arrays, sub_meta)
        return cls(parts, meta)

    def part(self, scenario: Scenario) -> SubLibrary | None:
        return self.parts.get(library_key(scenario))


ARRAY_NAMES = ("features", "basin_scenario", "basin_heading", "basin_cost", "basin_guess")


def packaged_path() -> Path:
    """Where the shipped library file is (planner/data/)."""
    return Path(str(resources.files("planner") / "data" / LIBRARY_FILE))


OFF_WORDS = frozenset({"off", "0", "false", "no"})
ON_WORDS = frozenset({"", "on", "1", "true", "yes"})
"""Unset is on: a cold plan in a few solves instead of the sweep's many, and within the
library's quality gate of the sweep's cost (bench/README.md, "Cold starts")."""


def setting_problem(setting: str) -> str | None:
    """What is wrong with ``FIREDROP_LIBRARY=setting`` (None: nothing): a word that is
    neither on nor off names a library file, which must be there."""
    word = setting.strip().lower()
    if word in ON_WORDS | OFF_WORDS or Path(setting.strip()).is_file():
        return None
    return (
        "no such library file; give on (the shipped library), off (the heading sweep "
        "alone) or the path of a library file"
    )


def library_from_env(enabled: bool | None = None) -> DiveLibrary | None:
    """The library a planner uses: none when ``enabled`` is False, or when it is None and
    ``FIREDROP_LIBRARY`` says off; the file that variable names, or the shipped one (none
    when it is missing: an install without planner/data/ sweeps).

    Raises
    ------
    ValueError
        When the variable names a file that is not there, or one of another version.
    """
    setting = os.environ.get(LIBRARY_VARIABLE, "").strip()
    word = setting.lower()
    if enabled is False or (enabled is None and word in OFF_WORDS):
        return None
    named = word not in ON_WORDS | OFF_WORDS
    problem = setting_problem(setting) if named else None
    if problem is not None:
        raise ValueError(f"{LIBRARY_VARIABLE}={setting}: {problem}")
    path = Path(setting) if named else packaged_path()
    if not path.is_file():
        return None
    return DiveLibrary.load(path)
