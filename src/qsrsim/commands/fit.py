"""``qsrsim fit DATA -o RESULTS.lp``: step 3, N-Bins on a labelled dataset.

Reads the labelled rows and the step-2 limits of a dataset, fits
:class:`qsrsim.learn.nbins.NBinsClassifier` in integer units (SI x 1000), prints
per parameter the weight, number of bins, sVal, SValLim and the worst
value (SI units), and writes the ASP facts ``RESULTS.lp`` with the JSON
twin ``RESULTS.json`` (each written to a temporary file, then renamed, so
an existing result is never half overwritten).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from qsrsim.commands import share_arg
from qsrsim.core.errors import InputError
from qsrsim.core.params import AUG_BIN, BIN_MUL, PARAMETERS, UNIT_SCALE
from qsrsim.core.util import output_lock, refuse_overwriting_inputs

HELP = "step 3: fit N-Bins on a labelled dataset; write sVal, SValLim, worst as ASP facts"


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive number: {text!r}")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer: {text!r}")
    return value


def add_arguments(parser) -> None:
    parser.add_argument("data", metavar="DATA", type=Path,
                        help="labelled dataset (Parquet) written by `qsrsim label`")
    parser.add_argument("-o", "--output", metavar="RESULTS.lp", type=Path, required=True,
                        help="ASP facts to write; the JSON twin gets the suffix .json")
    parser.add_argument("--bin-mul", type=_positive_float, default=BIN_MUL,
                        help=f"binMul of the paper (default {BIN_MUL})")
    parser.add_argument("--aug-bin", type=_positive_int, default=AUG_BIN,
                        help=f"augBin of the paper (default {AUG_BIN})")
    parser.add_argument("--calibration", metavar="DATA", type=Path, default=None,
                        help="labelled releases of another seed (Parquet, same scene) on "
                             "which the default allowed/3 is calibrated; without it every "
                             "third training row (instance %% 3 == 0) is split off for it")
    parser.add_argument("--precision", type=share_arg, default=0.99, metavar="P",
                        help="target precision of the default allowed/3 (default 0.99); the "
                             "calibration data must give a one-sided 95 %% lower bound of "
                             "1 - (1 - P)/2 (0.995 for 0.99)")


def _fmt(v: float) -> str:
    # Bin centres of a range symmetric about 0 come out as ~1e-17: show 0.
    return f"{0.0 if abs(v) < 1e-12 else v:.4g}"


def format_table(result) -> str:
    """The per-parameter table, in SI units."""
    from qsrsim.learn.asp_numbers import si_unit  # deferred: start-up time

    u = float(result.unit_scale)
    header = ("param", "unit", "weight", "rank", "bins", "sVal", "SValLim", "worst")
    rows = []
    for f, name in enumerate(result.parameters):
        lo, hi = result.sval_limits[f]
        rows.append((name, si_unit(name), f"{result.weights[f]:.4f}", str(result.ranks[f]),
                     str(result.n_bins[f]), _fmt(result.sval[f] / u),
                     f"[{_fmt(lo / u)}, {_fmt(hi / u)}]", _fmt(result.worst[f] / u)))
    widths = [max(len(r[i]) for r in rows + [header]) for i in range(len(header))]

    def line(r):
        return "  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip()

    out = [line(header), line(tuple("-" * w for w in widths))]
    out += [line(r) for r in rows]
    return "\n".join(out)


def _refuse_region_data(path, data, what: str) -> None:
    """A dataset drawn inside a candidate region is no sample of the limits:
    it certifies its own region (``qsrsim certify``) and nothing else."""
    region = (data.meta or {}).get("region")
    if region:
        raise InputError(f"{what} {path}: its releases were drawn inside candidate region "
                         f"{region} ({data.meta.get('drawn_for', 'certify')}), not over the "
                         "limits; it can only certify that region (qsrsim certify)")


def run(args) -> int:
    import numpy as np  # deferred: start-up time (the CLI parser stays cheap)

    from qsrsim.learn.result_files import twin_paths, write_fitted_model  # deferred: start-up
    from qsrsim.pipeline.fitting import fit_safe, fit_training  # deferred: start-up time
    from qsrsim.sample.dataset import load_training  # deferred: start-up time

    lp, js = twin_paths(args.output)
    refuse_overwriting_inputs([("-o", lp), ("-o (JSON twin)", js)], [("DATA", args.data)])
    data = load_training(args.data)
    _refuse_region_data(args.data, data, "DATA")
    cal = None
    if args.calibration is not None:
        refuse_overwriting_inputs([("-o", lp), ("-o (JSON twin)", js)],
                                  [("--calibration", args.calibration)])
        cal = load_training(args.calibration)
        _refuse_region_data(args.calibration, cal, "--calibration")
        if (cal.action, cal.object1, cal.object2) != (data.action, data.object1, data.object2):
            raise InputError(f"{args.calibration}: calibration data of "
                             f"{cal.action}({cal.object1}, {cal.object2}), training data of "
                             f"{data.action}({data.object1}, {data.object2})")
        if cal.meta.get("seed") == data.meta.get("seed") and \
                cal.meta.get("scene_hash", 1) == data.meta.get("scene_hash", 2):
            raise InputError(f"{args.calibration}: same seed as the training data; "
                             "calibration needs releases the model was not fitted on")
    if not lp.parent.is_dir():
        raise InputError(f"{lp}: output folder {lp.parent} does not exist")
    model = fit_training(data, args.bin_mul, args.aug_bin, source=args.data)
    safe = fit_safe(data, cal, args.precision, source=args.data,
                    calibration_source=args.calibration)
    with output_lock(lp, "-o"):
        result = write_fitted_model(model, PARAMETERS, data.action, data.object1,
                                    data.object2, lp, safe=safe)
    n0, n1 = (int(c) for c in model.class_counts_)
    print(f"N-Bins for {data.action}({data.object1}, {data.object2}): "
          f"{n0 + n1} instances, {n1} desired, {n0} undesired; "
          f"binMul {args.bin_mul:g}, augBin {args.aug_bin}")
    print(format_table(result))
    acc = float(np.mean(model.predict(data.X * UNIT_SCALE) == data.y))
    print(f"training accuracy {acc:.3f}")
    c = safe.calibration
    print(f"default allowed/3: {int(safe.safe.sum())} of {len(safe.boxes)} boxes safe at "
          f"target precision {args.precision:g}; calibration ({c['source']}): "
          f"{c['allowed']} of {c['n']} in safe boxes, {c['desired']} desired, one-sided "
          f"95 % lower bound {c['lower']:.4f} (aim {c.get('aim', args.precision):g})"
          + ("" if not safe.touchdown else ", boxes also bound the touchdown point"
             + (" and its margin inside object2's outline" if safe.touchdown.get("edges")
                else "")
            + (" and its clearance from the clutter" if safe.touchdown.get("clutter")
                else ""))
          + ("" if safe.threshold_permille is not None else
             " -- no box reached the aim: the default allowed/3 allows nothing"))
    print(f"wrote {lp} and {js}")
    return 0
