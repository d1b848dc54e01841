"""viewer.text.sortie: the sortie in words, the rate and the line covered as the sortie
gives them, a drop that was not planned with its reason."""

from __future__ import annotations

from made_up_sorties import make_sortie

import schemas
from viewer.text import sortie as words


def test_the_rate_and_the_line_covered_read_as_the_sortie_s_figures():
    sortie, _ = make_sortie()
    assert words.rate_words(sortie) == (
        f"covered 140 m of 201 m in 181 s: rate {140 / 181 * 3600:.0f} m/h"
    )
    rows = dict(words.sortie_rows(sortie))
    assert rows["Sortie"] == "Sortie partial (some drops not planned): 2 of 3 drops, 2 vehicles"
    assert rows["Limited by"] == sortie.limits.words
    assert rows["alpha"] == "home at 181 s: transit 120 s, drops 16 s, refill 45 s"


def test_a_drop_not_planned_says_why_in_red():
    sortie, _ = make_sortie()
    html = words.sortie_html(sortie)
    line = words.drop_words(sortie.drops[1])
    assert line == (
        "drop 1 (bravo, trip 0, 110 m along) infeasible: "
        "the solver found no plan within the deadline"
    )
    assert 'style="color:#c01010">drop 1 (bravo' in html
    assert words.drop_words(sortie.drops[0]) == (
        "drop 0 (alpha, trip 0, 40 m along) optimal, release at 34 s"
    )
    assert words.drop_label(sortie.drops[2]) == "drop 2 (alpha): optimal"


def test_the_progress_counts_drops():
    job = schemas.SortieJob(
        id="s1",
        state="running",
        created_at="2026-12-24T00:00:00Z",
        location="/v1/sorties/s1",
        drops_total=3,
        drops_done=1,
    )
    assert words.progress_text(job) == "planning drops: 1 of 3 done"
