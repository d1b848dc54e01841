"""What a release model is: the :class:`ReleaseModel` protocol and the registry of models.

A release model says how the payload leaves the vehicle (eqs. 8-11) and
everything that follows from it, in one class: the request fields it reads,
its own OCP parameters, the release stage of the multi-stage OCP (its
intervals, extra decision variables and step F of eq. 16 with its mass law,
eq. 17), the payload left at each release node for the aim of eq. 14, the
re-flight's outflow rate, the masses of the solved manoeuvre and of its dense
trajectory, the initial guess and the feasibility check of the stage's
duration. The rest of the planner asks the model and never its name.

Code that only has a problem shape's name (the OCP, the verifier's compiled
steps) finds the class with :func:`release_model_class`; a new model makes
itself known with :func:`register_release_model` and needs no edit elsewhere.
"""

from __future__ import annotations

import dataclasses
import importlib
import os
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, Literal, Protocol, TypeVar

import numpy as np

from planner.model.errors import ScenarioError

if TYPE_CHECKING:
    from planner.model.vehicle import Vehicle

Aim = Literal["first", "centroid"]
Actuator = Literal["gripper", "pump"]
LOC = "payload.release"
"""Where a request holds the release section (the prefix of its errors)."""


class PayloadParameters(Protocol):
    """The OCP parameters a release model's guesses, bounds and mass laws read (numbers or
    symbols); :class:`planner.ocp.parameters.OcpParameters` is one."""

    @property
    def m_pyld(self) -> Any:
        """The payload at the start, kg."""
        ...

    @property
    def release(self) -> Mapping[str, Any]:
        """The model's own :attr:`ReleaseModel.parameters` by name."""
        ...


@dataclass(frozen=True)
class PayloadValues:
    """:class:`PayloadParameters` as plain numbers, for code that has no OCP parameters."""

    m_pyld: float
    release: Mapping[str, float]


class VehicleParameters(PayloadParameters, Protocol):
    """What a release stage's OCP step reads besides the payload: the vehicle's mass."""

    @property
    def m_uav(self) -> Any: ...


class PlaneDynamics(Protocol):
    """The vehicle in plane T as a release stage's OCP step sees it (eq. 13 on symbols).

    :class:`planner.ocp.shooting.PlaneVehicle` is one.
    """

    @property
    def par(self) -> VehicleParameters:
        """The NLP's parameters: the base ones and the release model's own."""
        ...

    @property
    def m_loaded(self) -> Any:
        """m_UAV + m_pyld."""
        ...

    def rhs(self, z: list, mass: Any, u: list) -> list:
        """dX/dt of eq. 13 at state ``z[:5]`` with total ``mass`` under control ``u``."""
        ...

    def felt_gravity(self, z: list, u: list, mass: Any) -> Any:
        """g + dv_z/dt at state ``z[:5]`` (the gravity the fluid feels, eq. 11)."""
        ...


