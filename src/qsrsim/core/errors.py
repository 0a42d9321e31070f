"""Errors that the command line turns into exit status 2, and the warning of
a damaged cache entry."""

from __future__ import annotations

import warnings


class InputError(Exception):
    """Bad user input: a scene file, dataset, argument or ``.lp`` file.

    The message names what is wrong and where; the CLI prints it on one line
    and exits with status 2, without a traceback.
    """


class SceneError(InputError):
    """A scene file that cannot be used: names the file and the key."""

    def __init__(self, path, key: str | None, problem: str):
        self.path = str(path)
        self.key = key
        self.problem = problem
        where = f"{self.path}: {key}" if key else self.path
        super().__init__(f"{where}: {problem}")


class CacheWarning(UserWarning):
    """A cache entry or resumable output that is truncated, damaged or of
    another version: it is computed again, never trusted.  The command
    line prints it as one ``qsrsim: warning:`` line."""


def warn_cache(path, what: str, then: str) -> None:
    """One :class:`CacheWarning` line, ``PATH: WHAT; THEN`` (e.g. ``damaged
    (not JSON); the pair is learnt again``).  Issued from this one place, so
    the same entry found twice in one process is shown once."""
    warnings.warn(f"{path}: {what}; {then}", CacheWarning, stacklevel=1)


def why(exc: BaseException) -> str:
    """A short reason for a damaged entry: the error's own words, on one line."""
    text = getattr(exc, "strerror", None) or " ".join(str(exc).split())
    return (text or exc.__class__.__name__)[:160]
