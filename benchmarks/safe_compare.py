"""Candidates for the default allowed/3, measured on a finished ``qsrsim run``.

Reads ``dataset.parquet`` (training), ``calibration.parquet`` and
``fresh.parquet`` of a run folder and prints, per candidate rule, the fresh
releases it allows, their precision with the Wilson 95 % interval, and the
coverage (share of desired fresh releases allowed).  Every calibrated rule
meets ``calibration_aim(target)`` (0.995 for 0.99) as a one-sided 95 % Wilson
lower bound on the calibration releases (``qsrsim.learn.safe``), as the
default does.

    python benchmarks/safe_compare.py runs/die_table [--precision 0.99]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--precision", type=float, default=0.99)
    args = ap.parse_args(argv)

    from sklearn.ensemble import RandomForestClassifier
    from sklearn.tree import DecisionTreeClassifier

    from qsrsim import PARAMETERS
    from qsrsim.core.params import UNIT_SCALE
    from qsrsim.core.stats import wilson_interval
    from qsrsim.learn.box_fit import (
        calibrate_threshold,
        calibration_aim,
        fit_safe_boxes,
        int_limits,
    )
    from qsrsim.learn.result_format import NBinsResult
    from qsrsim.pipeline.fitting import fit_safe, fit_training
    from qsrsim.sample.dataset import load_training

    tr, ca, te = (load_training(args.run / f) for f in
                  ("dataset.parquet", "calibration.parquet", "fresh.parquet"))
    target = args.precision
    I = lambda d: np.rint(d.X * UNIT_SCALE)          # noqa: E731
    Xtr, Xca, Xte = I(tr), I(ca), I(te)
    lim = int_limits(tr.limits * UNIT_SCALE)
    inside = lambda X: np.all((X >= lim[:, 0]) & (X <= lim[:, 1]), axis=1)  # noqa: E731
    model = fit_training(tr)
    res = NBinsResult.from_model(model, PARAMETERS, "a", "b", "c")
    cs = model.decision_function

    # per-parameter veto: bins whose training desired share has a Wilson upper
    # bound below the overall share
    base, idx = tr.y.mean(), model.apply(Xtr)
    veto = []
    for f in range(12):
        nb = model.n_bins_[f]
        n = np.bincount(idx[:, f], minlength=nb)
        k = np.bincount(idx[:, f], weights=tr.y, minlength=nb)
        veto.append(wilson_interval(k, n)[1] < base)
    vetoed = lambda X: np.any([veto[f][model.apply(X)[:, f]] for f in range(12)], axis=0)  # noqa

    def gate(score_ca, ok_ca, score_te, ok_te):
        t = calibrate_threshold(np.where(ok_ca, score_ca, -np.inf), ca.y,
                                calibration_aim(target))[0]
        return np.zeros(len(te.y), bool) if t is None else (score_te >= t) & ok_te

    rules = {
        "paper Conditions 1-3": res.predict_paper(Xte).astype(bool),
        "Condition 3 inside the limits": (cs(Xte) > 0) & inside(Xte),
        "Condition 3 gated (calibrated strength threshold)":
            gate(cs(Xca), inside(Xca), cs(Xte), inside(Xte)),
        "Condition 3 + per-parameter veto": (cs(Xte) > 0) & inside(Xte) & ~vetoed(Xte),
        "Condition 3 gated + veto": gate(cs(Xca), inside(Xca) & ~vetoed(Xca), cs(Xte),
                                         inside(Xte) & ~vetoed(Xte)),
    }
    td = tr.meta.get("touchdown")
    td_at = (td["height"], td["gravity"]) if td else None
    for msl in (10, 25, 50):
        sb = fit_safe_boxes(Xtr, tr.y, lim, Xca, ca.y, target=target, min_samples_leaf=msl,
                            touchdown_at=td_at)
        name = f"tree boxes{' + touchdown' if sb.touchdown else ''}, min_samples_leaf {msl}"
        rules[name] = sb.predict(Xte).astype(bool)
        if td and td.get("edges"):
            sbm = fit_safe_boxes(Xtr, tr.y, lim, Xca, ca.y, target=target, min_samples_leaf=msl,
                                 touchdown_at=(td["height"], td["gravity"], td["edges"]))
            if sbm.touchdown and sbm.touchdown.get("edges"):
                rules[f"tree boxes + touchdown + margin, min_samples_leaf {msl}"] = \
                    sbm.predict(Xte).astype(bool)
        if msl == 25 and sb.touchdown:
            sb12 = fit_safe_boxes(Xtr, tr.y, lim, Xca, ca.y, target=target)
            rules["tree boxes, twelve parameters only, min_samples_leaf 25"] = \
                sb12.predict(Xte).astype(bool)
        # each box on its own: calibration lower bound of the box >= target
        tree = DecisionTreeClassifier(min_samples_leaf=msl, random_state=0).fit(Xtr, tr.y)
        leaf_ca, leaf_te = tree.apply(Xca), tree.apply(Xte)
        L = tree.tree_.node_count
        n = np.bincount(leaf_ca, minlength=L)
        k = np.bincount(leaf_ca, weights=ca.y, minlength=L)
        rules[f"tree boxes {msl}, each box's own lower bound >= aim"] = \
            (wilson_interval(k, n, z=1.6448536269514722)[0][leaf_te] >= calibration_aim(target)) \
            & inside(Xte)
    best = fit_safe(tr, ca, target)
    rules[f"default: the best of {len(best.calibration['candidates'])} trees (chose "
          f"min_samples_leaf {best.min_samples_leaf}"
          f"{', touchdown' if best.touchdown else ''}"
          f"{' + margin' if best.touchdown and best.touchdown.get('edges') else ''})"] = \
        best.predict(Xte).astype(bool)
    rf = RandomForestClassifier(200, min_samples_leaf=5, random_state=0).fit(Xtr, tr.y)
    p = lambda X: rf.predict_proba(X)[:, 1]         # noqa: E731
    rules["random forest, calibrated (reference; not in ASP)"] = \
        gate(p(Xca), inside(Xca), p(Xte), inside(Xte))

    desired = int((te.y == 1).sum())
    print(f"{args.run}: {len(tr.y)} training, {len(ca.y)} calibration, {len(te.y)} fresh "
          f"({desired} desired); target {target:g}")
    print("| rule | allowed | precision [Wilson 95 %] | coverage |\n|---|---|---|---|")
    for name, a in rules.items():
        hits = int((a & (te.y == 1)).sum())
        lo, hi = wilson_interval(hits, int(a.sum()))
        prec = f"{hits / a.sum():.3f} [{lo:.3f}, {hi:.3f}]" if a.sum() else "n/a (none allowed)"
        print(f"| {name} | {int(a.sum())} | {prec} | {hits / desired:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
