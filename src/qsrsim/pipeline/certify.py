"""The certified safe default on a scene: exploration rounds, the candidate
region, releases drawn inside it, the test (:mod:`qsrsim.learn.certify`).

Files in a run folder (or beside ``qsrsim certify``'s output):

* ``dataset.parquet``: round 1, releases drawn over the limits (the N-Bins
  training set of the paper's step 3);
* ``explore.parquet``: round 2, drawn by rejection inside the straddle
  region of round 1 (boxes exploration has not shown unsafe);
* ``certify.parquet``: drawn inside the candidate region proposed from
  rounds 1 and 2; it records the region's digest.

Round k's states depend only on the seed and the earlier rounds' rows, so
a resumed run gives the same rows on any executor and any ``--jobs``.  A
start that penetrates a solid is unusable; in a region dataset that is
rejection (the row is not counted), and the dataset is topped up until it
holds the usable rows asked for.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from qsrsim.core.errors import InputError
from qsrsim.core.params import UNIT_SCALE
from qsrsim.learn import certify as cert
from qsrsim.learn.results import touchdown_at_of
from qsrsim.learn.safe import SafeBoxes, int_limits
from qsrsim.pipeline.datasets import derived_seed
from qsrsim.sample.dataset import TrainingData, load_training
from qsrsim.sample.label import label_dataset

EXPLORE_SALT = "qsrsim-run-explore"
CERTIFY_SALT = "qsrsim-run-certify"
MC_SALT = "qsrsim-run-mass"

#: stream salts of :func:`qsrsim.learn.certify.draw_in_region`
STREAM_EXPLORE, STREAM_CERTIFY, STREAM_MASS = 2, 3, 4


@dataclass
class Stages:
    """Sizes of the stages of a budget: ``explore1`` (over the limits),
    ``explore2`` (inside the straddle region), ``certify``."""

    explore1: int
    explore2: int
    certify: int

    @property
    def budget(self) -> int:
        return self.explore1 + self.explore2 + self.certify

    def as_dict(self) -> dict:
        return {"explore1": self.explore1, "explore2": self.explore2,
                "certify": self.certify, "budget": self.budget}


def plan_stages(budget: int | None, n: int | None, n_certify: int | None) -> Stages:
    """The stages of ``qsrsim run``.

    ``n`` (``-n``) is round 1, default half the budget; round 2 takes a
    sixth of the budget; certification the rest, or ``n_certify``
    (``--calibration``) when given.  Default budget: 6000 (or 2 n)."""
    if budget is None:
        budget = 2 * n if n is not None else 6000
    if budget < 3:
        raise InputError(f"--budget {budget}: must be at least 3")
    n1 = n if n is not None else max(1, budget // 2)
    n2 = int(round(budget / 6))
    n3 = n_certify if n_certify is not None else budget - n1 - n2
    if n3 < 1:
        raise InputError(f"--budget {budget}: leaves no certification release after "
                         f"{n1} + {n2} exploration releases (raise --budget or lower -n)")
    return Stages(n1, n2, n3)


def _int(X) -> np.ndarray:
    return np.rint(np.asarray(X, dtype=np.float64) * UNIT_SCALE).astype(np.int64)


def region_draw(limits, region: cert.Region, stream: int):
    """``(n, seed) -> states`` of the scene's sampler conditioned on ``region``."""
    def draw(n: int, seed: int) -> np.ndarray:
        states, _ = cert.draw_in_region(limits.sample, region.contains, n, seed, stream,
                                        unit_scale=UNIT_SCALE)
        return states
    return draw


