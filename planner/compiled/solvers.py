"""A drop problem with its IPOPT solvers: on the compiled library when cached, else CasADi's VM.

:class:`CompiledProblem` is what the search calls: it builds the NLP of
:class:`planner.ocp.problem.DropProblem` once, keeps one buffered solver per
option variant (the cold one at construction, the others on first use), and
turns IPOPT's answer into a :class:`planner.ocp.layout.RawSolution`.
"""

from __future__ import annotations

import math
import os
import time
from typing import Any

import casadi as ca
import numpy as np

from planner.compiled import codegen
from planner.compiled.buffered import BufferedFunction, BufferedSolver
from planner.compiled.deadline import CHECK_EVERY, StopAtDeadline, extend_stop
from planner.compiled.newton import NewtonSolver
from planner.compiled.solver_options import DEFAULT_IPOPT, WARM_IPOPT
from planner.ocp import blocks
from planner.ocp.layout import Layout, ProblemShape, RawSolution
from planner.ocp.parameters import OcpParameters
from planner.ocp.problem import DropProblem

VM_DERIVATIVES = {"grad_f": "nlp_grad_f", "jac_g": "nlp_jac_g", "hess_lag": "nlp_hess_l"}
"""nlpsol's options for the derivative functions, and the names the solver gives its own."""

REPLAN_SOLVERS = ("ipopt", "newton")
"""How the warm solver solves a re-plan: IPOPT (the default), or the active-set Newton
steps of :mod:`planner.compiled.newton` with IPOPT as the fallback (not faster here:
bench/README.md, "Warm re-plans")."""


def replan_solver_from_env() -> str:
    """``FIREDROP_REPLAN_SOLVER`` (one of :data:`REPLAN_SOLVERS`), "ipopt" when unset."""
    name = os.environ.get("FIREDROP_REPLAN_SOLVER", "ipopt").strip().lower() or "ipopt"
    if name not in REPLAN_SOLVERS:
        raise ValueError(f"FIREDROP_REPLAN_SOLVER={name!r}: use one of {', '.join(REPLAN_SOLVERS)}")
    return name


