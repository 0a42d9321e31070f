"""The ``qsrsim`` command line: one sub-command per step of the approach."""

from __future__ import annotations

import argparse
import importlib
import sys
import traceback
import warnings

from qsrsim import __version__
from qsrsim.commands import VERBS
from qsrsim.core.errors import InputError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="qsrsim",
        description="Learn safe releases of an object from one example "
                    "simulation, and tell planners which releases are allowed.")
    parser.add_argument("--version", action="version",
                        version=f"qsrsim {__version__}")
    sub = parser.add_subparsers(dest="verb", metavar="VERB")
    sub.required = True
    for verb in VERBS:
        try:
            module = importlib.import_module(f"qsrsim.commands.{verb}")
        except ModuleNotFoundError as exc:
            if exc.name == f"qsrsim.commands.{verb}":
                continue  # verb not built yet
            raise
        p = sub.add_parser(verb, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    """Warnings (e.g. a mesh used through its convex hull) as one line each."""
    print(f"qsrsim: warning: {message}", file=sys.stderr if file is None else file)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    warnings.showwarning = _one_line_warning
    try:
        return int(args._run(args) or 0)
    except InputError as exc:
        print(f"qsrsim {args.verb}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"qsrsim {args.verb}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except Exception:  # an internal error: a bug worth a traceback
        traceback.print_exc()
        print(f"qsrsim {args.verb}: internal error (exit 1)", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
