"""Fingerprint what qsrsim computes, to show that a change of form kept it.

    python benchmarks/behaviour.py --out DIR [--root CHECKOUT] [--jobs 2]
    python benchmarks/behaviour.py --compare BEFORE/summary.json AFTER/summary.json

The first form runs, with the code of CHECKOUT (default: this checkout;
its ``src`` goes first on ``PYTHONPATH``):

- seeded ``qsrsim run`` of the die, the rock and the carton (clutter):
  the SHA-256 of ``nbins.lp``, the content hash of every dataset, and
  the default ``allowed/3`` answers of plain clingo on the run's 1000
  fresh releases;
- ``qsrsim fit`` on the carton's exploration dataset: its results file;
- ``qsrsim plan scenes/tasks/two_in_bin.toml --budget 1500 --precision
  0.9 -k 10``: ``plan.json`` without its ``seconds``;
- ``benchmarks/certify.py --budgets 3000`` on the die, the ball and the
  carton: its table.

It writes ``DIR/summary.json``.  The second form prints every entry that
differs and exits 1 when any does.  Only clingo, pyarrow and numpy are
imported here, so that the script reads any version of qsrsim alike.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent
RUN_SCENES = ("die_table", "rock_table", "carton_table")
CERTIFY_SCENES = ("die_table", "ball_basket", "carton_table")
UNIT_SCALE = 1000          # m, rad, m/s, rad/s -> mm, mrad, mm/s, mrad/s
PARAMETERS = ("x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz", "wx", "wy", "wz")


def sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def qsrsim(root: Path, *args: str, ok=(0, 3)) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(root / "src"))
    proc = subprocess.run([sys.executable, "-m", "qsrsim", *args], cwd=root, env=env,
                          capture_output=True, text=True)
    if proc.returncode not in ok:
        raise SystemExit(f"qsrsim {' '.join(args)}: exit {proc.returncode}\n{proc.stderr[-3000:]}")
    return proc


def dataset_hashes(folder: Path) -> dict:
    import pyarrow.parquet as pq
    return {p.name: pq.read_schema(p).metadata[b"qsrsim_sha256"].decode()
            for p in sorted(folder.glob("*.parquet"))}


def allowed_answers(root: Path, run: Path) -> dict:
    """Plain clingo's ``candidate_allowed/…`` over the run's fresh releases."""
    import clingo
    import numpy as np
    import pyarrow.parquet as pq

    table = pq.read_table(run / "fresh.parquet", columns=list(PARAMETERS))
    X = np.rint(np.column_stack([table[p].to_numpy() for p in PARAMETERS]) * UNIT_SCALE)
    head = json.loads(pq.read_schema(run / "fresh.parquet").metadata[b"qsrsim"])
    key = f"{head.get('action', 'release')},{head['object1']},{head['object2']}"
    facts = "".join(f"candidate_state({k},{key},{p},{int(v)}).\n"
                    for k, row in enumerate(X) for p, v in zip(PARAMETERS, row))
    ctl = clingo.Control(["--warn=none"])
    ctl.load(str(root / "logic" / "allowed.lp"))
    ctl.load(str(run / "nbins.lp"))
    ctl.add("base", [], facts)
    ctl.ground([("base", [])])
    allowed: list[int] = []

    def on_model(model):
        allowed.extend(sym.arguments[0].number for sym in model.symbols(shown=True)
                       if sym.name == "candidate_allowed")
    ctl.solve(on_model=on_model)
    allowed.sort()
    return {"fresh": int(len(X)), "allowed": len(allowed),
            "allowed_sha256": hashlib.sha256(json.dumps(allowed).encode()).hexdigest()}


def without_seconds(value):
    if isinstance(value, dict):
        return {k: without_seconds(v) for k, v in value.items() if "seconds" not in k}
    if isinstance(value, list):
        return [without_seconds(v) for v in value]
    return value


def fingerprint(root: Path, out: Path, jobs: int) -> dict:
    summary: dict = {"runs": {}}
    for scene in RUN_SCENES:
        folder = out / "run" / scene
        qsrsim(root, "run", f"scenes/{scene}.toml", "--out", str(folder), "--record", "0",
               "--no-progress", "--jobs", str(jobs), "--seed", "0")
        summary["runs"][scene] = {"nbins.lp": sha(folder / "nbins.lp"),
                                  "datasets": dataset_hashes(folder),
                                  "allowed": allowed_answers(root, folder)}
        print(scene, json.dumps(summary["runs"][scene]), flush=True)
    fit = out / "fit" / "carton.lp"
    fit.parent.mkdir(parents=True, exist_ok=True)
    proc = qsrsim(root, "fit", str(out / "run" / "carton_table" / "dataset.parquet"),
                  "-o", str(fit), ok=(0,))
    summary["fit_carton"] = {"nbins.lp": sha(fit),
                             "stdout": proc.stdout.replace(str(out), "OUT")}
    plan = out / "plan"
    qsrsim(root, "plan", "scenes/tasks/two_in_bin.toml", "--out", str(plan), "--budget",
           "1500", "--precision", "0.9", "-k", "10", "--jobs", str(jobs))
    summary["plan"] = without_seconds(json.loads((plan / "plan.json").read_text()))
    env = dict(os.environ, PYTHONPATH=str(root / "src"))
    proc = subprocess.run([sys.executable, str(root / "benchmarks" / "certify.py"),
                           *CERTIFY_SCENES, "--budgets", "3000", "--out", str(out / "certify"),
                           "--jobs", str(jobs)], cwd=root, env=env, capture_output=True,
                          text=True, check=True)
    summary["certify_table"] = [line for line in proc.stdout.splitlines()
                                if line.startswith("|") or line.startswith("pooled")]
    (out / "summary.json").write_text(json.dumps(summary, indent=1, sort_keys=True))
    return summary


def differences(a, b, where=""):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            yield from differences(a.get(k), b.get(k), f"{where}/{k}")
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            yield from differences(x, y, f"{where}[{i}]")
    elif a != b:
        yield where, a, b


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path)
    ap.add_argument("--root", type=Path, default=HERE)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--compare", nargs=2, type=Path, metavar=("BEFORE", "AFTER"))
    args = ap.parse_args()
    if args.compare:
        a, b = (json.loads(p.read_text()) for p in args.compare)
        found = list(differences(a, b))
        for where, x, y in found:
            print(f"{where}:\n  before: {x}\n  after:  {y}")
        print(f"{len(found)} differences")
        return 1 if found else 0
    if args.out is None:
        ap.error("--out or --compare is needed")
    fingerprint(args.root.resolve(), args.out.resolve(), args.jobs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
