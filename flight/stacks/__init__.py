"""What PX4 and ArduPilot need to fly a plan: their limits, setpoints and parameter files."""
