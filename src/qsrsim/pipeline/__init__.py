"""The four steps chained: ``run`` (one scene end to end) and ``evaluate``
(the paper's accuracy protocol), with the evaluation split by concern into
``methods`` (registry and model selection), ``datasets`` (test and training
data) and ``validation`` (checks of the suggestion in simulation).
Pipelines return dataclasses; :mod:`qsrsim.present` writes them."""
