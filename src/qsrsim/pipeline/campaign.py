"""Steps 1-4 for many object/surface pairs, into one ASP knowledge base.

A catalog (TOML) lists scene files, paths relative to the catalog::

    scenes = ["die_table.toml", "carton_table.toml"]
    n = 3000        # optional: instances per pair (default 3000)
    seed = 0        # optional (default 0)

:func:`run_campaign` describes every scene, schedules the chunks of every
pair's three datasets (training, calibration of the safe allowed/3, fresh
releases that measure it; sizes and seeds as ``qsrsim run``'s) on one
executor at once, then fits, validates and reports each pair as ``qsrsim
run`` does, in ``DIR/<action>-<object1>-<object2>/``.
It adds ``DIR/kb.lp`` (every pair's N-Bins facts: ``logic/allowed.lp`` with
it answers ``allowed(A,O1,O2)`` for any pair in one clingo call),
``DIR/domain.pddl`` (the ``allowed`` precondition), ``DIR/problem.pddl``
(every pair's objects and task, and the ``(allowed o1 o2)`` facts that
hold for sVal) and ``DIR/campaign.md`` (one row per pair).

A campaign resumes: a pair whose folder holds a finished run of the same
scene content, n, seed and vocabulary (``pair.json``) is not run again,
and every interrupted dataset (training, calibration or fresh) resumes
chunk by chunk.
"""

from __future__ import annotations

import json
import time
import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path

from qsrsim.core.errors import InputError
from qsrsim.core.util import prepare_folder, write_text_atomic
from qsrsim.describe.example import conjunction
from qsrsim.world.scene import Scene, load_scene

DEFAULT_N = 3000
_KEYS = ("scenes", "n", "seed")


@dataclass
class Catalog:
    """A loaded catalog: its scenes (validated), instances per pair and seed."""

    path: Path
    scenes: list[Scene]
    n: int = DEFAULT_N
    seed: int = 0


def pair_name(scene: Scene) -> str:
    """The folder (and knowledge-base key) of a scene: ``action-object1-object2``."""
    return f"{scene.action}-{scene.object1.name}-{scene.object2.name}"


