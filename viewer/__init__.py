"""firedrop's operator viewer: a Viser app in the browser.

The operator places the target on sloped terrain, sets wind, payload, vehicle,
start, heading rule and clearance, presses Plan, and watches the optimised
dive-release-recover manoeuvre in 3D. The viewer is a client of the planning
service, like a ground station: it calls the REST API through
:class:`firedrop.client.FiredropClient` and never imports the planner.

One idea per module:

* :mod:`viewer.geometry.terrain` the terrain plane, its mesh, grid, compass and ray picking.
* :mod:`viewer.geometry.wind` the wind arrow.
* :mod:`viewer.geometry.manoeuvre` a plan as geometry: stage-coloured path, markers, arcs.
* :mod:`viewer.geometry.animation` the multicopter model and its pose over time.
* :mod:`viewer.plots.charts` a plan as uPlot series (speed, pitch, thrust, mass).
* :mod:`viewer.text.summary` a plan as the operator's summary, and a comparison.
* :mod:`viewer.geometry.risk` a plan's risk as geometry: landing ellipses, clearance band,
  sampled flights; :mod:`viewer.text.risk` its figures in words, and the warning.
* :mod:`viewer.panels.controls` the GUI values and their mapping to a PlanRequest;
  :mod:`viewer.session.limits` the service's bounds on them, read from :mod:`schemas`.
* :mod:`viewer.session.replanning` the debounced background worker, and what changed.

The GUI and the scene, one object each (``ViewerApp`` composes them):

* :mod:`viewer.panels.plan` the Plan folder; :mod:`viewer.text.status` its status line.
* :mod:`viewer.panels.player` the Playback folder and the animation clock.
* :mod:`viewer.panels.plan_list` the Plans folder; :mod:`viewer.panels.compare` two plans compared.
* :mod:`viewer.panels.results` the Summary, Plots and Compare tabs.
* :mod:`viewer.panels.envelope_note` the envelope figures under the payload.
* :mod:`viewer.panels.scenario` a request saved as a file and loaded back;
  :mod:`viewer.panels.exports` the inspected plan's export files and URL.
* :mod:`viewer.views.map_overlay` the floating north arrow and scale bar.
* :mod:`viewer.views.risk` the Risk folder, the summary's risk box and ``/risk``.
* :mod:`viewer.panels.planning` the calls to the service, re-planning and its fallback.
* :mod:`viewer.views.site`, :mod:`viewer.views.plans`, :mod:`viewer.views.vehicle` the
  scene's ``/site``, ``/plans`` and ``/anim``; :mod:`viewer.views.camera` framing a plan;
  :mod:`viewer.views.target_pick` placing the target with a click.
* :mod:`viewer.panels.handles` writing a viser input's value, typed.
* :mod:`viewer.app` the composition, and :func:`viewer.app.run`.
"""
