"""A plan flown over MAVLink: its setpoints sent to a vehicle at their times."""
