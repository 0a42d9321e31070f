"""The robust sVal in the results: ASP facts beside ``sval/5`` and a JSON twin.

``qsrsim robustness --pick`` (and ``qsrsim run`` on a scene with
``[uncertainty]``) adds to ``RESULTS.lp`` one block of facts (A, O1, O2 =
action, object1, object2; integer units as ``sval/5``)::

    robust_sval(A,O1,O2,P,V).                 the robust sVal of parameter P
    success_permille(A,O1,O2,Which,Lo,Hi).    Wilson 95 % interval of the success
                                              rate under uncertainty, in permille
                                              (Lo rounded down, Hi up);
                                              Which = sval | robust_sval
    success_trials(A,O1,O2,Which,S,K).        S of K noisy releases were desired

and to ``RESULTS.json`` the key ``robust`` (SI values, the rates, and every
candidate tried).  Writing again replaces the block; fitting again (``qsrsim
fit``) writes results without it, as a new model has not been tried.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from qsrsim.core.errors import InputError
from qsrsim.core.params import PARAMETERS
from qsrsim.learn.asp_numbers import asp_term
from qsrsim.learn.result_files import read_results, sealed_json, twin_paths, write_atomic

BEGIN = "% --- robust sVal (qsrsim robustness --pick) ---"
END = "% --- end of robust sVal ---"


def robust_facts(result, robust: dict) -> str:
    """The block of facts for ``robust`` (the JSON form, see :func:`robust_json`)."""
    key = ",".join(asp_term(t) for t in (result.action, result.object1, result.object2))
    u = result.unit_scale
    lines = [BEGIN,
             f"% picked from {len(robust['candidates'])} candidates, "
             f"{robust['trials']} trials each (seed {robust['seed']}); rates from "
             f"{robust['trials']} fresh trials (seed {robust['seed'] + 1})"]
    lines.append(" ".join(f"robust_sval({key},{asp_term(p)},{int(round(v * u))})."
                          for p, v in zip(PARAMETERS, robust["robust_sval"])))
    for which in ("sval", "robust_sval"):
        s = robust["success"][which]
        lo, hi = math.floor(s["lower"] * 1000 + 1e-9), math.ceil(s["upper"] * 1000 - 1e-9)
        lines.append(f"success_permille({key},{which},{lo},{hi}). "
                     f"success_trials({key},{which},{s['successes']},{s['trials']}).")
    lines.append(END)
    return "\n".join(lines) + "\n"


def robust_json(pick) -> dict:
    """The JSON form of a :class:`qsrsim.pipeline.robustness.RobustPick`."""
    u = pick.unit_scale
    return {"robust_sval": [v / u for v in pick.robust_int],
            "sval": [v / u for v in pick.sval_int],
            "parameters": list(PARAMETERS),
            "picked": pick.pick.name, "margin": pick.pick.margin,
            "trials": pick.trials, "seed": pick.seed,
            "success": {"sval": pick.sval.as_json(), "robust_sval": pick.robust.as_json()},
            "candidates": [c.as_json(u) for c in pick.candidates]}


def _strip(text: str) -> str:
    start = text.find(BEGIN)
    if start < 0:
        return text
    end = text.find(END, start)
    end = len(text) if end < 0 else end + len(END) + 1
    return text[:start] + text[end:]


def add_robust(path, robust: dict) -> None:
    """Add (or replace) the robust sVal in ``RESULTS.lp`` and its JSON twin.

    Both files are replaced only once both are written; the JSON twin's
    content hash is that of the new pair.
    """
    result = read_results(path)
    lp, js = twin_paths(path)
    try:
        lp_text = lp.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{lp}: cannot read results ({exc.strerror})") from None
    doc = json.loads(js.read_text(encoding="utf-8"))
    doc["robust"] = robust
    lp_text = _strip(lp_text)
    if not lp_text.endswith("\n"):
        lp_text += "\n"
    lp_text += robust_facts(result, robust)
    write_atomic([(lp, lp_text), (js, sealed_json(lp_text, doc))])


def read_robust(path) -> dict | None:
    """The ``robust`` section of the results' JSON twin, or None."""
    _, js = twin_paths(Path(path))
    try:
        doc = json.loads(js.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    robust = doc.get("robust") if isinstance(doc, dict) else None
    return robust if isinstance(robust, dict) else None
