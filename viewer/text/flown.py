"""A plan's latest flight in words: the outcome, where the payload lands, the miss.

The rows are (label, value) pairs, as the summary's, so a test can hold the page to the
report the service returns; the landing and miss are the executor's prediction from the
led release state (``FlightReport.release``), the landing ENU about the target.
"""

from __future__ import annotations

import html

import schemas

FLIGHT_BOX_CLASS = "firedrop-flight"


def landing_words(landing_m: list[float] | None) -> str:
    if landing_m is None:
        return "-"
    east, north = landing_m[0], landing_m[1]
    across = f"{abs(east):.2f} m {'E' if east >= 0 else 'W'}"
    return f"{across}, {abs(north):.2f} m {'N' if north >= 0 else 'S'} of the target"


def flight_rows(flight: schemas.Flight, count: int) -> list[tuple[str, str]]:
    """The latest of ``count`` flights of a plan, in rows."""
    report, release = flight.report, flight.report.release
    when = flight.created_at.strftime("%Y-%m-%d %H:%M UTC")
    outcome = f"{report.outcome} on {report.stack}"
    if report.mode_flown:
        outcome += f" ({report.mode_flown})"
    rows = [
        ("Flown", f"{outcome}, {when}" + (f"; {count} flights" if count > 1 else "")),
        ("Landing (flown)", landing_words(release.predicted_landing_m)),
        (
            "Miss (flown)",
            "-" if release.predicted_miss_m is None else f"{release.predicted_miss_m:.2f} m",
        ),
    ]
    if report.tracking_error_max_m is not None:
        rows.append(("Tracking error (flown)", f"{report.tracking_error_max_m:.2f} m at most"))
    if report.reasons:
        rows.append(("Why (flown)", "; ".join(report.reasons)))
    return rows


def flight_html(flight: schemas.Flight | None, count: int = 1, note: str | None = None) -> str:
    """The summary's flight box: the latest flight's rows, or ``note`` (why none is shown)."""
    if flight is None:
        return (
            "" if note is None else f'<p class="{FLIGHT_BOX_CLASS}"><i>{html.escape(note)}</i></p>'
        )
    rows = "".join(
        f"<tr><td>{html.escape(label)}</td><td>{html.escape(value)}</td></tr>"
        for label, value in flight_rows(flight, count)
    )
    return (
        f'<table class="{FLIGHT_BOX_CLASS}" data-flight-id="{html.escape(flight.id)}" '
        'style="font-size:0.85em;border-collapse:collapse;margin-top:6px">'
        f"<thead><tr><th colspan='2' style='text-align:left'>Latest flight</th></tr></thead>"
        f"<tbody>{rows}</tbody></table>"
    )
