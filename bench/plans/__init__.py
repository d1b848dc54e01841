"""What a plan costs: the planner's own benches, the naive baseline, the library's gate."""
