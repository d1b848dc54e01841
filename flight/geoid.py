"""Heights above mean sea level: the EGM96 geoid from Debian's proj-data, through pyproj.

A WGS84 ellipsoidal height h and a height above mean sea level H differ by
the geoid undulation N (``h = H + N``), tens of metres and either sign (about
+48 m in central Europe, -105 m south of India). firedrop takes N from the
EGM96 grid (``egm96_15.gtx``, 15 arc-minutes) that Debian's ``proj-data``
package installs under ``/usr/share/proj``; pyproj's wheel bundles PROJ and
its database but no grids, so that directory is appended to its search path.
The network is switched off: nothing is downloaded at run time.

PROJ quietly falls back to a "ballpark" transformation (N = 0) when the grid
is missing, so a transformer is used only when PROJ says the best operation
(the grid's) is available; otherwise :func:`available` is False and the
exports keep the request's own datum.
"""

from __future__ import annotations

import os
import threading
from typing import Any

import numpy as np

GEOID_MODEL = "EGM96"
GRID_FILE = "egm96_15.gtx"
SOURCE_CRS = "EPSG:4979"
"""WGS 84 geographic 3D: latitude, longitude, ellipsoidal height."""
TARGET_CRS = "EPSG:4326+5773"
"""WGS 84 + EGM96 height: latitude, longitude, height above the EGM96 geoid."""
DEBIAN_PROJ_DATA = "/usr/share/proj"
PACKAGE_HINT = "install Debian's proj-data package (apt-get install proj-data)"

_local = threading.local()  # pyproj transformers are not shared between threads.
_setup_lock = threading.Lock()
_set_up = False


class GeoidUnavailable(RuntimeError):
    """No EGM96 grid is installed where PROJ looks, so AMSL heights cannot be computed."""


def _data_dirs() -> list[str]:
    extra = os.environ.get("FIREDROP_PROJ_DATA")
    candidates = [extra] if extra else []
    candidates.append(DEBIAN_PROJ_DATA)
    return [d for d in candidates if os.path.isfile(os.path.join(d, GRID_FILE))]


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


def _transformer() -> Any | None:
    """This thread's ellipsoidal -> EGM96 transformer, or None when the grid is missing."""
    if not hasattr(_local, "transformer"):
        try:
            _setup()
            from pyproj.transformer import TransformerGroup

            group = TransformerGroup(SOURCE_CRS, TARGET_CRS, always_xy=True)
            best = group.transformers[0] if group.best_available and group.transformers else None
            if best is not None and "ballpark" in best.description.lower():
                best = None  # Only the N = 0 fallback: no grid.
        except ImportError:
            best = None
        _local.transformer = best
    return _local.transformer


def available() -> bool:
    """True when the EGM96 grid is installed and PROJ uses it."""
    return _transformer() is not None


def undulation_m(lat_deg: Any, lon_deg: Any) -> np.ndarray:
    """The geoid undulation N = h - H (m) at WGS84 points; raises GeoidUnavailable."""
    transformer = _transformer()
    if transformer is None:
        raise GeoidUnavailable(
            f"no {GEOID_MODEL} geoid grid ({GRID_FILE}) in {DEBIAN_PROJ_DATA}: {PACKAGE_HINT}"
        )
    lat = np.atleast_1d(np.asarray(lat_deg, dtype=float))
    lon = np.atleast_1d(np.asarray(lon_deg, dtype=float))
    _, _, amsl = transformer.transform(lon, lat, np.zeros_like(lat), errcheck=True)
    return -np.asarray(amsl, dtype=float)


def amsl_m(lat_deg: Any, lon_deg: Any, ellipsoidal_m: Any) -> np.ndarray:
    """Heights above the EGM96 geoid of ellipsoidal heights: H = h - N."""
    return np.asarray(ellipsoidal_m, dtype=float) - undulation_m(lat_deg, lon_deg)


def ellipsoidal_m(lat_deg: Any, lon_deg: Any, amsl: Any) -> np.ndarray:
    """Ellipsoidal heights of heights above the EGM96 geoid: h = H + N."""
    return np.asarray(amsl, dtype=float) + undulation_m(lat_deg, lon_deg)
