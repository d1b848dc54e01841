"""The library of solved dives: the nearest solved neighbours give a cold plan's start."""
