"""Real sites: DEMs, their datums and local grids, and the plan placed on them.

Reading a GeoTIFF DEM and naming its heights' datum (``dem``), the geoid
(``geoid``), a local ENU grid about the target (``grid``) and the raw raster
at full resolution in ENU (``surface``), the solver's interpolants as CasADi
functions with parametric coefficients (``spline``), the planner's plane
checked against a DEM (``plane``), the DEM as the ground a plan flies over: its
profile along a heading for the OCP and its raster for the checks (``site``), WGS84
points and ENU (``coordinates``), a request's geodetic target and start as today's ENU
fields (``request``). Obstacles, keep-out zones and the wind with height are
``planner.airspace``'s.

The room stands on ``planner.model`` and ``schemas`` and nothing above them.
"""
