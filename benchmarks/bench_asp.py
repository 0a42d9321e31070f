"""Benchmark the ASP side: labelling a batch, and judging candidates.

Usage::

    python benchmarks/bench_asp.py [--scene scenes/die_table.toml]
        [--sizes 500 3000] [--repeats 5] [--cache FILE] [--candidates 1000]

Labelling: simulates ``max(sizes)`` releases sampled inside the scene's
limits once (about 1 ms each; ``--cache`` keeps the measurements in a
pickle for the next run), renders their final states as the workers do
(``schema.measurement_facts``, not timed: workers do it in parallel), and
times ``batch_labels.label_batch`` on the first N for each size.  Each call is
split into the clingo steps it makes (Control + loading the encodings,
``add`` = parsing the facts, ``ground``, ``solve``) and the Python rest
(building the facts text, reading the model).

Allowed: fits N-Bins on 3000 synthetic die releases and times one
grounding of ``logic/allowed.lp`` judging ``--candidates`` states in its
batch form (``candidate_state/6``), split the same way.

``--compare DIR``: labels the largest batch alternately with the ``.lp``
files of DIR (another version of ``logic/``, e.g. ``git archive`` of an
older commit; a file it lacks is empty, or ours under ``show/``, which is
what this code reads of a batch) and with the package's, in one
process, and prints the medians of both and their ratio: on a shared
machine that is fairer than two runs one after the other.

Prints medians (min, max) in ms.  Not a test: the figures depend on the
machine.
"""

from __future__ import annotations

import argparse
import pickle
import statistics
import time
from pathlib import Path

import clingo
import numpy as np

from qsrsim import PARAMETERS
from qsrsim.core import asp
from qsrsim.describe import schema
from qsrsim.sample import batch_labels

STEPS = ("setup", "add", "ground", "solve")


class _Timed(clingo.Control):
    """A Control that adds the time of each step to ``_Timed.spent``."""

    spent: dict[str, float] = {}

    def __init__(self, *args, **kw):
        t0 = time.perf_counter()
        super().__init__(*args, **kw)
        self._charge("setup", t0)

    def _charge(self, step, t0):
        _Timed.spent[step] = _Timed.spent.get(step, 0.0) + time.perf_counter() - t0

    def load(self, path):
        t0 = time.perf_counter()
        super().load(path)
        self._charge("setup", t0)

    def add(self, *args, **kw):
        t0 = time.perf_counter()
        super().add(*args, **kw)
        self._charge("add", t0)

    def ground(self, *args, **kw):
        t0 = time.perf_counter()
        super().ground(*args, **kw)
        self._charge("ground", t0)

    def solve(self, *args, **kw):
        t0 = time.perf_counter()
        out = super().solve(*args, **kw)
        self._charge("solve", t0)
        return out


def split_timed(fn, repeats):
    """Run ``fn`` ``repeats`` times; per step, the list of times (s)."""
    runs = {k: [] for k in (*STEPS, "python", "total")}
    real = asp.clingo.Control
    asp.clingo.Control = _Timed
    try:
        for _ in range(repeats):
            _Timed.spent = {}
            t0 = time.perf_counter()
            fn()
            total = time.perf_counter() - t0
            for k in STEPS:
                runs[k].append(_Timed.spent.get(k, 0.0))
            runs["python"].append(total - sum(_Timed.spent.values()))
            runs["total"].append(total)
    finally:
        asp.clingo.Control = real
    return runs


def report(title, runs):
    print(title)
    for k, times in runs.items():
        ms = [t * 1e3 for t in times]
        print(f"  {k:<8} median {statistics.median(ms):8.1f} ms   "
              f"(min {min(ms):7.1f}, max {max(ms):7.1f}, n={len(ms)})")


# ------------------------------------------------------------ labelling

def measurements(scene_path: Path, n: int, cache: Path | None):
    """(scene, model, goal facts, [(i, reason, steps, settled, m)]) of n releases."""
    from qsrsim.describe.example import describe
    from qsrsim.sample.limits import compute_limits, sample
    from qsrsim.world.measure import measure
    from qsrsim.world.scene import load_scene
    scene = load_scene(scene_path)
    d = describe(scene)
    base = d.label_base()
    key = (str(scene_path), scene.digest, n)
    if cache is not None and cache.is_file():
        stored = pickle.loads(cache.read_bytes())
        if stored["key"] == key:
            return scene, d.model, base, stored["done"]
    from qsrsim.world.sim import Simulator
    sim = Simulator(scene, updated=True)
    done = []
    t0 = time.perf_counter()
    for i, params in enumerate(sample(compute_limits(d).si, n, 0)):
        r = sim.release(params)
        done.append((i, r.reason, r.steps, r.settled,
                     measure(d.model, r.final) if r.ok else None))
    sim.close()
    print(f"simulated {n} releases in {time.perf_counter() - t0:.1f} s")
    if cache is not None:
        cache.write_bytes(pickle.dumps({"key": key, "done": done}))
    return scene, d.model, base, done


