"""Sorties in the viewer: the Sortie folder, its request, the scene and the timeline tab."""
