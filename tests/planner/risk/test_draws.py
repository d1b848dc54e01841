"""The navigation noise's bank: a cached read is a fresh draw, and the noise is N(0, sigma)."""

import math

import hypothesis
import hypothesis.strategies as st
import numpy as np
import pytest

from planner.risk import Uncertainty
from planner.risk.draws import NOISE_BANK, NOISE_STREAM, NoiseBank, draw
from planner.sim.grid import step_grid


@hypothesis.settings(max_examples=25, deadline=None)
@hypothesis.given(
    st.integers(0, 2**32 - 1),
    st.integers(1, 7),
    st.lists(st.integers(0, 40), min_size=1, max_size=4),
)
def test_rows_read_in_any_order_are_the_streams_first_rows(seed, samples, rows):
    # The stream's own draw of the most rows, step-major, is what every read must give.
    child = np.random.SeedSequence(seed, spawn_key=(NOISE_STREAM,))
    fresh = np.random.default_rng(child).standard_normal((max(rows), 6, samples))
    bank = NoiseBank()
    for n in rows:
        got = bank.normals(np.random.SeedSequence(seed), samples, n)
        assert got.shape == (n, 6, samples)
        assert np.array_equal(got, fresh[:n])
        assert not got.flags.writeable  # every plan of the seed shares it


def test_a_bank_past_its_budget_is_drawn_afresh_with_the_same_numbers():
    small = NoiseBank(budget_bytes=6 * 10 * 8)  # 10 rows of one sample fit, 11 do not
    seed = np.random.SeedSequence(3)
    first = small.normals(seed, 1, 30)
    assert np.array_equal(small.normals(seed, 1, 30), first)
    assert np.array_equal(small.normals(seed, 1, 10), first[:10])
    assert np.array_equal(small.normals(np.random.SeedSequence(4), 1, 10).shape, (10, 6, 1))
    assert not np.array_equal(small.normals(np.random.SeedSequence(4), 1, 10), first[:10])


def test_a_plans_draws_do_not_depend_on_the_plans_drawn_before(paper_plan):
    grid = step_grid(paper_plan, 2)
    u = Uncertainty()
    NOISE_BANK.clear()
    alone = draw(paper_plan, grid, u, 40, np.random.default_rng(5))
    # Another sample count and a longer grid of the same seed first: the bank holds other rows.
    longer = step_grid(paper_plan, 4)
    draw(paper_plan, longer, u, 40, np.random.default_rng(5))
    draw(paper_plan, grid, u, 7, np.random.default_rng(5))
    after = draw(paper_plan, grid, u, 40, np.random.default_rng(5))
    assert after.navigation_noise.shape == (6, grid.steps + 1, 40)
    for name in ("navigation_noise", "gusts", "thrust_scale", "wind_error", "position_bias"):
        assert np.array_equal(getattr(alone, name), getattr(after, name)), name


def test_the_navigation_noise_is_white_with_the_models_sigmas(paper_plan):
    grid = step_grid(paper_plan, 2)
    u = Uncertainty()
    noise = draw(paper_plan, grid, u, 400, np.random.default_rng(11)).navigation_noise
    sigmas = [u.position_noise_m, u.velocity_noise_mps] * 3
    n = noise[0].size
    for channel, sigma in enumerate(sigmas):
        z = noise[channel].ravel() / sigma
        # Mean 0 and variance 1 to 5 standard errors (var of s^2 is 2 / n for a normal).
        assert abs(z.mean()) < 5.0 / math.sqrt(n)
        assert abs(z.var() - 1.0) < 5.0 * math.sqrt(2.0 / n)
        # Kurtosis 3 (a normal's), to 5 standard errors (24 / n).
        assert abs(np.mean(z**4) / z.var() ** 2 - 3.0) < 5.0 * math.sqrt(24.0 / n)
    # White: no correlation between steps, channels or samples beyond 5 standard errors.
    flat = noise / np.array(sigmas)[:, None, None]
    pairs = [(flat[:, 1:], flat[:, :-1]), (flat[1:], flat[:-1]), (flat[..., 1:], flat[..., :-1])]
    for a, b in pairs:
        assert abs(np.corrcoef(a.ravel(), b.ravel())[0, 1]) < 5.0 / math.sqrt(a.size)


def test_the_open_loop_draws_no_navigation_noise(paper_plan):
    grid = step_grid(paper_plan, 2)
    draws = draw(paper_plan, grid, Uncertainty(), 9, np.random.default_rng(1), navigation=False)
    assert draws.navigation_noise.shape == (6, 0, 9)


@pytest.mark.parametrize("seed", [0, 1, 2**32 - 1])
def test_the_noise_stream_is_not_the_draws_stream(seed):
    # The per-sample draws come from default_rng(seed): the noise must not repeat them.
    main = np.random.default_rng(seed).standard_normal(6 * 20)
    noise = NoiseBank().normals(np.random.SeedSequence(seed), 20, 1).ravel()
    assert not np.isin(noise, main).any()


def test_the_warm_up_draws_the_default_seeds_noise():
    from planner.risk import compiled
    from schemas import DEFAULT_RISK_SAMPLES, RiskSettings

    NOISE_BANK.clear()
    default = np.random.SeedSequence(RiskSettings().seed)
    assert NOISE_BANK.held(default, DEFAULT_RISK_SAMPLES) == 0
    compiled.warm_up()
    assert NOISE_BANK.held(default, DEFAULT_RISK_SAMPLES) == compiled.WARM_NOISE_ROWS
    assert RiskSettings().samples == DEFAULT_RISK_SAMPLES
