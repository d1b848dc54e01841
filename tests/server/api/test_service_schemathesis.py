"""schemathesis over the service's own OpenAPI schema, every check: no 5xx, answers conform.

Cases come from the schema, valid (positive) and invalid (negative), for
every operation; each is sent over real HTTP to the shared server and its
answer checked against the schema: status code documented, content type
documented, body valid for it, headers as declared, invalid data refused.
"""

from __future__ import annotations

import httpx
import pytest
import schemathesis
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis.errors import Unsatisfiable
from schemathesis.checks import CHECKS, load_all_checks
from schemathesis.specs.openapi.checks import positive_data_acceptance
from service_harness import API_KEY

from schemas import cross_field_rule  # the rules the schema cannot state field by field

load_all_checks()
# A DEM upload's body is a GeoTIFF's bytes (POST /v1/terrains): sent as raw bytes, as any
# binary body is. Drawn bytes are no GeoTIFF: their 422 names ``dem`` (CROSS_FIELD_RULES).
schemathesis.serializer.alias("image/tiff", "application/octet-stream")
# `schemathesis run --checks all`: every check schemathesis has, on every answer.
ALL_CHECKS = list(CHECKS.get_all())
MODE_CHECKS = {"positive_data_acceptance": "positive", "negative_data_rejection": "negative"}
PHYSICS = "urn:firedrop:problem:scenario-rejected"


def _physics_refusal(response) -> bool:
    """A 422 of the planner's physics (fields each valid, together not flyable: T/W <= 1),
    or of a rule of :data:`CROSS_FIELD_RULES`.

    The schema cannot say either: it bounds fields one by one.
    """
    if response.status_code != 422:
        return False
    try:
        problem = response.json()
    except ValueError:
        return False
    locs = {error.get("loc") for error in problem.get("errors", [])}
    ruled = bool(locs) and all(cross_field_rule(str(loc)) for loc in locs)
    return problem.get("type") == PHYSICS or ruled


def positive_data_acceptance_but_physics(ctx, response, case):
    """``positive_data_acceptance``, except for the physics refusals the schema cannot express."""
    if _physics_refusal(response):
        return None
    return positive_data_acceptance(ctx, response, case)


CHECKS_BY_MODE = {
    mode: [
        positive_data_acceptance_but_physics if c is positive_data_acceptance else c
        for c in ALL_CHECKS
        if MODE_CHECKS.get(c.__name__, mode) == mode
    ]
    for mode in ("positive", "negative")
}
# Fewer cases for the operations that solve: each valid one may run the planner (the
# positive POST /v1/plans was 24 s of 25 cases in CI; schemathesis draws its explicit
# examples first, then 15 generated bodies).
EXAMPLES = {
    "POST /v1/plans": 15,
    "POST /v1/plans/{plan_id}/replan": 8,
    # A valid sortie queues a plan per drop: a few cases.
    "POST /v1/sorties": 5,
}


@pytest.fixture(scope="module")
def schema(service):
    document = httpx.get(service.url + "/openapi.json", timeout=30).json()
    loaded = schemathesis.openapi.from_dict(document)
    loaded.config.update(base_url=service.url)
    return loaded


def _operations(schema) -> list:
    return [result.ok() for result in schema.get_all_operations()]


def _fuzz(operation, mode, url: str) -> None:
    """Send every generated case of one operation and check the answer."""
    label = f"{operation.method.upper()} {operation.path}"
    checks = CHECKS_BY_MODE[mode.value]
    headers = {"X-API-Key": API_KEY}

    @settings(
        max_examples=EXAMPLES.get(label, 40),
        deadline=None,
        database=None,
        derandomize=True,
        phases=[Phase.explicit, Phase.generate],
        suppress_health_check=list(HealthCheck),
    )
    @given(case=operation.as_strategy(generation_mode=mode))
    def run(case) -> None:
        response = case.call(base_url=url, headers=headers, timeout=60)
        case.validate_response(response, checks=checks, headers=headers)

    run()


@pytest.mark.parametrize(
    "mode", [schemathesis.GenerationMode.POSITIVE, schemathesis.GenerationMode.NEGATIVE]
)
def test_every_operation_conforms(schema, service, mode):
    failures: list[str] = []
    for operation in _operations(schema):
        try:
            _fuzz(operation, mode, service.url)
        except Unsatisfiable:
            # No invalid input exists for it (no parameters, or any string is a valid id).
            assert mode == schemathesis.GenerationMode.NEGATIVE
        except Exception as exc:  # Collect every operation's failure, then report them all.
            failures.append(f"{operation.method.upper()} {operation.path}: {exc}")
    assert not failures, "\n\n".join(failures)
