"""Step 4: ask ``allowed/3`` in ASP, and add it to a PDDL operator."""

MODES = ("safe", "paper")
"""The modes of ``allowed.lp`` (``#const allowed_mode``): the default safe
box model, or the paper's Conditions 1-3."""

DEFAULT_MARGIN = 0.1
"""Default ``--margin`` of a repair: the repaired state keeps 10 % of its
target region's width (a safe box, or SValLim in mode paper) from each side."""

MAX_MARGIN = 0.45
"""Largest ``--margin``."""
