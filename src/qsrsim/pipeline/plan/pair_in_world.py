"""One pair (object, target) learnt in one world of a plan.

A pair is learnt in a world as ``qsrsim run --budget`` learns a scene: the
example (in the world without the added objects) gives S_init and S_goal,
releases over the limits and inside the boxes not shown unsafe explore,
releases inside the candidate region certify the default allowed/3 at
``--precision``.  The earlier objects are dynamic bodies in the sampling
world; a release is desired only when they still hold their goal atoms
(``logic/labels.lp``).  Everything a pair learnt lives in
``DIR/worlds/w_<digest>/<object>_<target>/`` with a ``pair.json`` that later
steps, replans and runs reuse.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

import qsrsim
from qsrsim.allow.query import query
from qsrsim.core import asp
from qsrsim.core.errors import InputError, warn_cache, why
from qsrsim.core.params import PARAMETERS, UNIT_SCALE
from qsrsim.core.util import write_text_atomic
from qsrsim.describe import schema
from qsrsim.describe.example import describe, holds_by_state
from qsrsim.describe.vocabulary import LABEL_FILES, vocabulary_hash
from qsrsim.learn.certify import Region
from qsrsim.learn.result_files import read_results, write_result
from qsrsim.learn.result_format import NBinsResult
from qsrsim.pipeline.fitting import fit_training
from qsrsim.pipeline.plan.digests import listify, placed_items, round_pose, world_digest, world_name
from qsrsim.pipeline.stages import certified_safe, nothing_line, plan_stages
from qsrsim.present.run_report import write_description
from qsrsim.sample.batch_labels import Simulated, label_facts
from qsrsim.sample.dataset import load_training
from qsrsim.sample.kept import kept_facts
from qsrsim.sample.limits import compute_limits
from qsrsim.sample.resume import dataset_version
from qsrsim.sample.sampling import Sampling, label_dataset
from qsrsim.world.sim import Simulator

_PAIR_FORMAT = 1


@dataclass
class PairKnowledge:
    """What learning a pair in a world gave (``pair.json``)."""

    world: str                    # digest
    object1: str
    object2: str
    allowed: bool                 # some release certified and the chosen one allowed
    reason: str = ""              # why not allowed / why the step failed
    state: list | None = None     # the chosen release (SI)
    chosen_by: str = ""
    label: int | None = None      # the chosen release simulated in the world, in ASP
    final: dict = field(default_factory=dict)   # its final holds
    after: list = field(default_factory=list)   # [(object, pos mm, rpy mrad)] of the next world
    certified_boxes: int = 0
    certified_draws: int = 0
    certified_failures: int = 0
    lower: float = 0.0
    releases: int = 0             # simulations spent
    desired: int = 0              # desired releases among the exploration round 1
    explored: int = 0
    seconds: float = 0.0
    key: dict = field(default_factory=dict)

    @property
    def usable(self) -> bool:
        """Allowed, and the chosen release reached the goal in the world."""
        return self.allowed and self.label == 1

    @property
    def folder_name(self) -> str:
        """The pair's folder under ``DIR/worlds``: ``w_<digest>/<object>_<target>``."""
        return f"{world_name(self.world)}/{self.object1}_{self.object2}"


def _pair_key(task, world: str, name: str, budget: int, precision: float, seed: int) -> dict:
    return {"format": _PAIR_FORMAT, "task": task.digest, "world": world, "object": name,
            "budget": budget, "precision": precision, "seed": seed,
            "vocabulary": vocabulary_hash(), "version": qsrsim.__version__}


def _box_middle(sb) -> np.ndarray:
    """The middle of the first ranked box (12 parameters, integer units)."""
    order = Region(sb, np.asarray(sb.rank)).order
    box = np.asarray(sb.boxes[int(order[0])], dtype=float)[:len(PARAMETERS)]
    lim = np.asarray(sb.limits, dtype=float)[:len(PARAMETERS)]
    lo, hi = np.maximum(box[:, 0], lim[:, 0]), np.minimum(box[:, 1], lim[:, 1])
    return np.rint((lo + hi) / 2)


