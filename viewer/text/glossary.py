"""Every symbol the viewer shows, in words: its hover texts, and docs/glossary.md's lines.

:data:`GLOSSARY` maps a symbol as the viewer writes it (``v_nd``, ``T/W``, ``CEP50``) to
one sentence with its unit. :func:`explained` wraps each symbol of a text in an HTML
``<abbr>`` whose ``title`` is that sentence, so hovering it in the summary, the plots'
note or the status says what it is. docs/glossary.md holds the same entries (a test
keeps the two together).
"""

from __future__ import annotations

import html
import re

GLOSSARY: dict[str, str] = {
    "v_nd": (
        "v_nd (m/s): the fastest level flight of the loaded vehicle, sqrt(f sin(theta_nd) / k) "
        "(eq. 4); beyond it a multicopter must trade height for speed. For the paper's "
        "experiment eqs. 3-4 give 9.4 m/s, not the 7.9 m/s the paper prints"
    ),
    "v_max": "v_max (m/s): the terminal speed of a fall at full thrust, sqrt(f / k) (eq. 5)",
    "theta_nd": (
        "theta_nd (deg): the steepest pitch at which the usable thrust still holds the loaded "
        "weight, arccos(m g / f) (eq. 3)"
    ),
    "theta_ref": "theta_ref (deg): the commanded pitch; the pitch follows it (eq. 6)",
    "theta": "theta (deg): the pitch, positive tilting the thrust forward (eq. 6)",
    "K_theta": (
        "K_theta (1/s): the pitch loop's gain of eq. 6, theta' = K_theta (theta_ref - theta)"
    ),
    "T/W": (
        "T/W: thrust-to-weight, the usable thrust over the weight (no unit); the vehicle "
        "hovers only above 1"
    ),
    "h_min": (
        "h_min (m): the minimum clearance, the least height above the terrain the plan keeps "
        "(eq. 18)"
    ),
    "h": "h (m): the height above the terrain below, p_z - p_x (x_T . r) (eq. 18)",
    "v_x": "v_x (m/s): the speed along the heading, in the manoeuvre plane",
    "v_z": "v_z (m/s): the vertical speed, positive up",
    "f_th": "f_th (N): the collective thrust of the rotors",
    "m_UAV": "m_UAV (kg): the vehicle's mass without the payload",
    "k": "k (kg/m): the lumped drag, rho C_D A; drag is k v |v| per axis (eq. 13)",
    "t_rel": "t_rel (s): when the payload is released, from the start of the manoeuvre",
    "t_ff": "t_ff (s): the payload's fall time from the release to the terrain",
    "CEP50": (
        "CEP50 (m): the radius of the circle about the target that holds half the simulated "
        "landings"
    ),
    "CEP90": (
        "CEP90 (m): the radius of the circle about the target that holds 90 % of the "
        "simulated landings"
    ),
    "p05": "p05 (m): the 5th percentile: 95 % of the simulated flights keep more than this",
    "P(contact)": (
        "P(contact): the probability that the vehicle touches the terrain, from the Monte "
        "Carlo flights"
    ),
    "P(ground contact)": (
        "P(ground contact): the probability that the vehicle touches the terrain, from the "
        "Monte Carlo flights"
    ),
    "ENU": "ENU: the local frame, x east, y north, z up (m), origin at the target on the ground",
    "eqs. 3-5": "eqs. 3-5: the paper's envelope figures theta_nd, v_nd and v_max",
    "release speed": (
        "release speed (m/s): the speed over the ground at the release, |v|, with its "
        "horizontal and vertical parts"
    ),
    "abort gate": (
        "abort gate: the last point of the approach from which the drop can still be called "
        "off: the loaded vehicle, levelled at full usable thrust, keeps h_min; after it the "
        "drop is committed"
    ),
    "verdict": "verdict: go or no-go for the plan, with its reasons (set when a plan is finished)",
    "miss": "miss distance (m): from where the re-flown payload lands to the target",
    "stuck payload": (
        "stuck payload: the release fails and the vehicle keeps its full mass; the paper's "
        "7th test crashed so"
    ),
    "failsafe": (
        "failsafe: a plan whose flight with a stuck payload also keeps the clearance "
        "(safety.failsafe = stuck_payload)"
    ),
    "conventional drop": (
        "conventional drop: the same drop kept inside the safe envelope (speed <= v_nd, pitch "
        "<= theta_nd), for comparison"
    ),
    "CI": "CI: confidence interval; 95 % CI: the range that holds the true value 95 times in 100",
    "rate": (
        "rate (m/h): the fire line a sortie covers per hour, covered_m / duration_s x 3600, "
        "duration_s from the first take-off to the last vehicle home"
    ),
}
"""Symbol -> one sentence with its unit. Keep docs/glossary.md in step (a test checks)."""

_SYMBOLS = sorted(GLOSSARY, key=len, reverse=True)
_PATTERN = re.compile(r"(?<![\w/(])(" + "|".join(re.escape(s) for s in _SYMBOLS) + r")(?![\w/])")
"""A symbol standing alone (``v_nd`` but not ``v_nd_mps``); the longest first."""
_WORDS = frozenset(
    {"miss", "release speed", "abort gate", "verdict", "stuck payload", "failsafe"}
    | {"conventional drop", "rate"}
)
"""Entries that are plain words: explained on the summary's own labels, not wherever the
word appears in a sentence."""


def symbols_in(text: str) -> list[str]:
    """The glossary's symbols in ``text``, in order (each once)."""
    found = [m.group(1) for m in _PATTERN.finditer(text) if m.group(1) not in _WORDS]
    return list(dict.fromkeys(found))


def abbr(symbol: str, shown: str | None = None) -> str:
    """``shown`` (default the symbol) as an ``<abbr>`` whose hover text is its entry."""
    title = html.escape(GLOSSARY[symbol], quote=True)
    text = html.escape(shown if shown is not None else symbol)
    return f'<abbr class="firedrop-term" title="{title}">{text}</abbr>'


def explained(text: str) -> str:
    """``text`` HTML-escaped, each glossary symbol in it an ``<abbr>`` with its hover text."""
    out, last = [], 0
    for match in _PATTERN.finditer(text):
        symbol = match.group(1)
        if symbol in _WORDS:
            continue
        out.append(html.escape(text[last : match.start()]))
        out.append(abbr(symbol))
        last = match.end()
    out.append(html.escape(text[last:]))
    return "".join(out)


def hint(*symbols: str) -> str:
    """A control's hover text: the entries of ``symbols``, one sentence each."""
    return " ".join(GLOSSARY[s] + "." for s in symbols)