def label_region(scene, d, region: cert.Region, n: int, seed: int, path: Path, stream: int,
                 kind: str, jobs: int = 2, executor=None, progress=None,
                 fresh: bool = False, replace_other: bool = False) -> TrainingData:
    """``n`` usable releases inside ``region`` into ``path`` (topped up past
    penetrating starts, up to 3 n rows).  ``replace_other``: a file (or an
    interrupted run) drawn for another region is started over (``qsrsim
    run``'s own files, whose region follows its exploration); otherwise it
    is refused."""
    digest = cert.region_digest(region.model, region.rank)
    meta = {"region": digest, "drawn_for": kind}
    if replace_other and not fresh and _drawn_for_other(path, digest):
        fresh = True            # the run's own file, of an earlier region: drawn anew
    total = n
    while True:
        label_dataset(scene, total, seed, jobs, path, progress=progress, description=d,
                      fresh=fresh, keep_extra=True, executor=executor,
                      draw=region_draw(d.limits, region, stream), extra_meta=meta)
        fresh = False
        data = load_training(path)
        if len(data.y) >= n or total >= 3 * n or data.meta.get("n", total) < total:
            return data
        total += n - len(data.y) + 20


def _drawn_for_other(path: Path, digest: str) -> bool:
    import json

    from qsrsim.sample.dataset import read_meta
    from qsrsim.sample.label import _parts_dir
    try:
        if path.exists():
            return read_meta(path).get("region") != digest
        manifest = _parts_dir(path) / "manifest.json"
        if manifest.exists():
            return json.loads(manifest.read_text()).get("region") != digest
    except (InputError, OSError, ValueError):
        return False        # unreadable: the labelling refuses it with its own message
    return False


def mass_draws(limits, seed: int, k: int = cert.MC_DRAWS) -> np.ndarray:
    """``k`` integer states of the sampler (not simulated): box masses."""
    return _int(limits.sample(k, cert.block_seed(seed, STREAM_MASS, 0)))


def _stack(datas) -> tuple[np.ndarray, np.ndarray]:
    X = np.vstack([_int(t.X) for t in datas if len(t.y)]) if datas else np.zeros((0, 12))
    y = np.concatenate([np.asarray(t.y) for t in datas if len(t.y)]) if datas else np.zeros(0)
    return X, y.astype(int)


def scene_touchdown_at(scene, meta) -> tuple | None:
    """The derived features' inputs of a dataset's metadata
    (:func:`~qsrsim.learn.results.touchdown_at_of`), with the footprints of
    the scene's clutter as a fourth element when the metadata hold the
    outline and the scene has clutter (the ``td_clear`` variant); otherwise
    exactly what the metadata give."""
    td_at = touchdown_at_of(meta)
    if td_at is None or td_at[2] is None or not getattr(scene, "clutter", ()):
        return td_at
    from qsrsim.sample.limits import clutter_edges
    clutter = clutter_edges(scene)
    return (*td_at, clutter) if clutter else td_at


def certified_safe(scene, d, round1: TrainingData, out: Path, stages: Stages,
                   target: float, *, jobs: int = 2, executor=None, progress=None,
                   fresh: bool = False, log=print) -> SafeBoxes:
    """Rounds 2 and 3 after round 1 (``round1``, the run's dataset): the
    certified box model.  Writes ``explore.parquet`` and ``certify.parquet``
    in ``out``."""
    lim = int_limits(round1.limits * UNIT_SCALE)
    td_at = scene_touchdown_at(scene, round1.meta)
    Xe, ye = _stack([round1])
    if len(set(ye.tolist())) < 2:
        raise InputError(f"{out / 'dataset.parquet'}: the box model needs both outcomes "
                         "in its exploration rows")
    explored = [round1]
    if stages.explore2:
        reg = cert.straddle_region(Xe, ye, lim, target, td_at)
        if reg is not None:
            s2 = derived_seed(scene.name, EXPLORE_SALT)
            r2 = label_region(scene, d, reg, stages.explore2, s2, out / "explore.parquet",
                              STREAM_EXPLORE, "explore", jobs, executor, progress, fresh,
                              replace_other=True)
            explored.append(r2)
            log(f"    exploration round 2: {len(r2.y)} releases inside the {int((reg.rank > 0).sum())}"
                f" boxes not shown unsafe (seed {s2})")
    Xe, ye = _stack(explored)
    mc = mass_draws(d.limits, derived_seed(scene.name, MC_SALT))
    sb, rank, pred = cert.propose(Xe, ye, lim, mc, stages.certify, target,
                                  touchdown_at=td_at,
                                  source=", ".join(str(Path(t.meta.get("path", "")).name)
                                                   or "dataset" for t in explored))
    pred["scene_hash"] = scene.digest
    pred["desired_share"] = float(np.mean(round1.y == 1))
    pred["stages"] = stages.as_dict()
    region = cert.Region(sb, rank)
    s3 = derived_seed(scene.name, CERTIFY_SALT)
    cal = label_region(scene, d, region, stages.certify, s3, out / "certify.parquet",
                       STREAM_CERTIFY, "certify", jobs, executor, progress, fresh,
                       replace_other=True)
    return finish_certification(sb, rank, pred, cal, target, attempts=1,
                                source=f"certify.parquet, seed {s3}")


