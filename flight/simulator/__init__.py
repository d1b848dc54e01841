"""A MAVLink vehicle to fly against: PX4's or ArduPilot's conventions behind pymavlink on a socket.

For the executor's tests and the demo, not for flight. One process is one
vehicle (``python -m flight.simulator CONFIG.json``): it speaks MAVLink 2 on a
pymavlink URL, flies the planner's vehicle model under a simple position and
velocity controller, and writes a log of what it saw and did (sim clock)
when it stops.

- :mod:`.config`: the vehicle, its stack, its parameters and the faults to inject;
- :mod:`.dynamics`: the vehicle in 3D (eqs. 2, 6, 13), behind one function;
- :mod:`.controller`: the position and velocity controller, with thrust and tilt limits;
- :mod:`.autopilot`: each stack's documented rules (modes, timeouts, COMMAND_ACK);
- :mod:`.payload`: the gripper, the payload's mass and its fall;
- :mod:`.telemetry`: the messages the vehicle sends;
- :mod:`.simulator`: the loop that ties them to the socket and the clock.
"""
