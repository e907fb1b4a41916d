"""The ``simplugin`` command line.

Each sub-command lives in a module of :mod:`simplugin.commands` that defines
``register(subparsers)``; that function adds its parser and sets ``func`` to a
callable ``func(args) -> int``. Modules are discovered, so adding a command is
adding a file.

Every command ends with one line on stderr for an error it expected and a documented exit
code (:mod:`simplugin.errors`: 2 usage/config, 3 time source, 4 scene, 5 strict budget,
6 OpenGL, 7 monitor saw only rejected input, 130 stopped by SIGINT/SIGTERM/SIGHUP).
``-v``/``-vv``, ``-q`` and ``--log-level LEVEL`` go anywhere on the line (before or after
the command); log lines carry a UTC timestamp.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import pkgutil
import sys
import time

from . import __version__
from .clioutput import set_quiet
from .errors import EXIT_USAGE, SimPluginError, exit_code
from .signals import stop_signals

LOG_LEVELS = ("debug", "info", "warning", "error", "critical")


def split_log_options(argv: list[str]) -> tuple[list[str], int | None]:
    """(argv without -v/-vv/--verbose/-q/--log-level, the level they ask for or None).

    Scanned before argparse so they work after the sub-command too; everything after a
    bare ``--`` is left alone.
    """
    rest: list[str] = []
    level: int | None = None
    verbose = quiet = 0
    i = 0
    while i < len(argv):
        a = argv[i]
        if a == "--":
            rest.extend(argv[i:])
            break
        if a in ("-v", "--verbose") or (a.startswith("-v") and set(a[1:]) == {"v"}):
            verbose += 1 if a == "--verbose" else len(a) - 1
        elif a == "-q":
            quiet += 1
        elif a == "--log-level" or a.startswith("--log-level="):
            if "=" in a:
                value = a.partition("=")[2]
            else:
                if i + 1 >= len(argv):
                    raise _UsageError("--log-level needs a value: " + ", ".join(LOG_LEVELS))
                i += 1
                value = argv[i]
            if value.lower() not in LOG_LEVELS:
                raise _UsageError(f"--log-level {value!r}: one of {', '.join(LOG_LEVELS)}")
            level = getattr(logging, value.upper())
        else:
            rest.append(a)
        i += 1
    if level is None and (verbose or quiet):
        level = logging.WARNING - 10 * min(verbose, 2) + 10 * min(quiet, 2)
    return rest, level


class _UsageError(Exception):
    pass


class _UTCFormatter(logging.Formatter):
    def formatTime(self, record, datefmt=None):  # noqa: N802 - logging's name
        t = time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(record.created))
        return f"{t}.{int(record.msecs):03d}Z"


def setup_logging(level: int) -> None:
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(_UTCFormatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    root = logging.getLogger()
    for h in list(root.handlers):
        if getattr(h, "_simplugin", False):
            root.removeHandler(h)
    handler._simplugin = True  # type: ignore[attr-defined]
    root.addHandler(handler)
    root.setLevel(level)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    from . import commands

    parser = _Parser(
        prog="simplugin",
        description="simplugin: an airport image generator lit for the simulated time of day and weather.",
    )
    parser.add_argument("--version", action="version", version=f"simplugin {__version__}")
    parser.add_argument(
        "-v", "--verbose", action="count", default=0, help="more logging (-vv: debug); anywhere"
    )
    parser.add_argument("-q", action="count", default=0, help="less logging (errors only)")
    parser.add_argument(
        "--log-level", choices=LOG_LEVELS, help="debug|info|warning|error|critical; anywhere"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        argv, level = split_log_options(argv)
    except _UsageError as exc:
        print(f"simplugin: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    parser = build_parser()
    args = parser.parse_args(argv)
    setup_logging(logging.WARNING if level is None else level)
    set_quiet(level is not None and level >= logging.ERROR)  # -q: no progress bars
    try:
        with stop_signals():
            return int(args.func(args) or 0)
    except SimPluginError as exc:
        print(f"simplugin {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return exit_code(exc)
    except KeyboardInterrupt:
        return exit_code(KeyboardInterrupt())
    except RecursionError:
        print(f"simplugin {args.command}: error: input nested too deeply", file=sys.stderr)
        return EXIT_USAGE


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


if __name__ == "__main__":
    sys.exit(main())
