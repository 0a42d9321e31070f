"""The certification procedure replayed on the oracle's labelled releases.

    python benchmarks/certify_pool.py SCENE [--oracle-dir bench/certify]
        [--budget 6000] [--stages N1,N2,N3] [--reps 12] [--variants auto,extend,auto@0]

No physics: ``benchmarks/certify.py --oracle`` has already labelled 30000
releases of the run's sampler for SCENE (``oracle-fit``, ``-threshold``
and ``-test`` parquet files under ``ORACLE_DIR/SCENE``).  Each repetition
shuffles the first 25000 (seeded by the repetition) and runs the stages
of ``qsrsim run --budget`` on them (``plan_stages``: 3000, 1000 and 2000
at 6000; ``--stages`` replays another split of the budget): round 1 is
the first rows of the
first 40 %, round 2 the next rows of that part inside the straddle
region, and the certification the rows of the other 60 % that fall in
the candidate region (the sampler conditioned on it by rejection, as
``run`` draws it).  When the region holds too few of them, the
certification resamples them with replacement; such repetitions are
counted as ``short`` (their test is optimistic).  Precision and coverage
are measured on the 5000 test releases.  It compares proposal variants
on data that no benchmark run has seen:

* ``auto``: the default proposal (:func:`qsrsim.learn.certify.propose`):
  the boosted one, or the trees' ``extend`` when the boosted one predicts
  no prefix that passes;
* ``boosted``: the boosted proposal alone
  (:func:`qsrsim.learn.certify.propose_boosted`);
* the family of trees (``propose(..., proposer="trees")``), in three forms:
* ``plan``: the candidate region is the plan's prefix (no extension);
* ``flat``: extended (:func:`qsrsim.learn.certify.extend_region`), each
  box predicted with a flat Beta(1, 1) prior;
* ``extend``: the trees' default, extended and predicted with the prior of
  :func:`qsrsim.learn.certify.box_prior`.

A variant may end in ``@F`` (e.g. ``auto@0.98``): the boosted proposal's
tail floor (``tail_floor`` of :func:`qsrsim.learn.certify.propose`) is
then F, 0 for none; without it, the default (the target).

Each variant prints its mean coverage, the mean chance that ``run``'s
check on 1000 fresh releases would fail (the binomial chance at each
repetition's test precision and allowed share), and then every
repetition's coverage.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

VARIANTS = ("auto", "boosted", "plan", "flat", "extend")


def load(scene: str, oracle_dir: Path):
    """Pool (25000), test (5000), integer limits and touchdown of SCENE
    (with its clutter footprints, as ``qsrsim run`` gives them)."""
    from qsrsim.core.params import UNIT_SCALE
    from qsrsim.learn.box_fit import int_limits
    from qsrsim.learn.certify import usable_ints
    from qsrsim.pipeline.stages import scene_touchdown_at
    from qsrsim.sample.dataset import load_training
    from qsrsim.world.scene import load_scene

    d = oracle_dir / scene
    parts = [load_training(d / f"oracle-{n}.parquet") for n in ("fit", "threshold", "test")]
    lim = int_limits(parts[0].limits * UNIT_SCALE)
    Xp, yp = usable_ints(parts[:2])
    Xt, yt = usable_ints(parts[2:])
    path = ROOT / "scenes" / f"{scene}.toml"
    if not path.exists():
        path = ROOT / "scenes" / "sweep" / f"{scene}.toml"
    return Xp, yp, Xt, yt, lim, scene_touchdown_at(load_scene(path), parts[0].meta)


TARGET = 0.99
"""The precision the replays certify, and the fresh check's target."""


