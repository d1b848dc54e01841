"""The Monte Carlo and the figures it gives: speed, fidelity, the price of safety."""
