"""One module per CLI verb.

Each module defines ``HELP`` (one line), ``add_arguments(parser)`` and
``run(args) -> int``.  ``qsrsim.cli`` registers the verbs listed in
``VERBS`` in that order.
"""

VERBS = ("describe", "vocabulary", "limits", "label", "fit", "allowed",
         "operator", "record", "run", "evaluate")
