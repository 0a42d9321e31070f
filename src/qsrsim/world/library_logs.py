"""Log quieting of the libraries that read model files (trimesh, yourdfpy).

qsrsim reports what matters about a model file as its own one-line
errors and warnings; the parsers' own log records stay off the terminal.
"""

from __future__ import annotations

import logging

#: loggers of the model-file libraries: their parser messages ("Unsupported
#: version '0.0' ... Using different parsing approach.", a missing
#: material) say nothing a user of qsrsim can act on, and qsrsim reports
#: what matters about a model as its own one-line errors and warnings
LIBRARY_LOGGERS = ("yourdfpy", "trimesh", "lxml")


def quiet_libraries() -> None:
    """Keep the log output of the model-file libraries off the terminal."""
    for name in LIBRARY_LOGGERS:
        logger = logging.getLogger(name)
        if not logger.handlers:
            logger.addHandler(logging.NullHandler())
        logger.propagate = False
