"""The certified default allowed/3 per scene and budget, against an oracle.

    python benchmarks/certify.py [SCENE ...] [--budgets 3000,6000,12000]
        [--out bench/certify] [--jobs 2] [--oracle]

For each scene (default: every scene of scenes/ and scenes/sweep/) and
budget, ``qsrsim run`` runs into ``OUT/<scene>/<budget>/`` (resumable: a
finished run is read back, an interrupted one resumes).  Its 1000 fresh
releases are then asked through plain clingo (``python -m clingo
logic/allowed.lp nbins.lp candidates.lp``), and the table gives precision
with its Wilson 95 % interval, the exact one-sided upper bound, coverage,
and the simulations spent per stage.

``--oracle`` adds, for the scenes named in ORACLE_SCENES, the figure of
the issue: scikit-learn's HistGradientBoostingClassifier fitted on 20000
releases, its threshold chosen on 5000 others (the largest coverage
whose one-sided 95 % Wilson lower bound reaches 0.99) and measured on
5000 more (labelled once into ``OUT/<scene>/oracle-*.parquet``, cached).
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
ORACLE_SCENES = ("die_table", "carton_table", "ball_basket", "cube_bin", "toy_urdf_table",
                 "bottle_table")


def scenes_of(names):
    found = (sorted((ROOT / "scenes").glob("*.toml"))
             + sorted((ROOT / "scenes/sweep").glob("*.toml")))
    if not names:
        return found
    return [p for p in found if p.stem in names]


def run_one(scene: Path, budget: int, out: Path, jobs: int) -> dict:
    """``qsrsim run`` at ``budget`` (resumes; reads back a finished run)."""
    done = out / "bench.json"
    if done.exists():
        return json.loads(done.read_text())
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "qsrsim", "run", str(scene), "--out", str(out),
                        "--budget", str(budget), "--jobs", str(jobs), "--record", "0",
                        "--no-progress"], capture_output=True, text=True, cwd=ROOT)
    seconds = time.perf_counter() - t0
    if r.returncode not in (0, 3):
        raise SystemExit(f"{scene.name} at {budget}: exit {r.returncode}\n{r.stderr[-2000:]}")
    res = {"scene": scene.stem, "budget": budget, "exit": r.returncode, "seconds": seconds,
           "last_line": r.stdout.strip().splitlines()[-1]}
    res.update(plain_clingo_figures(out))
    done.write_text(json.dumps(res, indent=1))
    return res


def plain_clingo_figures(out: Path) -> dict:
    """Precision and coverage of the default on the run's fresh releases,
    asked through plain clingo, and the run's stages."""
    from qsrsim.core.stats import wilson_interval
    from qsrsim.learn.certify import cp_upper
    from qsrsim.learn.result_files import read_results
    from qsrsim.sample.dataset import load_training

    result = read_results(out / "nbins.lp")
    test = load_training(out / "fresh.parquet")
    X = np.rint(test.X * result.unit_scale).astype(np.int64)
    key = f"{result.action},{result.object1},{result.object2}"
    cand = out / "bench_candidates.lp"
    cand.write_text("".join(f"candidate_state({k},{key},{p},{int(v)}).\n"
                            for k, row in enumerate(X) for p, v in zip(result.parameters, row)))
    proc = subprocess.run([sys.executable, "-m", "clingo", "logic/allowed.lp",
                           str(out / "nbins.lp"), str(cand), "--outf=0", "-V0"],
                          cwd=ROOT, capture_output=True, text=True)
    allowed = np.zeros(len(X), dtype=bool)
    allowed[[int(m) for m in re.findall(r"candidate_allowed\((\d+),", proc.stdout)]] = True
    agree = bool(np.array_equal(allowed, result.predict_safe(X).astype(bool)))
    y = test.y == 1
    hits, n_allowed = int((allowed & y).sum()), int(allowed.sum())
    lo, hi = wilson_interval(hits, n_allowed)
    sb = result.safe_model()
    cert = sb.certification or {}
    stages = ((sb.calibration or {}).get("proposal") or {}).get("stages", {})
    return {"fresh": int(len(y)), "fresh_desired": int(y.sum()), "allowed": n_allowed,
            "allowed_desired": hits, "precision": hits / n_allowed if n_allowed else None,
            "wilson": [lo, hi], "upper_one_sided": cp_upper(hits, n_allowed) if n_allowed
            else None, "coverage": hits / int(y.sum()) if y.sum() else None,
            "clingo_agrees_with_python": agree, "stages": stages,
            "certified_prefix": cert.get("prefix"), "certified_lower": cert.get("lower"),
            "certification_draws": cert.get("draws")}


