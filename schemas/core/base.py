"""Shared model configuration: strict about unknown fields, types and non-finite numbers."""

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field
from pydantic.fields import ComputedFieldInfo, FieldInfo

UNITS = (
    (("kg", "per", "m3"), "kg/m³"),
    (("kg", "per", "m2"), "kg/m²"),
    (("kg", "per", "m"), "kg/m"),
    (("kg", "per", "s"), "kg/s"),
    (("per", "s"), "1/s"),
    (("mps",), "m/s"),
    (("m2",), "m²"),
    (("m",), "m"),
    (("ms",), "ms"),
    (("s",), "s"),
    (("kg",), "kg"),
    (("deg",), "deg"),
    (("rad",), "rad"),
    (("n",), "N"),
    (("percent",), "%"),
)
"""Field-name endings and the unit each spells, longest first (``speed_mps``: m/s)."""


def readable_title(name: str, _info: FieldInfo | ComputedFieldInfo | None = None) -> str:
    """The OpenAPI title of field ``name``: words in sentence case, then the unit.

    ``speed_mps`` is "Speed (m/s)", ``flow_kg_per_s`` "Flow (kg/s)", where
    pydantic's own would be "Speed Mps" and "Flow Kg Per S".
    """
    words = name.split("_")
    unit = None
    for ending, spelled in UNITS:
        if len(words) > len(ending) and tuple(words[-len(ending) :]) == ending:
            words, unit = words[: -len(ending)], spelled
            break
    text = " ".join(words)
    text = text[:1].upper() + text[1:]
    return f"{text} ({unit})" if unit else text


class Strict(BaseModel):
    """Base of every request model: unknown fields, NaN/inf and coerced types are errors.

    Strict types: ``true`` is not the number 1 and ``"0.85"`` is not a number
    (a ground station that sends either has a bug the planner must not hide);
    whole numbers are still numbers, and JSON arrays are lists.
    """

    model_config = ConfigDict(
        extra="forbid",
        allow_inf_nan=False,
        frozen=True,
        strict=True,
        field_title_generator=readable_title,
    )


class Output(BaseModel):
    """Base of every response model: tolerant readers, finite numbers."""

    model_config = ConfigDict(
        extra="ignore", allow_inf_nan=False, field_title_generator=readable_title
    )


Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
"""An ENU vector (x east, y north, z up), metres or metres per second."""