def finish_certification(sb: SafeBoxes, rank, prediction: dict, cal: TrainingData,
                         target: float, attempts: int, source: str) -> SafeBoxes:
    """Test the region on its in-region releases ``cal``; the certified model."""
    digest = cert.region_digest(sb, rank)
    if cal.meta.get("region") != digest:
        raise InputError(f"{source}: drawn for region {cal.meta.get('region')}, not for "
                         f"these boxes ({digest})")
    Xc, yc = _stack([cal])
    c = cert.certify_boxes(sb, rank, Xc, yc, prediction["start"], target,
                           attempts=attempts, source=source)
    c["scene_hash"] = prediction.get("scene_hash")
    c["relaxed"] = _relaxed(sb, rank, c, prediction)
    sb.rank = [int(v) for v in rank]
    sb.certification = c
    sb.calibration = {"n": int(len(yc)), "allowed": c["certified_draws"],
                      "desired": c["certified_desired"], "lower": c["lower"],
                      "aim": float(target), "source": source, "proposal": prediction}
    sb.target = float(target)
    return sb


def _relaxed(sb, rank, c, prediction) -> dict | None:
    """What a lower --precision would have allowed: the level and the region's
    estimated share of the desired releases (mass under the sampler times
    the certification's success, over the sampler's desired share)."""
    tests = c.get("tests") or []
    order = cert.Region(sb, rank).order
    mass = np.asarray(prediction.get("box_mass") or [], dtype=float)
    desired_share = prediction.get("desired_share")
    for level in (0.98, 0.95, 0.9, 0.8, 0.7, 0.5):
        if level >= c["target"]:
            continue
        passed = None
        for t in tests:
            if cert.cp_lower(t["desired"], t["draws"], c["alpha"]) >= level:
                passed = t
            else:
                break
        if passed is None and tests:
            continue
        if passed is None:
            return None
        k = passed["prefix"]
        cov = None
        if mass.size and desired_share:
            m = float(mass[order[:k]].sum())
            cov = min(1.0, m * passed["desired"] / max(passed["draws"], 1) / desired_share)
        return {"precision": level, "coverage": cov, "prefix": k}
    return None


def nothing_line(c: dict, target: float) -> str:
    """How far a certification that allowed nothing got (one line)."""
    r = c.get("relaxed")
    at = None if not r or r.get("coverage") is None else (r["precision"], r["coverage"])
    line = cert.nothing_certified_line(c, target, at)
    if r and r.get("coverage") is None:
        line += f"; --precision {r['precision']:g} would allow some releases"
    return line


def region_dataset_path(out_lp: Path) -> Path:
    """Where ``qsrsim certify -o NEW.lp`` keeps its in-region releases:
    ``NEW.certify.parquet``."""
    out_lp = Path(out_lp)
    return out_lp.with_name(out_lp.stem + ".certify.parquet")


