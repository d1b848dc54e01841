"""Compiled solvers: the NLP's functions as C, built once per machine and cached.

CasADi evaluates the NLP's functions (constraints, Jacobian, Lagrangian
Hessian) in its virtual machine unless they are generated as C and compiled.
A solve on the compiled library takes about two thirds of the VM's time
(with the compact derivatives of :mod:`planner.ocp.blocks`), and the library
loads in milliseconds, so a restarted worker does not pay the symbolic build
again.

The re-flight of :mod:`planner.report.verify` is compiled the same way (one step
function per release model, a few seconds each).

Libraries live in ``FIREDROP_SOLVER_CACHE`` (default ``~/.cache/firedrop``),
keyed by the problem shape and a hash of the modules that define it, so a
change to the model never loads a stale solver. ``firedrop compile-solvers``
fills the cache (the Dockerfile runs it at build time); without a cached
library the planner uses CasADi's virtual machine, which gives the same plans.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path

import casadi as ca

MATHS_MODULES = (
    "ocp/layout.py",
    "ocp/parameters.py",
    "ocp/shooting.py",
    "ocp/problem.py",
    "ocp/blocks.py",
    "model/dynamics.py",
    "model/environment.py",
    "model/release/__init__.py",
    "model/release/base.py",
    "model/release/immediate.py",
    "model/release/pump.py",
    "model/release/bucket.py",
    "model/ballistics.py",
    "model/constants.py",
    "terrain/spline.py",
    "ocp/obstacle_rows.py",
    "airspace/clearance.py",
    "airspace/corridor.py",
    "airspace/profile_sx.py",
    "airspace/wind_profile.py",
)
"""What the NLP is made of, under planner/ (with CasADi's version and the compiler flags,
the cache key): every module whose code runs while :class:`planner.ocp.problem.DropProblem`
and its blocked derivatives are built (tests/planner/compiled/test_maths_modules.py)."""
FLIGHT_MODULES = (
    "compiled/flight_step.py",
    "airspace/wind_profile.py",
    "model/airframe.py",
    "model/dynamics.py",
    "model/environment.py",
    "model/release/__init__.py",
    "model/release/base.py",
    "model/release/immediate.py",
    "model/release/pump.py",
    "model/release/bucket.py",
    "model/constants.py",
)
"""What the re-flight is made of (re-flight libraries are keyed ``flight_*``): the modules
whose code runs while :func:`planner.compiled.flight_step.flight_step` is built, not the
cache's own code (:mod:`planner.compiled.flights`)."""
COMPILER_FLAGS = ("-O1", "-fPIC", "-shared")


def cache_dir() -> Path:
    """The solver cache directory (``FIREDROP_SOLVER_CACHE``, else the XDG cache)."""
    environ = os.environ
    return _cache_dir(
        environ.get("FIREDROP_SOLVER_CACHE"), environ.get("XDG_CACHE_HOME"), environ.get("HOME")
    )


@lru_cache(maxsize=16)
def _cache_dir(explicit: str | None, xdg: str | None, home: str | None) -> Path:
    # Keyed by the variables it reads: every problem lookup asks (LibraryWatch), and
    # building the path (Path.home) took a few per cent of a warm re-plan.
    if explicit is not None:
        return Path(explicit)
    return Path(xdg if xdg is not None else Path.home() / ".cache") / "firedrop"


def _hash(modules: tuple[str, ...]) -> str:
    here = Path(__file__).parents[1]  # planner/
    version = ca.__version__  # type: ignore[attr-defined]  # not in CasADi's stubs
    digest = hashlib.sha256(" ".join((version, *COMPILER_FLAGS)).encode())
    for name in modules:
        digest.update((here / name).read_bytes())
    return digest.hexdigest()[:16]


_HASHES = {"nlp": _hash(MATHS_MODULES), "flight": _hash(FLIGHT_MODULES)}


def library_path(key: str) -> Path:
    """Where the compiled library of ``key`` (a problem, or ``flight_*``) is cached."""
    kind = "flight" if key.startswith("flight_") else "nlp"
    return cache_dir() / f"{key}-{_HASHES[kind]}.so"


def cached_library(key: str) -> Path | None:
    path = library_path(key)
    return path if path.is_file() else None


class LibraryWatch:
    """Tells when libraries may have been added to the cache since the last look.

    A background compile (``firedrop serve``) adds libraries while workers solve
    on the VM; one ``stat`` of the cache directory per look is cheap enough for
    every problem lookup, and a library is moved in by a rename, which changes it.
    """

    def __init__(self) -> None:
        self._seen = self._mtime()

    @staticmethod
    def _mtime() -> int:
        try:
            return cache_dir().stat().st_mtime_ns
        except OSError:
            return 0

    def changed(self) -> bool:
        now = self._mtime()
        if now == self._seen:
            return False
        self._seen = now
        return True


NLP_FUNCTIONS = ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_grad", "nlp_hess_l")
"""What IPOPT calls, besides the oracle ``nlp``: the names ``nlpsol`` loads from a library."""


def compile_library(solver: ca.Function, key: str, replacements: dict[str, ca.Function]) -> Path:
    """Generate C for ``solver``'s NLP functions, with ``replacements`` (by name: the
    blocked functions of :mod:`planner.ocp.blocks`) for CasADi's own, compile, and cache.

    ``solver`` is an ``nlpsol`` on CasADi's VM; the library holds the same
    functions under the same names as its ``generate_dependencies``, so
    ``nlpsol`` loads it in the same way.
    """

    def generate(name: str) -> None:
        generator = ca.CodeGenerator(name, {"with_header": False})
        generator.add(solver.oracle())
        for function in NLP_FUNCTIONS:
            replaced = function in replacements
            generator.add(replacements[function] if replaced else solver.get_function(function))
        generator.generate()

    return _build(key, generate)


def compile_function(function: ca.Function, key: str) -> Path:
    """Generate C for ``function`` itself (load it with ``ca.external``), compile, cache."""
    return _build(key, lambda name: function.generate(name))


def _build(key: str, generate: Callable[[str], object]) -> Path:
    target = library_path(key)
    target.parent.mkdir(parents=True, exist_ok=True)
    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        raise RuntimeError("no C compiler (gcc or cc) on PATH: cannot compile solvers")
    with tempfile.TemporaryDirectory() as work:
        source = Path(work) / f"{key}.c"
        cwd = os.getcwd()
        try:
            os.chdir(work)  # CasADi's generators write into the working directory
            generate(source.name)
        finally:
            os.chdir(cwd)
        built = Path(work) / f"{key}.so"
        subprocess.run(
            [compiler, *COMPILER_FLAGS, str(source), "-o", str(built), "-lm"],
            check=True,
            capture_output=True,
        )
        # Atomic: a worker starting meanwhile sees the old library or the new, never half.
        partial = target.with_suffix(f".{os.getpid()}.part")
        shutil.copyfile(built, partial)
        os.replace(partial, target)
    return target
