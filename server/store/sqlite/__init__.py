"""The SQLite plan store: its tables and migrations (``store``), the job queue (``jobs``) and the
room it keeps on a full disk (``room``)."""
