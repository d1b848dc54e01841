"""Every symbol the viewer and the command line show has a hover text or a glossary line."""

from __future__ import annotations

import re
from pathlib import Path

from made_up_plans import make_plan
from risky_plans import with_risk

from firedrop.summary import plan_summary
from viewer.geometry import manoeuvre
from viewer.plots import charts
from viewer.text import glossary, risk, summary
from viewer.text.glossary import GLOSSARY, explained, symbols_in

DOCS = Path(__file__).resolve().parents[3] / "docs" / "glossary.md"
SYMBOL = re.compile(r"\b(?:[A-Za-z]+_[A-Za-z0-9]+|CEP\d+|T/W|ENU|p05)\b")
"""What reads as a symbol: a name with an underscore (v_nd), CEP50, T/W, ENU, p05."""


def shown_texts(plan) -> list[str]:
    """What the viewer shows of ``plan`` in words: summary, risk box, charts, legends."""
    texts = [value for _, value in summary.summary_rows(plan)]
    texts += [f"{k} {v}" for k, v in risk.risk_rows(plan)]
    for chart in charts.plan_charts(plan):
        texts += [chart.title, chart.y_label, *(s["label"] for s in chart.series)]
    texts += [marker.label for marker in _markers(plan)]
    return texts


def _markers(plan):
    geometry = manoeuvre.plan_geometry(plan)
    found = [geometry.entry, geometry.release, geometry.min_clearance, geometry.abort_gate]
    return [m for m in found if m is not None]


def test_every_entry_has_its_line_in_docs_glossary():
    page = DOCS.read_text()
    for symbol in GLOSSARY:
        head = symbol.split(" ")[0] if symbol == "miss" else symbol
        assert f"**{head}" in page, f"{symbol} has no line in docs/glossary.md"


def test_every_symbol_the_viewer_shows_is_explained(viser_server):
    from viewer.panels.controls import ControlPanel

    plan = with_risk(make_plan(release_model="pump"))
    texts = shown_texts(plan)
    controls = ControlPanel(viser_server.gui)
    texts += [label for label, _ in controls._labels.values()]
    found = {s for text in texts for s in SYMBOL.findall(text) if s.count("_") < 2}
    page = DOCS.read_text()
    missing = {s for s in found if s not in GLOSSARY and f"**{s}**" not in page}
    assert not missing, missing
    # Each symbol of the summary and the risk box carries its hover text there.
    html = summary.summary_html(plan) + risk.risk_html(plan)
    boxed = [v for _, v in summary.summary_rows(plan)] + [
        f"{k} {v}" for k, v in risk.risk_rows(plan)
    ]
    symbols = {symbol for text in boxed for symbol in symbols_in(text)}
    assert {"t_rel", "t_ff", "v_nd", "CEP50", "CEP90", "p05"} <= symbols
    for symbol in symbols:
        assert glossary.abbr(symbol) in html, symbol


def test_every_symbol_the_command_line_prints_is_in_the_glossary():
    text = plan_summary("drop.json", with_risk(make_plan()).model_dump(mode="json"))
    found = {s for s in SYMBOL.findall(text) if s.count("_") < 2}
    page = DOCS.read_text()
    assert not {s for s in found if f"**{s}" not in page}
    assert "docs/glossary.md" in text


def test_a_symbol_in_prose_gets_its_hover_text_and_a_longer_name_does_not():
    html = explained("v_nd 9.4 m/s; v_nd_mps is a field; T/W 1.08")
    assert html.count('class="firedrop-term"') == 2
    assert ">v_nd<" in html and ">T/W<" in html and "v_nd_mps" in html
