"""Real sites: DEMs, obstacles, wind profiles, the viewer's site, sorties, flights."""
