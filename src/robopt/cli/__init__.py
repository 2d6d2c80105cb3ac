"""The ``robopt`` command: one module per subcommand, registered here.

Each subcommand module defines ``NAME``, ``HELP``, ``EXAMPLE``,
``register(parser)`` and ``run(args) -> int``.  Exit codes: 0 ok, 1 infeasible
or not converged, 2 bad input.  Errors raised on purpose (robopt.errors) are
printed as one line — never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time

from ..errors import ConvergenceError, InfeasibleError, InputError, RobotError

# Subcommand modules, in the order --help lists them.
COMMANDS = ["simulate", "synthesize", "maxspeed", "plan", "playback", "ik", "move", "pickplace", "runs", "report", "serve", "demo", "study", "export"]

EXIT_OK, EXIT_FAIL, EXIT_INPUT = 0, 1, 2


def _modules():
    mods = []
    for name in COMMANDS:
        mods.append(importlib.import_module(f".{name}", __name__))
    return mods


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="robopt",
        description="Computer-aided design of high-speed planar robot arms (ROBOPT). "
                    "Units are those of the design file (ft-slug-s or m-kg-s); "
                    "angles on the command line are degrees, absolute.",
        epilog="Exit status: 0 ok, 1 infeasible or not converged, 2 bad input.",
    )
    from .. import __version__
    parser.add_argument("--version", action="version", version=f"robopt {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for mod in _modules():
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
    parser = build_parser()
    args = parser.parse_args(normalise_argv(parser, argv))
    if not getattr(args, "_run", None):
        parser.print_help()
        return EXIT_INPUT
    args.cpu_start = time.process_time()  # CPU time of the run (runs.record_run)
    try:
        return int(args._run(args) or 0)
    except InputError as exc:
        print(f"robopt {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except (ConvergenceError, InfeasibleError) as exc:
        print(f"robopt {args.command}: {exc}", file=sys.stderr)
        return EXIT_FAIL
    except RobotError as exc:
        print(f"robopt {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_FAIL
    except UnicodeDecodeError as exc:
        print(f"robopt {args.command}: error: a file is not UTF-8 text ({exc.reason})", file=sys.stderr)
        return EXIT_INPUT
    except OSError as exc:  # files the user named: unreadable input, unwritable output
        where = f" '{exc.filename}'" if exc.filename else ""
        print(f"robopt {args.command}: error: cannot use{where}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print(f"robopt {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
