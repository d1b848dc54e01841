"""A real site in the viewer: a DEM and obstacles, uploaded from the browser, drawn, planned over.

The Site folder (``panel``), what a loaded site is and how a request names it
(``session``), and its scene under ``/site/dem`` and ``/site/obstacles`` (``view``). The
viewer reads the GeoTIFF and the GeoJSON with the planner's own readers
(``planner.terrain``, ``planner.airspace``), so it draws exactly the ground and the
obstacles the service plans over; the plan itself still comes from the service.
"""
