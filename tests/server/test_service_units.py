"""The service's pieces on their own: settings, the SQLite store, problem translation."""

from __future__ import annotations

import sqlite3
from datetime import UTC, datetime

import pytest
from made_up_records import plan

from schemas import PlanRequest
from server.core.config import Settings, default_worker_count, is_loopback
from server.core.problems import field_errors
from server.store import SqlitePlanStore, StoreFull


def test_settings_read_firedrop_variables(monkeypatch, tmp_path):
    monkeypatch.setenv("FIREDROP_DATA_DIR", str(tmp_path))
    monkeypatch.setenv("FIREDROP_API_KEYS", " alpha, beta ,,gamma ")
    monkeypatch.setenv("FIREDROP_CORS_ORIGINS", "https://a.example,https://b.example")
    monkeypatch.setenv("FIREDROP_WORKERS", "3")
    settings = Settings()
    assert settings.database_path == tmp_path / "plans.sqlite3"
    assert settings.key_values() == ["alpha", "beta", "gamma"]
    assert "alpha" not in repr(settings)  # Keys are secrets: never in logs.
    assert settings.cors_origins == ["https://a.example", "https://b.example"]
    assert settings.worker_count == 3 and settings.queue_capacity == 12


def test_settings_defaults(monkeypatch):
    for name in (
        "FIREDROP_DATA_DIR",
        "FIREDROP_API_KEYS",
        "FIREDROP_WORKERS",
        "FIREDROP_CORS_ORIGINS",
    ):
        monkeypatch.delenv(name, raising=False)
    settings = Settings()
    assert str(settings.data_dir) == "var"
    assert settings.api_keys == [] and settings.cors_origins == []
    assert settings.allow_unauthenticated is False
    assert 1 <= settings.worker_count == default_worker_count()


@pytest.mark.parametrize(
    "text,problem",
    [
        ("12,4", "needs 3 counts"),
        ("12,4,12,4", "needs 3 counts"),
        ("12,x,12", "is no request's nodes"),
        ("2,4,12", "approach"),  # under Nodes' ge=4: the stage is named
    ],
)
def test_warm_up_nodes_are_three_counts_of_a_request(monkeypatch, text, problem):
    from pydantic import ValidationError

    from server.pool.worker import warm_up_nodes

    monkeypatch.setenv("FIREDROP_WARM_UP_NODES", " 12, 4 ,12 ")
    assert Settings().warm_up_nodes == [12, 4, 12]
    assert warm_up_nodes().model_dump() == {"approach": 12, "release": 4, "recovery": 12}
    monkeypatch.setenv("FIREDROP_WARM_UP_NODES", "")
    assert Settings().warm_up_nodes is None and warm_up_nodes() is None
    monkeypatch.setenv("FIREDROP_WARM_UP_NODES", text)
    with pytest.raises(ValidationError) as raised:
        Settings()
    message = str(raised.value)
    assert "warm_up_nodes" in message and problem in message
    assert "approach,release,recovery" in message or "FIREDROP_WARM_UP_NODES=" in message


@pytest.mark.parametrize(
    "host,loopback",
    [
        ("127.0.0.1", True),
        ("127.3.2.1", True),
        ("::1", True),
        ("[::1]", True),
        ("localhost", True),
        ("0.0.0.0", False),
        ("::", False),
        ("10.0.0.5", False),
        ("planner.local", False),
    ],
)
def test_loopback_hosts(host, loopback):
    assert is_loopback(host) is loopback


def test_store_is_wal_and_survives_reopening(tmp_path):
    path = tmp_path / "plans.sqlite3"
    store = SqlitePlanStore(path)
    store.put(plan("kept", datetime.now(UTC)))
    # No close: as if the process died. A second opener sees the committed plan.
    with sqlite3.connect(path) as db:
        assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    again = SqlitePlanStore(path)
    assert again.get("kept") is not None
    again.close()
    store.close()


def test_store_quota_full_is_store_full_and_keeps_what_it_had(tmp_path):
    store = SqlitePlanStore(tmp_path / "plans.sqlite3", max_bytes=96 * 1024)
    kept = []
    with pytest.raises(StoreFull) as err:
        for i in range(1000):
            store.put(plan(f"p{i:04d}", datetime.now(UTC)))
            kept.append(f"p{i:04d}")
    assert "full" in str(err.value) and kept
    assert store.health() == "full"
    assert all(store.get(plan_id) is not None for plan_id in kept)
    assert store.integrity() == "ok"
    # Deleting frees pages: the store takes plans again.
    for plan_id in kept[:10]:
        store.delete(plan_id)
    store.put(plan("after", datetime.now(UTC)))
    assert store.health() == "ok"
    store.close()


def _errors(body: dict) -> list:
    from pydantic import ValidationError

    try:
        PlanRequest.model_validate(body)
    except ValidationError as exc:
        # FastAPI reports body fields under "body"; the translation removes it.
        raw = [{**e, "loc": ("body", *e["loc"])} for e in exc.errors()]
        return field_errors(raw, body)
    raise AssertionError("expected a validation error")


def test_union_tags_are_not_part_of_the_path():
    errors = _errors({"payload": {"mass_kg": 1, "release": {"model": "pump", "flow_kg_per_s": -1}}})
    assert [e.loc for e in errors] == ["payload.release.flow_kg_per_s"]
    assert errors[0].limit == 0.001 and errors[0].value == -1


def test_messages_say_what_to_change():
    errors = _errors(
        {"payload": {"mass_kg": float("nan")}, "wat": 1, "start": {"altitude_m": 1000}}
    )
    by_loc = {e.loc: e for e in errors}
    assert "finite" in by_loc["payload.mass_kg"].message
    assert by_loc["payload.mass_kg"].value == "nan"
    assert "not a known field" in by_loc["wat"].message
    assert by_loc["start.altitude_m"].message == "must be at most 500.0 (got 1000)"
