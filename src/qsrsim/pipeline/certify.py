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
                 fresh: bool = False) -> TrainingData:
    """``n`` usable releases inside ``region`` into ``path`` (topped up past
    penetrating starts, up to 3 n rows)."""
    digest = cert.region_digest(region.model, region.rank)
    meta = {"region": digest, "drawn_for": kind}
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


def mass_draws(limits, seed: int, k: int = cert.MC_DRAWS) -> np.ndarray:
    """``k`` integer states of the sampler (not simulated): box masses."""
    return _int(limits.sample(k, cert.block_seed(seed, STREAM_MASS, 0)))


def _stack(datas) -> tuple[np.ndarray, np.ndarray]:
    X = np.vstack([_int(t.X) for t in datas if len(t.y)]) if datas else np.zeros((0, 12))
    y = np.concatenate([np.asarray(t.y) for t in datas if len(t.y)]) if datas else np.zeros(0)
    return X, y.astype(int)


def certified_safe(scene, d, round1: TrainingData, out: Path, stages: Stages,
                   target: float, *, jobs: int = 2, executor=None, progress=None,
                   fresh: bool = False, log=print) -> SafeBoxes:
    """Rounds 2 and 3 after round 1 (``round1``, the run's dataset): the
    certified box model.  Writes ``explore.parquet`` and ``certify.parquet``
    in ``out``."""
    lim = int_limits(round1.limits * UNIT_SCALE)
    td_at = touchdown_at_of(round1.meta)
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
                              STREAM_EXPLORE, "explore", jobs, executor, progress, fresh)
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
                       STREAM_CERTIFY, "certify", jobs, executor, progress, fresh)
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