def load_catalog(path, n: int | None = None, seed: int | None = None) -> Catalog:
    """Read and check a catalog; ``n`` and ``seed`` override the file's."""
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{path}: no such catalog file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read the catalog ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: invalid TOML: {exc}") from None
    extra = sorted(set(raw) - set(_KEYS))
    if extra:
        raise InputError(f"{path}: {extra[0]}: unknown key (expected {', '.join(_KEYS)})")
    files = raw.get("scenes")
    if not isinstance(files, list) or not files or not all(isinstance(f, str) for f in files):
        raise InputError(f"{path}: scenes: expected a non-empty list of scene file names")
    for key, value, least in (("n", n if n is not None else raw.get("n", DEFAULT_N), 1),
                              ("seed", seed if seed is not None else raw.get("seed", 0), 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise InputError(f"{path}: {key}: expected an integer >= {least}, got {value!r}")
    scenes = [load_scene(path.parent / f) for f in files]
    seen: dict[tuple, Scene] = {}
    for s in scenes:
        key = (s.action, s.object1.name, s.object2.name)
        if key in seen:
            raise InputError(
                f"{path}: scenes {seen[key].path} and {s.path} both describe "
                f"{s.action}({s.object1.name}, {s.object2.name}); their facts would mix in "
                "one knowledge base (rename an object in one of them, or list one)")
        seen[key] = s
    return Catalog(path, scenes, n if n is not None else raw.get("n", DEFAULT_N),
                   seed if seed is not None else raw.get("seed", 0))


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
    from qsrsim.sample.worker import client_identity
    version, vocabulary = client_identity()
    return {"scene_hash": scene.digest, "n": n, "seed": seed, "version": version,
            "vocabulary_hash": vocabulary}


def _finished(folder: Path, ident: dict) -> PairOutcome | None:
    marker = folder / "pair.json"
    if not marker.exists() or not (folder / "nbins.lp").exists():
        return None
    try:
        data = json.loads(marker.read_text())
        outcome = PairOutcome(**data)
    except (OSError, ValueError, TypeError):
        return None
    if any(getattr(outcome, k) != v for k, v in ident.items()):
        return None
    return outcome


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


def precision_cell(f: dict | None) -> str:
    """One rule's precision as a table cell: value, hits/allowed, Wilson 95 %."""
    if f is None:
        return "not measured"
    if not f["allowed"]:
        return "none allowed"
    return (f"{f['precision']:.3f} ({f['allowed_desired']}/{f['allowed']}) "
            f"[{f['precision_lower']:.3f}, {f['precision_upper']:.3f}]")


def coverage_cell(f: dict | None) -> str:
    if f is None or f.get("coverage") is None:
        return "-"
    return f"{f['coverage']:.3f} ({f['allowed_desired']}/{f['desired']})"


def run_campaign(catalog: Catalog, out, executor, record: int = 0,
                 progress: bool | None = None, fresh: bool = False,
                 log=print) -> CampaignResult:
    """Run every pair of ``catalog`` into ``out`` on ``executor`` (see module doc)."""
    from qsrsim.core.util import output_lock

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
    runs: dict            # "dataset" / "fresh" -> LabelRun
    files: list
    seconds: float        # description and limits
    todo: int = 0         # instances its datasets still needed


#: the datasets of one pair: (file, role); sizes and seeds as ``qsrsim run``'s
DATASETS = ("dataset", "fresh")


def _open_runs(scene, folder, d, n, seed, fresh) -> dict:
    """The pair's round-1 and fresh datasets, opened (locked, resumed) with
    the sizes and seeds :func:`qsrsim.pipeline.run.finish_run` uses: ``n``
    releases over the limits (``seed``) and ``DEFAULT_FRESH`` fresh ones
    (seed derived from the scene name).  The later rounds (exploration
    inside the boxes not shown unsafe, certification inside the candidate
    region) depend on round 1's rows: ``finish_run`` labels them pair by
    pair on the campaign's executor."""
    from qsrsim.pipeline.datasets import derived_seed
    from qsrsim.pipeline.run import DEFAULT_FRESH, FRESH_SALT
    from qsrsim.sample.label import LabelRun

    plan = {"dataset": (n, seed, False),
            "fresh": (DEFAULT_FRESH, derived_seed(scene.name, FRESH_SALT), True)}
    runs: dict = {}
    try:
        for name, (size, s, keep_extra) in plan.items():
            # fresh files may hold more than asked (label_fresh
            # extends them until enough are usable): kept whole, as run does
            runs[name] = LabelRun(scene, size, s, folder / f"{name}.parquet", description=d,
                                  fresh=fresh, keep_extra=keep_extra)
    except BaseException:
        for r in runs.values():
            r.close()
        raise
    return runs


def _campaign_locked(catalog, out, executor, record, progress, fresh, log) -> CampaignResult:
    from qsrsim.pipeline.run import start_run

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
            started = time.perf_counter()
            log(f"[{name}] {scene.path}")
            prepare_folder(folder)
            d, files = start_run(scene, folder, log=lambda m: log(f"  {m}"))
            runs = _open_runs(scene, folder, d, catalog.n, catalog.seed, fresh)
            pending.append(_Pending(scene, folder, d, runs, files,
                                    time.perf_counter() - started,
                                    sum(len(r.todo) for r in runs.values())))
        return _label_and_finish(catalog, out, executor, record, progress, log, t0,
                                 outcomes, pending)
    finally:
        for p in pending:
            for r in p.runs.values():
                r.close()     # release every dataset's lock, whatever happened


def _label_and_finish(catalog, out, executor, record, progress, log, t0, outcomes,
                      pending) -> CampaignResult:
    from qsrsim.pipeline import safety as safety_mod
    from qsrsim.pipeline.run import finish_run, label_fresh
    from qsrsim.sample.dataset import load_training
    from qsrsim.sample.label import run_chunks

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
                               least=safety_mod.MIN_FRESH, executor=executor)
        rr = finish_run(scene, d, lab, folder, catalog.seed, record=record,
                        log=lambda m: log(f"  {m}"), files=p.files, executor=executor,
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


def write_knowledge(catalog: Catalog, out: Path, pairs: list[PairOutcome]) -> list[str]:
    """kb.lp, domain.pddl, problem.pddl and campaign.md from the pairs' folders."""
    kb = [f"% qsrsim campaign {catalog.path}: the N-Bins results of {len(pairs)} pair(s).",
          "% Query: python -m clingo logic/allowed.lp kb.lp CANDIDATES.lp", ""]
    for p in pairs:
        kb += [f"% ---- {p.pair} ({p.scene})", (out / p.pair / "nbins.lp").read_text(), ""]
    write_text_atomic(out / "kb.lp", "\n".join(kb))
    files = ["kb.lp"]
    files += _write_pddl(catalog, out, pairs)
    write_text_atomic(out / "campaign.md", campaign_md(catalog, pairs))
    files.append("campaign.md")
    return files


def _write_pddl(catalog: Catalog, out: Path, pairs: list[PairOutcome]) -> list[str]:
    """One domain with ``allowed`` in every action of the catalog, one problem."""
    from pddl import parse_problem
    from pddl.core import Problem
    from pddl.formatter import problem_to_string
    from pddl.logic import Predicate, constants
    from pddl.logic.base import And

    from qsrsim.allow.pddl import add_allowed

    by_pair = {p.pair: p for p in pairs}
    with_op = [s for s in catalog.scenes if s.operator is not None]
    if not with_op:
        return []
    domain_file = with_op[0].operator
    text = domain_file.read_text(encoding="utf-8")
    for action in dict.fromkeys(s.action for s in with_op if s.operator == domain_file):
        text = add_allowed(text, action, source=str(domain_file))
    write_text_atomic(out / "domain.pddl", text)
    files = ["domain.pddl"]

    objects, init, goals, domain_name = {}, set(), [], None
    for s in with_op:
        if s.problem is None or s.operator != domain_file:
            continue
        prob = parse_problem(str(s.problem))
        domain_name = domain_name or prob.domain_name
        for o in prob.objects:
            objects.setdefault(str(o.name), o)
        init |= set(prob.init)
        if prob.goal is not None:
            goals.append(prob.goal)
        if by_pair[pair_name(s)].sval_allowed:
            o1, o2 = constants(f"{s.object1.name} {s.object2.name}")
            init.add(Predicate("allowed", o1, o2))
    if domain_name is None:
        return files
    problem = Problem("campaign", domain_name=domain_name, objects=list(objects.values()),
                      init=init, goal=And(*goals) if len(goals) > 1 else goals[0])
    write_text_atomic(out / "problem.pddl",
                      f"; qsrsim campaign {catalog.path}: every pair's task; (allowed o1 o2)"
                      " where the pair's sVal is allowed\n" + problem_to_string(problem) + "\n")
    files.append("problem.pddl")
    return files


def campaign_md(catalog: Catalog, pairs: list[PairOutcome]) -> str:
    lab = {1: "desired", 0: "undesired", None: "unusable"}
    L = [f"# qsrsim campaign: {catalog.path.name}", "",
         f"{len(pairs)} pair(s), {catalog.n} instances each, seed {catalog.seed}. "
         "`python -m clingo logic/allowed.lp kb.lp CANDIDATES.lp` answers "
         "`allowed(A,O1,O2)` for every pair.", "",
         "| pair | S_init → S_goal | desired share | sVal landed | sVal allowed | "
         "precision of allowed/3 [Wilson 95 %] | coverage | paper mode precision "
         "[Wilson 95 %] | fresh releases | check | time (s) |",
         "|---|---|---|---|---|---|---|---|---|---|---|"]
    for p in pairs:
        usable = p.desired + p.undesired
        share = f"{p.desired / usable:.1%}" if usable else "-"
        s = p.safety or {}
        fresh = (f"{s['fresh']} ({s['fresh_desired']} desired)" if s else "-")
        L.append(f"| [{p.pair}]({p.pair}/report.md) | `{p.s_init}` → `{p.s_goal}` | {share} "
                 f"({p.desired}/{usable}) | {lab[p.sval_label]} | "
                 f"{'yes' if p.sval_allowed else 'no'} | {precision_cell(s.get('default'))} | "
                 f"{coverage_cell(s.get('default'))} | {precision_cell(s.get('paper'))} | "
                 f"{fresh} | {'FAILED: ' + '; '.join(p.problems) if p.problems else 'passed'} | "
                 f"{p.seconds:.1f} |")
    targets = sorted({p.safety["target"] for p in pairs
                      if p.safety and p.safety.get("target") is not None})
    L += ["", "Precision: the share of each pair's fresh releases (`fresh.parquet`, a seed "
              "never used for fitting) allowed by the default allowed/3 that landed "
              "desired (desired/allowed), with its Wilson 95 % interval; coverage: the "
              "share of the desired fresh releases it allows. The paper mode is "
              "`-c allowed_mode=paper` (any of Conditions 1-3). "
              + (f"Target precision of the default: {', '.join(f'{x:g}' for x in targets)}. "
                 if targets else "")
              + "\"none allowed\": no safe box reached the target on the calibration "
              "releases, so the default refuses every release of that pair.", "",
          "Check: the pair's own check, as `qsrsim run` makes it (sVal landed desired, "
          "every Condition-2 state desired, precision of the default at least the "
          "target); `qsrsim campaign` exits 3 when a pair failed it.", "",
          "Time per pair: description, fit, validation and report, plus its share of "
          "the simulation (all pairs' training, calibration and fresh chunks ran "
          "together)."]
    return "\n".join(L) + "\n"