def choose_state(result, folder: Path) -> tuple[np.ndarray | None, str]:
    """A certified release state: the middle of the best certified box when
    ``allowed/3`` (clingo) allows it, else the desired certification release
    nearest to it that is allowed.  (None, why) when none is."""
    sb = result.safe_model()
    c = sb.certification or {}
    k = int(c.get("prefix") or 0)
    if not k:
        return None, "nothing certified"

    def allowed(v) -> bool:
        return query(result, {p: int(x) for p, x in zip(PARAMETERS, v)})["allowed"]

    mid = _box_middle(sb)
    if allowed(mid):
        return mid / UNIT_SCALE, "middle of the best certified box"
    data = load_training(folder / "certify.parquet")
    X = np.rint(data.X * UNIT_SCALE)
    order = Region(sb, np.asarray(sb.rank)).order[:k]
    inside = np.isin(sb.box_of(X), order) & (data.y == 1)
    span = np.maximum(np.ptp(np.asarray(sb.limits, dtype=float)[:len(PARAMETERS)], axis=1), 1)
    for i in np.argsort(np.abs((X - mid) / span).sum(axis=1), kind="stable"):
        if inside[i] and allowed(X[i]):
            return X[i] / UNIT_SCALE, "desired certification release nearest the best box's middle"
    return None, "no certified release is allowed"


def describe_step(scene, d, rollout) -> tuple[int | None, dict, list[str]]:
    """The chosen release simulated in its world, described and labelled in
    ASP (the labelling rules, the earlier objects' goal atoms included):
    (label, final holds, earlier objects it left without their goal)."""
    if not rollout.ok:
        return None, {}, []
    kept = kept_facts(scene, [rollout], 0).get(0, "")
    res = [Simulated(0, rollout.reason, rollout.steps, rollout.settled,
                     schema.state_facts(schema.term_final(0), d.model, rollout.final) + kept)]
    shown = asp.solve(asp.encoding_paths(LABEL_FILES, scene.logic),
                      d.label_base() + label_facts(scene, res), scene.consts)
    labels = [s.arguments[1].number for s in asp.atoms(shown, "label", 2)]
    broken = sorted(str(s.arguments[1]) for s in asp.atoms(shown, "kept_broken", 2))
    return (labels[0] if labels else None), holds_by_state(shown).get("final(0)", {}), broken


def learn_pair(task, name: str, placed: list, out: Path, *, budget: int, precision: float,
               seed: int, jobs: int, executor, log) -> PairKnowledge:
    """Learn releasing ``name`` over its target in the world of ``placed``
    (or read what an earlier run learnt there)."""
    digest = world_digest(task, placed)
    target = task.obj(name).target
    folder = out / "worlds" / world_name(digest) / f"{name}_{target}"
    key = _pair_key(task, digest, name, budget, precision, seed)
    cached = folder / "pair.json"
    before = _learnt_before(cached, key)
    if before is not None:
        log(f"    {name} -> {target} in {world_name(digest)}: learnt before "
            f"({'allowed' if before.allowed else 'refused'}; {folder.relative_to(out)})")
        return before
    old = _old_version(cached, folder / "dataset.parquet")
    if old is not None:
        warn_cache(folder, f"learnt by qsrsim {old or 'of an unknown version'}",
                   "the pair is learnt again from the start")
    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    items = placed_items(task, placed)
    scene = task.pair_scene(name, items, world_digest=hashlib.sha256(
        (task.digest + digest).encode()).hexdigest())
    d = describe(scene)
    write_description(folder / "description.lp", d)
    limits = compute_limits(d)
    stages = plan_stages(budget, None, None)
    quiet = Sampling(jobs, executor=executor, progress=False, log=lambda *a, **k: None,
                     fresh=old is not None)
    kn = PairKnowledge(world=digest, object1=name, object2=target, allowed=False, key=key)
    data = _explore(kn, scene, d, limits, stages, folder, seed, quiet)
    if kn.desired == 0 or kn.desired == kn.explored:
        kn.reason = (f"none of {kn.explored} releases over the limits was desired"
                     if kn.desired == 0 else
                     f"all {kn.explored} releases over the limits were desired; the box "
                     "model needs both outcomes (raise --budget)")
    else:
        action = f"{task.action}({world_name(digest)})"
        _certify(kn, scene, d, limits, data, folder, stages, precision, quiet, action)
    if kn.allowed:
        _simulate_chosen(kn, scene, d, placed)
    kn.seconds = time.perf_counter() - t0
    write_text_atomic(cached, json.dumps(asdict(kn), indent=1) + "\n")
    _log_pair(kn, log)
    return kn


