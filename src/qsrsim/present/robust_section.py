"""The report section of the robust sVal (``report.md`` of ``qsrsim run``)."""

from __future__ import annotations

from qsrsim.core.params import PARAMETERS


def robust_md(robust: dict) -> str:
    """Markdown: sVal and the robust sVal, with their success rates."""
    k, seed = robust["trials"], robust["seed"]
    rows = []
    for name, which in (("sVal (the paper's)", "sval"), ("robust sVal", "robust_sval")):
        s = robust["success"][which]
        state = ", ".join(f"{p}={s['state'][p]:.4g}" for p in PARAMETERS)
        rows.append(f"| {name} | {s['successes']}/{s['trials']} | {s['rate']:.3f} | "
                    f"[{s['lower']:.3f}, {s['upper']:.3f}] | {state} |")
    tried = [c for c in robust["candidates"] if "trials" in c]
    L = ["", "## Robustness under the scene's uncertainty", "",
         f"Each state released {k} times with the execution noise of "
         "`[uncertainty.noise]` and physics drawn from `[uncertainty]` "
         f"(fresh draws, seed {seed + 1}); a trial succeeds when it lands desired.", "",
         "| state | desired | rate | Wilson 95 % | release |", "|---|---|---|---|---|", *rows,
         "", f"The robust sVal (`robust_sval/5` in nbins.lp) is candidate "
             f"`{robust['picked']}` of {len(robust['candidates'])} ({len(tried)} allowed, "
             f"inside the limits and matching S_init, each tried {k} times with seed "
             f"{seed}): the highest Wilson lower bound, and among the candidates level "
             f"with it the largest margin to a limit or a refused state "
             f"({robust['margin']:.3f} of a parameter's range). `states.png` shows it "
             "on the right.", ""]
    return "\n".join(L) + "\n"
