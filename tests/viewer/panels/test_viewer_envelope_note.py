"""viewer.panels.envelope_note: the loaded vehicle's figures, and a payload it cannot lift."""

from __future__ import annotations

from made_up_plans import make_plan

from viewer.panels.envelope_note import envelope_markdown


def test_the_note_gives_the_papers_figures():
    loaded = make_plan().envelope.loaded
    text = envelope_markdown(loaded)
    assert text.startswith(f"Loaded {loaded.mass_kg:.2f} kg: T/W {loaded.thrust_to_weight:.2f}")
    assert f"v_nd {loaded.v_nd_mps:.1f} m/s, v_max {loaded.v_max_mps:.1f} m/s" in text


def test_a_payload_too_heavy_to_hover_says_so():
    loaded = make_plan().envelope.loaded.model_copy(
        update={"v_nd_mps": None, "theta_nd_rad": None, "thrust_to_weight": 0.52}
    )
    text = envelope_markdown(loaded)
    assert text.startswith("**Cannot hover loaded**: T/W = 0.52")
