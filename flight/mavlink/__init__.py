"""A plan flown over MAVLink: the closed-loop executor and a simulated vehicle to fly it against.

- :mod:`.executor`: the flight, phase by phase (``firedrop fly``); :mod:`.stream` the
  open loop's dry-run schedule (``firedrop stream``);
- :mod:`.connection`, :mod:`.link`, :mod:`.tlog`: MAVLink 2, the heartbeat, both
  directions logged; :mod:`.vehicle_state`: what the vehicle says of itself;
- :mod:`.modes`: PX4's and ArduPilot's modes; :mod:`.frames`: the plan in the
  vehicle's frame; :mod:`.reference`: the plan as setpoints;
- :mod:`.preflight`, :mod:`.commands`, :mod:`.release`, :mod:`.payload_check`,
  :mod:`.replanning`, :mod:`.operator`: the checks, the command protocol, the
  predicted-impact release, the stuck payload, the re-plans, the operator's abort;
- :mod:`.options`, :mod:`.report`: how a flight is flown and what it wrote;
- :mod:`.sim`: the simulated vehicle (PX4 and ArduPilot conventions, faults).
"""
