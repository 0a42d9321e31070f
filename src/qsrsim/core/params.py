"""The facts every step shares: parameters, aspects, units and scales.

This is the only place they are written; every other module imports them.
"""

from __future__ import annotations

PARAMETERS = ("x", "y", "z", "roll", "pitch", "yaw",
              "vx", "vy", "vz", "wx", "wy", "wz")
"""The twelve release parameters, always in this order (SI units)."""
