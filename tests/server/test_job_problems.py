"""A failed job's problem survives the store: a poller on another replica gets the same answer."""

from __future__ import annotations

from schemas import FieldError
from server.core.problems import ServiceError
from server.job_problems import problem_from_json, problem_json
from server.jobs import store_problem
from server.store import StoreUnavailable


def test_a_problem_with_field_errors_and_headers_round_trips():
    error = ServiceError(
        422,
        "the payload is too heavy for this vehicle",
        slug="scenario-rejected",
        errors=[FieldError(loc="payload.mass_kg", message="at most 1.2 kg", value=3, limit=1.2)],
        headers={"X-Why": "mass"},
        extensions={"hint": {"mass_kg": 1.2}},
    )
    again = problem_from_json(problem_json(error))
    assert again.problem("/v1/plans/x") == error.problem("/v1/plans/x")
    assert again.headers == {"X-Why": "mass"} and again.status == 422


def test_a_store_problem_keeps_its_retry_after():
    error = store_problem(StoreUnavailable("the PostgreSQL plan store (db) cannot be reached"))
    again = problem_from_json(problem_json(error))
    assert again.headers["Retry-After"] == "30" and again.title == "Plan store unavailable"
    assert again.slug == "store-unavailable" and "cannot be reached" in again.detail
