"""The envelope note under the payload: eqs. 3-5 for the payload, so a hopeless one shows at once.

Asks ``POST /v1/envelope`` on its own background worker whenever the payload
or the vehicle changes, before any plan.
"""

from __future__ import annotations

import viser
from pydantic import ValidationError

import schemas
from firedrop.client import PlanningError
from viewer.panels.controls import ControlPanel
from viewer.panels.planning import PlanningService
from viewer.session.replanning import LatestJobWorker
from viewer.text.glossary import explained

ENVELOPE_FIELDS = frozenset(
    {
        "payload_kg",
        "vehicle_mass_kg",
        "max_thrust_n",
        "usable_thrust_fraction",
        "drag_k_kg_per_m",
        "pitch_gain_per_s",
    }
)
"""Fields that change the envelope figures (eqs. 3-5) shown under the payload."""

QUIET_S = 0.3
"""How long the payload and vehicle inputs rest before the envelope is asked."""


def envelope_markdown(loaded: schemas.EnvelopeFigures) -> str:
    """The loaded vehicle's figures, or why it cannot hover."""
    if loaded.v_nd_mps is None:
        return (
            f"**Cannot hover loaded**: T/W = {loaded.thrust_to_weight:.2f} "
            f"at {loaded.mass_kg:.2f} kg."
        )
    return (
        f"Loaded {loaded.mass_kg:.2f} kg: T/W {loaded.thrust_to_weight:.2f}, "
        f"v_nd {loaded.v_nd_mps:.1f} m/s, v_max {loaded.v_max_mps:.1f} m/s (eqs. 3-5)."
    )


def envelope_html(text: str) -> str:
    """The note as HTML, each symbol (T/W, v_nd, eqs. 3-5) with its hover text."""
    bold = text.startswith("**")
    body = explained(text.replace("**", ""))
    return f'<div style="font-size:0.85em{";font-weight:600" if bold else ""}">{body}</div>'


class EnvelopeNote:
    """A line (where it is built) that shows the envelope of the controls' payload."""

    def __init__(self, gui: viser.GuiApi, service: PlanningService) -> None:
        self._service = service
        self.note = gui.add_html("")
        self.worker: LatestJobWorker[schemas.EnvelopeRequest] = LatestJobWorker(
            self._show, name="firedrop-envelope"
        )

    def request(self, controls: ControlPanel) -> None:
        """Ask for the envelope of the controls' vehicle and payload, after a short rest."""
        try:
            request = schemas.EnvelopeRequest(
                vehicle=controls.request().vehicle, payload_mass_kg=controls.values().payload_kg
            )
        except ValidationError:
            return  # The Plan button will say what is wrong.
        self.worker.submit(request, delay_s=QUIET_S)

    def close(self) -> None:
        self.worker.close()

    def _show(self, request: schemas.EnvelopeRequest) -> None:
        """On the worker: ask the service, show its figures or why there are none."""
        try:
            loaded = self._service.envelope(request).loaded
        except PlanningError as err:
            self.note.content = envelope_html(f"Envelope unavailable: {err.problem.title}.")
            return
        self.note.content = envelope_html(envelope_markdown(loaded))
