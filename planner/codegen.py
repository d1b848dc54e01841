"""Compiled solvers: the NLP's functions as C, built once per machine and cached.

CasADi evaluates the NLP's functions (constraints, Jacobian, Lagrangian
Hessian) in its virtual machine unless they are generated as C and compiled.
The compiled library is about a third faster per solve and loads in
milliseconds, so a restarted worker does not pay the symbolic build again.

Libraries live in ``FIREDROP_SOLVER_CACHE`` (default ``~/.cache/firedrop``),
keyed by the problem shape and a hash of the planner's maths modules, so a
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
from pathlib import Path

import casadi as ca

MATHS_MODULES = (
    "ocp.py",
    "dynamics.py",
    "environment.py",
    "release.py",
    "ballistics.py",
    "constants.py",
    "codegen.py",
)
COMPILER_FLAGS = ("-O1", "-fPIC", "-shared")


def cache_dir() -> Path:
    default = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "firedrop"
    return Path(os.environ.get("FIREDROP_SOLVER_CACHE", default))


def _maths_hash() -> str:
    here = Path(__file__).parent
    digest = hashlib.sha256(ca.__version__.encode())
    for name in MATHS_MODULES:
        digest.update((here / name).read_bytes())
    return digest.hexdigest()[:16]


_HASH = _maths_hash()


def library_path(key: str) -> Path:
    """Where the compiled library of problem ``key`` is cached."""
    return cache_dir() / f"{key}-{_HASH}.so"


def cached_library(key: str) -> Path | None:
    path = library_path(key)
    return path if path.is_file() else None


def compile_library(solver: ca.Function, key: str) -> Path:
    """Generate C for ``solver``'s NLP functions, compile it, and cache the library."""
    target = library_path(key)
    target.parent.mkdir(parents=True, exist_ok=True)
    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        raise RuntimeError("no C compiler (gcc or cc) on PATH: cannot compile solvers")
    with tempfile.TemporaryDirectory() as work:
        source = Path(work) / f"{key}.c"
        cwd = os.getcwd()
        try:
            os.chdir(work)  # generate_dependencies writes into the working directory
            solver.generate_dependencies(source.name)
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
