"""The box model's two records: its ASP facts and its JSON section.

:class:`qsrsim.learn.boxes.SafeBoxes` is written as the input facts of
``logic/safe_boxes.lp`` (and of ``logic/touchdown.lp`` when the boxes bound
the derived features) by :func:`boxes_asp`, and as the ``safe`` section of
a results file's JSON twin by :func:`boxes_dict`; :func:`check_boxes`
checks a section read back.  The methods ``to_asp``, ``to_dict`` and
``from_dict`` of :class:`~qsrsim.learn.boxes.SafeBoxes` call these.
"""

from __future__ import annotations

import math

import numpy as np

from qsrsim.learn.box_index import cached_box_index
from qsrsim.world.touchdown import check_touchdown

__all__ = ["boxes_asp", "boxes_dict", "check_boxes"]


def boxes_dict(sb) -> dict:
    """The JSON section of box model ``sb`` (plain ints, floats, lists)."""
    return {"limits": [list(map(int, r)) for r in sb.limits],
            "boxes": [[list(map(int, r)) for r in b] for b in sb.boxes],
            "train_n": list(map(int, sb.train_n)),
            "train_desired": list(map(int, sb.train_desired)),
            "score_permille": list(map(int, sb.score_permille)),
            "threshold_permille": (None if sb.threshold_permille is None
                                   else int(sb.threshold_permille)),
            "target": float(sb.target), "calibration": dict(sb.calibration),
            "min_samples_leaf": int(sb.min_samples_leaf),
            **({} if sb.rank is None else {
                "rank": list(map(int, sb.rank)),
                "failure_weight": float(sb.failure_weight),
                "certification": None if sb.certification is None
                else dict(sb.certification)}),
            "touchdown": None if not sb.touchdown else {
                k: ([list(map(int, e)) for e in v] if k in ("limits", "edges")
                    else list(map(int, v)) if k == "centre"
                    else [[list(map(int, e)) for e in body] for body in v]
                    if k == "clutter" else v)
                for k, v in sb.touchdown.items()}}


def check_boxes(sb, n_features: int) -> None:
    """Raise ``ValueError`` naming the bad entry unless box model ``sb``, as
    rebuilt from a JSON section, is valid for ``n_features`` parameters."""
    lim = np.asarray(sb.limits)
    if lim.shape != (n_features, 2) or lim.dtype.kind not in "iu":
        raise ValueError(f"'safe.limits' must be {n_features} integer pairs")
    if sb.touchdown is not None:
        check_touchdown(sb.touchdown)
    nf = sb.n_features
    boxes = np.asarray(sb.boxes)
    if boxes.size and (boxes.ndim != 3 or boxes.shape[1:] != (nf, 2)
                       or boxes.dtype.kind not in "iu"):
        raise ValueError(f"'safe.boxes' must be boxes of {nf} integer pairs")
    L = len(sb.boxes)
    for name in ("train_n", "train_desired", "score_permille"):
        vals = getattr(sb, name)
        if len(vals) != L or not all(isinstance(v, int) and not isinstance(v, bool)
                                     for v in vals):
            raise ValueError(f"'safe.{name}' must hold {L} integers")
    if sb.rank is not None:
        if len(sb.rank) != L or not all(isinstance(v, int) and not isinstance(v, bool)
                                        and v >= 0 for v in sb.rank):
            raise ValueError(f"'safe.rank' must hold {L} integers >= 0")
        c = sb.certification
        if c is not None and (not isinstance(c, dict)
                              or not isinstance(c.get("prefix"), int)
                              or isinstance(c.get("prefix"), bool)
                              or not 0 <= c["prefix"] <= max(sb.rank, default=0)):
            raise ValueError("'safe.certification' must hold an integer 'prefix' between "
                             "0 and the number of ranked boxes")
    if sb.threshold_permille is not None and (
            not isinstance(sb.threshold_permille, int)
            or isinstance(sb.threshold_permille, bool)):
        raise ValueError("'safe.threshold_permille' must be an integer or null")
    if (isinstance(sb.target, bool) or not isinstance(sb.target, (int, float))
            or not 0 < sb.target < 1):
        raise ValueError(f"'safe.target' must be a number in (0, 1), got {sb.target!r}")


def boxes_asp(sb, key: str, names) -> str:
    """Facts of ``logic/safe_boxes.lp`` (see there) for box model ``sb``:
    ``key`` the results' ``A,O1,O2`` terms, ``names`` the parameters' terms."""
    lines = [f"% safe boxes: tree leaves (min_samples_leaf {sb.min_samples_leaf}), "
             f"target precision {sb.target:g}",
             f"safe_model({key}).",
             f"safe_target_permille({key},{int(round(sb.target * 1000))})."]
    if sb.threshold_permille is not None:
        lines.append(f"safe_threshold_permille({key},{sb.threshold_permille}).")
    for p, (lo, hi) in zip(names, sb.limits):
        lines.append(f"safe_limit({key},{p},{lo},{hi}).")
    features = list(names)
    if sb.touchdown:
        lines += _touchdown_facts(sb, key)
        features += sb.derived
    c = sb.certification
    if c is not None:
        lines.append(f"safe_certified({key},{int(c['prefix'])},"
                     f"{int(c.get('certified_draws', 0))},"
                     f"{int(c.get('certified_desired', 0))},"
                     f"{int(math.floor(1000 * float(c.get('lower', 0.0)) + 1e-9))},"
                     f"{int(c.get('attempts', 1))}).")
    for b, box in enumerate(sb.boxes, start=1):
        lines.append(f"box_score({key},{b},{sb.score_permille[b - 1]},"
                     f"{sb.train_desired[b - 1]},{sb.train_n[b - 1]}).")
        if sb.rank is not None and sb.rank[b - 1] > 0:
            lines.append(f"box_rank({key},{b},{int(sb.rank[b - 1])}).")
            if c is not None and c.get("box_draws"):
                lines.append(f"box_certification({key},{b},"
                             f"{int(c['box_draws'][b - 1])},"
                             f"{int(c['box_desired'][b - 1])}).")
        lines.append(" ".join(f"box({key},{b},{p},{lo},{hi})."
                              for p, (lo, hi) in zip(features, box)))
    splits, buckets = cached_box_index(sb.boxes)
    if splits or buckets:
        lines.append("% the boxes' search tree (box_split/8, box_bucket/5)")
        lines.extend(f"box_split({key},{n},{features[f]},{c},{left},{right})."
                     for n, f, c, left, right in splits)
        lines.extend(f"box_bucket({key},{n},{b + 1})." for n, b in buckets)
    return "\n".join(lines) + "\n"


def _touchdown_facts(sb, key: str) -> list[str]:
    """The input facts of ``logic/touchdown.lp`` for a box model with
    derived features: the height and gravity, the features' ranges, the
    outline's edges and centre, the clutter's edges."""
    td = sb.touchdown
    lines = [f"safe_touchdown({key},{td['height']},{td['gravity']})."]
    for f, (lo, hi) in zip(sb.derived, td["limits"]):
        lines.append(f"safe_feature_limit({key},{f},{lo},{hi}).")
    for k, (a, b, c) in enumerate(td.get("edges") or [], start=1):
        lines.append(f"safe_outline_edge({key},{k},{a},{b},{c}).")
    if td.get("centre"):
        lines.append(f"safe_outline_centre({key},{td['centre'][0]},{td['centre'][1]}).")
    for c, body in enumerate(td.get("clutter") or [], start=1):
        for k, (a, b, cc) in enumerate(body, start=1):
            lines.append(f"safe_clutter_edge({key},{c},{k},{a},{b},{cc}).")
    return lines
