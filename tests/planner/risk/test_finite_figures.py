"""planner.outcome._finite: a risk dict with a non-finite number anywhere is refused."""

import math

import hypothesis
import hypothesis.strategies as st
import numpy as np

from planner.outcome import _finite

NUMBERS = (
    st.floats()
    | st.floats().map(np.float64)
    | st.floats(width=32).map(np.float32)
    | st.lists(st.floats(), max_size=4).map(np.array)
    | st.integers(-(2**40), 2**40)
)
LEAVES = NUMBERS | st.none() | st.booleans() | st.text(max_size=3)
FIGURES = st.recursive(
    LEAVES,
    lambda inner: (
        st.lists(inner, max_size=4)
        | st.tuples(inner, inner)
        | st.dictionaries(st.text(max_size=3), inner, max_size=4)
    ),
    max_leaves=25,
)


def _all_finite(value) -> bool:
    """The oracle: every float of every leaf (arrays element by element) finite."""
    if isinstance(value, dict):
        return all(_all_finite(v) for v in value.values())
    if isinstance(value, (list, tuple)):
        return all(_all_finite(v) for v in value)
    if isinstance(value, np.ndarray):
        return all(math.isfinite(float(x)) for x in value.ravel())
    if isinstance(value, (float, np.floating)):
        return math.isfinite(float(value))
    return True


@hypothesis.settings(max_examples=300)
@hypothesis.given(FIGURES)
def test_finite_exactly_when_every_number_is(value):
    assert _finite(value) == _all_finite(value)


@hypothesis.given(FIGURES, st.sampled_from([math.nan, math.inf, -math.inf]))
def test_one_non_finite_number_deep_in_the_figures_is_found(value, bad):
    nested = {"closed_loop": {"min_clearance_m": {"p01": 1.0}, "band": [value, [2.0, bad]]}}
    assert not _finite(nested)
    assert not _finite({"a": value, "b": np.array([0.0, bad])})
