"""schemas.service.logs: the one line format, and lines that split back into their fields."""

import logging

from hypothesis import given
from hypothesis import strategies as st

from schemas.service.logs import KeyValueFormatter, parse_line


def _line(msg: str, **fields) -> str:
    record = logging.LogRecord("firedrop.test", logging.WARNING, __file__, 1, msg, (), None)
    record.fields = fields
    return KeyValueFormatter().format(record)


def test_a_line_starts_with_time_level_logger_and_message():
    line = _line("POST /v1/plans 422", status=422, ms=5.12345, ok=False, none=None)
    assert line.split(" ")[1:4] == ["level=warning", "logger=firedrop.test", 'msg="POST']
    assert line.endswith("status=422 ms=5.123 ok=false")  # None is left out


@given(st.text(), st.text(alphabet=st.characters(codec="utf-8")))
def test_any_message_and_value_split_back(msg, reason):
    line = _line(msg, reason=reason)
    assert "\n" not in line  # a traceback or a multi-line reason stays one line
    fields = parse_line(line)
    assert fields["msg"] == msg and fields["reason"] == reason
