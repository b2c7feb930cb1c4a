"""The ``electrograsp`` command line: ``field solve|bake|render``, ``robots list|show|render|compose``, ``demo``.

Errors raised on purpose by the library (:class:`~electrograsp.errors.ElectrograspError`) are printed
as one line ``error: ...`` on stderr with exit status 2, without a traceback; ``--verbose`` shows the
library's INFO log. Printing and progress bars live here only; the library logs.

    electrograsp field solve spray_bottle --json
    electrograsp field bake spray_bottle --resolution 64 -o out/spray_bottle.npz
    electrograsp field render spray_bottle -o out/spray_bottle.png --lines 48
    electrograsp robots show lwr4_sdh --json
    electrograsp robots render shadow_hand -o out/shadow_hand.png
    electrograsp demo -o out --quick
"""

from __future__ import annotations

import argparse
import decimal
import logging
import re
import sys
from collections.abc import Sequence

from .._version import __version__
from ..errors import ElectrograspError
from . import demo, field, verify
from . import robots as robots_cli

__all__ = ["EXIT_ERROR", "EXIT_INTERRUPTED", "EXIT_OK", "EXIT_OS_ERROR", "build_parser", "main",
           "numbers_as_positionals"]

#: Exit statuses: success; a bad input or failed computation (ElectrograspError); a file-system error
#: (OSError); interrupted by Ctrl-C.
EXIT_OK = 0
EXIT_ERROR = 2
EXIT_OS_ERROR = 1
EXIT_INTERRUPTED = 130
_LOG_FORMAT = "%(levelname)s %(name)s: %(message)s"


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``electrograsp`` with all subcommands."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-v", "--verbose", action="store_true", default=argparse.SUPPRESS,
                        help="show the library's INFO log on stderr")
    parser = argparse.ArgumentParser(
        prog="electrograsp", parents=[common],
        description="Transferable reach-and-grasp through electrostatic representations: charge objects, "
                    "bake their fields, draw them.")
    parser.add_argument("--version", action="version", version=f"electrograsp {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    field.add_parser(sub, common)
    robots_cli.add_parser(sub, common)
    demo.add_parser(sub, common)
    verify.add_parser(sub, common)
    _add_plugins(sub, common)
    return parser


#: Entry-point group of subcommands contributed by other packages (capture, hil): ``add_parser(sub, common)``.
PLUGIN_GROUP = "electrograsp.commands"


def _add_plugins(sub, common: argparse.ArgumentParser) -> None:
    """Subcommands of the installed plugins, in name order; one that fails to load is skipped with a warning."""
    from importlib.metadata import entry_points

    for ep in sorted(entry_points(group=PLUGIN_GROUP), key=lambda e: e.name):
        try:
            ep.load()(sub, common)
        except Exception as exc:  # noqa: BLE001 - a broken plugin must not take the core CLI down
            logging.getLogger("electrograsp.cli").warning("subcommand %r (%s) not available: %s", ep.name,
                                                          ep.value, exc)


def _log_handler(verbose: bool) -> tuple[logging.Logger, logging.Handler, int]:
    logger = logging.getLogger("electrograsp")
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter(_LOG_FORMAT))
    previous = logger.level
    logger.setLevel(logging.INFO if verbose else logging.WARNING)
    logger.addHandler(handler)
    return logger, handler, previous


#: What argparse itself reads as a negative number, not an option (its own test).
_ARGPARSE_NEGATIVE = re.compile(r"^-\d+$|^-\d*\.\d+$")


def numbers_as_positionals(argv: Sequence[str]) -> list[str]:
    """``argv`` with each negative number argparse would take for an option ("-1e-3", "-2.") written out
    in positional notation ("-0.001", "-2"), the same value exactly; the rest (and all after "--") as is."""
    out: list[str] = []
    for k, tok in enumerate(argv):
        if tok == "--":
            return out + list(argv[k:])
        if tok.startswith("-") and not _ARGPARSE_NEGATIVE.match(tok):
            try:
                value = decimal.Decimal(tok)
            except decimal.InvalidOperation:
                value = None
            if value is not None and value.is_finite():
                tok = format(value.normalize(), "f")
        out.append(tok)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(numbers_as_positionals(sys.argv[1:] if argv is None else argv))
    logger, handler, previous = _log_handler(getattr(args, "verbose", False))
    try:
        return int(args.run(args) or EXIT_OK)
    except ElectrograspError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except OSError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_OS_ERROR
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        logger.removeHandler(handler)
        logger.setLevel(previous)
