"""The firedrop planning service: REST API, solver worker pool, plan store.

This package stays light on import: the viewer and the CLI import
``server.client`` without loading FastAPI. The app itself is built by
``server.main``.
"""