def bench_labels(args):
    scene, model, base, done = measurements(args.scene, max(args.sizes), args.cache)
    # the workers' output (simulate_chunk): facts rendered per final state
    results = [batch_labels.Simulated(i, reason, steps, settled, None if m is None else
                               schema.measurement_facts(schema.term_final(i), model, m))
               for i, reason, steps, settled, m in done]
    for n in args.sizes:
        batch = results[:n]
        text = batch_labels.label_facts(scene, batch)
        out = batch_labels.label_batch(scene, base, batch)
        desired = sum(1 for v in out.values() if v.get("label") == 1)
        report(f"label_batch, {n} instances ({len(text) / 1e6:.2f} MB of facts, "
               f"{desired} desired of {len(out)})",
               split_timed(lambda batch=batch: batch_labels.label_batch(scene, base, batch),
                           args.repeats))


# -------------------------------------------------------------- allowed

def bench_allowed(args):
    from qsrsim.core.paths import logic_file
    from qsrsim.learn.nbins import NBinsClassifier
    from qsrsim.learn.result_format import NBinsResult
    rng = np.random.default_rng(0)
    lo = np.array([-450, -250, 770, -196, -196, -785, -50, -50, -50, -100, -100, -100.0])
    hi = -lo
    hi[2] = 950

    def synthetic(n):
        X = rng.uniform(lo, hi, size=(n, 12))
        fail = (np.abs(X[:, 0]) > 400) | (np.abs(X[:, 1]) > 210) | (
            (X[:, 2] > 880) & (np.hypot(X[:, 3], X[:, 4]) > 120))
        return X, np.where(fail ^ (rng.random(n) < 0.03), 0, 1)

    X, y = synthetic(3000)
    clf = NBinsClassifier(limits=np.column_stack([lo, hi])).fit(X, y)
    res = NBinsResult.from_model(clf, PARAMETERS, "release", "die", "table")
    T = np.rint(synthetic(args.candidates)[0]).astype(int)
    facts = res.to_asp() + "".join(
        f"candidate_state({k},release,die,table,{p},{T[k, f]})."
        for k in range(len(T)) for f, p in enumerate(PARAMETERS))
    shown = asp.solve([logic_file("allowed.lp")], facts=facts)
    by3 = {s.arguments[0].number for s in asp.atoms(shown, "candidate_allowed_by", 5)
           if s.arguments[4].number == 3}
    agree = np.mean([(k in by3) == bool(p) for k, p in enumerate(clf.predict(T))])
    report(f"allowed.lp, {len(T)} candidates (Condition 3 agrees with predict: "
           f"{agree:.3f})",
           split_timed(lambda: asp.solve([logic_file("allowed.lp")], facts=facts),
                       args.repeats))


def bench_compare(args):
    """Alternate label_batch between the logic of ``args.compare`` and ours."""
    import shutil
    import tempfile

    from qsrsim.core import paths
    scene, model, base, done = measurements(args.scene, max(args.sizes), args.cache)
    batch = [(i, reason, steps, settled,
              None if m is None else schema.measurement_facts(schema.term_final(i), model, m))
             for i, reason, steps, settled, m in done]
    ours = paths.logic_dir()
    other = Path(tempfile.mkdtemp(prefix="qsrsim-logic-"))
    for f in ours.rglob("*.lp"):
        rel = f.relative_to(ours)
        target = other / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        given = args.compare / rel
        if given.is_file():
            target.write_text(given.read_text())
        else:   # show/ is the Python side's output: ours; other files: empty
            target.write_text(f.read_text() if rel.parts[0] == "show" else "")
    real = paths.logic_dir
    runs = {}
    outputs = {}
    try:
        for r in range(args.repeats):
            for name, folder in ((("dir", other), ("ours", ours)) if r % 2 == 0
                                 else (("ours", ours), ("dir", other))):
                paths.logic_dir = lambda folder=folder: folder
                got = split_timed(lambda name=name: outputs.__setitem__(
                    name, batch_labels.label_batch(scene, base, batch)), 1)
                for k, v in got.items():
                    runs.setdefault(name, {}).setdefault(k, []).extend(v)
    finally:
        paths.logic_dir = real
        shutil.rmtree(other, ignore_errors=True)
    print(f"label_batch, {len(batch)} instances, {args.repeats} alternating rounds; "
          f"same rows: {outputs['dir'] == outputs['ours']}")
    for k in runs["ours"]:
        a = statistics.median(runs["dir"][k]) * 1e3
        b = statistics.median(runs["ours"][k]) * 1e3
        print(f"  {k:<8} {args.compare}: {a:8.1f} ms   logic/: {b:8.1f} ms   "
              f"ratio {b / a if a else float('nan'):.3f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", type=Path, default=Path("scenes/die_table.toml"))
    ap.add_argument("--sizes", type=int, nargs="+", default=[500, 3000])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--cache", type=Path, default=None,
                    help="pickle of the simulated measurements (read if it matches)")
    ap.add_argument("--candidates", type=int, default=1000)
    ap.add_argument("--no-label", action="store_true")
    ap.add_argument("--no-allowed", action="store_true")
    ap.add_argument("--compare", type=Path, default=None, metavar="DIR",
                    help="alternate the labelling between DIR's .lp files and logic/")
    args = ap.parse_args()
    if args.compare is not None:
        bench_compare(args)
        return
    if not args.no_label:
        bench_labels(args)
    if not args.no_allowed:
        bench_allowed(args)


if __name__ == "__main__":
    main()
