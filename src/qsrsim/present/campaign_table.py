"""The page of a campaign, ``campaign.md``: one row per pair.

:func:`campaign_md` turns a catalog and its pairs' outcomes (any objects
with the fields of :class:`qsrsim.pipeline.campaign.PairOutcome`, their
``safety`` as :func:`qsrsim.pipeline.campaign.safety_figures` gives it)
into Markdown.
"""

from __future__ import annotations


def precision_cell(f: dict | None) -> str:
    """One rule's precision as a table cell: value, hits/allowed, Wilson 95 %."""
    if f is None:
        return "not measured"
    if not f["allowed"]:
        return "none allowed"
    return (f"{f['precision']:.3f} ({f['allowed_desired']}/{f['allowed']}) "
            f"[{f['precision_lower']:.3f}, {f['precision_upper']:.3f}]")


def coverage_cell(f: dict | None) -> str:
    """One rule's coverage as a table cell: value and hits/desired."""
    if f is None or f.get("coverage") is None:
        return "-"
    return f"{f['coverage']:.3f} ({f['allowed_desired']}/{f['desired']})"


def campaign_md(catalog, pairs: list) -> str:
    """``campaign.md`` of ``catalog`` (its path, n and seed) and its pairs' outcomes."""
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
