"""The ``robopt`` command: one module per subcommand, registered here.

Each subcommand module defines ``NAME``, ``HELP``, ``EXAMPLE``,
``register(parser)`` and ``run(args) -> int``.  Exit codes: 0 ok, 1 infeasible
or not converged, 2 bad input.  Errors raised on purpose (robopt.errors) are
printed as one line — never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sqlite3
import sys
import time

from ..errors import ConvergenceError, InfeasibleError, InputError, RobotError, one_line

# Subcommand modules, in the order --help lists them.
COMMANDS = ["simulate", "synthesize", "maxspeed", "plan", "playback", "ik", "move", "pickplace", "runs", "report", "serve", "demo", "study", "export"]

EXIT_OK, EXIT_FAIL, EXIT_INPUT = 0, 1, 2


class OneLineParser(argparse.ArgumentParser):
    """ArgumentParser whose refusals are one line: ``robopt CMD: error: ...`` and exit 2.

    Every subparser (and nested ones such as ``runs list``) is of this class, since
    ``add_subparsers`` makes parsers of the parent's class.
    """

    def error(self, message):
        text = " ".join(str(message).split())
        self.exit(EXIT_INPUT, f"{self.prog}: error: {text} (see '{self.prog} --help')\n")


def _modules(names=None):
    return [importlib.import_module(f".{name}", __name__) for name in (names or COMMANDS)]


def build_parser(commands: list[str] | None = None) -> argparse.ArgumentParser:
    """The ``robopt`` parser with the subcommands ``commands`` (default: all of them).

    :func:`main` registers only the command the line names first (``robopt maxspeed ...``):
    each subcommand module imports what it needs, so a command does not wait for the
    others' imports (the compiled integrator's, 0.4 s, for a ``maxspeed``)."""
    parser = OneLineParser(
        prog="robopt",
        description="Computer-aided design of high-speed planar robot arms (ROBOPT). "
                    "Units are those of the design file (ft-slug-s or m-kg-s); "
                    "angles on the command line are degrees, absolute.",
        epilog="Exit status: 0 ok, 1 infeasible or not converged, 2 bad input.",
    )
    from .. import __version__
    parser.add_argument("--version", action="version", version=f"robopt {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for mod in _modules(commands):
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.HELP,
                           epilog="example:\n  " + mod.EXAMPLE,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        mod.register(p)
        p.set_defaults(_run=mod.run)
    return parser


def _value_options(parser: argparse.ArgumentParser) -> dict[str, set[str]]:
    """Per subcommand, the option strings that take a value."""
    out: dict[str, set[str]] = {}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sp in action.choices.items():
                out[name] = {o for a in sp._actions for o in a.option_strings
                             if a.nargs is None and not isinstance(
                                 a, (argparse._StoreTrueAction, argparse._StoreFalseAction,
                                     argparse._StoreConstAction, argparse._HelpAction,
                                     argparse._VersionAction, argparse._CountAction))}
    return out


def _chosen_actions(parser: argparse.ArgumentParser, args):
    """The actions of the chosen subcommand and of its chosen nested subcommands
    (``runs list``): every parser on the way whose name is among the parsed values."""
    out, todo = [], [parser]
    chosen = {v for v in vars(args).values() if isinstance(v, str)}
    while todo:
        p = todo.pop()
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                todo.extend(sp for name, sp in action.choices.items()
                            if (name == args.command if p is parser else name in chosen))
            elif p is not parser:
                out.append(action)
    return out


def check_number_options(parser: argparse.ArgumentParser, args) -> None:
    """Every ``type=float`` option of the chosen subcommand: |x| <= MAX_MAGNITUDE (so not
    infinite) and not subnormal (0 < |x| < MIN_MAGNITUDE); every ``type=int`` option (counts,
    seeds): |n| <= 2^63 - 1 — one check for every command (docs/limits.md).  NaN is refused
    by each command's own check; each command adds its own ranges."""
    from ..validate import MAX_INT, MAX_MAGNITUDE, MIN_MAGNITUDE
    for a in _chosen_actions(parser, args):
        if a.type not in (float, int) or not a.option_strings:
            continue
        value = getattr(args, a.dest, None)
        values = value if isinstance(value, list) else [value]
        for v in values:
            if v is None:
                continue
            if a.type is int:  # counts and seeds: a 64-bit integer at most (numpy, SQLite, C)
                if abs(v) > MAX_INT:
                    raise InputError(a.option_strings[-1], v, f"must be an integer of magnitude at "
                                     f"most {MAX_INT} (2^63 - 1)", "command line")
                continue
            # NaN is left to the command's own check (it names its field); inf is too large
            if abs(v) > MAX_MAGNITUDE or (v != 0 and abs(v) < MIN_MAGNITUDE):
                raise InputError(a.option_strings[-1], v, f"must be a finite number of magnitude "
                                 f"{MIN_MAGNITUDE:g} to {MAX_MAGNITUDE:g} (or 0)", "command line")


def normalise_argv(parser: argparse.ArgumentParser, argv: list[str]) -> list[str]:
    """Join ``--opt -1.8,1.3`` into ``--opt=-1.8,1.3`` so values may start with '-'."""
    table = _value_options(parser)
    command = next((a for a in argv if a in table), None)
    if command is None:
        return argv
    takes_value = table[command]
    out, i = [], 0
    while i < len(argv):
        a = argv[i]
        if a in takes_value and i + 1 < len(argv):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
        else:
            out.append(a)
            i += 1
    return out


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser([argv[0]] if argv and argv[0] in COMMANDS else None)
    args = parser.parse_args(normalise_argv(parser, argv))
    if not getattr(args, "_run", None):
        parser.print_help()
        print(f"robopt: error: a command is required: one of {', '.join(COMMANDS)} (see 'robopt --help')",
              file=sys.stderr)
        return EXIT_INPUT
    args.cpu_start = time.process_time()  # CPU time of the run (runs.record_run)
    try:
        check_number_options(parser, args)
        return int(args._run(args) or 0)
    except InputError as exc:
        _say(args, f"error: {exc}")
        return EXIT_INPUT
    except (ConvergenceError, InfeasibleError) as exc:
        _say(args, str(exc))
        return EXIT_FAIL
    except RobotError as exc:
        _say(args, f"error: {exc}")
        return EXIT_FAIL
    except UnicodeDecodeError as exc:
        _say(args, f"error: a file is not UTF-8 text ({exc.reason})")
        return EXIT_INPUT
    except OSError as exc:  # files the user named: unreadable input, unwritable output
        where = f" '{exc.filename}'" if exc.filename else ""
        _say(args, f"error: cannot use{where}: {exc.strerror or exc}")
        return EXIT_INPUT
    except sqlite3.Error as exc:  # a store damaged or locked after it was opened
        _say(args, f"error: the store cannot be used ({exc})")
        return EXIT_INPUT
    except (RecursionError, MemoryError) as exc:  # a limit missed by the validators: still one line
        _say(args, f"error: the input is too large or too deeply nested ({type(exc).__name__}); "
                   "see docs/limits.md")
        return EXIT_INPUT
    except KeyboardInterrupt:
        _say(args, "interrupted")
        return 130


def _say(args, text: str) -> None:
    """The one line of a refusal or failure on stderr: ``robopt CMD: TEXT``."""
    print(one_line(f"robopt {args.command}: {text}", limit=4000), file=sys.stderr)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
