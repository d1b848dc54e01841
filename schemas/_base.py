"""Shared model configuration: strict about unknown fields and non-finite numbers."""

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field


class Strict(BaseModel):
    """Base of every request model: unknown fields and NaN/inf are errors."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


class Output(BaseModel):
    """Base of every response model: tolerant readers, finite numbers."""

    model_config = ConfigDict(extra="ignore", allow_inf_nan=False)


Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
"""An ENU vector (x east, y north, z up), metres or metres per second."""
