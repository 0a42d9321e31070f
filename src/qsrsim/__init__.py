"""qsrsim: simulation-based avoidance of external faults in release actions.

The package follows the four steps of the paper "Simulation-based approach
for avoiding external faults": describe an example simulation in ASP,
derive parameter limits and label sampled releases, learn N-Bins, and
assert the result back into ASP and PDDL as ``allowed/3``.
"""

__version__ = "0.1.0"

PARAMETERS = ("x", "y", "z", "roll", "pitch", "yaw",
              "vx", "vy", "vz", "wx", "wy", "wz")
"""The twelve release parameters, always in this order (SI units)."""
