"""The tracker's backward Riccati sweep compiled: :func:`riccati_sweep`.

The same sweep as :func:`planner.sim.tracker.riccati`, which stays the reference (and
what ``FIREDROP_MC_ENGINE=numpy`` runs): the same products in the same order, numba's
``@`` and ``np.linalg.solve`` calling BLAS's dgemm and LAPACK's dgesv as numpy's do, so
the gains are the reference's to the bit where both link the same BLAS (a test; the
wheels here: numpy's and scipy's OpenBLAS). numpy's sweep is a Python loop of ~10 small
array calls a step: ~6-9 ms of a 180-step plan, against ~0.3 ms here.

Imported at the first compiled sweep (numba's import is not part of ``import planner``);
its machine code is cached on disk like :mod:`planner.sim.kernel`'s (keyed by this
file's text, which reads no other module's globals).
"""

from __future__ import annotations

import numba
import numpy as np


def _njit(function):
    """numba.njit with the machine code cached on disk; where no cache directory is
    writable numba refuses ``cache=True`` at import, and the sweep then compiles in memory
    at its first call (as :func:`planner.sim.kernel.njit`)."""
    try:
        return numba.njit(cache=True, nogil=True)(function)
    except RuntimeError:
        return numba.njit(nogil=True)(function)


@_njit
def riccati_sweep(
    a: np.ndarray, b: np.ndarray, dt: np.ndarray, q: np.ndarray, r: np.ndarray, p_end: np.ndarray
) -> np.ndarray:
    """Gains K_k (M, 2, 5) of ``dx[k+1] = A_k dx[k] + B_k du[k]`` (A (M, 5, 5), B (M, 5, 2),
    C-contiguous) with stage weights Q dt_k, R dt_k and terminal weight ``p_end``."""
    p = p_end.copy()
    gains = np.empty((len(dt), 2, 5))
    for k in range(len(dt) - 1, -1, -1):
        ak, bk = a[k], b[k]
        pb = p @ bk
        gain = np.linalg.solve(r * dt[k] + bk.T @ pb, pb.T @ ak)
        p = q * dt[k] + ak.T @ p @ (ak - bk @ gain)
        p = 0.5 * (p + p.T)  # as the reference: symmetric against rounding
        gains[k] = gain
    return gains