class CompiledProblem:
    """The NLP of one :class:`ProblemShape` and the solvers that solve it.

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

    Attributes
    ----------
    replan_solver
        One of :data:`REPLAN_SOLVERS`: with "newton", a warm solve on IPOPT's re-plan
        options (``variants`` without its own "warm", so not the sweep's continuation)
        first tries the Newton steps and solves with IPOPT only when they do not
        converge. ``newton_tries`` and ``newton_converged`` count them.
    """

    def __init__(
        self,
        shape: ProblemShape,
        ipopt: dict[str, Any] | None = None,
        variants: dict[str, dict[str, Any]] | None = None,
    ) -> None:
        started = time.perf_counter()
        self.ocp = DropProblem(shape)
        self.approach_rollout: BufferedFunction | None = None
        if not shape.heading_free:
            self.approach_rollout = BufferedFunction(self.ocp.approach_rollout())
        self._ipopt = {**DEFAULT_IPOPT, **(ipopt or {})}
        # The warm solver is the re-plan's when the caller leaves its options alone.
        self._newton_serves_warm = "warm" not in (variants or {})
        self.replan_solver = replan_solver_from_env()
        self._newton: NewtonSolver | None = None
        self.newton_tries = self.newton_converged = 0
        variants = dict(variants or {})
        variants["warm"] = {**WARM_IPOPT, **variants.get("warm", {})}
        self._variant_options = {k: {**self._ipopt, **v} for k, v in variants.items()}
        self._bounds: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
        # Each block's slice and shape, for unpacking a solution: Layout.unpack sizes
        # every block again on each call (numpy's prod), a few per cent of a re-plan's
        # Python.
        self._blocks = [
            (name, slice(start, start + math.prod(dims)), dims)
            for name, (start, dims) in self.layout.blocks.items()
        ]
        self.library = codegen.cached_library(self.key)
        self._deadline_callback: StopAtDeadline | None = None
        self._vm_derivatives: dict[str, ca.Function] = {}
        # The solvers as called, by variant (None: the cold one), each with its buffers.
        self._solvers: dict[str | None, BufferedSolver] = {
            None: BufferedSolver(self._nlpsol(self._ipopt))
        }
        self.build_s = time.perf_counter() - started

    @property
    def shape(self) -> ProblemShape:
        return self.ocp.shape

    @property
    def layout(self) -> Layout:
        return self.ocp.layout

    @property
    def key(self) -> str:
        return self.ocp.key

    @property
    def n_constraints(self) -> int:
        return self.ocp.n_constraints

    @property
    def g_slices(self) -> dict[str, slice]:
        return self.ocp.g_slices

    def _nlpsol(self, ipopt: dict[str, Any]) -> ca.Function:
        """IPOPT on the compiled library when the cache has it, else on CasADi's VM."""
        # lam_p (the parameters' multipliers) is not used: its extra evaluation of the
        # Lagrangian's gradient costs 2 % of a short solve.
        options: dict[str, Any] = {
            "ipopt": ipopt,
            "print_time": False,
            "error_on_fail": False,
            "calc_lam_p": False,
            # A trial point where a row is NaN (the bucket's outflow about an empty bucket)
            # IPOPT backs off from; CasADi's line on stderr for each, dozens a plan, tells
            # an operator nothing. A solve that fails still says so in its return status.
            "show_eval_warnings": False,
            "iteration_callback": self._stop_at_deadline(),
            "iteration_callback_step": CHECK_EVERY,  # iteration 0, then every CHECK_EVERY
        }
        name = f"drop_{self.shape.release_model}"
        if self.library is not None:
            return ca.nlpsol(name, "ipopt", str(self.library), options)
        # On the VM, every solver of this NLP takes the first one's derivative functions:
        # CasADi would build the Jacobian and the Hessian again for each (0.2-0.9 s).
        solver = ca.nlpsol(name, "ipopt", self.ocp.nlp, {**options, **self._vm_derivatives})
        if not self._vm_derivatives:
            self._vm_derivatives = {
                option: solver.get_function(made) for option, made in VM_DERIVATIVES.items()
            }
        return solver

    def _stop_at_deadline(self) -> StopAtDeadline:
        """The iteration callback that stops a solve at the plan's deadline, made once
        per problem (CasADi holds it by reference only)."""
        if self._deadline_callback is None:
            nlp = self.ocp.nlp
            self._deadline_callback = StopAtDeadline(
                f"stop_{self.key}", nlp["x"].numel(), nlp["g"].numel(), nlp["p"].numel()
            )
        return self._deadline_callback

    def compile(self) -> None:
        """Compile this problem's NLP to C, cache it, and use it from now on.

        The library's constraints, Jacobian and Hessian come from :mod:`planner.ocp.blocks`.
        """
        options = {"print_time": False, "calc_lam_p": False}
        vm = ca.nlpsol(f"drop_{self.shape.release_model}", "ipopt", self.ocp.nlp, options)
        replacements = blocks.blocked_functions(self.ocp, vm)
        self.library = codegen.compile_library(vm, self.key, replacements)
        self._solvers = {None: BufferedSolver(self._nlpsol(self._ipopt))}
        self._newton = None

    def adopt_library(self) -> bool:
        """Solve on the compiled library from now on if it was cached since this problem
        was built on the VM (a background compile); the solvers built so far are rebuilt
        on it. True when it was swapped in."""
        if self.library is not None:
            return False
        library = codegen.cached_library(self.key)
        if library is None:
            return False
        self.library = library
        self._newton = None
        variants = [name for name in self._solvers if name is not None]
        self._solvers = {None: BufferedSolver(self._nlpsol(self._ipopt))}
        for name in variants:
            self._buffered_solver(name)
        return True

    @property
    def solver(self) -> ca.Function:
        """The cold solver (IPOPT with this problem's options)."""
        return self._solvers[None].function

    def has_variant(self, name: str) -> bool:
        """Whether the solver ``name`` of ``variants`` is built already."""
        return name in self._solvers

    def variant(self, name: str) -> ca.Function:
        """The solver ``name`` of ``variants`` (same NLP, other options), built on first use."""
        return self._buffered_solver(name).function

    def _buffered_solver(self, variant: str | None) -> BufferedSolver:
        if variant not in self._solvers:
            assert variant is not None, "the cold solver is built with the problem"
            started = time.perf_counter()
            function = self._nlpsol(self._variant_options[variant])
            self._solvers[variant] = BufferedSolver(function)
            built_s = time.perf_counter() - started
            self.build_s += built_s
            extend_stop(built_s)  # building a solver is not solving, as for the problem
        return self._solvers[variant]

    @property
    def warm_solver(self) -> ca.Function:
        """The same NLP with IPOPT's warm-start options, built on first use."""
        return self.variant("warm")

    def bounds(self, values: OcpParameters[float], fixed_tau: dict[str, float] | None = None):
        """Numeric variable bounds (lbx, ubx) for one scenario (see :meth:`DropProblem.bounds`)."""
        return self.ocp.bounds(values, fixed_tau)

    def solve(
        self,
        values: OcpParameters[float],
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
        p = values.pack(self.shape)
        # The bounds depend on the scenario only through the payload and fixed durations.
        key = (values.m_pyld, tuple(sorted((fixed_tau or {}).items())))
        if key not in self._bounds:
            self._bounds = {key: self.ocp.bounds(values, fixed_tau)}  # the last one only
        lbx, ubx = self._bounds[key]
        x0 = np.clip(guess, lbx, ubx)
        if variant == "warm" and self._newton_serves_warm and self.replan_solver == "newton":
            newton = self._newton_solve(p, x0, lbx, ubx, lam_w, lam_g)
            if newton is not None:
                return newton
        solver = self._buffered_solver(variant)
        started = time.perf_counter()
        out, stats = solver(
            x0=x0,
            p=p,
            lbx=lbx,
            ubx=ubx,
            lbg=self.ocp.lbg,
            ubg=self.ocp.ubg,
            lam_x0=lam_w,
            lam_g0=lam_g,
        )
        wall = time.perf_counter() - started
        w = out["x"]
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
            parts=self._unpack(w),
            violations=self.ocp.violations(w, out["g"], lbx, ubx),
        )

    def _unpack(self, w: np.ndarray) -> dict[str, np.ndarray]:
        """``w`` by block, as :meth:`Layout.unpack` (views into ``w``)."""
        return {name: w[where].reshape(dims) for name, where, dims in self._blocks}

    def _newton_solve(self, p, x0, lbx, ubx, lam_w, lam_g) -> RawSolution | None:
        """The Newton steps of :mod:`planner.compiled.newton` from a warm start, as a
        solution IPOPT's way ("Solve_Succeeded"), or None when they do not converge."""
        if lam_w is None or lam_g is None:
            return None
        if self._newton is None:
            self._newton = NewtonSolver(self.solver, self.ocp.lbg, self.ocp.ubg)
        self.newton_tries += 1
        started = time.perf_counter()
        found = self._newton.solve(x0, p, lbx, ubx, lam_w, lam_g)
        if found is None:
            return None
        self.newton_converged += 1
        return RawSolution(
            shape=self.shape,
            success=True,
            return_status="Solve_Succeeded",
            iterations=found.steps,
            wall_s=time.perf_counter() - started,
            cost=found.cost,
            w=found.w,
            lam_w=found.lam_w,
            lam_g=found.lam_g,
            parts=self._unpack(found.w),
            violations=self.ocp.violations(found.w, found.g, lbx, ubx),
        )
