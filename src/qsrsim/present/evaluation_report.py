"""The files of ``qsrsim evaluate``: ``test_set.csv``, ``accuracy.csv``,
``accuracy.png``, ``accuracy.md``, ``validation.md`` and the summary it
prints.

The pipeline (:mod:`qsrsim.pipeline.evaluate`) computes an
``Evaluation``; the ``write_*`` functions here turn it into files, each
written atomically.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from qsrsim.core.params import AUG_BIN, BIN_MUL
from qsrsim.core.util import write_text_atomic
from qsrsim.present.plots import plot_accuracy
from qsrsim.present.tables import accuracy_csv, test_set_csv


def _best(summary, methods, size):
    means = [summary[(m.key, size)][0] for m in methods]
    valid = [v for v in means if v is not None]
    return max(valid) if valid else None


def accuracy_table_md(summary, methods, sizes) -> list[str]:
    head = "| method | " + " | ".join(f"N = {s}" for s in sizes) + " |"
    lines = [head, "|---|" + "---|" * len(sizes)]
    for m in methods:
        cells = []
        for s in sizes:
            mean, std, k, total = summary[(m.key, s)]
            if mean is None:
                cells.append("n/a")
                continue
            text = f"{100 * mean:.1f} ± {100 * std:.1f}"
            if k < total:
                text += f" ({k}/{total})"
            best = _best(summary, methods, s)
            cells.append(f"**{text}**" if best is not None and abs(mean - best) < 1e-12
                         else text)
        lines.append(f"| {m.label} (`{m.key}`) | " + " | ".join(cells) + " |")
    return lines


def summary_text(summary, methods, sizes) -> str:
    width = max(len(m.label) for m in methods) + 2
    lines = ["accuracy on the balanced test set, % (mean over seeds; * best per size)",
             " " * width + "".join(f"{s:>9}" for s in sizes)]
    for m in methods:
        cells = []
        for s in sizes:
            mean = summary[(m.key, s)][0]
            best = _best(summary, methods, s)
            if mean is None:
                cells.append(f"{'n/a':>9}")
            else:
                star = "*" if abs(mean - best) < 1e-12 else " "
                cells.append(f"{100 * mean:>8.1f}{star}")
        lines.append(f"{m.label:<{width}}" + "".join(cells))
    return "\n".join(lines)


def _pct(a: int, b: int) -> str:
    return f"{a}/{b} ({100 * a / b:.1f} %)" if b else f"{a}/{b}"


def validation_md(check, size: int) -> list[str]:
    """The simulated checks of a :class:`qsrsim.pipeline.validation.SimulatedCheck`."""
    text = {1: "**desired**", 0: "**undesired**", None: "unusable (simulation went wrong)"}
    return [
        f"N-Bins model (`bin_mul` {BIN_MUL}, `aug_bin` {AUG_BIN}) of the {size}-instance "
        "training set "
        "of seed 1; every state released in the updated model and labelled in ASP.", "",
        f"- Condition 1: sVal released: {text[check.sval_label]} "
        f"(the worst state: {text[check.worst_label]})",
        f"- Condition 2: {check.cond2_states} random states inside SValLim "
        f"(seed {check.seeds['condition2']}): "
        f"{_pct(check.cond2_desired, check.cond2_states)} desired, "
        f"{check.cond2_unusable} unusable (the paper: all desired)",
        f"- Condition 3 only: of {check.random_states} random states inside the limits "
        f"(seed {check.seeds['random']}, rounded to mm / mrad), {check.cond3_only} satisfy "
        f"Condition 3 but neither 1 nor 2; desired in simulation: "
        f"{_pct(check.cond3_only_desired, check.cond3_only)}",
        f"- for comparison: refused states (no condition) desired: "
        f"{_pct(check.refused_desired, check.refused)}; all random states desired: "
        f"{_pct(check.random_desired, check.random_states)}; "
        f"{check.cond1_or_2} random state(s) met Condition 1 or 2",
    ]


def evaluation_md(ev) -> str:
    """``accuracy.md`` of a :class:`qsrsim.pipeline.evaluate.Evaluation`."""
    scene, scoring, seeds, folds = ev.scene, ev.scoring, ev.seeds, ev.cv_folds
    t = ev.test
    biggest = ev.sizes[-1]
    L = [f"# qsrsim evaluate: {scene.name}", "",
         f"Accuracy of predicting the label of unseen releases of {scene.object1.name} over "
         f"{scene.object2.name} (the protocol of the paper's Fig. 10). Scene `{scene.path}`.",
         "", "## Data", "",
         f"- Test set: **{len(t.y)} instances, {int(np.sum(t.y == 1))} desired and "
         f"{int(np.sum(t.y == 0))} undesired**, the first of each class in a pool of "
         f"{t.pool} samples inside the step-2 limits ({t.pool_desired} desired, "
         f"{t.pool_undesired} undesired; `test.parquet`), seed {t.seed} (derived from the "
         f"scene name and the salt `{ev.test_salt}`; every training seed is 1..{seeds}). "
         f"Pool rows equal to a training row skipped: {t.excluded}; test rows equal to a "
         "training row: 0.",
         f"- Training: per seed k = 1..{seeds} one dataset (`train-seed<k>.parquet`); the "
         f"training set of size N is its first N labelled instances:"]
    for k, (n1, n0) in ev.train_counts.items():
        L.append(f"  - seed {k}: of {biggest}, {n1} desired and {n0} undesired")
    L += ["", "## Methods", "",
          f"Each method's parameters are chosen by a grid search with stratified "
          f"{folds}-fold cross-validation (shuffled, seed k; scoring `{scoring}`) on "
          "its training set only, then refitted on the whole training set. Fewer than "
          f"{folds} minority instances: as many folds as there are (at least 2), else "
          "not evaluable. StandardScaler precedes k-NN, the MLP and the SVM.", ""]
    L += ["| key | method | grid |", "|---|---|---|"]
    for m in ev.methods:
        grid = ", ".join(f"`{k}` in {list(v)}" for k, v in m.grid.items()) or \
            f"none: the paper's bin_mul {BIN_MUL}, aug_bin {AUG_BIN}"
        L.append(f"| `{m.key}` | {m.label} | {grid} |")
    L += ["", "## Accuracy on the balanced test set (%)", "",
          f"Mean ± sample standard deviation over {seeds} seed(s); best mean per size in "
          "bold; (k/K) when only k of K runs were evaluable.", ""]
    L += accuracy_table_md(ev.summary, ev.methods, ev.sizes)
    notes = sorted({f"`{r.method}` N = {r.size} seed {r.seed}: {r.note}"
                    for r in ev.rows if r.note})
    if notes:
        L += ["", "Notes:", ""] + [f"- {n}" for n in notes]
    L += ["", "![accuracy against training size](accuracy.png)", "",
          "Per run (method, size, seed): [accuracy.csv](accuracy.csv) with the chosen "
          "parameters."]
    if ev.check is not None:
        L += ["", "## Validation in simulation", ""] + validation_md(ev.check, biggest)
        L += ["", "Also in [validation.md](validation.md)."]
    s = ev.seconds
    L += ["", f"Times: data {s.get('data', 0):.1f} s, model selection "
              f"{s.get('models', 0):.1f} s, validation {s.get('validation', 0):.1f} s, "
              f"total {s.get('total', 0):.1f} s."]
    return "\n".join(L) + "\n"


def validation_page(ev) -> str:
    """``validation.md``: the simulated checks of an evaluation on their own."""
    return "\n".join([f"# qsrsim evaluate: {ev.scene.name}, validation in simulation", ""]
                     + validation_md(ev.check, ev.sizes[-1])) + "\n"


def write_test_set(path: Path, test_set) -> None:
    """``test_set.csv`` of a :class:`qsrsim.pipeline.evaluation_data.TestSet`."""
    write_text_atomic(path, test_set_csv(test_set))


def write_evaluation(ev) -> list[str]:
    """The tables, figure and pages of an evaluation, in ``ev.out``.

    Writes ``accuracy.csv``, ``accuracy.png``, ``validation.md`` (when the
    suggestion was checked) and ``accuracy.md``; returns their names.
    """
    out = Path(ev.out)
    files = ["accuracy.csv", "accuracy.md", "accuracy.png"]
    write_text_atomic(out / "accuracy.csv", accuracy_csv(ev.rows))
    plot_accuracy(ev.summary, ev.methods, ev.sizes, out / "accuracy.png",
                  f"{ev.scene.name}: balanced test set of {len(ev.test.y)} (mean ± std "
                  f"over {ev.seeds} seed{'s' if ev.seeds > 1 else ''})")
    if ev.check is not None:
        write_text_atomic(out / "validation.md", validation_page(ev))
        files.append("validation.md")
    write_text_atomic(out / "accuracy.md", evaluation_md(ev))
    return files
