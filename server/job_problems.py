"""A failed job's problem as JSON in the store, so that a poller on any replica learns why."""

from __future__ import annotations

import json

from schemas import FieldError
from server.core.problems import ServiceError


def problem_json(error: ServiceError) -> str:
    return json.dumps(
        {
            "status": error.status,
            "detail": error.detail,
            "title": error.title,
            "slug": error.slug,
            "errors": [e.model_dump(mode="json") for e in error.errors],
            "headers": error.headers,
            "extensions": error.extensions,
        }
    )


def problem_from_json(text: str) -> ServiceError:
    data = json.loads(text)
    return ServiceError(
        int(data["status"]),
        str(data["detail"]),
        title=data.get("title"),
        slug=data.get("slug"),
        errors=[FieldError.model_validate(e) for e in data.get("errors", [])],
        headers=data.get("headers") or {},
        extensions=data.get("extensions") or {},
    )
