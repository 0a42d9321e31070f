"""Steps 1-4 for many object/surface pairs, into one ASP knowledge base.

A catalog (:mod:`qsrsim.pipeline.catalog`) lists the scenes.
:func:`run_campaign` describes every scene, schedules the chunks of every
pair's datasets (training and the fresh releases that measure the safe
allowed/3; sizes and seeds as ``qsrsim run``'s) on one executor at once,
then fits, certifies, validates and reports each pair as ``qsrsim run``
does, in ``DIR/<action>-<object1>-<object2>/``, and writes the shared
artefacts of :mod:`qsrsim.pipeline.knowledge` (``kb.lp``, ``domain.pddl``,
``problem.pddl``, ``campaign.md``).

A campaign resumes: a pair whose folder holds a finished run of the same
scene content, n, seed, vocabulary and qsrsim version (``pair.json``) is
not run again (one of another version is run again from the start),
and every interrupted dataset (training, calibration or fresh) resumes
chunk by chunk.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

from qsrsim.core.errors import InputError, warn_cache, why
from qsrsim.core.util import output_lock, prepare_folder, write_text_atomic
from qsrsim.describe.example import conjunction
from qsrsim.learn.result_files import read_results
from qsrsim.pipeline import safety as safety_mod
from qsrsim.pipeline.catalog import Catalog, pair_name
from qsrsim.pipeline.knowledge import write_knowledge
from qsrsim.pipeline.run import (
    DEFAULT_FRESH,
    FRESH_SALT,
    RunSettings,
    finish_run,
    label_fresh,
    start_run,
)
from qsrsim.pipeline.seeds import derived_seed
from qsrsim.sample.dataset import load_training
from qsrsim.sample.dataset_run import LabelRun
from qsrsim.sample.resume import dataset_version
from qsrsim.sample.sampling import Sampling, run_chunks
from qsrsim.sample.worker import client_identity
from qsrsim.world.model import Scene


@dataclass
class PairOutcome:
    """One pair's line of ``campaign.md`` (also its ``pair.json``)."""

    pair: str
    scene: str
    scene_hash: str
    n: int
    seed: int
    version: str
    vocabulary_hash: str
    s_init: str
    s_goal: str
    desired: int
    undesired: int
    unusable: int
    sval_label: int | None
    sval_allowed: bool
    safety: dict | None
    """The pair's fresh-release figures (:func:`safety_figures`), None if not measured."""
    seconds: float
    problems: list = field(default_factory=list)
    """Why the pair's run failed its own check (``qsrsim run`` would exit 3);
    empty when it passed."""


@dataclass
class CampaignResult:
    out: Path
    pairs: list[PairOutcome]
    redone: list[str]            # pairs run (or finished) by this call
    files: list[str]
    seconds: float


def _identity(scene: Scene, n: int, seed: int) -> dict:
    version, vocabulary = client_identity()
    return {"scene_hash": scene.digest, "n": n, "seed": seed, "version": version,
            "vocabulary_hash": vocabulary}


def _finished(folder: Path, ident: dict) -> PairOutcome | None:
    """The pair's outcome when ``folder`` holds a finished run of identity
    ``ident``, else None.  A damaged ``pair.json`` (or results failing their
    content hash) is run again, with one warning line; one of another
    qsrsim version is run again from the start (:func:`_old_version`)."""
    marker = folder / "pair.json"
    if not marker.exists() or not (folder / "nbins.lp").exists():
        return None
    again = "the pair is run again"
    try:
        data = json.loads(marker.read_bytes())
        if not isinstance(data, dict):
            raise ValueError("not a JSON table")
        outcome = PairOutcome(**data)
        if all(getattr(outcome, k) == v for k, v in ident.items()):
            read_results(folder / "nbins.lp")       # its content hash checked
            return outcome
    except (OSError, ValueError, TypeError, RecursionError, InputError) as exc:
        warn_cache(marker, f"damaged ({why(exc)})", again)
    return None


def _old_version(folder: Path) -> str | None:
    """The qsrsim version that ran the pair in ``folder`` (its ``pair.json``,
    else its dataset) when it is not this one, else None; one warning line
    then, and all the pair's datasets are labelled again."""
    try:
        version = json.loads((folder / "pair.json").read_bytes()).get("version")
    except (OSError, ValueError, RecursionError, AttributeError):
        version = None
    if version is None:
        version = dataset_version(folder / "dataset.parquet")
    if version is None or version == client_identity()[0]:
        return None
    warn_cache(folder, f"run by qsrsim {version or 'of an unknown version'}",
               "the pair is run again from the start")
    return version


def safety_figures(safety: dict | None) -> dict | None:
    """What ``campaign.md`` shows of a run's ``safety`` (:mod:`qsrsim.pipeline.safety`):
    the fresh releases, the target, and the figures of the default allowed/3
    (``safe_box``) and of the paper mode, taken as they are."""
    if not safety or "rules" not in safety:
        return None
    return {"fresh": safety.get("fresh"), "fresh_desired": safety.get("fresh_desired"),
            "seed": safety.get("seed"), "target": safety.get("target"),
            "default": dict(safety["rules"]["safe_box"]),
            "paper": dict(safety["rules"]["paper"])}


def run_campaign(catalog: Catalog, out, executor, record: int = 0,
                 progress: bool | None = None, fresh: bool = False,
                 log=print) -> CampaignResult:
    """Run every pair of ``catalog`` into ``out`` on ``executor`` (see module doc)."""
    out = Path(out)
    prepare_folder(out)
    with output_lock(out, "--out"):
        return _campaign_locked(catalog, out, executor, record, progress, fresh, log)


