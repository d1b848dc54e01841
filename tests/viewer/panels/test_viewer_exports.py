"""The Export folder: files of the inspected plan, from the service (viewer.panels.exports)."""

import typing

from fake_service import FakeService, problem

from firedrop.client import TrajectoryFormat
from viewer.panels.exports import (
    EXPORT_FORMATS,
    FILE_SUFFIXES,
    ExportPanel,
    export_filename,
    plan_url,
    plan_url_html,
)


def test_every_format_of_the_service_is_offered_with_a_file_name(plan):
    assert set(EXPORT_FORMATS) == set(typing.get_args(TrajectoryFormat))
    assert set(FILE_SUFFIXES) == set(EXPORT_FORMATS)
    names = {export_filename(plan, f) for f in EXPORT_FORMATS}
    assert len(names) == len(EXPORT_FORMATS)
    assert export_filename(plan, "qgc").endswith(".plan")


def test_the_plan_url_is_the_services_and_can_be_copied(plan):
    url = plan_url("http://127.0.0.1:8000/", plan)
    assert url == f"http://127.0.0.1:8000/v1/plans/{plan.id}"
    box = plan_url_html(url)
    assert f'href="{url}"' in box and "navigator.clipboard.writeText" in box


class Event:
    """A GUI event from one browser, which records the files it is sent."""

    def __init__(self):
        self.files: list[tuple[str, bytes]] = []
        self.client = self

    def send_file_download(self, name, content, save_immediately=False):
        self.files.append((name, content))


def test_download_sends_the_services_export_to_the_browser(viser_server, plan):
    service, statuses = FakeService(), []
    panel = ExportPanel(viser_server.gui, service, lambda text, tone: statuses.append(tone))
    assert panel.download.disabled
    panel.show(plan)
    assert not panel.download.disabled and plan.id in panel.url.content
    panel.format.value = "px4_setpoints"
    event = Event()
    panel._download_export(event)
    assert service.calls == [("trajectory", (plan.id, "px4_setpoints"))]
    assert event.files == [
        (export_filename(plan, "px4_setpoints"), f"export of {plan.id} as px4_setpoints\n".encode())
    ]
    panel._download_plan(event)
    assert event.files[-1][1].decode().startswith("{")

    service.export_refusal = problem(422, "Bad format", "qgc needs the request's target")
    panel._download_export(event)
    assert statuses == ["error"] and len(event.files) == 2


def test_a_plan_not_for_the_current_inputs_cannot_be_exported(viser_server, plan):
    from viewer.panels.exports import STALE_EXPORT_NOTE

    service = FakeService()
    panel = ExportPanel(viser_server.gui, service, lambda text, tone: None)
    panel.show(plan, stale=True)
    assert panel.download.disabled and panel.download_plan.disabled
    assert "Export is off" in panel.note.content and STALE_EXPORT_NOTE[:20] in panel.note.content
    event = Event()
    panel._download_export(event)  # a click that raced the button's disabling
    panel._download_plan(event)
    assert event.files == [] and service.calls == []
    panel.set_stale(False)
    assert not panel.download.disabled and not panel.download_plan.disabled
    assert panel.note.content == ""
