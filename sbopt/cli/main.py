"""The ``sbopt`` command: one CLI with subcommands over the library API.

One module per command group (:mod:`sbopt.cli.span_commands`, :mod:`sbopt.cli.placement_commands`,
:mod:`sbopt.cli.run_commands`, :mod:`sbopt.cli.service_commands`), each registering its
subcommands. Exit status: 0 success, 2 bad input (file, key, value or option; nothing is
written), 1 a computation that failed (e.g. a damping fixed point that did not converge).
"""

from __future__ import annotations

import argparse
import sys

from sbopt import __version__
from sbopt.cli import (catalogue_commands, placement_commands, run_commands,
                       service_commands, span_commands)
from sbopt.cli.common import UsageError
from sbopt.io.span_file import SpanFileError
from sbopt.physics.span_model.response import NonConvergenceError

__all__ = ["main", "build_parser"]


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="sbopt", description="Stockbridge damper placement: "
                                "exact span model, optimisation and reports.")
    p.add_argument("--version", action="version", version=f"sbopt {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    for group in (span_commands, placement_commands, run_commands, service_commands,
                  catalogue_commands):
        group.register(sub)
    return p


def _show_warning(message, category, filename, lineno, file=None, line=None):
    print(f"warning: {message}", file=sys.stderr)


def main(argv=None) -> int:
    import warnings

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            return args.run(args)
    except SpanFileError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except UsageError as exc:
        print(f"sbopt {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # an output that cannot be written (or an input gone meanwhile)
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"error: {where}{exc.strerror or exc}; choose a location you can write to",
              file=sys.stderr)
        return 2
    except (NonConvergenceError, FloatingPointError, RuntimeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