class ReleaseModel(Protocol):
    """One release model: how the mass leaves (eqs. 8-11) and what the planner needs of it.

    Implemented by a frozen dataclass whose fields are the request's
    ``payload.release`` fields (``model`` among them, and ``aim`` where the
    request may choose it; a one-parcel model has it as a class constant); the class is
    registered under ``model`` with :func:`register_release_model`. Members that
    code holding only a :class:`planner.ocp.layout.ProblemShape` needs are class
    members (class variables and classmethods); the others read the request's
    values from the instance.

    Identity and request
        ``model``: the name, the key of the registry, of ``ProblemShape.release_model``
        and of a request's ``payload.release.model``. ``aim``: which parcel the
        ballistic constraint G aims, ``"first"`` or the mass-weighted ``"centroid"``.
        ``__dataclass_fields__``: the request fields the model reads.
    OCP (eqs. 14-17)
        :attr:`parameters`, :meth:`parameter_values`, :meth:`stage_intervals`,
        :attr:`node_variables`, :meth:`variable_bounds`, :meth:`stage_step`,
        :meth:`payload_left`, :meth:`fixed_duration_s`.
    Initial guess
        :meth:`guess_duration_s`, :meth:`guess_variables`.
    Reports
        :meth:`flight_rate` and :meth:`flight_drops` (the verifier's ODE),
        :meth:`release_payloads` (the manoeuvre's masses), :meth:`dense_start`,
        :meth:`dense_mass` and :meth:`dense_rate` (the dense trajectory's mass law).
    Feasibility
        :meth:`check_duration`.
    Risk (:mod:`planner.risk`)
        :attr:`actuator` (whose latency delays the release), :meth:`outflow_time_scale`
        (the outflow of a payload that is not the planned one).
    """

    __dataclass_fields__: ClassVar[dict[str, Any]]
    parameters: ClassVar[tuple[str, ...]]
    """Its own OCP parameters, appended to the base ones (and inputs of its re-flight)."""
    node_variables: ClassVar[tuple[str, ...]]
    """Extra decision variables, one value per release node (the bucket's s = sqrt(m))."""
    actuator: ClassVar[Actuator]
    """What lets the payload go, for its latency: ``"gripper"`` (a magnet, a latch or a
    valve: :mod:`planner.risk` takes the gripper's latency) or ``"pump"`` (its spin-up)."""

    @property
    def model(self) -> str: ...

    @property
    def aim(self) -> Aim: ...

    def parameter_values(self) -> dict[str, float]:
        """The values of :attr:`parameters` for this request."""
        ...

    @classmethod
    def stage_intervals(cls, requested: int) -> int:
        """N_rel: the release stage's shooting intervals; 0 makes the release a mass step."""
        ...

    @classmethod
    def variable_bounds(
        cls, values: PayloadParameters, intervals: int
    ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """(lower, upper) bounds of each of :attr:`node_variables` (N_rel + 1 values each)."""
        ...

    @classmethod
    def stage_step(
        cls, vehicle: PlaneDynamics, x: list, u: list, dt: Any, j: Any, variables: Sequence
    ) -> list:
        """F of eq. 16 over release interval ``j`` with this model's mass law (eq. 17):
        X[k+1], then the :attr:`node_variables` at node j + 1 (``variables`` at node j)."""
        ...

    @classmethod
    def payload_left(
        cls, par: PayloadParameters, dt: Any, variables: Mapping[str, Any], j: int
    ) -> Any:
        """The payload aboard at release node ``j`` (symbols; ``variables`` by name, whole
        blocks), from which the parcels of the centroid aim follow (eq. 14)."""
        ...

    def fixed_duration_s(self, payload_kg: float) -> float | None:
        """tau_rel when the model fixes it (the pump's m_pyld / flow, eq. 9), else None."""
        ...

    @classmethod
    def guess_duration_s(cls, values: PayloadParameters) -> float:
        """tau_rel of the initial guess, from the OCP parameter values."""
        ...

    @classmethod
    def guess_variables(cls, values: PayloadParameters, intervals: int) -> dict[str, np.ndarray]:
        """The initial guess of :attr:`node_variables`, by name."""
        ...

    @classmethod
    def flight_rate(
        cls, par: Mapping[str, Any], x: list, thrust: Any, mass: Any, payload: Any
    ) -> Any:
        """-dm/dt >= 0 that the verifier integrates while releasing (CasADi symbols;
        ``par``: the re-flight's inputs by name, :attr:`parameters` among them, and
        ``drag_vertical``, the vertical drag in N of the drag model flown)."""
        ...

    def flight_drops(self, intervals: int) -> tuple[tuple[int, float], ...]:
        """Mass steps of the re-flight: (interval after the release node, share of the
        payload aboard that leaves at its start); the immediate model's eq. 8 is (0, 1)."""
        ...

    def outflow_time_scale(self, payload_kg: np.ndarray, planned_kg: float) -> np.ndarray:
        """The factor on the time axis of the planned outflow curve when ``payload_kg``
        (an array) is aboard instead of the planned ``planned_kg``, under the plan's felt
        gravity: the pump's m / m_planned (eq. 9), the bucket's sqrt(m / m_planned)
        (eq. 11); 1 keeps the planned curve."""
        ...

    def release_payloads(
        self, payload_kg: float, elapsed_s: np.ndarray, variables: Mapping[str, np.ndarray]
    ) -> tuple[np.ndarray, np.ndarray]:
        """Payload aboard as planned at release nodes 0..N_rel (just before any step there)
        and over the interval each of them starts; ``elapsed_s`` since t_rel."""
        ...

    def dense_start(
        self, interval_mass: np.ndarray, variables: Mapping[str, np.ndarray]
    ) -> np.ndarray:
        """The dense trajectory's mass variable at the start of each release interval."""
        ...

    def dense_mass(self, vehicle_mass_kg: float, a: np.ndarray) -> np.ndarray:
        """Total mass of the dense trajectory's mass variable ``a`` (release intervals)."""
        ...

    def dense_rate(
        self, states: np.ndarray, thrust: np.ndarray, mass: np.ndarray, drag_vertical: np.ndarray
    ) -> np.ndarray:
        """d a / dt of the dense mass variable over the release intervals (states (m, 5);
        ``drag_vertical`` (m,) N, of the plan's drag model)."""
        ...

    def check_duration(
        self, payload_kg: float, vehicle: Vehicle, intervals: int, longest_s: float
    ) -> None:
        """Raise :class:`ScenarioError` if the release cannot fit in ``intervals`` release
        intervals of at most ``longest_s`` seconds in all."""
        ...


class ReleaseDefaults:
    """Members most models share: no parameters, no extra variables, no mass step.

    A model may inherit these and define only what differs (this is a mixin,
    not the protocol: a class conforms to :class:`ReleaseModel` by its members).
    """

    parameters: ClassVar[tuple[str, ...]] = ()
    node_variables: ClassVar[tuple[str, ...]] = ()
    actuator: ClassVar[Actuator] = "gripper"

    def parameter_values(self) -> dict[str, float]:
        return {}

    @classmethod
    def stage_intervals(cls, requested: int) -> int:
        return requested

    @classmethod
    def variable_bounds(
        cls, values: PayloadParameters, intervals: int
    ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        return {}

    @classmethod
    def payload_left(
        cls, par: PayloadParameters, dt: Any, variables: Mapping[str, Any], j: int
    ) -> Any:
        raise NotImplementedError(f"{cls.__name__} has no release stage")

    def fixed_duration_s(self, payload_kg: float) -> float | None:
        return None

    @classmethod
    def guess_duration_s(cls, values: PayloadParameters) -> float:
        return 0.5

    @classmethod
    def guess_variables(cls, values: PayloadParameters, intervals: int) -> dict[str, np.ndarray]:
        return {}

    @classmethod
    def flight_rate(
        cls, par: Mapping[str, Any], x: list, thrust: Any, mass: Any, payload: Any
    ) -> Any:
        return 0.0

    def flight_drops(self, intervals: int) -> tuple[tuple[int, float], ...]:
        return ()

    def outflow_time_scale(self, payload_kg: np.ndarray, planned_kg: float) -> np.ndarray:
        return np.ones_like(payload_kg)

    def dense_start(
        self, interval_mass: np.ndarray, variables: Mapping[str, np.ndarray]
    ) -> np.ndarray:
        return interval_mass

    def dense_mass(self, vehicle_mass_kg: float, a: np.ndarray) -> np.ndarray:
        return a

    def dense_rate(
        self, states: np.ndarray, thrust: np.ndarray, mass: np.ndarray, drag_vertical: np.ndarray
    ) -> np.ndarray:
        return np.zeros(len(mass))

    def check_duration(
        self, payload_kg: float, vehicle: Vehicle, intervals: int, longest_s: float
    ) -> None:
        return None


# -- the registry -------------------------------------------------------------------

ModelClass = TypeVar("ModelClass", bound=type)
_MODELS: dict[str, type[ReleaseModel]] = {}


def register_release_model(cls: ModelClass) -> ModelClass:
    """Make ``cls`` the release model of its ``model`` name (usable as a class decorator)."""
    name = getattr(cls, "model", None)
    if not isinstance(name, str) or not dataclasses.is_dataclass(cls):
        raise TypeError(f"{cls!r} must be a dataclass with a default str field 'model'")
    known = _MODELS.get(name)
    # The same class imported again (a reloaded module) replaces itself; another may not.
    if known is not None and (known.__module__, known.__qualname__) != (
        cls.__module__,
        cls.__qualname__,
    ):
        raise ValueError(f"release model {name!r} is already {known.__qualname__}")
    _MODELS[name] = cls  # type: ignore[assignment]
    return cls


def release_model_class(name: str) -> type[ReleaseModel]:
    """The registered class of release model ``name``; KeyError names the known ones."""
    try:
        return _MODELS[name]
    except KeyError:
        raise KeyError(f"unknown release model {name!r}; known: {sorted(_MODELS)}") from None


def release_model_names() -> tuple[str, ...]:
    """The registered models' names, in the order they were registered."""
    return tuple(_MODELS)


MODULES_VARIABLE = "FIREDROP_RELEASE_MODULES"
"""Environment variable: modules a child process imports so that their models register."""


def registering_modules() -> tuple[tuple[str, str], ...]:
    """(module, the sys.path entry it imports from) of every model registered from
    outside this package, so that another process can register them too."""
    found = {}
    for cls in _MODELS.values():
        module = sys.modules.get(cls.__module__)
        file = getattr(module, "__file__", None)
        ours = cls.__module__.startswith(f"{__package__}.") or cls.__module__ == "__main__"
        if ours or file is None:
            continue
        # a.b.c in /x/a/b/c.py (or /x/a/b/c/__init__.py) imports from /x.
        depth = cls.__module__.count(".") + (Path(file).name == "__init__.py")
        found[cls.__module__] = str(Path(file).resolve().parents[depth])
    return tuple(found.items())


def import_registering_modules() -> None:
    """Import the modules :data:`MODULES_VARIABLE` names (a helper process's models)."""
    for name in filter(None, os.environ.get(MODULES_VARIABLE, "").split(",")):
        importlib.import_module(name)


def release_from_fields(model: str, fields: Mapping[str, Any]) -> ReleaseModel:
    """The release object of a request's ``payload.release`` section.

    ``fields`` are the section's values (a ``model`` among them must be ``model``);
    raises :class:`ScenarioError` for an unknown model or field.
    """
    if model not in _MODELS:
        raise ScenarioError(
            f"{LOC}.model",
            f"unknown release model {model!r}; use one of {sorted(_MODELS)}",
            model,
        )
    cls = _MODELS[model]
    known = {f.name for f in dataclasses.fields(cls)}
    for key, value in fields.items():
        if key not in known:
            raise ScenarioError(
                f"{LOC}.{key}", f"unknown field; expected one of {sorted(known)}", value
            )
    if fields.get("model", model) != model:
        raise ScenarioError(f"{LOC}.model", f"must be {model!r}", fields["model"])
    return cls(**{key: value for key, value in fields.items() if key != "model"})


def release_intervals(release: ReleaseModel, requested: int) -> int:
    """N_rel of ``release`` when the request asks for ``requested`` release intervals."""
    return type(release).stage_intervals(requested)
