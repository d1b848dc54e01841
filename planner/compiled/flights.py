"""The re-flight's compiled steps: the planned controls flown by fine RK4 steps, as C.

The verifier (:mod:`planner.report.verify`) flies every plan again with an
integrator independent of the OCP's one step per interval: 16 RK4 steps per
shooting interval, with the release model integrated as the ODE it is, in the truth
model of :mod:`planner.model.airframe` (its switches are inputs, so one function flies
the truth model and the planning model alike). One
CasADi function per release model steps one interval; it is generated as C and
cached like the problems' (:mod:`planner.compiled.codegen`), and chained over
a plan's intervals with ``mapaccum``. The step's maths is
:mod:`planner.compiled.flight_step`'s; this module caches and chains it.
"""

from __future__ import annotations

import casadi as ca

from planner.compiled import codegen
from planner.compiled.buffered import BufferedFunction
from planner.compiled.flight_step import (
    FINE_STEPS,
    SAMPLES_PER_INTERVAL,
    TOLERANCE,
    flight_inputs,
    flight_key,
    flight_step,
)
from planner.model.release import RELEASE_MODELS

__all__ = ["SAMPLES_PER_INTERVAL", "Flights", "flight_inputs", "flight_key"]

DESCRIPTIONS = {
    "rk": f"RK4, {FINE_STEPS * SAMPLES_PER_INTERVAL} steps per shooting interval",
    "cvodes": f"SUNDIALS CVODES, Adams, abstol = reltol = {TOLERANCE:g}",
}


class Flights:
    """Re-flight functions, one per (release model, intervals); build once.

    ``method`` is ``"rk"`` (fixed fine RK4 steps, cheap and deterministic: the
    default) or a key of :data:`planner.compiled.flight_step.INTEGRATORS`. The ``"rk"``
    step runs as C when :meth:`compile` has cached it (about ten times faster than
    CasADi's VM)."""

    def __init__(self, method: str = "rk") -> None:
        self.method = method
        self.description = DESCRIPTIONS[method]
        self._steps: dict[tuple[str, str], ca.Function] = {}
        self._chains: dict[tuple[str, int, str], BufferedFunction] = {}
        self._on_vm: set[tuple[str, str]] = set()  # (release model, profile) steps on the VM
        self._watch = codegen.LibraryWatch()

    def step(self, release_model: str, wind_profile: str = "") -> ca.Function:
        """The step of ``release_model`` (in a wind profile of that model: the VM's until
        :meth:`compile` has cached it)."""
        key = (release_model, wind_profile)
        if key not in self._steps:
            name = flight_key(release_model, wind_profile)
            library = codegen.cached_library(name) if self.method == "rk" else None
            if library is not None:
                step = ca.external(name, str(library))
            else:
                step = flight_step(release_model, self.method, wind_profile)
                self._on_vm.add(key)
            self._steps[key] = step
        return self._steps[key]

    def chain(self, release_model: str, intervals: int, wind_profile: str = "") -> BufferedFunction:
        """(z0, q (inputs x intervals)) -> (z at each interval's end, z at every sample)."""
        if self._watch.changed():
            self._adopt_compiled()
        key = (release_model, intervals, wind_profile)
        if key not in self._chains:
            chain = self.step(release_model, wind_profile).mapaccum("flight", intervals)
            self._chains[key] = BufferedFunction(chain)
        return self._chains[key]

    def _adopt_compiled(self) -> None:
        """Drop the VM steps (and their chains) whose C has been cached since: a background
        compile; they are rebuilt on the library at their next use."""
        if self.method != "rk":
            return
        cached = [k for k in self._on_vm if codegen.cached_library(flight_key(*k)) is not None]
        for model, profile in cached:
            self._on_vm.discard((model, profile))
            del self._steps[(model, profile)]
            for key in [k for k in self._chains if (k[0], k[2]) == (model, profile)]:
                del self._chains[key]

    @property
    def compiled(self) -> bool:
        """Whether every built-in release model's step is cached as C."""
        return all(codegen.cached_library(flight_key(m)) is not None for m in RELEASE_MODELS)

    def compiled_in(self, wind_profile: str) -> bool:
        """Whether every built-in release model's step in a ``wind_profile`` wind (a
        profile model, :func:`planner.airspace.wind_profile.profile_kind`) is cached as C."""
        return all(
            codegen.cached_library(flight_key(m, wind_profile)) is not None for m in RELEASE_MODELS
        )

    def compile(self) -> None:
        """Generate the ``"rk"`` steps as C, compile and cache them, and use them."""
        self.compile_in("")

    def compile_in(self, wind_profile: str) -> None:
        """:meth:`compile` for the steps in a ``wind_profile`` wind ("": the uniform one)."""
        for model in RELEASE_MODELS:
            key = flight_key(model, wind_profile)
            codegen.compile_function(flight_step(model, "rk", wind_profile), key)
        self._steps.clear()
        self._chains.clear()
        self._on_vm.clear()
