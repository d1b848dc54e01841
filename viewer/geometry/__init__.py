"""Pure geometry and numbers, no GUI: terrain, wind, fall, trajectory, manoeuvre, risk, safety."""
