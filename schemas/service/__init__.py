"""What the service adds around plans: listings, sorties, flight reports, terrains and
the log format.

Import from ``schemas``; the modules here are its floors."""
