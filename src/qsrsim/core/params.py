"""The facts every step shares: parameters, aspects, units and scales.

This is the only place they are written; every other module imports them.
``logic/params.lp`` is the ASP twin of the parameter table (a test checks
that both agree).
"""

from __future__ import annotations

PARAMETERS = ("x", "y", "z", "roll", "pitch", "yaw",
              "vx", "vy", "vz", "wx", "wy", "wz")
"""The twelve release parameters, always in this order (SI units)."""

UNITS_SI = ("m", "m", "m", "rad", "rad", "rad", "m/s", "m/s", "m/s",
            "rad/s", "rad/s", "rad/s")
"""SI unit of each parameter, in :data:`PARAMETERS` order."""

UNITS_ASP = ("mm", "mm", "mm", "mrad", "mrad", "mrad", "mm_s", "mm_s", "mm_s",
             "mrad_s", "mrad_s", "mrad_s")
"""Integer unit of each parameter in ASP facts (``param/4`` of params.lp)."""

UNIT_SCALE = 1000
"""Integer units per SI unit, the same for every parameter and measurement
(mm per m, mrad per rad, mm/s per m/s, mrad/s per rad/s)."""

AREA_SCALE = UNIT_SCALE ** 2
"""mm² per m² (areas in the measurement facts)."""

ASPECTS = ("p1", "p2", "p3", "p4", "p5")
"""The five aspects of the description (Table I of the paper), in order."""

ASPECT_NAMES = {"p1": "connectedness", "p2": "direction", "p3": "orientation",
                "p4": "linear velocity", "p5": "angular velocity"}
"""What each aspect describes."""

DEFAULT_LABEL_ASPECTS = ("p1", "p3")
"""Aspects compared with S_goal when labelling, unless a scene says otherwise
(the paper's choice; ``default_label_aspect/1`` in logic/labels.lp)."""

SAMPLER_VERSION = 2
"""Version of the release sampler, part of every dataset's identity: 1 was
the uniform sampler over the limits before the key existed, 2 adds datasets
drawn inside a region by rejection, which record the region's digest."""

BIN_MUL = 1.8
"""The paper's default binMul of N-Bins."""

AUG_BIN = 4
"""The paper's default augBin of N-Bins."""

#: ``qsrsim plan``: simulations per pair and world (explore and
#: certify, as ``qsrsim run --budget``) and the least share of the noisy
#: executions of a plan that must reach the goal (49 of 50 meet it)
PLAN_BUDGET = 6000
PLAN_TARGET = 0.98
