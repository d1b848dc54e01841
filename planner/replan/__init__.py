"""Re-planning along a plan: the warm re-plan from the vehicle's state, and its closed loop."""
