"""The service under load: pools, heartbeats, the demo's cold start, a fuzzer."""
