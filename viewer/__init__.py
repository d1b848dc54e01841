"""firedrop's operator viewer: a Viser app in the browser, a client of the planning service.

The operator places the target on sloped terrain, sets wind, payload, vehicle,
start, heading rule and clearance, presses Plan, and watches the optimised
dive-release-recover manoeuvre in 3D. Every plan comes from the service's REST
API through :class:`firedrop.client.FiredropClient`, as for a ground station;
the viewer never imports the planner.

``python -m viewer --server URL`` runs it (:mod:`viewer.cli`); :func:`run` does
the same from Python, and :class:`ViewerApp` is one viewer on a given viser
server. The sub-packages, each importing only those listed before it:

* :mod:`viewer.geometry` pure geometry and numbers: terrain, wind, the payload's
  fall, the sampled trajectory, the manoeuvre, the animated vehicle, risk, safety.
* :mod:`viewer.plots` a plan as uPlot charts, two plans overlaid, a stack of charts.
* :mod:`viewer.text` a plan in words: the summary, its risk and safety rows, the status.
* :mod:`viewer.session` the service's limits on the inputs, the kept plans, re-planning.
* :mod:`viewer.panels` the GUI folders and tabs, and the Plan folder's service calls.
* :mod:`viewer.views` the 3D scene: site, plans, vehicle, risk, safety, camera, picking.

:mod:`viewer.app` composes them. Importing this package loads none of them (nor
viser) until :func:`run` or :class:`ViewerApp` is first used.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from viewer.app import ViewerApp, run

__all__ = ["ViewerApp", "run"]


def __getattr__(name: str) -> object:
    """``run`` and ``ViewerApp`` from :mod:`viewer.app`, imported on first use."""
    if name in __all__:
        from viewer import app

        return getattr(app, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
