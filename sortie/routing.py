"""Which vehicle flies which drop, in what order: OR-Tools vehicle routing.

Each trip carries one drop (capacity one): out from the vehicle's base to the drop's
start, the manoeuvre, back to the base; a refill between trips. So the transit of
vehicle v from drop i to drop j is ``man[v, i] + back[v, i] + refill[v] + out[v, j]``,
from its base to drop j ``out[v, j]``, from drop i home ``man[v, i] + back[v, i]``. A
drop whose trip does not fit a vehicle's endurance is not offered to it. The cost is
the makespan (the last vehicle home), weighted :data:`SPAN_WEIGHT` over the summed
flight time, which breaks ties towards the shorter legs. With the fire's arrival at
each drop (``due_s``) the start of a drop after it costs :data:`LATE_WEIGHT` per second
(a soft time window). Times are integer milliseconds in the solver.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from ortools.constraint_solver import pywrapcp, routing_enums_pb2

SPAN_WEIGHT = 100
LATE_WEIGHT = 1000


@dataclass(frozen=True)
class Legs:
    """The trip parts, seconds, (vehicles, drops) each; ``refill_s`` and ``endurance_s`` per
    vehicle; ``due_s`` per drop or None."""

    out_s: np.ndarray
    manoeuvre_s: np.ndarray
    back_s: np.ndarray
    refill_s: np.ndarray
    endurance_s: np.ndarray
    due_s: np.ndarray | None = None

    @property
    def trip_s(self) -> np.ndarray:
        return self.out_s + self.manoeuvre_s + self.back_s

    @property
    def allowed(self) -> np.ndarray:
        return self.trip_s <= self.endurance_s[:, None]


@dataclass(frozen=True)
class Routes:
    orders: list[list[int]]
    """Per vehicle, its drops in the order flown."""
    objective: int
    wall_ms: float


def _ms(seconds: np.ndarray) -> np.ndarray:
    return np.rint(np.asarray(seconds) * 1e3).astype(np.int64)


def time_limit_s(drops: int) -> float:
    """The local search's budget: enough for a few drops' optimum, a second for 200."""
    return 0.05 + 0.005 * drops


def route(legs: Legs, limit_s: float | None = None) -> Routes:
    """Assign and order the drops (module docstring). Every drop must be allowed to some
    vehicle (``legs.allowed``): the caller refuses the request otherwise."""
    started = time.perf_counter()
    vehicles, drops = legs.out_s.shape
    out, man, back = _ms(legs.out_s), _ms(legs.manoeuvre_s), _ms(legs.back_s)
    refill = _ms(legs.refill_s)
    manager = pywrapcp.RoutingIndexManager(
        vehicles + drops, vehicles, list(range(vehicles)), list(range(vehicles))
    )
    model = pywrapcp.RoutingModel(manager)

    def transit_of(v: int):
        def transit(from_index: int, to_index: int) -> int:
            a, b = manager.IndexToNode(from_index), manager.IndexToNode(to_index)
            if a < vehicles and b < vehicles:
                return 0
            if a < vehicles:
                return int(out[v, b - vehicles])
            i = a - vehicles
            home = int(man[v, i] + back[v, i])
            return home if b < vehicles else home + int(refill[v] + out[v, b - vehicles])

        return model.RegisterTransitCallback(transit)

    callbacks = [transit_of(v) for v in range(vehicles)]
    for v, callback in enumerate(callbacks):
        model.SetArcCostEvaluatorOfVehicle(callback, v)
    horizon = int(np.sum(np.max(out + man + back, axis=0)) + drops * int(refill.max()) + 1)
    model.AddDimensionWithVehicleTransits(callbacks, 0, horizon, True, "time")
    clock = model.GetDimensionOrDie("time")
    clock.SetGlobalSpanCostCoefficient(SPAN_WEIGHT)
    allowed = legs.allowed
    for j in range(drops):
        index = manager.NodeToIndex(vehicles + j)
        barred = [int(v) for v in np.flatnonzero(~allowed[:, j])]
        if barred:
            model.VehicleVar(index).RemoveValues(barred)
        if legs.due_s is not None:
            clock.SetCumulVarSoftUpperBound(index, int(_ms(legs.due_s[j])), LATE_WEIGHT)
    search = pywrapcp.DefaultRoutingSearchParameters()
    search.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    search.local_search_metaheuristic = (
        routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    )
    search.time_limit.FromMilliseconds(int(1e3 * (limit_s or time_limit_s(drops))))
    solution = model.SolveWithParameters(search)
    if solution is None:
        raise RuntimeError("the routing found no assignment (every drop had a vehicle)")
    orders = []
    for v in range(vehicles):
        index, order = model.Start(v), []
        while not model.IsEnd(index):
            node = manager.IndexToNode(index)
            if node >= vehicles:
                order.append(node - vehicles)
            index = solution.Value(model.NextVar(index))
        orders.append(order)
    return Routes(orders, int(solution.ObjectiveValue()), (time.perf_counter() - started) * 1e3)


def objective(legs: Legs, orders: list[list[int]]) -> int:
    """The routing's cost of ``orders`` as the solver counts it (for checks and bounds)."""
    out, man, back, refill = (
        _ms(legs.out_s),
        _ms(legs.manoeuvre_s),
        _ms(legs.back_s),
        _ms(legs.refill_s),
    )
    spans, total, late = [], 0, 0
    for v, order in enumerate(orders):
        t = 0
        for k, j in enumerate(order):
            t += int(out[v, j])
            if legs.due_s is not None:
                late += max(0, t - int(_ms(legs.due_s[j])))
            t += int(man[v, j] + back[v, j])
            if k + 1 < len(order):
                t += int(refill[v])
        spans.append(t)
        total += t
    return SPAN_WEIGHT * max(spans, default=0) + total + LATE_WEIGHT * late
