"""The tracker's compiled Riccati sweep gives the numpy reference's gains, bit for bit."""

import hypothesis
import hypothesis.strategies as st
import numpy as np

from planner.risk.montecarlo import nominal_tracking
from planner.sim import tracker
from planner.sim.tracker import TrackerWeights, linearise, riccati, riccati_compiled

WEIGHTS = st.builds(
    TrackerWeights,
    along_m=st.floats(0.5, 5.0),
    height_m=st.floats(0.1, 1.0),
    thrust_n=st.floats(1.0, 10.0),
    terminal_factor=st.floats(0.5, 10.0),
)


@hypothesis.settings(max_examples=30, deadline=None)
@hypothesis.given(st.integers(1, 40), st.integers(0, 2**32 - 1), WEIGHTS)
def test_the_compiled_sweep_is_the_reference_sweep(steps, seed, weights):
    rng = np.random.default_rng(seed)
    dt = rng.uniform(0.01, 0.05, steps)
    # A step of a stable-ish plant: near the identity, as F's Jacobian over one short step.
    a = np.eye(5) + dt[:, None, None] * rng.normal(0.0, 1.0, (steps, 5, 5))
    b = dt[:, None, None] * rng.normal(0.0, 5.0, (steps, 5, 2))
    reference = riccati(a, b, dt, weights)
    assert np.isfinite(reference).all()
    assert np.array_equal(riccati_compiled(a, b, dt, weights), reference)
    # A strided A (as linearise's slice of its Jacobian) gives the same gains.
    wide = np.concatenate([a, b], axis=2)
    assert np.array_equal(riccati_compiled(wide[:, :, :5], b, dt, weights), reference)


def test_the_plans_sweep_is_the_same_with_either_engine(paper_plan, monkeypatch):
    # The plan's own linearisation (captured from its tracker's design), swept both ways.
    seen = []

    def capture(*args, **kwargs):
        seen.append((out := linearise(*args, **kwargs), args[2]))
        return out

    monkeypatch.setattr(tracker, "linearise", capture)
    weights = TrackerWeights()
    design = nominal_tracking(paper_plan, weights)
    (a, b), dt = seen[0]
    assert a.shape == (len(design.nominal) - 1, 5, 5)
    assert np.array_equal(design.gains.in_plane, riccati(a, b, dt, weights))
    assert np.array_equal(riccati_compiled(a, b, dt, weights), riccati(a, b, dt, weights))
