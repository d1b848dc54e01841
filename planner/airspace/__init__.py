"""The air a drop flies through: obstacles and keep-out zones, and a wind that changes with height.

Obstacles and keep-out zones from GeoJSON in the site's ENU frame (``obstacles``: prisms
with a height, wires with a height and a radius, no-fly polygons), their signed
distances, smooth for the solver and exact for the verifier (``clearance``), and the
wind profile (``wind_profile``: power law, log law or measured layers from a reference
height, as problem-shape choices with parametric numbers: ``profile_kind``,
``profile_values``, ``profile_wind``). The OCP and every flight fly the wind profile
(docs/sites.md, "Wind with height"); obstacles not yet (``planner.model.feasibility``
refuses them), their geometry and numbers are tested here.

The room stands on ``planner.terrain`` (coordinates, errors), ``planner.model`` and
``schemas``.
"""
