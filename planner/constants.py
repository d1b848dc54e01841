"""Physical constants shared by every model."""

GRAVITY_MPS2 = 9.80665
"""g, standard gravity (m/s^2)."""
