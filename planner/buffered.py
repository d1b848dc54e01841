"""An NLP solver called on numpy arrays it owns: no conversion of its inputs and outputs.

Calling a CasADi ``Function`` with numpy arrays converts each input to a ``DM``
and each output back, and allocates the solver's work vectors, on every call:
about 0.3 ms a solve here, a tenth of a re-plan's IPOPT and as much as half an
iteration of a sweep solve. A ``FunctionBuffer`` binds the inputs and outputs
once to arrays and then evaluates in place (bench/README.md, seventh session).
"""

from __future__ import annotations

import threading
from typing import Any

import casadi as ca
import numpy as np


class BufferedSolver:
    """``solver`` (an ``nlpsol``) evaluated on its own input and output arrays.

    One call at a time: the arrays are shared, so calls from several threads
    take turns (a planner solves in one thread; the helper is a process).
    """

    def __init__(self, solver: ca.Function) -> None:
        self.function = solver
        self._buffer, self._evaluate = solver.buffer()
        self._defaults = {
            solver.name_in(i): np.asarray(solver.default_in(i), dtype=float)
            for i in range(solver.n_in())
        }
        self._in = {
            name: np.full(solver.nnz_in(i), self._defaults[name])
            for i, name in enumerate(solver.name_in())
        }
        self._out = {name: np.zeros(solver.nnz_out(i)) for i, name in enumerate(solver.name_out())}
        for i, name in enumerate(solver.name_in()):
            self._buffer.set_arg(i, memoryview(self._in[name]))
        for i, name in enumerate(solver.name_out()):
            self._buffer.set_res(i, memoryview(self._out[name]))
        self._lock = threading.Lock()

    def __call__(self, **inputs: np.ndarray | None) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Solve; inputs left out (or None) take the solver's defaults (zero multipliers).

        Returns copies of the outputs (``x``, ``f``, ``g``, ``lam_x``, ``lam_g``, ...)
        and IPOPT's statistics.
        """
        unknown = set(inputs) - set(self._in)
        if unknown:
            raise KeyError(f"unknown solver inputs {sorted(unknown)}")
        with self._lock:
            for name, array in self._in.items():
                value = inputs.get(name)
                array[:] = self._defaults[name] if value is None else value
            self._evaluate()
            code = self._buffer.ret()
            if code != 0:
                raise RuntimeError(f"{self.function.name()} failed (return code {code})")
            return {name: array.copy() for name, array in self._out.items()}, self._buffer.stats()
