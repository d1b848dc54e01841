"""What a request asks: the vehicle, payload, site, wind, risk and verdict settings of a
plan request.

Import from ``schemas``; the modules here are its floors."""