@dataclass
class _Pending:
    """A pair to run: its three datasets are labelled together with every
    other pair's, then it is fitted and reported."""

    scene: Scene
    folder: Path
    description: object
    limits: object        # the step-2 limits of start_run
    runs: dict            # "dataset" / "fresh" -> LabelRun
    files: list
    seconds: float        # description and limits
    todo: int = 0         # instances its datasets still needed
    stale: bool = False   # its files are of another qsrsim version: all labelled anew


#: the datasets of one pair: (file, role); sizes and seeds as ``qsrsim run``'s
DATASETS = ("dataset", "fresh")


def _open_runs(scene, folder, d, limits, n, seed, fresh) -> dict:
    """The pair's round-1 and fresh datasets, opened (locked, resumed) with
    the sizes and seeds :func:`qsrsim.pipeline.run.finish_run` uses: ``n``
    releases over the limits (``seed``) and ``DEFAULT_FRESH`` fresh ones
    (seed derived from the scene name).  The later rounds (exploration
    inside the boxes not shown unsafe, certification inside the candidate
    region) depend on round 1's rows: ``finish_run`` labels them pair by
    pair on the campaign's executor."""
    plan = {"dataset": (n, seed, False),
            "fresh": (DEFAULT_FRESH, derived_seed(scene.name, FRESH_SALT), True)}
    runs: dict = {}
    try:
        for name, (size, s, keep_extra) in plan.items():
            # fresh files may hold more than asked (label_fresh
            # extends them until enough are usable): kept whole, as run does
            runs[name] = LabelRun(scene, size, s, folder / f"{name}.parquet", description=d,
                                  fresh=fresh, keep_extra=keep_extra, limits=limits)
    except BaseException:
        for r in runs.values():
            r.close()
        raise
    return runs


def _campaign_locked(catalog, out, executor, record, progress, fresh, log) -> CampaignResult:
    t0 = time.perf_counter()
    outcomes: dict[str, PairOutcome] = {}
    pending: list[_Pending] = []
    try:
        for scene in catalog.scenes:
            name = pair_name(scene)
            folder = out / name
            ident = _identity(scene, catalog.n, catalog.seed)
            done = None if fresh else _finished(folder, ident)
            if done is not None:
                outcomes[name] = done
                log(f"[{name}] already done ({done.desired} desired, {done.undesired} "
                    "undesired): kept")
                continue
            stale = not fresh and _old_version(folder) is not None
            started = time.perf_counter()
            log(f"[{name}] {scene.path}")
            prepare_folder(folder)
            d, limits, files = start_run(scene, folder, log=lambda m: log(f"  {m}"))
            runs = _open_runs(scene, folder, d, limits, catalog.n, catalog.seed,
                              fresh or stale)
            pending.append(_Pending(scene, folder, d, limits, runs, files,
                                    time.perf_counter() - started,
                                    sum(len(r.todo) for r in runs.values()), stale))
        return _label_and_finish(catalog, out, executor, record, progress, log, t0,
                                 outcomes, pending)
    finally:
        for p in pending:
            for r in p.runs.values():
                r.close()     # release every dataset's lock, whatever happened


def _label_and_finish(catalog, out, executor, record, progress, log, t0, outcomes,
                      pending) -> CampaignResult:
    per_instance = 0.0
    if pending:
        # every pair's round-1 and fresh chunks in one schedule
        runs = [p.runs[k] for p in pending for k in DATASETS]
        left = sum(p.todo for p in pending)
        counts = {k: sum(len(p.runs[k].todo) for p in pending) for k in DATASETS}
        log(f"[2] {left} instances of {len(pending)} pair(s) on {executor.describe()} "
            f"({counts['dataset']} round-1 exploration, {counts['fresh']} fresh; the "
            "later rounds follow pair by pair)")
        t_sim = time.perf_counter()
        run_chunks(executor, runs, progress)
        per_instance = (time.perf_counter() - t_sim) / max(1, left)

    for p in pending:
        scene, folder, d = p.scene, p.folder, p.description
        name = pair_name(scene)
        started = time.perf_counter()
        lab = p.runs["dataset"].finish()
        fresh_run = p.runs["fresh"]
        fresh_run.finish()
        test = load_training(folder / "fresh.parquet")
        if len(test.y) < safety_mod.MIN_FRESH:      # too many unusable: label more
            test = label_fresh(scene, d, fresh_run.n, fresh_run.seed, executor.workers,
                               folder / "fresh.parquet", progress,
                               least=safety_mod.MIN_FRESH, executor=executor,
                               limits=p.limits)
        settings = RunSettings(seed=catalog.seed, record=record,
                               sampling=Sampling(2, executor=executor, fresh=p.stale,
                                                 log=lambda m: log(f"  {m}")))
        rr = finish_run(scene, d, p.limits, lab, folder, settings, files=p.files,
                        fresh_releases=test)
        seconds = p.seconds + time.perf_counter() - started + p.todo * per_instance
        outcome = PairOutcome(
            pair=name, scene=str(scene.path), **_identity(scene, catalog.n, catalog.seed),
            s_init=conjunction(d.s_init), s_goal=conjunction(d.s_goal),
            desired=lab.desired, undesired=lab.undesired, unusable=lab.unusable,
            sval_label=rr.validation.sval_label, sval_allowed=bool(rr.answers["sval"]["allowed"]),
            safety=safety_figures(rr.safety), seconds=round(seconds, 1),
            problems=list(rr.problems))
        write_text_atomic(folder / "pair.json", json.dumps(asdict(outcome), indent=1) + "\n")
        outcomes[name] = outcome

    pairs = [outcomes[pair_name(s)] for s in catalog.scenes]
    files = write_knowledge(catalog, out, pairs)
    return CampaignResult(out, pairs, [pair_name(p.scene) for p in pending], files,
                          time.perf_counter() - t0)
