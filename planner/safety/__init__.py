"""The alternative plans: the conventional drop, the failsafe's payload limit, the risk bound."""
