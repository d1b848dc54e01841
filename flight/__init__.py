"""From a plan to a vehicle: export formats, flight-stack limits, geodesy, MAVLink.

Everything that turns a plan (``schemas.Plan`` as JSON) into what a ground
station or an autopilot reads, for the service, the command line and the
viewer alike:

- :mod:`flight.finish`: the plan finished for flying (the flight stacks' limits added);
- :mod:`flight.exports`: the export formats, dispatched by name (:func:`export`);
- :mod:`flight.samples`: the plan on a fixed time grid; :mod:`flight.events` the release
  and the end of flow as exact samples (heights above mean sea level from the planner's
  one geoid, :mod:`planner.terrain.geoid`);
- :mod:`flight.stacks`: PX4 and ArduPilot limits, setpoints and parameter files;
- :mod:`flight.missions`: the waypoint fallback as QGC and ArduPilot missions;
- :mod:`flight.mavlink`: the link to a vehicle; :mod:`flight.executor`: the drop flown over
  it (``firedrop fly``, ``firedrop stream``); :mod:`flight.simulator`: a simulated PX4 or
  ArduPilot vehicle to fly it against.

The exports read plans as JSON and import of the planner only its geoid; the executor
re-plans with it, and the simulated vehicle flies its model. Nothing here imports the service
or the viewer.
"""
