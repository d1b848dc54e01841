"""From a plan to a vehicle: export formats, flight-stack limits, geodesy, MAVLink.

Everything that turns a plan (``schemas.Plan`` as JSON) into what a ground
station or an autopilot reads, for the service, the command line and the
viewer alike:

- :mod:`flight.finish`: the plan finished for flying (the flight stacks' limits added);
- :mod:`flight.exports`: the export formats, dispatched by name (:func:`export`);
- :mod:`flight.samples`: the plan on a fixed time grid; :mod:`flight.events` the release
  and the end of flow as exact samples; :mod:`planner.terrain.geoid` heights above mean sea level;
- :mod:`flight.stacks`: PX4 and ArduPilot limits, setpoints and parameter files;
- :mod:`flight.missions`: the waypoint fallback as QGC and ArduPilot missions;
- :mod:`flight.mavlink`: the setpoints sent over MAVLink.

It reads plans as JSON and never imports the planner.
"""
