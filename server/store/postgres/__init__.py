"""The PostgreSQL plan store: the store (``store``), the job queue (``jobs``) and the schema
with its migrations (``schema``)."""
