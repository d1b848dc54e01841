"""A plan's dict holds plain, finite numbers only (planner.report.result.finite)."""

from __future__ import annotations

import math

import hypothesis
import hypothesis.strategies as st
import numpy as np
import pytest

from planner.report.result import finite

LEAVES = (
    st.none()
    | st.booleans()
    | st.integers()
    | st.text(max_size=5)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.floats(allow_nan=False, allow_infinity=False).map(np.float64)
    | st.floats(width=32, allow_nan=False, allow_infinity=False).map(np.float32)
)
PLANS = st.recursive(
    LEAVES,
    lambda inner: (
        st.lists(inner, max_size=4)
        | st.tuples(inner, inner)
        | st.dictionaries(st.text(max_size=4), inner, max_size=4)
    ),
    max_leaves=30,
)


def _plain(value):
    """What the walk must give: numpy numbers as floats, tuples as lists, the rest as is."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return float(value) if isinstance(value, np.generic) else value


@hypothesis.given(PLANS)
def test_finite_values_come_back_equal_and_plain(value):
    out = finite(value)
    assert out == _plain(value)
    pending = [out]
    while pending:  # no numpy number, no tuple left anywhere
        item = pending.pop()
        assert not isinstance(item, (np.generic, tuple))
        pending.extend(
            item.values() if isinstance(item, dict) else item if isinstance(item, list) else []
        )


@hypothesis.given(
    PLANS,
    st.sampled_from([math.nan, math.inf, -math.inf]),
    st.sampled_from([float, np.float64, np.float32]),
)
def test_a_non_finite_number_anywhere_is_refused(value, bad, kind):
    for nested in ([value, kind(bad)], {"a": value, "b": {"c": [kind(bad)]}}, (kind(bad),)):
        with pytest.raises(ValueError, match="non-finite number in the plan"):
            finite(nested)


@pytest.mark.parametrize(("column", "bad"), [("states", math.nan), ("controls", math.inf)])
def test_a_non_finite_state_or_control_is_refused_by_the_samples(paper_plan, column, bad):
    # The samples are not walked by finite() (LeanReplan.flight_dict): sample checks them.
    import dataclasses

    from planner.report.trajectory import sample

    assert all(math.isfinite(s["thrust_n"]) for s in sample(paper_plan))
    broken = getattr(paper_plan, column).copy()
    broken[3, 0] = bad
    with pytest.raises(ValueError, match="non-finite"):
        sample(dataclasses.replace(paper_plan, **{column: broken}))
