"""The certified safe default of ``qsrsim run``: the stages of its budget
run by :func:`qsrsim.learn.certify.explore_and_certify` with datasets on
disk (:func:`certified_safe`), and the record of the certification.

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

from dataclasses import replace
from pathlib import Path

import numpy as np

from qsrsim.core.errors import InputError
from qsrsim.core.params import UNIT_SCALE
from qsrsim.learn import certify as cert
from qsrsim.learn.box_fit import int_limits
from qsrsim.learn.boxes import SafeBoxes
from qsrsim.learn.certify import Stages, plan_stages
from qsrsim.pipeline.fitting import touchdown_at_of
from qsrsim.pipeline.seeds import derived_seed
from qsrsim.sample.dataset import TrainingData, load_training, read_meta
from qsrsim.sample.limits import clutter_edges
from qsrsim.sample.resume import parts_dir, parts_identity
from qsrsim.sample.sampling import Sampling, label_dataset

__all__ = ["Stages", "plan_stages", "run_seeds", "label_region", "scene_touchdown_at",
           "certified_safe", "check_drawn_for", "record_certification", "nothing_line"]

EXPLORE_SALT = "qsrsim-run-explore"
CERTIFY_SALT = "qsrsim-run-certify"
MC_SALT = "qsrsim-run-mass"

#: the run's files of the later stages, and the kind each records
STAGE_FILES = {"explore2": ("explore.parquet", "explore"),
               "certify": ("certify.parquet", "certify")}


def run_seeds(scene_name: str, seed: int) -> cert.StageSeeds:
    """The seeds of ``qsrsim run``'s stages: ``seed`` (the training seed)
    for round 1, seeds derived from the scene name for the others."""
    return cert.StageSeeds(explore1=int(seed),
                           explore2=derived_seed(scene_name, EXPLORE_SALT),
                           certify=derived_seed(scene_name, CERTIFY_SALT),
                           mass=derived_seed(scene_name, MC_SALT))


def label_region(scene, d, limits, region: cert.Region, draw, n: int, seed: int, path: Path,
                 kind: str, sampling: Sampling, replace_other: bool = False) -> TrainingData:
    """``n`` usable releases of ``draw`` (the sampler of ``limits``
    conditioned on ``region``) into ``path`` (topped up past penetrating
    starts, up to 3 n rows; ``sampling``: how, as :func:`label_dataset`
    takes it).  ``replace_other``: a file (or an interrupted
    run) drawn for another region is started over (``qsrsim run``'s own
    files, whose region follows its exploration); otherwise it is
    refused."""
    digest = cert.region_digest(region.model, region.rank)
    meta = {"region": digest, "drawn_for": kind}
    fresh = sampling.fresh
    if replace_other and not fresh and _drawn_for_other(path, digest):
        fresh = True            # the run's own file, of an earlier region: drawn anew
    total = n
    while True:
        label_dataset(scene, total, seed, replace(sampling, fresh=fresh), path,
                      description=d, keep_extra=True, draw=draw, extra_meta=meta,
                      limits=limits)
        fresh = False
        data = load_training(path)
        if len(data.y) >= n or total >= 3 * n or data.meta.get("n", total) < total:
            return data
        total += n - len(data.y) + 20


def _drawn_for_other(path: Path, digest: str) -> bool:
    try:
        if path.exists():
            return read_meta(path).get("region") != digest
        parts = parts_dir(path)
        if parts.exists():
            ident = parts_identity(parts)
            return ident is not None and ident.get("region") != digest
    except (InputError, OSError, ValueError):
        return False        # unreadable: the labelling refuses it with its own message
    return False


def scene_touchdown_at(scene, meta) -> tuple | None:
    """The derived features' inputs of a dataset's metadata
    (:func:`~qsrsim.pipeline.fitting.touchdown_at_of`).  A dataset labelled
    before the metadata carried the clutter's half-planes gets the scene's
    (the ``td_clear`` variant) as a fourth element, when the metadata hold
    the outline and the scene has clutter; otherwise exactly what the
    metadata give."""
    td_at = touchdown_at_of(meta)
    if (td_at is None or len(td_at) > 3 or td_at[2] is None
            or not getattr(scene, "clutter", ())):
        return td_at
    clutter = clutter_edges(scene)
    return (*td_at, clutter) if clutter else td_at


class RunLabeller:
    """The ``label`` step of ``qsrsim run``: round 1 is step 2's dataset
    (``round1``, labelled already); the later stages are labelled into
    the run folder ``out`` (:data:`STAGE_FILES`, :func:`label_region`)."""

    def __init__(self, scene, d, limits, round1: TrainingData, out: Path, sampling: Sampling):
        self.scene, self.d, self.limits, self.round1, self.out = scene, d, limits, round1, out
        self.sampling, self.log = sampling, sampling.log

    def __call__(self, batch: cert.Batch) -> cert.Releases:
        if batch.kind == "explore1":
            return cert.Releases(self.round1.X, self.round1.y, _dataset_name(self.round1),
                                 self.round1)
        name, kind = STAGE_FILES[batch.kind]
        data = label_region(self.scene, self.d, self.limits, batch.region, batch.draw,
                            batch.n, batch.seed, self.out / name, kind, self.sampling,
                            replace_other=True)
        if batch.kind == "certify":
            return cert.Releases(data.X, data.y, f"{name}, seed {batch.seed}", data)
        self.log(f"    exploration round 2: {len(data.y)} releases inside the "
                 f"{int((batch.region.rank > 0).sum())} boxes not shown unsafe "
                 f"(seed {batch.seed})")
        return cert.Releases(data.X, data.y, _dataset_name(data), data)


def _dataset_name(data: TrainingData) -> str:
    """How the proposal's ``source`` names an exploration dataset: the file
    name its metadata record, else ``dataset``."""
    return str(Path(data.meta.get("path", "")).name) or "dataset"


def certified_safe(scene, d, limits, round1: TrainingData, out: Path, stages: Stages,
                   target: float, sampling: Sampling) -> SafeBoxes:
    """Rounds 2 and 3 after round 1 (``round1``, the run's dataset): the
    certified box model.  Writes ``explore.parquet`` and ``certify.parquet``
    in ``out``; ``limits`` are the step-2 limits of the description ``d``,
    ``sampling`` says how the rounds are simulated.

    The stages are those of :func:`plan_stages`; the procedure is
    :func:`qsrsim.learn.certify.explore_and_certify`, with the sampler of
    the scene's limits, :class:`RunLabeller` and :func:`run_seeds`.
    """
    lim = int_limits(round1.limits * UNIT_SCALE)
    label = RunLabeller(scene, d, limits, round1, out, sampling)
    try:
        o = cert.explore_and_certify(limits.sample, label, lim, stages,
                                     run_seeds(scene.name, round1.meta.get("seed", 0)),
                                     target, touchdown_at=scene_touchdown_at(scene, round1.meta),
                                     unit_scale=UNIT_SCALE)
    except cert.OneOutcome:
        raise InputError(f"{out / 'dataset.parquet'}: the box model needs both outcomes "
                         "in its exploration rows") from None
    pred = o.prediction
    pred["scene_hash"] = scene.digest
    pred["desired_share"] = float(np.mean(round1.y == 1))
    pred["stages"] = stages.as_dict()
    cal = o.rounds[-1]
    check_drawn_for(cal.data, o.model, o.rank, cal.source)
    return record_certification(o.model, o.rank, pred, o.certification, o.spent["certify"],
                                target)


def check_drawn_for(cal: TrainingData, sb: SafeBoxes, rank, source: str) -> None:
    """Refuse in-region releases ``cal`` drawn for another region than the
    boxes ``sb`` ranked by ``rank`` (InputError naming ``source``)."""
    digest = cert.region_digest(sb, rank)
    if cal.meta.get("region") != digest:
        raise InputError(f"{source}: drawn for region {cal.meta.get('region')}, not for "
                         f"these boxes ({digest})")


def record_certification(sb: SafeBoxes, rank, prediction: dict, c: dict, n_cal: int,
                         target: float) -> SafeBoxes:
    """The certified model: ``sb`` with its ``rank``, the certification
    ``c`` (:func:`qsrsim.learn.certify.certify_boxes` of ``n_cal`` usable
    in-region releases) and what a lower precision would have allowed."""
    c["scene_hash"] = prediction.get("scene_hash")
    c["relaxed"] = _relaxed(sb, rank, c, prediction)
    sb.rank = [int(v) for v in rank]
    sb.certification = c
    sb.calibration = {"n": int(n_cal), "allowed": c["certified_draws"],
                      "desired": c["certified_desired"], "lower": c["lower"],
                      "aim": float(target), "source": c["source"], "proposal": prediction}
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
        passing = cert.passing_tests(tests, level, c["alpha"])
        passed = tests[passing - 1] if passing else None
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
