"""RFC 9457 problem details, with the field path for validation errors."""

from typing import Any

from pydantic import BaseModel, Field


class FieldError(BaseModel):
    loc: str = Field(description="Dotted path of the field, e.g. payload.mass_kg")
    message: str
    value: Any = None
    limit: Any = None


class Problem(BaseModel):
    type: str = "about:blank"
    title: str
    status: int
    detail: str
    instance: str | None = None
    errors: list[FieldError] = Field(default_factory=list)