def oracle(scene: Path, out: Path, jobs: int) -> dict:
    """HistGradientBoosting on 20000, threshold on 5000, measured on 5000."""
    from sklearn.ensemble import HistGradientBoostingClassifier

    from qsrsim.core.stats import Z_LOWER, wilson_interval
    from qsrsim.core.stats import wilson_interval as wilson_arr
    from qsrsim.learn.certify import ALPHA
    from qsrsim.sample.dataset import load_training
    from qsrsim.sample.sampling import label_dataset
    from qsrsim.world.scene import load_scene

    sc = load_scene(scene)
    parts = {}
    for name, n, seed in (("fit", 20000, 101), ("threshold", 5000, 102), ("test", 5000, 103)):
        path = out / f"oracle-{name}.parquet"
        if not path.exists():
            label_dataset(sc, n, seed, jobs, path, progress=False)
        parts[name] = load_training(path)
    clf = HistGradientBoostingClassifier(random_state=0).fit(parts["fit"].X, parts["fit"].y)
    s = clf.predict_proba(parts["threshold"].X)[:, 1]
    order = np.argsort(-s)
    k = np.cumsum(parts["threshold"].y[order] == 1)
    n = np.arange(1, len(order) + 1)
    lower, _ = wilson_arr(k, n, Z_LOWER)
    ok = np.flatnonzero(lower >= 0.99)
    if not ok.size:
        return {"oracle_precision": None, "oracle_coverage": 0.0}
    t = s[order][ok[-1]]
    st = clf.predict_proba(parts["test"].X)[:, 1] >= t
    yt = parts["test"].y == 1
    hits = int((st & yt).sum())
    return {"oracle_precision": hits / max(int(st.sum()), 1),
            "oracle_wilson": list(wilson_interval(hits, int(st.sum()))),
            "oracle_coverage": hits / max(int(yt.sum()), 1), "alpha": ALPHA}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenes", nargs="*")
    ap.add_argument("--budgets", default="3000,6000,12000")
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "certify")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--oracle", action="store_true")
    ap.add_argument("--report", action="store_true",
                    help="only print the table of the runs already finished")
    args = ap.parse_args()
    budgets = [int(b) for b in args.budgets.split(",")]
    rows = []
    for scene in scenes_of(args.scenes):
        for b in budgets:
            folder = args.out / scene.stem / str(b)
            if args.report and not (folder / "bench.json").exists():
                continue
            res = run_one(scene, b, folder, args.jobs)
            res["stage_seconds"] = res.get("seconds")
            if args.oracle and scene.stem in ORACLE_SCENES:
                cache = args.out / scene.stem / "oracle.json"
                if not cache.exists():
                    cache.write_text(json.dumps(oracle(scene, args.out / scene.stem,
                                                       args.jobs)))
                res.update(json.loads(cache.read_text()))
            rows.append(res)
            print(json.dumps(res), flush=True)
    print("\n| scene | budget | stages (1 / 2 / certify) | precision [Wilson 95 %] "
          "| upper (one-sided) | coverage | clingo = Python | exit | oracle precision / coverage |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        st = r.get("stages") or {}
        prec = ("none allowed" if r["precision"] is None else
                f"{r['precision']:.3f} [{r['wilson'][0]:.3f}, {r['wilson'][1]:.3f}]")
        up = "n/a" if r["upper_one_sided"] is None else f"{r['upper_one_sided']:.3f}"
        orc = ("" if "oracle_coverage" not in r else
               f"{r['oracle_precision'] or 0:.3f} / {r['oracle_coverage']:.3f}")
        print(f"| `{r['scene']}` | {r['budget']} | {st.get('explore1')} / {st.get('explore2')} / "
              f"{st.get('certify')} | {prec} | {up} | {r['coverage'] or 0:.3f} | "
              f"{r['clingo_agrees_with_python']} | {r['exit']} | {orc} |")
    for b in budgets:
        mine = [r for r in rows if r["budget"] == b]
        n = sum(r["allowed"] for r in mine)
        k = sum(r["allowed_desired"] for r in mine)
        if n:
            from qsrsim.core.stats import wilson_interval
            lo, hi = wilson_interval(k, n)
            print(f"\npooled at budget {b} over {len(mine)} scenes: {k} of {n} allowed fresh "
                  f"releases desired, precision {k / n:.4f} [{lo:.4f}, {hi:.4f}]")


if __name__ == "__main__":
    main()
