"""Result files: ``RESULTS.lp`` and its JSON twin, written together and
read back.

A result (:class:`~qsrsim.learn.result_format.NBinsResult`) is always
written as a pair: the ASP facts and the JSON twin beside them
(:func:`twin_paths`).  Each file goes to a temporary file first and
replaces its old one only once both are written (:func:`write_atomic`), so
an existing result is never half overwritten.  Reading goes through the
JSON twin, which holds the exact integer-unit model.
"""

from __future__ import annotations

from contextlib import ExitStack
from pathlib import Path

from qsrsim.core.errors import InputError
from qsrsim.core.util import atomic_output
from qsrsim.learn.result_format import NBinsResult

__all__ = ["twin_paths", "write_atomic", "write_fitted_model", "write_result", "read_results"]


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
            tmp.write_text(text, encoding="utf-8")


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
    write_atomic([(lp, result.to_asp()), (js, result.to_json())])
    return result


def read_results(path) -> NBinsResult:
    """Read results from ``RESULTS.lp`` or ``RESULTS.json`` (via the JSON twin).

    Raises
    ------
    InputError
        Naming the file when it is missing or not a results file.
    """
    _, js = twin_paths(path)
    try:
        text = js.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{js}: no such results file (the JSON twin of {path})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{js}: cannot read results ({exc})") from None
    try:
        return NBinsResult.from_json(text)
    except (ValueError, TypeError, KeyError) as exc:
        raise InputError(f"{js}: not a qsrsim results file ({exc})") from None
