"""The seeds of the streams a run draws from, derived from the scene name.

Training seeds are the small integers the user gives (``--seed``, the
evaluation's ``1 .. K``); every other stream (the later exploration and
certification rounds, the fresh releases, the evaluation's test pool, the
states of the simulation checks) is seeded by :func:`derived_seed` from
the scene name and a salt of its own.  A derived seed has bit 63 set, so
it is never equal to a training seed below 2**63, and two streams share a
seed only if they share a salt.
"""

from __future__ import annotations

import hashlib


def derived_seed(scene_name: str, salt: str) -> int:
    """A 64-bit seed from the scene name and a salt, with bit 63 set.

    Training seeds are the small integers ``1 .. K``; a derived seed is at
    least 2**63, so the streams never share a seed.
    """
    digest = hashlib.sha256(f"{salt}\0{scene_name}".encode()).digest()
    return int.from_bytes(digest[:8], "big") | (1 << 63)