def _learnt_before(cached: Path, key: dict) -> PairKnowledge | None:
    """What ``pair.json`` says an earlier run learnt with the same ``key``,
    else None.  A damaged entry (not JSON, not a pair's, its results
    failing their content hash) is learnt again, with one warning line."""
    if not cached.exists():
        return None
    again = "the pair is learnt again"
    try:
        raw = json.loads(cached.read_bytes())
        if not isinstance(raw, dict):
            raise ValueError("not a JSON table")
        if raw.get("key") != key:
            return None         # another budget, ... (another version: _old_version)
        kn = PairKnowledge(**raw)
        results = cached.parent / "nbins.lp"
        if results.exists() or kn.allowed:
            read_results(results)       # its content hash checked
    except (OSError, ValueError, TypeError, RecursionError, InputError) as exc:
        warn_cache(cached, f"damaged ({why(exc)})", again)
        return None
    return kn


def _old_version(cached: Path, dataset: Path) -> str | None:
    """The qsrsim version that learnt the pair in ``cached``'s folder (its
    ``pair.json`` key, else its first dataset) when it is not this one,
    else None: that pair's files are all labelled again."""
    try:
        key = json.loads(cached.read_bytes()).get("key")
        version = key.get("version") if isinstance(key, dict) else None
    except (OSError, ValueError, RecursionError, AttributeError):
        version = None
    if version is None:
        version = dataset_version(dataset)
    return None if version is None or version == qsrsim.__version__ else version


def _explore(kn: PairKnowledge, scene, d, limits, stages, folder: Path, seed: int,
             sampling: Sampling):
    """Label the exploration round 1 (``dataset.parquet``); count it into ``kn``."""
    lab = label_dataset(scene, stages.explore1, seed, sampling, folder / "dataset.parquet",
                        description=d, limits=limits)
    data = load_training(folder / "dataset.parquet")
    kn.explored, kn.desired = int(len(data.y)), int(np.sum(data.y == 1))
    kn.releases = lab.n
    return data


def _certify(kn: PairKnowledge, scene, d, limits, data, folder: Path, stages,
             precision: float, sampling: Sampling, action: str) -> None:
    """Fit, certify (``nbins.lp``) and choose a release state; the figures into ``kn``."""
    model = fit_training(data, source=folder / "dataset.parquet")
    safe = certified_safe(scene, d, limits, data, folder, stages, precision, sampling)
    result = NBinsResult.from_model(model, PARAMETERS, action, kn.object1, kn.object2,
                                    safe=safe)
    write_result(result, folder / "nbins.lp")
    c = safe.certification
    kn.releases = stages.budget
    kn.certified_boxes = int(c["prefix"])
    kn.certified_draws = int(c.get("certified_draws") or 0)
    kn.certified_failures = kn.certified_draws - int(c.get("certified_desired") or 0)
    kn.lower = float(c.get("lower") or 0.0)
    if not c["prefix"]:
        kn.reason = nothing_line(c, precision)
        return
    state, how = choose_state(result, folder)
    if state is None:
        kn.reason = how
    else:
        kn.allowed, kn.state, kn.chosen_by = True, [float(v) for v in state], how


def _simulate_chosen(kn: PairKnowledge, scene, d, placed: list) -> None:
    """Release the chosen state once in the world; its label, and the next world."""
    sim = Simulator(scene, updated=True)
    try:
        rollout = sim.release(np.asarray(kn.state))
    finally:
        sim.close()
    label, final, broken = describe_step(scene, d, rollout)
    kn.label, kn.final = label, final
    if label != 1:
        what = (f"it left {', '.join(broken)} without its goal" if broken else
                f"it ended {final.get('p1', rollout.reason or 'undescribed')}")
        kn.reason = f"the chosen release simulated in this world is undesired: {what}"
    else:
        moved = [(n, *round_pose(s)) for (n, _, _), s in zip(placed, rollout.others)]
        kn.after = [list(map(listify, t))
                    for t in moved + [(kn.object1, *round_pose(rollout.final))]]


def _log_pair(kn: PairKnowledge, log) -> None:
    if kn.allowed:
        log(f"    certified {kn.certified_boxes} box(es): {kn.certified_draws} releases, "
            f"{kn.certified_failures} failures, lower bound {kn.lower:.3f}; chosen: "
            f"{kn.chosen_by}; simulated: {'desired' if kn.label == 1 else 'undesired'}"
            + (f" ({kn.final.get('p1')})" if kn.final else ""))
    else:
        log(f"    refused: {kn.reason}")
