"""What building the problems costs: build time, warm-up, memory per shape."""