def certify_results(result, results_path: Path, scene, n: int, out_lp: Path, seed: int,
                    target: float, *, jobs: int = 2, executor=None, progress=None,
                    fresh: bool = False, log=print):
    """``qsrsim certify``: draw ``n`` releases inside the candidate region of
    ``result`` (an :class:`~qsrsim.learn.results.NBinsResult`), simulate
    them, test, and write the certified results to ``out_lp`` (and its JSON
    twin), atomically and under the output's lock.

    Refused (InputError, exit 2): results without a candidate region, a
    scene of another digest or other limits, an output that is an input,
    and a region whose earlier certification failed unless ``fresh``; with
    ``fresh`` the level is ALPHA divided by the attempts recorded for the
    region (this one included).  Returns the new result; its
    ``safe["certification"]["prefix"]`` is 0 when nothing passed.
    """
    from qsrsim.core.util import output_lock, refuse_overwriting_inputs
    from qsrsim.describe.example import describe
    from qsrsim.learn.results import twin_paths, write_result

    lp, js = twin_paths(out_lp)
    in_lp, in_js = twin_paths(results_path)
    data_path = region_dataset_path(lp)
    refuse_overwriting_inputs([("-o", lp), ("-o (JSON twin)", js),
                               ("the in-region dataset", data_path)],
                              [("RESULTS", in_lp), ("RESULTS (JSON twin)", in_js),
                               *scene.input_files])
    sb = result.safe_model()
    if sb is None or sb.rank is None or not any(sb.rank):
        raise InputError(f"{results_path}: holds no candidate region to certify (results "
                         "of qsrsim fit are calibrated, not proposed; qsrsim run proposes "
                         "and certifies one)")
    proposal = dict((sb.calibration or {}).get("proposal") or {})
    if proposal.get("scene_hash") not in (None, scene.digest):
        raise InputError(f"{scene.path}: not the scene {results_path} was learnt on "
                         f"(scene digest {scene.digest[:12]}, results "
                         f"{str(proposal.get('scene_hash'))[:12]})")
    if not lp.parent.is_dir():
        raise InputError(f"-o {lp}: output folder {lp.parent} does not exist")
    d = describe(scene)
    lim = int_limits(d.limits.si * UNIT_SCALE).tolist()
    if lim != [list(map(int, r)) for r in sb.limits]:
        raise InputError(f"{scene.path}: its step-2 limits differ from those of "
                         f"{results_path} (another scene, vocabulary or constants)")
    rank = np.asarray(sb.rank, dtype=np.int64)
    digest = cert.region_digest(sb, rank)
    history = list((sb.certification or {}).get("history") or [])
    if sb.certification is not None:
        c0 = sb.certification
        history.append({"region": c0.get("region"), "prefix": c0.get("prefix"),
                        "target": c0.get("target"), "alpha": c0.get("alpha"),
                        "source": c0.get("source")})
    mine = [h for h in history if h.get("region") == digest]
    failed = [h for h in mine if not h.get("prefix")]
    if failed and not fresh:
        raise InputError(f"{results_path}: its candidate region {digest} failed "
                         f"certification ({len(mine)} attempt(s) recorded); certifying it "
                         "again is optional stopping: --fresh does so at level "
                         f"{cert.ALPHA:g}/{len(mine) + 1}")
    attempts = len(mine) + 1
    mass = np.asarray(proposal.get("box_mass") or [], dtype=float)
    region = cert.Region(sb, rank)
    if mass.size == len(sb.boxes):      # the test plan for these M draws
        proposal["start"] = cert.start_prefix(mass[region.order], n, target,
                                              share=float(proposal.get("start_share") or 0.0))
    with output_lock(lp, "-o"):
        cal = label_region(scene, d, region, n, seed, data_path, STREAM_CERTIFY, "certify",
                           jobs, executor, progress, fresh)
        sb = finish_certification(sb, rank, proposal, cal, target, attempts=attempts,
                                  source=f"{data_path.name}, seed {seed}")
        sb.certification["history"] = history
        result.safe = sb.to_dict()
        result.safety = None        # measured on other releases: never carried over stale
        write_result(result, lp)
    c = sb.certification
    if c["prefix"]:
        log(f"certified {c['prefix']} of {int((rank > 0).sum())} candidate boxes at target "
            f"{target:g}: {c['certified_draws']} releases, "
            f"{c['certified_draws'] - c['certified_desired']} failures, exact lower bound "
            f"{c['lower']:.4f} at level {c['alpha']:.4g} (attempt {attempts})")
    else:
        log(nothing_line(c, target))
    log(f"wrote {lp}, {js} and {data_path} ({len(cal.y)} usable releases in the region)")
    return result
