"""The 3D scene: the site, the kept plans, the vehicle, risk and safety, the camera and picking."""
