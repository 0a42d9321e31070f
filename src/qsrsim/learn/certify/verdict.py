"""The test of the candidate region: the fixed-sequence rule over its
nested prefixes (:func:`fixed_sequence`, the one place it is written),
the per-box counts of the in-region releases, and the certification
record they give."""

from __future__ import annotations

import numpy as np

from qsrsim.core.stats import ALPHA, cp_lower
from qsrsim.learn.boxes import SafeBoxes
from qsrsim.learn.certify.region import Region, region_digest


def fixed_sequence(draws, desired, start: int, target: float, alpha: float = ALPHA):
    """Fixed-sequence test of nested prefixes.

    draws, desired : (j,) int
        Certification releases that fell in each candidate box, in the
        proposal's order, and how many of them landed desired.
    start : int
        First prefix length tested (1-based).
    Returns ``(k, tests)``: the longest prefix certified (0: none) and the
    tested prefixes ``{"prefix", "draws", "desired", "lower"}`` up to and
    including the first that failed.
    """
    D = np.cumsum(np.asarray(draws, dtype=np.int64))
    K = np.cumsum(np.asarray(desired, dtype=np.int64))
    k, tests = 0, []
    for j in range(max(start, 1), len(D) + 1):
        lo = cp_lower(K[j - 1], D[j - 1], alpha)
        tests.append({"prefix": j, "draws": int(D[j - 1]), "desired": int(K[j - 1]),
                      "lower": lo})
        if lo < target:
            break
        k = j
    return k, tests


def certify_boxes(sb: SafeBoxes, rank, X_cert, y_cert, start: int, target: float,
                  alpha: float = ALPHA, attempts: int = 1, source: str = "",
                  tried: int | None = None) -> dict:
    """Count the certification releases per candidate box and test.

    ``X_cert`` (integer states) were drawn inside the region; rows outside
    it (none, unless the caller mixed data) are not counted.  The level is
    ``alpha / attempts`` (a region certified again after a failure pays
    for the earlier looks).  Returns the ``certification`` dict of
    :class:`SafeBoxes`.
    """
    rank = np.asarray(rank, dtype=np.int64)
    region = Region(sb, rank)
    order = region.order
    dn, dk = sb.counts(X_cert, y_cert)
    level = alpha / max(int(attempts), 1)
    k, tests = fixed_sequence(dn[order], dk[order], start, target, level)
    inside = int(dn[order].sum())
    return {"prefix": int(k), "start": int(start), "target": float(target),
            "alpha": float(level), "attempts": int(attempts),
            "draws": inside, "desired": int(dk[order].sum()),
            "certified_draws": int(dn[order[:k]].sum()),
            "certified_desired": int(dk[order[:k]].sum()),
            "lower": (tests[-1]["lower"] if k == 0 and tests
                      else next((t["lower"] for t in tests if t["prefix"] == k), 0.0)),
            "box_draws": dn.astype(int).tolist(), "box_desired": dk.astype(int).tolist(),
            "tests": tests, "region": region_digest(sb, rank), "rank": rank.tolist(),
            "source": str(source), "candidates_tried": tried}


def best_lower(cert: dict) -> tuple[float, int]:
    """The best Clopper-Pearson lower bound over the tested prefixes and its
    draws (what :func:`nothing_certified_line` reports)."""
    tests = cert.get("tests") or []
    if not tests:
        return 0.0, 0
    t = max(tests, key=lambda t: (t["lower"], t["draws"]))
    return float(t["lower"]), int(t["draws"])


def nothing_certified_line(cert: dict, target: float, coverage_at=None) -> str:
    """What a run that certified nothing says: how far it got.

    ``coverage_at`` : optional (precision, coverage) of a lower target that
    would have allowed something (estimated on the certification data).
    """
    lo, d = best_lower(cert)
    s = (f"best region: lower bound {lo:.4f} over {d} releases; nothing allowed at "
         f"{target:g}")
    if coverage_at is not None:
        p, c = coverage_at
        s += f"; --precision {p:g} would allow about {c:.2f} of the desired releases"
    return s



def passing_tests(tests, level: float, alpha: float) -> int:
    """How many of the recorded ``tests`` pass at another ``level``.

    tests : list of dict
        Tested prefixes as :func:`fixed_sequence` records them (cumulative
        ``draws`` and ``desired``, in test order).

    The rule is :func:`fixed_sequence`'s, run on the recorded prefixes
    alone: a prefix past the first that failed at the target is never
    reached.  Returns the number of leading tests that pass (0: none).
    """
    draws = np.diff([0] + [int(t["draws"]) for t in tests])
    desired = np.diff([0] + [int(t["desired"]) for t in tests])
    return fixed_sequence(draws, desired, 1, level, alpha)[0]
