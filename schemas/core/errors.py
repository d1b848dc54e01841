"""Validation errors in an operator's words: one wording for the service, the planner and the CLI.

``field_errors`` turns pydantic's error dicts into :class:`FieldError` values
that name the field as a dotted path in the operator's JSON, say what to
change, and echo the value and the limit.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from typing import Any

from schemas.core.problem import FieldError

CROSS_FIELD_RULES = frozenset(
    {
        "nodes",
        "constraints",
        "payload.release",
        "risk.sample_flights",
        "vehicle.min_thrust_fraction",
        "cursor",
        "stored_after",
        "start",
        "environment.wind",
        "environment.obstacles",
        "environment.terrain",
        "environment.terrain.dem_id",
        "dem",
        "vertical_datum",
        "fire_line.coordinates",
        "spacing_m",
        "vehicles",
        "drop.nodes",
        "drop.constraints",
        "drop.start",
        "drop.risk.sample_flights",
    }
)
"""Where a refusal (422) names a field whose limit the JSON schema cannot state field by
field: the node total (against the service's own cap), one heading rule (heading_deg or
heading_sector_deg), a bucket's hole smaller than its base, risk.sample_flights at most
risk.samples, vehicle.min_thrust_fraction below usable_thrust_fraction, a cursor (valid
only as this service gave it out) and stored_after with a cursor; one start rule (a
position, a bearing or a distance), a wind profile that fits (layers rising, given as
layers or as a speed, a log law's reference above its roughness), obstacles whose geometry
fits their kind (closed rings, [lon, lat] in degrees), a sortie's drop options under the
same rules (drop.constraints, drop.start, drop.risk.sample_flights), and a DEM in place of
a graded plane (dem_id with grade_percent 0); a DEM's id (valid only as this service gave
it out, and while it keeps the DEM) and an uploaded DEM's content (a GeoTIFF the service
reads: ``dem``, and ``vertical_datum`` when the file does not say); a sortie's fire line
that crosses itself or is too short to hold (``fire_line.coordinates``), a spacing that
makes too many drops (``spacing_m``), vehicles whose bases are too far for their
endurance or whose names repeat (``vehicles``), a drop's node total over the service's cap
(``drop.nodes``). A client generating
requests from the OpenAPI document can meet these refusals; the service's fuzzer and its
schemathesis test accept them and no others, a sortie's vehicles and drop included
(:func:`cross_field_rule`)."""

_SORTIE_PLAN = re.compile(r"^(?:vehicles\.\d+\.|drop\.)")


def cross_field_rule(loc: str) -> bool:
    """Whether a refusal at ``loc`` is one of :data:`CROSS_FIELD_RULES`, a sortie's too: its
    vehicles and its drop are plan requests' parts (``vehicles.3.vehicle.min_thrust_fraction``
    is ``vehicle.min_thrust_fraction``'s rule, ``drop.risk.sample_flights`` that of
    ``risk.sample_flights``)."""
    return loc in CROSS_FIELD_RULES or _SORTIE_PLAN.sub("", loc) in CROSS_FIELD_RULES


_BOUND_WORDS = {"gt": "greater than", "ge": "at least", "lt": "less than", "le": "at most"}
_BOUND_KINDS = ("greater_than", "greater_than_equal", "less_than", "less_than_equal")
_NUMBER_KINDS = ("float_parsing", "float_type")
_WHOLE_NUMBER_KINDS = ("int_parsing", "int_type", "int_from_float")
_OBJECT_KINDS = ("model_type", "model_attributes_type", "dict_type")


def json_safe(value: Any) -> Any:
    """Echo a value back only if it is a small JSON scalar; NaN becomes its name."""
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if value is None or isinstance(value, bool | int | float):
        return value
    if isinstance(value, str):
        value = _printable(value)
        return value if len(value) <= 200 else value[:200] + "..."
    return None


def _shown(value: Any) -> Any:
    """A value as the message echoes it: a whole float as the integer it is (-1.0 is -1),
    so a value reads the same whichever JSON parser or Python caller produced it."""
    value = json_safe(value)
    if isinstance(value, float) and value.is_integer() and abs(value) < 2**53:
        return int(value)
    return value


def _type_message(kind: str, given: Any) -> str:
    """Why a value is not the number it should be; strict types name the usual slips."""
    wanted = "a number" if kind in _NUMBER_KINDS else "a whole number"
    if isinstance(given, bool):
        return f"must be {wanted}, not {str(given).lower()}: booleans are not numbers"
    if isinstance(given, str):
        try:
            float(given)
        except ValueError:
            return f"must be {wanted} (got {json_safe(given)!r})"
        return f"must be {wanted}, not the string {json_safe(given)!r}: drop the quotes"
    if isinstance(given, float) and kind in _WHOLE_NUMBER_KINDS:
        return f"must be a whole number (got {given!r}): write it without a fraction"
    return f"must be {wanted} (got {_shown(given)!r})"


def _message(err: Mapping[str, Any]) -> tuple[str, Any]:
    """What is wrong with one field, and the limit it broke (None if there is none)."""
    kind = err.get("type", "")
    ctx = err.get("ctx") or {}
    for bound, words in _BOUND_WORDS.items():
        if bound in ctx and kind in _BOUND_KINDS:
            return f"must be {words} {ctx[bound]} (got {_shown(err.get('input'))})", ctx[bound]
    if kind == "missing":
        return "is required", None
    if kind == "extra_forbidden":
        return "is not a known field; remove it or check its spelling", None
    if kind == "finite_number":
        return "must be a finite number (NaN and infinity are not allowed)", None
    if kind in _NUMBER_KINDS or kind in _WHOLE_NUMBER_KINDS:
        return _type_message(kind, err.get("input")), None
    if kind in _OBJECT_KINDS:
        return "must be a JSON object of named fields", None
    if kind in ("too_short", "too_long"):
        low, high = ctx.get("min_length"), ctx.get("max_length")
        if low == high and low is not None:
            return f"must have exactly {low} items", low
        return err.get("msg", "has the wrong length"), high if kind == "too_long" else low
    if kind == "union_tag_invalid":
        expected = ctx.get("expected_tags", "")
        return (
            f"unknown {ctx.get('discriminator', 'kind')} {ctx.get('tag')!r}; use {expected}",
            None,
        )
    if kind == "union_tag_not_found":
        return f"needs {ctx.get('discriminator', 'a tag')} to say which kind it is", None
    if kind == "literal_error":
        return f"must be one of {ctx.get('expected')}", ctx.get("expected")
    if kind == "json_invalid":
        return f"is not valid JSON: {ctx.get('error', 'parse error')}", None
    if kind == "value_error":
        return str(err.get("msg", "")).removeprefix("Value error, "), None
    return err.get("msg", "is invalid"), None


def _dotted(loc: tuple, body: Any) -> str:
    """Dotted JSON path of a location, without FastAPI's ``body`` and pydantic's tags.

    Pydantic puts the tag of a discriminated union into the location
    (``payload.release.pump.flow_kg_per_s``) and the member of a plain union
    after the value (``since.function-before[...]``); walking the request body
    tells them from real keys, so the path is the one in the operator's JSON.
    A query, path or header parameter is named by itself.
    """
    parts = list(loc)
    if parts and parts[0] in ("query", "path", "header"):
        return _printable(str(parts[1])) if len(parts) > 1 else "request"
    if parts and parts[0] == "body":
        parts = parts[1:]
    out: list[str] = []
    node = body
    for part in parts:
        if isinstance(node, Mapping) and part in node:
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node):
            node = node[part]
        elif isinstance(node, Mapping) and isinstance(part, str) and part in node.values():
            continue  # A discriminator tag, not a key.
        elif out and node is not None and not isinstance(node, Mapping | list):
            break  # Past a value: the rest names pydantic's union members, not fields.
        else:
            node = None
        out.append(_printable(str(part)))
    return ".".join(out) or "body"


def _printable(text: str) -> str:
    """Text that encodes as UTF-8: a lone surrogate from a client becomes its escape."""
    return text.encode("utf-8", "backslashreplace").decode("utf-8")


def field_errors(errors: Iterable[Mapping[str, Any]], body: Any = None) -> list[FieldError]:
    """Pydantic's errors (``ValidationError.errors()``) of ``body`` as field errors."""
    result = []
    for err in errors:
        message, limit = _message(err)
        # A parse error's location is a character offset, not a field.
        where = ("body",) if err.get("type") == "json_invalid" else tuple(err.get("loc", ()))
        result.append(
            FieldError(
                loc=_dotted(where, body),
                message=message,
                value=json_safe(err.get("input")),
                limit=json_safe(limit),
            )
        )
    return result
