"""The plan reads of ``PlanStore``, written once for both stores: by id, by request key,
the listings and their filters, the count.

Each is a query on :mod:`server.store.rows` in the store's :class:`~server.store.rows.Dialect`,
run by the store's ``_read``, which holds its connection and turns the driver's errors into
``StoreError``.
"""

from __future__ import annotations

import builtins
from datetime import datetime
from typing import Any, ClassVar

from server.store.base import PlanRecord
from server.store.rows import LISTED_FIELDS, Dialect, plan_columns, plan_record


class PlanReads:
    """The reads of plans; mixed into ``SqlitePlanStore`` and ``PostgresPlanStore``."""

    _dialect: ClassVar[Dialect]

    def _read(self, sql: str, args: tuple[Any, ...]) -> builtins.list[tuple[Any, ...]]:
        """The rows of one query, the driver's errors raised as ``StoreError``."""
        raise NotImplementedError

    def _seq_column(self) -> str:
        """The column that numbers plans in the order they were stored."""
        return "seq"

    def _keyed(self) -> bool:
        """Whether plans have their ``request_key`` and ``reused_from`` columns."""
        return True

    def _plan_columns(self) -> str:
        return plan_columns(self._dialect, seq=self._seq_column(), keyed=self._keyed())

    def get(self, plan_id: str) -> PlanRecord | None:
        rows = self._read(
            f"SELECT {self._plan_columns()} FROM plans WHERE id = {self._dialect.mark}",
            (plan_id,),
        )
        return plan_record(self._dialect, rows[0]) if rows else None

    def find_reusable(self, request_key: str) -> PlanRecord | None:
        if not self._keyed():
            return None  # A store from before the keys: no plan has one.
        rows = self._read(
            f"SELECT {self._plan_columns()} FROM plans WHERE request_key = {self._dialect.mark} "
            "ORDER BY seq DESC LIMIT 1",
            (request_key,),
        )
        return plan_record(self._dialect, rows[0]) if rows else None

    def list(
        self,
        *,
        limit: int,
        before: tuple[datetime, str] | None = None,
        since: datetime | None = None,
        until: datetime | None = None,
        status: str | None = None,
        stored_after: int | None = None,
    ) -> builtins.list[PlanRecord]:
        dialect, seq = self._dialect, self._seq_column()
        created, mark = dialect.created, dialect.mark
        where: list[str] = []
        args: list[Any] = []
        if stored_after is not None:
            where.append(f"{seq} > {mark}")
            args.append(stored_after)
        if before is not None:
            where.append(f"({created}, id) < ({mark}, {mark})")
            args += [dialect.to_db(before[0]), before[1]]
        if since is not None:
            where.append(f"{created} >= {mark}")
            args.append(dialect.to_db(since))
        if until is not None:
            where.append(f"{created} < {mark}")
            args.append(dialect.to_db(until))
        if status is not None:
            where.append(f"status = {mark}")
            args.append(status)
        # A listing leaves the plan JSON out: an empty string stands in for it.
        sql = f"SELECT {dialect.columns(LISTED_FIELDS)}, '', {seq} FROM plans"
        if where:
            sql += " WHERE " + " AND ".join(where)
        order = f"{seq} ASC" if stored_after is not None else f"{created} DESC, id DESC"
        sql += f" ORDER BY {order} LIMIT {mark}"
        return [plan_record(dialect, row) for row in self._read(sql, (*args, limit))]

    def count(self) -> int:
        return int(self._read("SELECT count(*) FROM plans", ())[0][0])
