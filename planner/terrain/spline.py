"""The solver's terrain: cubic B-splines whose coefficients are parameters of a compiled problem.

A problem is built once per shape and serves any scenario, so the terrain
must reach it as numbers in p, not as constants baked into its graph. Two
interpolants, each a CasADi function built once per size:

- :func:`profile_function` (``samples``): the ground's height along a fixed
  heading as a function of p_x along x_T, the form eq. 18 needs when the
  heading is fixed (the sweep's and every re-plan's problems);
- :func:`surface_function` (``nx, ny``): the height over (east, north), for a
  free heading's problem (the point is ``p_x x_T`` with x_T a variable).

Both are ``casadi.bspline`` with *parametric coefficients* (the knots are
fixed, in grid units, so they depend on the size alone); the position enters
as ``u = (x - origin) / step``, so origin, step and coefficients are all
parameters. The coefficients are fitted here, in numbers, as the
not-a-knot cubic interpolant of the samples (scipy's ``make_interp_spline``,
axis by axis for the surface): the spline passes through every sample.
``casadi.interpolant(..., "bspline", ...)`` with its values as a parameter
was set aside: it refits the spline from the values inside every call, a
linear solve over the whole grid per evaluation (docs/sites.md). The
functions are ``never_inline`` so that the planner's SX graphs embed them
as call nodes (an MX B-spline cannot be expanded to SX); jacobians and
hessians with respect to the position work through them, derivatives with
respect to the coefficients do not (they are parameters).

Outside the samples the position is clamped: the ground keeps the edge's
height (:func:`~planner.terrain.grid.manoeuvre_extent` makes the grid
larger than the manoeuvre, so a solve meets the edge only on its way).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Generic, TypeVar

import casadi as ca
import numpy as np

from planner.terrain.grid import LocalGrid
from planner.terrain.surface import Surface

T = TypeVar("T")
DEGREE = 3
MIN_SAMPLES = 4
"""A cubic not-a-knot spline needs four samples a dimension."""


def knots(samples: int) -> list[float]:
    """The not-a-knot cubic knot vector over samples at u = 0 .. samples - 1."""
    if samples < MIN_SAMPLES:
        raise ValueError(f"a cubic spline needs at least {MIN_SAMPLES} samples, got {samples}")
    last = float(samples - 1)
    return [0.0] * (DEGREE + 1) + [float(u) for u in range(2, samples - 2)] + [last] * (DEGREE + 1)


def fit_coefficients(values: np.ndarray) -> np.ndarray:
    """The coefficients of the not-a-knot cubic interpolant of samples at unit steps, along
    every axis of ``values`` (a profile, or a grid ``[i, j]``)."""
    from scipy.interpolate import make_interp_spline

    coefficients = np.asarray(values, dtype=float)
    for axis in range(coefficients.ndim):
        u = np.arange(coefficients.shape[axis], dtype=float)
        spline = make_interp_spline(u, coefficients, k=DEGREE, axis=axis)
        assert np.array_equal(spline.t, knots(len(u)))  # The knots the CasADi side assumes.
        coefficients = np.moveaxis(np.asarray(spline.c), 0, axis)  # scipy puts it first.
    return coefficients


def _clamped(u: Any, samples: int) -> Any:
    return ca.fmin(ca.fmax(u, 0.0), float(samples - 1))


@lru_cache(maxsize=32)
def profile_function(samples: int) -> ca.Function:
    """``h(p_x, origin, step, c)``: the ground's height (m) at ``p_x`` of a profile of
    ``samples`` coefficients, sample k at ``origin + k step``."""
    px, origin, step = ca.MX.sym("p_x"), ca.MX.sym("origin"), ca.MX.sym("step")
    c = ca.MX.sym("c", samples)
    u = _clamped((px - origin) / step, samples)
    height = ca.bspline(u, c, [knots(samples)], [DEGREE], 1, {})
    return ca.Function(
        f"terrain_profile_{samples}",
        [px, origin, step, c],
        [height],
        ["p_x", "origin", "step", "c"],
        ["height"],
        {"never_inline": True},
    )


@lru_cache(maxsize=32)
def surface_function(nx: int, ny: int) -> ca.Function:
    """``h(east, north, east0, north0, step, c)``: the ground's height (m) over a grid of
    nx x ny coefficients (east fastest in ``c``), node (i, j) at (east0 + i step,
    north0 + j step)."""
    east, north = ca.MX.sym("east"), ca.MX.sym("north")
    east0, north0, step = ca.MX.sym("east0"), ca.MX.sym("north0"), ca.MX.sym("step")
    c = ca.MX.sym("c", nx * ny)
    u = ca.vertcat(_clamped((east - east0) / step, nx), _clamped((north - north0) / step, ny))
    height = ca.bspline(u, c, [knots(nx), knots(ny)], [DEGREE, DEGREE], 1, {})
    return ca.Function(
        f"terrain_surface_{nx}x{ny}",
        [east, north, east0, north0, step, c],
        [height],
        ["east", "north", "east0", "north0", "step", "c"],
        ["height"],
        {"never_inline": True},
    )


def _numeric(value: np.ndarray) -> Any:
    return float(value) if value.ndim == 0 else value


def _symbolic(*values: Any) -> bool:
    return any(isinstance(v, ca.SX | ca.MX) for v in values)


@dataclass(frozen=True)
class ProfileParameters(Generic[T]):
    """A terrain profile along a fixed heading: numbers (one site) or symbols (a problem's).

    In p: ``origin_m`` (p_x of the first sample), ``step_m``, then the coefficients.
    """

    origin_m: T
    step_m: T
    coefficients: Any
    """(samples,) numbers, or a symbol vector of that size."""

    @staticmethod
    def size(samples: int) -> int:
        """Entries of p the profile takes."""
        return 2 + samples

    @classmethod
    def symbols(cls, p: Any, samples: int) -> ProfileParameters[Any]:
        """The profile's entries of a symbolic vector ``p`` (its first ``size`` entries)."""
        return cls(p[0], p[1], p[2 : 2 + samples])

    def pack(self) -> np.ndarray:
        head = np.array([self.origin_m, self.step_m], dtype=float)
        return np.concatenate((head, np.asarray(self.coefficients, dtype=float)))

    @property
    def samples(self) -> int:
        return int(self.coefficients.shape[0])

    def height_m(self, px: Any) -> Any:
        """The ground's height at ``p_x`` (a number, an array, or a CasADi symbol)."""
        args: tuple[Any, ...] = (self.origin_m, self.step_m, self.coefficients)
        if _symbolic(px, *args):
            return profile_function(self.samples)(px, *args)
        # Numbers take scipy's evaluation of the same spline: CasADi's parametric B-spline
        # costs O(coefficients) a point, fine in a solver's graph, slow for many points.
        from scipy.interpolate import BSpline

        u = np.clip((np.asarray(px, float) - self.origin_m) / self.step_m, 0, self.samples - 1)
        return _numeric(BSpline(knots(self.samples), self.coefficients, DEGREE)(u))


@dataclass(frozen=True)
class SurfaceParameters(Generic[T]):
    """A terrain surface over (east, north): numbers or symbols, like :class:`ProfileParameters`.

    In p: ``east0_m``, ``north0_m``, ``step_m``, then nx x ny coefficients, east fastest.
    """

    east0_m: T
    north0_m: T
    step_m: T
    coefficients: Any
    shape: tuple[int, int]

    @staticmethod
    def size(shape: tuple[int, int]) -> int:
        return 3 + shape[0] * shape[1]

    @classmethod
    def symbols(cls, p: Any, shape: tuple[int, int]) -> SurfaceParameters[Any]:
        return cls(p[0], p[1], p[2], p[3 : 3 + shape[0] * shape[1]], shape)

    def pack(self) -> np.ndarray:
        head = np.array([self.east0_m, self.north0_m, self.step_m], dtype=float)
        return np.concatenate((head, np.ravel(np.asarray(self.coefficients, dtype=float))))

    def height_m(self, east: Any, north: Any) -> Any:
        """The ground's height at (east, north): numbers, arrays or CasADi symbols."""
        args: tuple[Any, ...] = (self.east0_m, self.north0_m, self.step_m, self.coefficients)
        if _symbolic(east, north, *args):
            return surface_function(*self.shape)(east, north, *args)
        from scipy.interpolate import NdBSpline  # numbers: as in ProfileParameters.height_m

        nx, ny = self.shape
        u = np.clip((np.asarray(east, float) - self.east0_m) / self.step_m, 0, nx - 1)
        v = np.clip((np.asarray(north, float) - self.north0_m) / self.step_m, 0, ny - 1)
        u, v = np.broadcast_arrays(u, v)
        c = np.reshape(self.coefficients, (nx, ny), order="F")
        spline = NdBSpline((np.array(knots(nx)), np.array(knots(ny))), c, DEGREE)
        return _numeric(spline(np.stack((u, v), axis=-1)))


def profile_along(
    surface: Surface | LocalGrid,
    heading_deg: float,
    px_min_m: float,
    px_max_m: float,
    samples: int,
) -> ProfileParameters[float]:
    """The profile of ``surface`` along ``heading_deg`` from p_x = ``px_min_m`` to
    ``px_max_m`` (behind the target is negative), fitted through ``samples`` samples."""
    psi = np.radians(heading_deg)
    px = np.linspace(px_min_m, px_max_m, samples)
    heights = surface.height_m(px * np.sin(psi), px * np.cos(psi))
    if not np.isfinite(heights).all():
        raise ValueError("the surface has no height somewhere along the profile")
    step = (px_max_m - px_min_m) / (samples - 1)
    return ProfileParameters(float(px_min_m), float(step), fit_coefficients(heights))


def surface_of(grid: LocalGrid) -> SurfaceParameters[float]:
    """The cubic interpolant of a local grid (its coefficients, east fastest in p)."""
    coefficients = fit_coefficients(grid.heights_m)  # [i east, j north]
    return SurfaceParameters(
        float(grid.east_m[0]),
        float(grid.north_m[0]),
        float(grid.spacing_m),
        coefficients.ravel(order="F"),
        (len(grid.east_m), len(grid.north_m)),
    )
