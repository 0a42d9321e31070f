"""Errors that the command line turns into exit status 2."""

from __future__ import annotations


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
