"""Warm re-plans for the loop, and probes of other solvers and steps."""
