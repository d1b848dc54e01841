"""A real site: the Site folder, its DEM and obstacles, their scene and requests."""
