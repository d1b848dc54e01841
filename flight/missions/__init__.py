"""The waypoint fallback of a planned drop: MAVLink mission items, QGC and ArduPilot files."""
