"""Errors of a site's data a crew can act on: what is wrong, the limit, what to change.

They are :class:`~planner.model.errors.FieldError` values, so the service and
the command line word them as they word a request's: ``loc`` names the input
(``dem`` for an uploaded raster, the request field for a geodetic start or an
obstacle), ``value`` what was given and ``limit`` the bound it broke.
"""

from __future__ import annotations

from planner.model.errors import FieldError


class SiteError(FieldError):
    """A site's data the planner cannot use (a DEM, an obstacle, a geodetic point)."""


class DemError(SiteError):
    """A DEM that cannot be read or used: not a TIFF, no CRS, too large, implausible."""


class CoverageError(DemError):
    """A DEM that does not reach as far as the manoeuvre, or has no data under it."""


class ObstacleError(SiteError):
    """An obstacle or keep-out zone that cannot be used as given."""
