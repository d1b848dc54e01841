"""A real site in the scene: a DEM's ground, its contours and WGS84 graticule, obstacles.

The ground as a regular ENU height grid about the target (``ground``: heights,
bilinear lookup, decimation to a vertex budget, ray picking), its mesh and hillshade
(``mesh``), contour lines by marching squares (``contours``), lines of constant
latitude and longitude on it (``graticule``), obstacles and keep-out volumes as
meshes (``obstacles``), and the path against the ground: the clearance floor and the
terrain profile along the approach (``profile``). Pure functions: arrays in, arrays out.
"""
