"""RFC 9457 problem details, with the field path for validation errors."""

from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from schemas.core.base import readable_title


class FieldError(BaseModel):
    """One refused field: where, what is wrong, the value sent and the limit it broke."""

    model_config = ConfigDict(field_title_generator=readable_title)

    loc: str = Field(description="Dotted path of the field, e.g. payload.mass_kg")
    message: str = Field(description="What is wrong and what to change, in words")
    value: Any = Field(None, description="The value the request sent (JSON), if any")
    limit: Any = Field(None, description="The bound or the allowed values the value broke")


class Problem(BaseModel):
    """An RFC 9457 problem (``application/problem+json``): every error answer of the service."""

    model_config = ConfigDict(field_title_generator=readable_title)

    type: str = Field("about:blank", description="URI naming the kind of problem")
    title: str = Field(description="Short summary of the kind of problem")
    status: int = Field(description="The HTTP status code of the answer")
    detail: str = Field(description="What went wrong with this request and what to do")
    instance: str | None = Field(None, description="The request path the problem is about")
    errors: list[FieldError] = Field(
        default_factory=list, description="The refused fields, for a 422; empty otherwise"
    )
