"""The planning session, no GUI: the service's limits on the inputs, the kept plans, re-planning."""
