"""The routing against brute force: every assignment of a few drops to a few vehicles."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sortie.routing import Legs, objective, route


@st.composite
def instances(draw):
    vehicles = draw(st.integers(1, 3))
    drops = draw(st.integers(1, 6 if vehicles < 3 else 5))
    seconds = st.floats(1.0, 300.0)
    grid = st.lists(seconds, min_size=vehicles * drops, max_size=vehicles * drops)
    shape = (vehicles, drops)
    out = np.reshape(draw(grid), shape)
    back = np.reshape(draw(grid), shape)
    man = np.reshape(
        draw(st.lists(st.floats(2.0, 20.0), min_size=vehicles * drops, max_size=vehicles * drops)),
        shape,
    )
    refill = np.array(draw(st.lists(st.floats(0.0, 120.0), min_size=vehicles, max_size=vehicles)))
    endurance = np.full(vehicles, 1e6)
    return Legs(out, man, back, refill, endurance)


@settings(max_examples=12, deadline=None)
@given(instances())
def test_the_routing_finds_the_brute_force_optimum(legs):
    vehicles, drops = legs.out_s.shape
    best = min(
        objective(legs, [[j for j in range(drops) if a[j] == v] for v in range(vehicles)])
        for a in itertools.product(range(vehicles), repeat=drops)
    )
    # The local search runs for its whole time limit: 1 s, so a loaded machine's share of
    # it still reaches the optimum of these small cases (0.3 s missed one under load).
    routes = route(legs, limit_s=1.0)
    assert sorted(j for order in routes.orders for j in order) == list(range(drops))
    assert objective(legs, routes.orders) == routes.objective
    assert routes.objective == best


def test_endurance_keeps_a_drop_from_the_vehicle_it_does_not_fit():
    out = np.array([[10.0, 10.0], [200.0, 200.0]])
    legs = Legs(out, np.full((2, 2), 5.0), out.copy(), np.zeros(2), np.array([30.0, 1000.0]))
    legs = Legs(
        np.array([[10.0, 40.0], [200.0, 200.0]]),
        np.full((2, 2), 5.0),
        np.array([[10.0, 40.0], [200.0, 200.0]]),
        np.zeros(2),
        np.array([30.0, 1000.0]),
    )
    routes = route(legs)
    assert routes.orders[0] == [0] and routes.orders[1] == [1]
