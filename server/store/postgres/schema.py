"""The PostgreSQL store's schema: numbered migrations, applied once, under an advisory lock.

Each step is SQL run in one transaction with its row in ``firedrop_migrations``,
so a database is always at a whole version. Replicas starting at the same time
each take ``pg_advisory_xact_lock`` first: one applies the steps, the others
wait and then find nothing left to do. Steps are only ever appended.
"""

from __future__ import annotations

import psycopg

from server.store.base import StoreUnavailable
from server.store.flights import POSTGRES_FLIGHTS
from server.store.sorties import POSTGRES_SORTIES

LOCK_KEY = 0x66697265_64726F70 & 0x7FFF_FFFF_FFFF_FFFF
"""The advisory lock's key ("firedrop" in ASCII), the same on every replica."""

MIGRATIONS: tuple[str, ...] = (
    # 1: the plans, numbered as they are stored. The one-row counter is updated in
    # each plan's transaction: it serialises stores, so seq order is commit order and
    # a poller syncing by seq never skips a plan committed late.
    """
    CREATE TABLE plans (
        id              text PRIMARY KEY,
        created_at      timestamptz NOT NULL,
        status          text NOT NULL,
        reason          text,
        heading_deg     double precision,
        miss_distance_m double precision,
        release_model   text NOT NULL,
        wall_ms         double precision NOT NULL,
        queue_ms        double precision NOT NULL,
        solve_ms        double precision NOT NULL,
        total_ms        double precision NOT NULL,
        replanned_from  text,
        plan_json       text NOT NULL,
        seq             bigint NOT NULL UNIQUE
    );
    CREATE INDEX plans_newest ON plans (created_at DESC, id DESC);
    CREATE INDEX plans_status ON plans (status, created_at DESC);
    CREATE TABLE store_sequence (last_seq bigint NOT NULL);
    INSERT INTO store_sequence VALUES (0);
    """,
    # 2: the accepted jobs, until their plan is stored; claims with leases.
    """
    CREATE TABLE jobs (
        id             text PRIMARY KEY,
        kind           text NOT NULL,
        payload_json   text NOT NULL,
        deadline_s     double precision NOT NULL,
        created_at     timestamptz NOT NULL,
        replanned_from text,
        state          text NOT NULL DEFAULT 'queued',
        claimed_by     text,
        lease_until    timestamptz,
        problem_json   text,
        expires_at     timestamptz
    );
    CREATE INDEX jobs_waiting ON jobs (created_at) WHERE state <> 'failed';
    """,
    # 3: the key a plan answers identical requests under (server.request_key; NULL: never
    # again, as for every plan stored before) and the solve a plan answered again carries.
    # The partial index holds keyed plans only: a look-up is one index probe.
    """
    ALTER TABLE plans ADD COLUMN request_key text, ADD COLUMN reused_from text;
    CREATE INDEX plans_request_key ON plans (request_key, seq) WHERE request_key IS NOT NULL;
    """,
    # 4: the DEMs uploaded to POST /v1/terrains (server.store.terrains), the file as bytea.
    """
    CREATE TABLE terrains (
        id            text PRIMARY KEY,
        created_at    timestamptz NOT NULL,
        metadata_json text NOT NULL,
        tiff          bytea NOT NULL
    );
    CREATE INDEX terrains_newest ON terrains (created_at DESC, id DESC);
    """,
    # 5: the sorties (server.store.sorties): request, layout, answer, the tending claim.
    POSTGRES_SORTIES,
    # 6: the flights of plans (server.store.flights): the executor's reports, cascading with
    # their plan's delete.
    POSTGRES_FLIGHTS,
)

SCHEMA_VERSION = len(MIGRATIONS)


def migrate(db: psycopg.Connection) -> int:
    """Bring the database to :data:`SCHEMA_VERSION`; the version it was at.

    Raises ``StoreUnavailable`` for a database written by a newer firedrop.
    """
    with db.transaction():
        db.execute("SELECT pg_advisory_xact_lock(%s)", (LOCK_KEY,))
        db.execute(
            "CREATE TABLE IF NOT EXISTS firedrop_migrations ("
            " version integer PRIMARY KEY, applied_at timestamptz NOT NULL DEFAULT now())"
        )
        row = db.execute("SELECT coalesce(max(version), 0) FROM firedrop_migrations").fetchone()
        found = int(row[0]) if row else 0
        if found > SCHEMA_VERSION:
            raise StoreUnavailable(
                f"the PostgreSQL plan store was written by a newer firedrop (schema {found} > "
                f"{SCHEMA_VERSION}); upgrade this service"
            )
        for version in range(found + 1, SCHEMA_VERSION + 1):
            db.execute(MIGRATIONS[version - 1].encode())
            db.execute("INSERT INTO firedrop_migrations (version) VALUES (%s)", (version,))
    return found
