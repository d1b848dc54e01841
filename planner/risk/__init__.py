"""Trust in every plan: the uncertainty model, Monte Carlo dispersion open and closed loop.

:func:`assess` is the entry point: a plan (its manoeuvre) and an
:class:`Uncertainty` in, the JSON-ready risk figures out. The modules, each
one idea:

- :mod:`~planner.risk.uncertainty`: the model, its defaults and factors;
- :mod:`~planner.risk.draws`: the per-sample draws (seeded);
- :mod:`~planner.sim.dryden`: Dryden turbulence, MIL-F-8785C low altitude;
- :mod:`~planner.sim.grid`: the time grid the samples fly;
- :mod:`~planner.sim.mass`: the release model's mass law per sample (eqs. 8-11);
- :mod:`~planner.sim.plane`: the sampled vehicle, eqs. 6, 7 and 13 and a lateral channel;
- :mod:`~planner.sim.payload_flight`: the payload's fall, ideal or with drag;
- :mod:`~planner.sim.tracker`: the time-varying LQR about the plan;
- :mod:`~planner.sim.trigger`: the predicted-impact release trigger;
- :mod:`~planner.risk.columns`: the sampled flights (columns) and their release triggers;
- :mod:`~planner.risk.simulate`: all sampled flights at once over the grid;
- :mod:`~planner.risk.recovery`: the stuck-payload branch after the plan;
- :mod:`~planner.risk.montecarlo`: one plan's open- and closed-loop flights;
- :mod:`~planner.risk.figures`: the estimators;
- :mod:`~planner.risk.sampled`: a few closed-loop flights as ENU paths (the viewer's);
- :mod:`~planner.risk.assess`: the figures as a dict.
"""

from planner.risk.assess import assess, assess_scenario, risk_dict
from planner.risk.montecarlo import MonteCarlo, Outcomes, monte_carlo
from planner.risk.uncertainty import FACTORS, Uncertainty
from planner.sim.tracker import TrackerWeights

__all__ = [
    "FACTORS",
    "MonteCarlo",
    "Outcomes",
    "TrackerWeights",
    "Uncertainty",
    "assess",
    "assess_scenario",
    "monte_carlo",
    "risk_dict",
]
