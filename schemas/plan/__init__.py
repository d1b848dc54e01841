"""What a plan answers: the plan with its trajectory, release, envelope, exposure, risk
figures and verdict.

Import from ``schemas``; the modules here are its floors."""
