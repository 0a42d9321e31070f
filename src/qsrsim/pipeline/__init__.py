"""The four steps chained: ``run`` (one scene end to end) and ``evaluate``
(the paper's accuracy protocol and the checks in simulation)."""
