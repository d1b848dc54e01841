"""A drop flown over MAVLink: the closed-loop executor (``firedrop fly``) and its open loop.

- :mod:`.executor`: the flight, phase by phase; :mod:`.stream` the open loop's dry-run
  schedule (``firedrop stream``);
- :mod:`.preflight`, :mod:`.release`, :mod:`.payload_check`, :mod:`.replanning`,
  :mod:`.operator`: the checks, the predicted-impact release, the stuck payload, the
  re-plans, the operator's abort;
- :mod:`.report`: what a flight wrote.
"""
