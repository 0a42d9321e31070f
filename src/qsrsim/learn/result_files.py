"""Result files: ``RESULTS.lp`` and its JSON twin, written together and
read back.

A result (:class:`~qsrsim.learn.result_format.NBinsResult`) is always
written as a pair: the ASP facts and the JSON twin beside them
(:func:`twin_paths`).  Each file goes to a temporary file first and
replaces its old one only once both are written (:func:`write_atomic`), so
an existing result is never half overwritten.  Reading goes through the
JSON twin, which holds the exact integer-unit model.

The JSON twin carries the content hash of the pair (key
``qsrsim_sha256``, :func:`results_hash`): the ``.lp`` file's bytes and the
JSON table without that key.  :func:`read_results` refuses a pair whose
hash does not match (either file edited or damaged); results written
before the hash existed, without the key, are read as they are.
"""

from __future__ import annotations

import hashlib
import json
from contextlib import ExitStack
from pathlib import Path

from qsrsim.core.errors import InputError
from qsrsim.core.util import atomic_output
from qsrsim.learn.result_format import NBinsResult

__all__ = ["twin_paths", "write_atomic", "write_fitted_model", "write_result", "read_results",
           "results_hash", "sealed_json", "HASH_KEY"]

#: the JSON twin's key of the pair's content hash
HASH_KEY = "qsrsim_sha256"


def twin_paths(path) -> tuple[Path, Path]:
    """``(RESULTS.lp, RESULTS.json)`` for a path given with either suffix."""
    path = Path(path)
    if path.suffix == ".json":
        return path.with_suffix(".lp"), path
    return path, path.with_suffix(".json")


def write_atomic(pairs: list[tuple[Path, str]]) -> None:
    """Write every (path, text); each file replaces its old one only once
    all of them are written."""
    with ExitStack() as stack:
        tmps = [stack.enter_context(atomic_output(path, "results")) for path, _ in pairs]
        for tmp, (_, text) in zip(tmps, pairs):
            tmp.write_bytes(text.encode("utf-8"))


def results_hash(lp_bytes: bytes, doc: dict) -> str:
    """The content hash of a results pair (SHA-256, hex): the digest of
    the ``.lp`` file's bytes, then the JSON twin's table ``doc`` without
    :data:`HASH_KEY` as canonical JSON (sorted keys, no spaces), so that
    either file changed changes it."""
    body = {k: v for k, v in doc.items() if k != HASH_KEY}
    h = hashlib.sha256(hashlib.sha256(lp_bytes).digest())
    h.update(json.dumps(body, sort_keys=True, separators=(",", ":")).encode())
    return h.hexdigest()


def sealed_json(lp_text: str, doc: dict) -> str:
    """The JSON twin's text of ``doc`` with the content hash of the pair
    it makes with the ``.lp`` text ``lp_text`` (the last key)."""
    body = {k: v for k, v in doc.items() if k != HASH_KEY}
    body[HASH_KEY] = results_hash(lp_text.encode("utf-8"), body)
    return json.dumps(body, indent=1) + "\n"


def write_fitted_model(model, names, action, object1, object2, path_lp,
                       bin_mul=None, aug_bin=None, safe=None, safety=None) -> NBinsResult:
    """Make the result of a fitted N-Bins model and write its files
    (``RESULTS.lp`` and the JSON twin), as :func:`write_result` does.

    Parameters
    ----------
    model : NBinsClassifier
        Fitted on values in integer units (SI x 1000).
    names : sequence of str
        Parameter names of the model's columns.
    action, object1, object2 : str
        Key of the facts.
    path_lp : path
        Where the facts go; the JSON twin is the same path with ``.json``.
    bin_mul, aug_bin : optional
        The model's hyper-parameters to record (default: the model's own).
    safe : SafeBoxes, optional
        The box model of the default ``allowed/3``.
    safety : dict, optional
        Measured precision and coverage on fresh releases.

    Returns
    -------
    NBinsResult

    Raises
    ------
    InputError
        When a file cannot be written (nothing existing is replaced then).
    """
    result = NBinsResult.from_model(model, names, action, object1, object2,
                                    bin_mul=bin_mul, aug_bin=aug_bin, safe=safe)
    result.safety = safety
    return write_result(result, path_lp)


def write_result(result: NBinsResult, path_lp) -> NBinsResult:
    """Write ``RESULTS.lp`` and its JSON twin of ``result`` (atomically)."""
    lp, js = twin_paths(path_lp)
    lp_text = result.to_asp()
    write_atomic([(lp, lp_text), (js, sealed_json(lp_text, json.loads(result.to_json())))])
    return result


def read_results(path) -> NBinsResult:
    """Read results from ``RESULTS.lp`` or ``RESULTS.json`` (via the JSON twin).

    Raises
    ------
    InputError
        Naming the file when it is missing, not a results file, or when
        the pair's content hash does not match (:func:`check_pair`).
    """
    lp, js = twin_paths(path)
    try:
        text = js.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{js}: no such results file (the JSON twin of {path})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{js}: cannot read results ({exc})") from None
    try:
        result = NBinsResult.from_json(text)
    except (ValueError, TypeError, KeyError, RecursionError) as exc:
        raise InputError(f"{js}: not a qsrsim results file ({exc})") from None
    check_pair(lp, js, json.loads(text))
    return result


def check_pair(lp: Path, js: Path, doc: dict) -> None:
    """InputError naming the files when the content hash of ``js`` (its
    table ``doc``) does not match ``lp`` and ``doc``; nothing is checked
    for results written without a hash."""
    want = doc.get(HASH_KEY)
    if want is None:
        return
    try:
        lp_bytes = lp.read_bytes()
    except OSError as exc:
        raise InputError(f"{lp}: cannot read it to check the content hash of {js.name} "
                         f"({exc.strerror})") from None
    if results_hash(lp_bytes, doc) != want:
        raise InputError(f"{js}: its content hash does not match {lp.name} and {js.name} "
                         "(one of them was edited or damaged after qsrsim wrote them); "
                         "refusing them (write them again with qsrsim fit, run or certify)")
