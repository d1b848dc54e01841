"""Sorties: a fire line held by several drops, several vehicles, refills, as one plan.

The floor between ``flight`` and ``server``: it lays the drops out along the line
(:mod:`sortie.line`, :mod:`sortie.targets`), routes them with OR-Tools
(:mod:`sortie.routing`), builds each drop's plan request (:mod:`sortie.layout`),
plans them (here with a process pool, :mod:`sortie.local`; the service plans them on
its pool) and assembles the timeline, the line covered and the rate
(:mod:`sortie.timeline`); :mod:`sortie.missions` writes each vehicle's whole sortie
as a QGC ``.plan`` or an ArduPilot mission. docs/sorties.md says how it reads the
problem.
"""

from sortie.errors import SortieInputError
from sortie.layout import Drop, Layout, lay_out
from sortie.local import outcome_of, plan_drops, plan_sortie
from sortie.timeline import DropOutcome, assemble

__all__ = [
    "Drop",
    "DropOutcome",
    "Layout",
    "SortieInputError",
    "assemble",
    "lay_out",
    "outcome_of",
    "plan_drops",
    "plan_sortie",
]
