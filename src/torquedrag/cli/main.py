"""Command line: ``torquedrag solve|cosim|sweep|calibrate|replay|replay-many ...``.

Exit codes (docs/cli.md): 0 ok; 2 bad input or an output that cannot be written (one line on
stderr, ``--debug`` shows the traceback); 3 a run that stopped early for a physical reason (an
FMU refused a step); 130 interrupted (SIGINT, Ctrl-C); 143 terminated (SIGTERM); 1 only for a bug
("internal error"). Subcommands live in the modules of this package (``torquedrag.cli.solve``,
...), each with ``register(subparsers)``; this module holds the dispatcher and the exit-code rule.
"""
from __future__ import annotations

import argparse
import importlib
import signal
import sys

from .. import interrupt
from ..errors import TorqueDragError

#: exit codes of every subcommand (docs/cli.md)
EXIT_OK, EXIT_BUG, EXIT_INPUT, EXIT_STOPPED = 0, 1, 2, 3
EXIT_INTERRUPTED, EXIT_TERMINATED = 128 + int(signal.SIGINT), 128 + int(signal.SIGTERM)

#: modules contributing subcommands (each defines register(subparsers))
SUBCOMMAND_MODULES = ("torquedrag.cli.solve", "torquedrag.cli.cosim", "torquedrag.cli.sweep", "torquedrag.cli.witsml",
                      "torquedrag.cli.replay", "torquedrag.cli.replay_many")


def _exit_without_finalisation(code: int) -> None:
    """Exit now, skipping interpreter finalisation, after hosting pythonfmu FMUs.

    pythonfmu 0.7 FMUs can corrupt the heap while the interpreter finalises after they were
    freed (NTNU-IHB/PythonFMU#228): the run has finished and every file is written, but the
    process would abort with "corrupted double-linked list" and a non-zero exit code.
    """
    import os

    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


class _OneLineParser(argparse.ArgumentParser):
    """argparse with its usage errors as one line on stderr (exit 2, EXIT_INPUT), pointing at --help;
    the subcommands' parsers are of this class too (add_subparsers takes the parent's class)."""

    def error(self, message):
        self.exit(EXIT_INPUT, f"{self.prog}: error: {message} (see: {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    p = _OneLineParser(prog="torquedrag", description="Drill-string torque & drag (stiff/soft string)")
    p.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    from .. import __version__
    p.add_argument("--version", action="version", version=f"torquedrag {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in SUBCOMMAND_MODULES:
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError as e:
            if e.name == name:
                continue  # subcommand not installed in this build
            raise
        mod.register(sub)
    return p


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv
    args = None
    import warnings

    def _one_line(message, category, filename, lineno, file=None, line=None):
        print(f"torquedrag: warning: {message}", file=sys.stderr)

    if not debug:
        warnings.showwarning = _one_line
    interrupt.install()   # SIGINT/SIGTERM: a clean stop, exit 130/143, no traceback
    import os

    os.environ.setdefault("RUST_LOG", "off")   # rerun's own log lines: its errors reach us as exceptions
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        code = int(args.func(args) or 0)
    except TorqueDragError as e:
        if debug:
            raise
        print(f"torquedrag: error: {e}", file=sys.stderr)
        code = EXIT_INPUT
    except interrupt.Interrupted as e:
        said = e.detail or "no output file was left half-written"
        print(f"\ntorquedrag: interrupted ({interrupt.signal_name(e.signum)}); {said}", file=sys.stderr)
        code = e.exit_code
    except KeyboardInterrupt:
        print("\ntorquedrag: interrupted (SIGINT); no output file was left half-written", file=sys.stderr)
        code = EXIT_INTERRUPTED
    except BrokenPipeError:
        code = 0
    except Exception as e:  # a bug: still one line, but say so
        if debug:
            raise
        print(f"torquedrag: internal error: {type(e).__name__}: {e} (run with --debug for the traceback)",
              file=sys.stderr)
        code = EXIT_BUG
    if args is not None and getattr(args, "hosted_fmus", False):
        _exit_without_finalisation(code)
    return code

