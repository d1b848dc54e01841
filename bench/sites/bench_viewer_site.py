"""The viewer's drawing of a real site: sampling, mesh, hillshade, contours, graticule.

The SRTM sample of Zion (tests/data/dem/srtm_zion.tif, 3" pixels) and a synthetic UTM
hill (tests/viewer/site_files.py, 10 m pixels), each drawn about its middle over
2 x 400 m at vertex budgets of 1 000 (the baseline, decimated) and 40 000 (the viewer's),
and at 2 x 1500 m: per case the median wall time of each step and the total's ratio to the
baseline, the vertices and contour segments. Not in ``make bench``.

    .venv/bin/python -m bench.sites.bench_viewer_site [--repeats 7]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path[:0] = [str(ROOT / "tests"), str(ROOT / "tests" / "viewer")]


def steps(raster, half_m: float, budget: int) -> tuple[dict[str, float], int, int]:
    """Seconds of each step once; vertices and contour segments drawn."""
    import numpy as np

    from viewer.geometry.site import contours, graticule, mesh
    from viewer.site.raster import raster_centre
    from viewer.site.session import site_about

    times, t = {}, time.perf_counter()
    lat, lon = raster_centre(raster)
    site = site_about(raster, lat, lon, half_m, budget)
    times["sample"], t = time.perf_counter() - t, time.perf_counter()
    vertices, _ = mesh.mesh_of(site.ground)
    mesh.vertex_colors(site.ground)
    times["mesh+shade"], t = time.perf_counter() - t, time.perf_counter()
    relief = float(np.nanmax(site.ground.heights_m) - np.nanmin(site.ground.heights_m))
    interval = contours.contour_interval(max(relief, 1.0))
    segments = sum(
        len(contours.contour_segments(site.ground, level))
        for level in contours.contour_levels(site.ground, interval)
    )
    times["contours"], t = time.perf_counter() - t, time.perf_counter()
    graticule.graticule(site.ground, site.origin)
    times["graticule"] = time.perf_counter() - t
    return times, len(vertices), segments


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    from dem_files import SRTM_ZION
    from site_files import dem_tiff

    from viewer.site.raster import read_raster

    rasters = {
        "zion": read_raster(SRTM_ZION.read_bytes(), "zion"),
        "hill": read_raster(dem_tiff(), "hill"),
    }
    cases = [(400.0, 1_000), (400.0, 40_000), (1500.0, 40_000)]
    columns = ["DEM", "half (m)", "budget", "vertices", "contour segs", "sample", "mesh+shade"]
    columns += ["contours", "graticule", "total (ms)", "x baseline"]
    print("| " + " | ".join(columns) + " |")
    print("|" + "---|" * len(columns))
    for name, raster in rasters.items():
        if name == "hill":
            cases = cases[:2]  # it covers 400 m only
        baseline = None
        for half, budget in cases:
            runs = [steps(raster, half, budget) for _ in range(args.repeats)]
            med = {k: statistics.median(r[0][k] for r in runs) * 1e3 for k in runs[0][0]}
            total = statistics.median(sum(r[0].values()) for r in runs) * 1e3
            baseline = baseline or total
            _, vertices, segments = runs[0]
            cells = " | ".join(f"{v:.1f}" for v in med.values())
            row = [name, f"{half:.0f}", str(budget), str(vertices), str(segments), cells]
            row += [f"{total:.1f}", f"{total / baseline:.2f}"]
            print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
