"""The release laws per sample: eq. 8's step, eq. 9's flow, the bucket's stretched curve;
the release models' own actuator and outflow time scale."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from planner.model.release import BucketRelease, ImmediateRelease, PumpRelease
from planner.risk.draws import _release_timing
from planner.risk.uncertainty import Uncertainty
from planner.sim.mass import ReleaseLaw

PLANNED_KG = 0.85


def _bucket_law():
    elapsed = np.linspace(0.0, 0.5, 11)
    share = (1.0 - elapsed / 0.5) ** 2  # eq. 11 under constant felt gravity: s linear in t
    return ReleaseLaw(True, PLANNED_KG, elapsed, share, BucketRelease().outflow_time_scale)


def _pump_law(flow):
    # The plan's curve of eq. 9: the planned payload empties at the constant flow.
    elapsed = np.linspace(0.0, PLANNED_KG / flow, 11)
    share = 1.0 - flow * elapsed / PLANNED_KG
    return ReleaseLaw(True, PLANNED_KG, elapsed, share, PumpRelease(flow).outflow_time_scale)


def _immediate_law():
    return ReleaseLaw(False, PLANNED_KG, np.array([0.0]), np.array([0.0]))


def test_immediate_release_is_a_step_and_its_mean_inverse_mass_is_exact():
    law = _immediate_law()
    t_rel, m_uav, payload = np.array([1.03]), 3.0, np.array([0.85])
    assert law.aboard(1.0, t_rel, payload)[0] == 0.85
    assert law.aboard(1.03, t_rel, payload)[0] == 0.0
    inv = law.inverse_mass(1.0, 0.1, t_rel, payload, m_uav)[0]
    assert np.isclose(inv, 0.3 / 3.85 + 0.7 / 3.0)


@given(st.floats(0.3, 1.5), st.floats(0.5, 4.0), st.floats(0.0, 1.0))
def test_pump_flows_at_its_rate_until_empty_whatever_the_sampled_payload(payload, flow, elapsed):
    law = _pump_law(flow)
    left = law.aboard(2.0 + elapsed, np.array([2.0]), np.array([payload]))[0]
    assert np.isclose(left, max(payload - flow * elapsed, 0.0), atol=1e-12)


def test_bucket_drains_a_larger_load_in_proportionally_longer_sqrt_time():
    law = _bucket_law()
    four = np.array([4 * 0.85])
    # Four times the load: twice the drain time, and the same share at twice the time.
    assert np.isclose(
        law.aboard(0.5, np.array([0.0]), four)[0] / four[0],
        law.aboard(0.25, np.array([0.0]), np.array([0.85]))[0] / 0.85,
    )
    assert law.aboard(1.0, np.array([0.0]), four)[0] == 0.0
    assert law.aboard(0.99, np.array([0.0]), four)[0] > 0.0


def test_not_released_yet_is_all_aboard():
    for law in (_immediate_law(), _pump_law(2.0), _bucket_law()):
        assert law.aboard(3.0, np.array([np.inf]), np.array([0.85]))[0] == 0.85


@given(st.floats(0.05, 5.0))
def test_outflow_time_scale_of_each_model(payload):
    m = np.array([payload])
    assert PumpRelease().outflow_time_scale(m, PLANNED_KG)[0] == pytest.approx(payload / 0.85)
    assert BucketRelease().outflow_time_scale(m, PLANNED_KG)[0] == pytest.approx(
        (payload / 0.85) ** 0.5
    )
    assert ImmediateRelease().outflow_time_scale(m, PLANNED_KG)[0] == 1.0


@pytest.mark.parametrize(
    "release, latency",
    [(ImmediateRelease(), 0.02), (BucketRelease(), 0.02), (PumpRelease(), 0.15)],
)
def test_the_release_delay_is_its_actuators(release, latency):
    class Plan:  # only what _release_timing reads
        class scenario:  # noqa: N801
            class payload:  # noqa: N801
                pass

    Plan.scenario.payload.release = release
    assert _release_timing(Plan(), Uncertainty())[0] == latency  # type: ignore[arg-type]


@given(
    st.sampled_from(["immediate", "pump", "bucket"]),
    st.floats(0.0, 3.0) | st.just(float("inf")),
    st.floats(0.0, 2.0),
    st.lists(st.floats(0.005, 0.2), min_size=1, max_size=30),
)
def test_every_steps_mass_in_one_call_is_each_steps_own_call(model, t_rel, payload, dts):
    # planner.risk.reference.nominal_mass: steps as columns give each step's own number.
    from types import SimpleNamespace

    from planner.risk.reference import nominal_mass

    law = {"immediate": _immediate_law, "pump": lambda: _pump_law(1.7), "bucket": _bucket_law}
    law = law[model]()
    times = np.r_[0.0, np.cumsum(dts)]
    grid = SimpleNamespace(times=times, dt=np.array(dts), steps=len(dts))
    one = np.ones(1)
    each = [
        1.0 / law.inverse_mass(t, h, t_rel * one, payload * one, 3.0)[0]
        for t, h in zip(times[:-1], dts, strict=True)
    ]
    got = nominal_mass(law, grid, t_rel, payload, 3.0)
    assert got.shape == (len(dts),)
    assert got.tolist() == each
    assert ((got >= 3.0 - 1e-12) & (got <= 3.0 + payload + 1e-12)).all()  # 1/(1/m) rounds