def one(Xp, yp, Xt, yt, lim, td, budget: int, rep: int, extend: bool = True,
        target: float = TARGET, prior: bool = True, stages=None,
        proposer: str = "auto", tail_floor: float | None = None) -> dict:
    """One replay of the stages; its figures on the test releases."""
    from qsrsim.learn import certify as cert
    from qsrsim.pipeline.stages import plan_stages

    rng = np.random.default_rng(rep)
    perm = rng.permutation(len(yp))
    Xp, yp = Xp[perm], yp[perm]
    cut = int(0.4 * len(yp))
    XA, yA, XB, yB = Xp[:cut], yp[:cut], Xp[cut:], yp[cut:]
    if stages is None:
        st = plan_stages(budget, None, None)
        stages = (st.explore1, st.explore2, st.certify)
    n1, n2, n3 = stages
    Xe, ye = XA[:n1], yA[:n1]
    reg = cert.straddle_region(Xe, ye, lim, target, td)
    if reg is not None and n2:
        inside = reg.contains(XA[n1:])
        Xe = np.vstack([Xe, XA[n1:][inside][:n2]])
        ye = np.concatenate([ye, yA[n1:][inside][:n2]])
    sb, rank, pred = cert.propose(Xe, ye, lim, Xp[:cert.MC_DRAWS], n3, target,
                                  touchdown_at=td, extend=extend, prior=prior,
                                  proposer=proposer, tail_floor=tail_floor)
    region = cert.Region(sb, rank)
    inside = region.contains(XB)
    Xc, yc = XB[inside], yB[inside]
    short = len(yc) < n3
    pick = rng.integers(0, len(yc), n3) if short and len(yc) else np.arange(min(n3, len(yc)))
    res = cert.certify_boxes(sb, rank, Xc[pick], yc[pick], pred["start"], target)
    allowed = np.isin(sb.box_of(Xt), region.order[:res["prefix"]])
    desired = yt == 1
    return {"coverage": float((allowed & desired).sum() / max(desired.sum(), 1)),
            "precision": float(yt[allowed].mean()) if allowed.any() else None,
            "pieces": int((rank > 0).sum()), "short": bool(short),
            "allowed_share": float(allowed.mean()),
            "proposer": pred.get("proposer", "trees")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene")
    ap.add_argument("--oracle-dir", type=Path, default=ROOT / "bench" / "certify")
    ap.add_argument("--budget", type=int, default=6000)
    ap.add_argument("--stages", default=None,
                    help="round 1, round 2 and certification draws (default: plan_stages)")
    ap.add_argument("--reps", type=int, default=12)
    ap.add_argument("--first", type=int, default=0, help="first repetition's seed")
    ap.add_argument("--variants", default="auto,extend")
    args = ap.parse_args()
    stages = None
    if args.stages:
        try:
            stages = tuple(int(v) for v in args.stages.split(","))
        except ValueError:
            stages = ()
        if len(stages) != 3 or stages[0] < 1 or stages[1] < 0 or stages[2] < 1:
            ap.error(f"--stages {args.stages!r}: three integers N1 >= 1, N2 >= 0, N3 >= 1, "
                     "e.g. 2500,500,3000")
    variants = []
    for v in args.variants.split(","):
        name, _, floor = v.partition("@")
        if name not in VARIANTS:
            ap.error(f"--variants: unknown variant {name!r} ({', '.join(VARIANTS)})")
        try:
            floor = float(floor) if floor else None
            if floor is not None and not 0.0 <= floor <= 1.0:
                raise ValueError
        except ValueError:
            ap.error(f"--variants: {v!r}: the floor after @ is a number in [0, 1]")
        variants.append((v, name, floor))
    data = load(args.scene, args.oracle_dir)
    from scipy.stats import binom

    from qsrsim.learn import certify as cert
    for label, variant, floor in variants:
        out = [one(*data, args.budget, r, extend=variant != "plan", prior=variant != "flat",
                   stages=stages, tail_floor=floor,
                   proposer=variant if variant in ("auto", "boosted") else "trees")
               for r in range(args.first, args.first + args.reps)]
        cov = np.array([o["coverage"] for o in out])
        prec = [o["precision"] for o in out if o["precision"] is not None]
        split = "/".join(map(str, stages)) if stages else str(args.budget)
        print(f"{args.scene} budget {split} {label}: coverage mean {cov.mean():.3f} "
              f"median {np.median(cov):.3f}, nothing certified in {int((cov == 0).sum())} of "
              f"{args.reps}, precision mean {np.mean(prec) if prec else float('nan'):.4f}, "
              f"pieces {np.mean([o['pieces'] for o in out]):.1f}, short "
              f"{sum(o['short'] for o in out)}, boosted "
              f"{sum(o['proposer'] == 'boosted' for o in out)}", flush=True)
        # chance that the run's check on 1000 fresh releases fails, at each
        # repetition's test precision and allowed share
        risk = []
        for o in out:
            if o["precision"] is None:
                continue
            n = int(round(1000 * o["allowed_share"]))
            f = np.arange(n + 1)
            up = np.array([cert.cp_upper(n - k, n) for k in f])
            risk.append(float(binom.pmf(f, n, 1 - o["precision"])[up < TARGET].sum()))
        print(f"    check fails with chance {np.mean(risk):.3f} (max {np.max(risk):.3f})")
        print("   ", " ".join(f"{c:.3f}" for c in cov), flush=True)


if __name__ == "__main__":
    main()
