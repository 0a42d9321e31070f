"""One batch of simulated releases labelled in ASP, in one grounding.

Every final state (and start) goes in as a compact ``measured/23`` fact
through clingo's backend; ``labels.lp`` and ``start.lp`` decide each
instance's label and whether its start matches S_init, and
``show/batch_rows.lp`` shows one row term per instance.  Python reads the
rows back; it decides nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import clingo
import numpy as np

from qsrsim.core import asp
from qsrsim.core.params import ASPECTS, DEFAULT_LABEL_ASPECTS
from qsrsim.describe import schema
from qsrsim.describe.example import holds_by_state
from qsrsim.describe.vocabulary import BATCH_FILES, COMPACT_TUPLE_FILES, LABEL_FILES
from qsrsim.sample.kept import kept_goal_facts
from qsrsim.world.scene import Scene


@dataclass
class Simulated:
    """One release simulated in a worker.

    facts : measurement facts of the final state (and the start) as ASP
        text, or None; for a plan step the ``kept_holds/4``
        facts of the objects earlier releases left
    compact : the compact measurements (``schema.measured_values``) of the
        final state and of the start, ``(final, initial)``, or None; the
        workers give these (labelled through clingo's backend, no text)
    Both None when the simulation went wrong (``reason`` says how).
    """

    instance: int
    reason: str
    steps: int
    settled: bool
    facts: str | None = None
    compact: tuple | None = None
    #: the state released when the drawn one penetrated a solid (redrawn)
    state: np.ndarray | None = None
    #: how many times the start was drawn again (0: the drawn state)
    redraws: int = 0


def label_facts(scene: Scene, results: list[Simulated]) -> str:
    """The ASP input of one batch: instances and their final states.

    The instances are written as ranges (``instance(0..24;26..499).``);
    the states are the results' text (:func:`label_symbols` gives those
    of the results' compact measurements).
    """
    done = [(r.instance, r.facts) for r in results if not r.reason]
    parts = [_instance_ranges([i for i, _ in done])]
    parts += [facts for _, facts in done if facts]
    if tuple(scene.label_aspects) != DEFAULT_LABEL_ASPECTS:  # the scene's own replace the defaults
        parts += [f"user_label_aspect({a}).\n" for a in scene.label_aspects]
    if getattr(scene, "placed", ()):  # a plan step: earlier objects' goal atoms
        parts.append(kept_goal_facts(scene))
    return "".join(parts)


def label_symbols(results: list[Simulated]) -> list:
    """The facts ``measured/23`` of final(I) and initial(I) of the results
    with compact measurements, as clingo symbols (see :func:`label_facts`)."""
    states = []
    for r in results:
        if not r.reason and r.compact is not None:
            final, initial = r.compact
            states.append(("final", r.instance, final))
            if initial is not None:
                states.append(("initial", r.instance, initial))
    return schema.measured_symbols(states)


def consecutive_runs(indices: list[int]) -> list[tuple[int, int]]:
    """Maximal runs of consecutive integers in sorted ``indices``: (first, last)."""
    runs = []
    for i in indices:
        if runs and i == runs[-1][1] + 1:
            runs[-1] = (runs[-1][0], i)
        else:
            runs.append((i, i))
    return runs


def _instance_ranges(indices: list[int]) -> str:
    """``instance/1`` facts for ``indices`` as one pooled fact of ranges."""
    if not indices:
        return ""
    return "instance(" + ";".join(f"{a}..{b}" if a != b else f"{a}"
                                  for a, b in consecutive_runs(indices)) + ").\n"


def label_batch(scene: Scene, base_facts: str, results: list[Simulated]) -> dict[int, dict]:
    """Label a batch in one grounding: {index: {"label": 0|1, "p1".."p5": text}}.

    An aspect with several predicates (possible only with odd constants)
    reports the greatest in clingo's symbol order, as a sorted listing of
    the holds/3 atoms would last.
    """
    # a scene's own rules may read the tuples of the compact states too
    files = BATCH_FILES + (COMPACT_TUPLE_FILES if scene.logic else [])
    # the output is that of logic/show/batch_rows.lp: (I, (L, P1..P5), M)
    # per instance, else (I, L, 0), (I, A, P) and (I, start, M)
    symbols = asp.solve(asp.encoding_paths(files, scene.logic),
                        base_facts + label_facts(scene, results), scene.consts,
                        sort=False, symbols=label_symbols(results))
    out: dict[int, dict] = {}
    # the text "(L,P1,..,P5),M" of a row and its start -> {"label": L,
    # "p1": ..., "p5": ...[, "start_match"]}: one clingo call (str) per
    # shown term, the row decoded once per outcome
    decoded: dict[str, tuple[dict, object]] = {}   # ... and the row symbol
    rows: dict[int, object] = {}    # instance -> its (first) row symbol
    others: list[tuple[int, list]] = []
    starts: dict[int, int] = {}     # instance -> start_match (1 | 0), shown apart
    for sym in symbols:
        text = str(sym)
        if not text.startswith("("):    # shown by a scene's own logic file
            continue
        comma = text.find(",")
        known = decoded.get(text[comma + 1:-1]) if comma > 0 else None
        if known is not None:
            i = int(text[1:comma])
            if i not in rows:
                out[i], rows[i] = dict(known[0]), known[1]
            else:                       # a further row of the same instance
                others.append((i, sym.arguments))
            continue
        args = sym.arguments
        if not args or args[0].type != clingo.SymbolType.Number:
            continue                    # a scene's own tuple
        i = args[0].number
        if len(args) == 3:
            if _is_row(args[1]):
                decoded[text[comma + 1:-1]] = known = (_decode_row(args[1], args[2]), args[1])
                if i not in rows:
                    out[i], rows[i] = dict(known[0]), known[1]
                else:
                    others.append((i, args))
                continue
            if args[1].type == clingo.SymbolType.Function and args[1].name == "start":
                starts[i] = min(starts.get(i, 1), args[2].number)
                continue
        others.append((i, args))
    if others:                      # several rows of one state, or no row
        best: dict[tuple[int, str], object] = {}
        for i, row in rows.items():
            best.update(((i, a), p) for a, p in zip(ASPECTS, row.arguments[1:]))
        for i, args in others:
            entry = out.setdefault(i, {})
            if _is_row(args[1]):     # a further row
                label_, *preds = args[1].arguments
                entry["label"] = label_.number
                pairs = list(zip(ASPECTS, preds))
            elif args[2].type == clingo.SymbolType.Number:   # (I, L, 0)
                entry["label"] = args[1].number
                pairs = []
            else:                    # (I, A, P)
                pairs = [(str(args[1]), args[2])]
            for aspect, pred in pairs:
                old = best.get((i, aspect))
                if old is None or old < pred:
                    best[i, aspect] = pred
                    entry[aspect] = str(pred)
    for i, m in starts.items():
        if i in out:
            out[i]["start_match"] = bool(m)
    return out


def _is_row(sym) -> bool:
    """Whether a shown term's second argument is a row (L, P1, ..., P5)."""
    return (sym.type == clingo.SymbolType.Function and sym.name == ""
            and len(sym.arguments) == 1 + len(ASPECTS))


def _decode_row(row, match) -> dict:
    label_, *preds = row.arguments
    out = {"label": label_.number, **{a: str(p) for a, p in zip(ASPECTS, preds)}}
    if match.type == clingo.SymbolType.Number:      # else none: no start given
        out["start_match"] = bool(match.number)
    return out


class Described(NamedTuple):
    """A finished rollout described in ASP: holds of its initial and final
    state ({aspect: predicate}) and its label (None when unusable)."""

    initial: dict
    final: dict
    label: int | None


def describe_rollouts(scene: Scene, description, rollouts) -> list[Described]:
    """Describe and label finished rollouts (outside a dataset) in one grounding.

    Returns, per rollout, (initial-state holds, final-state holds, label);
    the label is None for a rollout whose simulation went wrong.
    """
    model = description.model
    results = [Simulated(i, r.reason, r.steps, r.settled,
                         schema.state_facts(schema.term_final(i), model, r.final)
                         if r.ok else None)
               for i, r in enumerate(rollouts)]
    parts = [description.label_base(), label_facts(scene, results)]
    parts += [schema.state_facts(schema.term_initial(i), model, r.initial)
              for i, r in enumerate(rollouts)]
    symbols = asp.solve(asp.encoding_paths(LABEL_FILES, scene.logic), "".join(parts), scene.consts)
    holds = holds_by_state(symbols)
    labels = {s.arguments[0].number: s.arguments[1].number for s in asp.atoms(symbols, "label", 2)}
    return [Described(holds.get(schema.term_initial(i), {}), holds.get(schema.term_final(i), {}),
                      labels.get(i) if r.ok else None) for i, r in enumerate(rollouts)]
