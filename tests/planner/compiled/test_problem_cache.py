"""ProblemCache: at most ``max_shapes`` compiled problems, least recently used dropped first."""

from __future__ import annotations

import pytest

from planner.compiled.problems import (
    DEFAULT_MAX_SHAPES,
    MAX_SHAPES_VARIABLE,
    ProblemCache,
    max_shapes_from_env,
)
from planner.model.scenario import Nodes
from planner.ocp.values import shape_for


def _shape(approach: int, heading_free: bool = False):
    from planner.model.scenario import Scenario

    scenario = Scenario.from_dict({"payload": {"mass_kg": 0.85}})
    return shape_for(scenario, Nodes(approach=approach, release=4, recovery=8), heading_free)


def test_the_cache_keeps_the_most_recently_used_problems():
    built: list[tuple] = []

    def note(shape, sweep, seconds):
        if seconds is None:
            built.append(shape)
        else:
            assert seconds > 0 and built[-1] == shape

    cache = ProblemCache({}, max_shapes=3, on_build=note)
    a, b, c, d = (_shape(n) for n in (8, 9, 10, 11))
    first = cache.get(a)
    cache.get(b)
    cache.get(c)
    assert cache.get(a) is first  # A hit builds nothing and makes ``a`` the newest.
    cache.get(d)  # Drops ``b``, the least recently used.
    assert len(cache) == 3 and cache.evictions == 1
    assert (a, False) in cache and (b, False) not in cache and (d, False) in cache
    assert built == [a, b, c, d]
    cache.get(b)  # Built again, and announced again.
    assert built[-1] == b and (c, False) not in cache
    assert cache.build_s > 0


def test_the_bound_comes_from_the_environment(monkeypatch):
    monkeypatch.delenv(MAX_SHAPES_VARIABLE, raising=False)
    assert max_shapes_from_env() == DEFAULT_MAX_SHAPES
    monkeypatch.setenv(MAX_SHAPES_VARIABLE, "5")
    assert ProblemCache({}).max_shapes == 5
    monkeypatch.setenv(MAX_SHAPES_VARIABLE, "2")
    with pytest.raises(ValueError, match="at least 3"):
        max_shapes_from_env()


def test_a_search_is_prepared_once_with_every_build_announced():
    from planner.model.scenario import Scenario

    scenario = Scenario.from_dict(
        {"payload": {"mass_kg": 0.85}, "nodes": {"approach": 8, "release": 4, "recovery": 8}}
    )
    announced: list[tuple] = []
    cache = ProblemCache({}, on_build=lambda shape, sweep, s: announced.append((shape, sweep, s)))
    solvers = cache.search_solvers(scenario)
    assert [solver[1:] for solver in solvers] == [(True, "warm"), (False, "opinion")]
    took = cache.prepare(solvers)
    # Each problem and each variant: announced before (None) and after (its seconds).
    assert len(announced) == 2 * 2 * len(solvers)
    starts, ends = announced[0::2], announced[1::2]
    assert all(s is None for *_, s in starts) and all(s > 0 for *_, s in ends)
    assert [a[:2] for a in starts] == [a[:2] for a in ends]
    assert sum(s for *_, s in ends) == pytest.approx(cache.build_s, rel=1e-6)
    assert took >= cache.build_s
    for shape, sweep, variant in solvers:
        assert cache.get(shape, sweep).has_variant(variant)
    # Prepared: a second search builds nothing.
    announced.clear()
    assert cache.prepare(solvers) < 0.1 and announced == []
