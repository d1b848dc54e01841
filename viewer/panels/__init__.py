"""The GUI folders and tabs: controls, the Plan folder and its service calls, playback, results."""
