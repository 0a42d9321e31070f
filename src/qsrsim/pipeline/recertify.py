"""``qsrsim certify``: the candidate region of existing results certified
again with releases drawn inside it (:func:`certify_results`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from qsrsim.core.errors import InputError
from qsrsim.core.params import UNIT_SCALE
from qsrsim.core.util import output_lock, refuse_overwriting_inputs
from qsrsim.describe.example import describe
from qsrsim.learn import certify as cert
from qsrsim.learn.box_fit import int_limits
from qsrsim.learn.boxes import SafeBoxes
from qsrsim.learn.result_files import twin_paths, write_result
from qsrsim.pipeline.stages import check_drawn_for, label_region, nothing_line, record_certification
from qsrsim.sample.dataset import TrainingData
from qsrsim.sample.limits import compute_limits
from qsrsim.sample.sampling import Sampling


def region_dataset_path(out_lp: Path) -> Path:
    """Where ``qsrsim certify -o NEW.lp`` keeps its in-region releases:
    ``NEW.certify.parquet``."""
    out_lp = Path(out_lp)
    return out_lp.with_name(out_lp.stem + ".certify.parquet")


def finish_certification(sb: SafeBoxes, rank, prediction: dict, cal: TrainingData,
                         target: float, attempts: int, source: str) -> SafeBoxes:
    """Test the region on its in-region releases ``cal``; the certified model."""
    check_drawn_for(cal, sb, rank, source)
    Xc, yc = cert.usable_ints([cal])
    c = cert.certify_boxes(sb, rank, Xc, yc, prediction["start"], target,
                           attempts=attempts, source=source)
    return record_certification(sb, rank, prediction, c, len(yc), target)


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
    lp, js = twin_paths(out_lp)
    in_lp, in_js = twin_paths(results_path)
    data_path = region_dataset_path(lp)
    refuse_overwriting_inputs([("-o", lp), ("-o (JSON twin)", js),
                               ("the in-region dataset", data_path)],
                              [("RESULTS", in_lp), ("RESULTS (JSON twin)", in_js),
                               *scene.input_files])
    sb, proposal = _candidate_region(result, results_path, scene, lp)
    d = describe(scene)
    limits = compute_limits(d)
    lim = int_limits(limits.si * UNIT_SCALE).tolist()
    if lim != [list(map(int, r)) for r in sb.limits]:
        raise InputError(f"{scene.path}: its step-2 limits differ from those of "
                         f"{results_path} (another scene, vocabulary or constants)")
    rank = np.asarray(sb.rank, dtype=np.int64)
    history, attempts = _attempts(sb, rank, results_path, fresh)
    mass = np.asarray(proposal.get("box_mass") or [], dtype=float)
    region = cert.Region(sb, rank)
    if mass.size == len(sb.boxes):      # the test plan for these M draws
        proposal["start"] = cert.start_prefix(mass[region.order], n, target,
                                              share=float(proposal.get("start_share") or 0.0))
    draw = cert.region_sampler(limits.sample, region, cert.STREAM_CERTIFY, UNIT_SCALE)
    with output_lock(lp, "-o"):
        cal = label_region(scene, d, limits, region, draw, n, seed, data_path, "certify",
                           Sampling(jobs, executor=executor, progress=progress, fresh=fresh))
        sb = finish_certification(sb, rank, proposal, cal, target, attempts=attempts,
                                  source=f"{data_path.name}, seed {seed}")
        sb.certification["history"] = history
        result.safe = sb.to_dict()
        result.safety = None        # measured on other releases: never carried over stale
        write_result(result, lp)
    _report(sb.certification, rank, target, attempts, log)
    log(f"wrote {lp}, {js} and {data_path} ({len(cal.y)} usable releases in the region)")
    return result


def _candidate_region(result, results_path: Path, scene, lp: Path) -> tuple[SafeBoxes, dict]:
    """The box model of ``result`` and its proposal, refused (InputError)
    without a candidate region, for another scene, or with no folder for
    the output ``lp``."""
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
    return sb, proposal


def _attempts(sb: SafeBoxes, rank, results_path: Path, fresh: bool) -> tuple[list, int]:
    """The region's certification history (the earlier certification
    appended) and this attempt's number; a region whose certification
    failed is refused (InputError) unless ``fresh``."""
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
    return history, len(mine) + 1


def _report(c: dict, rank, target: float, attempts: int, log) -> None:
    """The line that says what the certification found."""
    if c["prefix"]:
        log(f"certified {c['prefix']} of {int((rank > 0).sum())} candidate boxes at target "
            f"{target:g}: {c['certified_draws']} releases, "
            f"{c['certified_draws'] - c['certified_desired']} failures, exact lower bound "
            f"{c['lower']:.4f} at level {c['alpha']:.4g} (attempt {attempts})")
    else:
        log(nothing_line(c, target))
