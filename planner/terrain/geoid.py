"""Heights above mean sea level: the EGM96 and EGM2008 geoids, through pyproj.

A WGS84 ellipsoidal height h and a height above mean sea level H differ by
the geoid undulation N (``h = H + N``), tens of metres and either sign (about
+48 m in central Europe, -105 m south of India). firedrop takes N from the
geoid grids PROJ finds on disk: EGM96 (``egm96_15.gtx``, 15 arc-minutes),
which Debian's ``proj-data`` package installs under ``/usr/share/proj``, and
EGM2008 (``us_nga_egm08_25.tif``) where a site has installed it. pyproj's
wheel bundles PROJ and its database but no grids, so that directory is
appended to its search path. The network is switched off: nothing is
downloaded at run time.

PROJ quietly falls back to a "ballpark" transformation (N = 0) when a grid
is missing, so a transformer is used only when PROJ says the best operation
(the grid's) is available; otherwise :func:`available` is False for that
model and the callers keep the heights in their own datum.

This is the one geoid of the project: the planner's DEM reader and the
flight exports both use it.
"""

from __future__ import annotations

import os
import threading
import warnings
from typing import Any

import numpy as np

EGM96 = "EGM96"
EGM2008 = "EGM2008"
GEOID_MODEL = EGM96
"""The model the exports' AMSL heights use (``alt_amsl_m``, QGroundControl's frame)."""
GRID_FILE = "egm96_15.gtx"
GRID_FILES = {EGM96: GRID_FILE, EGM2008: "us_nga_egm08_25.tif"}
"""The grid file PROJ reads for each model."""
SOURCE_CRS = "EPSG:4979"
"""WGS 84 geographic 3D: latitude, longitude, ellipsoidal height."""
TARGET_CRS = "EPSG:4326+5773"
"""WGS 84 + EGM96 height: latitude, longitude, height above the EGM96 geoid."""
TARGET_CRSS = {EGM96: TARGET_CRS, EGM2008: "EPSG:4326+3855"}
"""WGS 84 + the model's gravity-related height (EPSG:5773 EGM96, EPSG:3855 EGM2008)."""
DEBIAN_PROJ_DATA = "/usr/share/proj"
PACKAGE_HINT = "install Debian's proj-data package (apt-get install proj-data)"

_local = threading.local()  # pyproj transformers are not shared between threads.
_setup_lock = threading.Lock()
_set_up = False


class GeoidUnavailable(RuntimeError):
    """No grid of the geoid model is installed where PROJ looks, so AMSL heights in that
    model cannot be computed."""


def _data_dirs() -> list[str]:
    extra = os.environ.get("FIREDROP_PROJ_DATA")
    candidates = [extra] if extra else []
    candidates.append(DEBIAN_PROJ_DATA)
    return [d for d in candidates if os.path.isdir(d)]


def _setup() -> None:
    global _set_up
    with _setup_lock:
        if _set_up:
            return
        import pyproj.datadir
        import pyproj.network

        pyproj.network.set_network_enabled(False)
        current = pyproj.datadir.get_data_dir().split(os.pathsep)
        for directory in _data_dirs():
            if directory not in current:
                pyproj.datadir.append_data_dir(directory)
        _set_up = True


def _transformer(model: str = EGM96) -> Any | None:
    """This thread's ellipsoidal -> ``model`` transformer, or None when its grid is missing."""
    cached = getattr(_local, "transformers", None)
    if cached is None:
        cached = _local.transformers = {}
    if model not in cached:
        try:
            _setup()
            from pyproj.transformer import TransformerGroup

            with warnings.catch_warnings():
                # A missing grid is what best_available says; pyproj's warning repeats it.
                warnings.simplefilter("ignore", UserWarning)
                group = TransformerGroup(SOURCE_CRS, TARGET_CRSS[model], always_xy=True)
            best = group.transformers[0] if group.best_available and group.transformers else None
            if best is not None and "ballpark" in best.description.lower():
                best = None  # Only the N = 0 fallback: no grid.
        except ImportError:
            best = None
        cached[model] = best
    return cached[model]


def available(model: str = EGM96) -> bool:
    """True when the grid of ``model`` (EGM96 or EGM2008) is installed and PROJ uses it."""
    return _transformer(model) is not None


def undulation_m(lat_deg: Any, lon_deg: Any, model: str = EGM96) -> np.ndarray:
    """The geoid undulation N = h - H (m) at WGS84 points; raises GeoidUnavailable."""
    transformer = _transformer(model)
    if transformer is None:
        hint = PACKAGE_HINT if model == EGM96 else "install PROJ's EGM2008 grid there"
        raise GeoidUnavailable(
            f"no {model} geoid grid ({GRID_FILES[model]}) in {DEBIAN_PROJ_DATA}: {hint}"
        )
    lat = np.atleast_1d(np.asarray(lat_deg, dtype=float))
    lon = np.atleast_1d(np.asarray(lon_deg, dtype=float))
    _, _, amsl = transformer.transform(lon, lat, np.zeros_like(lat), errcheck=True)
    return -np.asarray(amsl, dtype=float)


def amsl_m(lat_deg: Any, lon_deg: Any, ellipsoidal_m: Any, model: str = EGM96) -> np.ndarray:
    """Heights above the ``model`` geoid of ellipsoidal heights: H = h - N."""
    return np.asarray(ellipsoidal_m, dtype=float) - undulation_m(lat_deg, lon_deg, model)


def ellipsoidal_m(lat_deg: Any, lon_deg: Any, amsl: Any, model: str = EGM96) -> np.ndarray:
    """Ellipsoidal heights of heights above the ``model`` geoid: h = H + N."""
    return np.asarray(amsl, dtype=float) + undulation_m(lat_deg, lon_deg, model)
