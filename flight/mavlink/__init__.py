"""MAVLink with a vehicle: the link, its heartbeat and log, the vehicle's state, modes, commands.

- :mod:`.connection`, :mod:`.link`, :mod:`.tlog`: MAVLink 2, the heartbeat, both
  directions logged; :mod:`.vehicle_state`: what the vehicle says of itself;
- :mod:`.modes`: PX4's and ArduPilot's modes; :mod:`.commands`: commands with their
  acknowledgement; :mod:`.frames`: the plan in the vehicle's frame;
- :mod:`.reference`: the plan as setpoints; :mod:`.options`: how a flight is flown.

The executor that flies a drop over this link is :mod:`flight.executor`; the
vehicle to fly it against in tests and the demo is :mod:`flight.simulator`.
"""
