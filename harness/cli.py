"""Command-line entry point: one subcommand per job."""

import argparse
import sys

from . import build


class UsageError(Exception):
    """Bad input from the user: reported in one line, exit code 2."""


def _cmd_build(args):
    build.build_all(force=args.force)
    return 0


def _cmd_validate(args):
    from .validate import validate_all

    problems = validate_all(args.dir)
    if problems:
        print("%d problem(s)" % problems, file=sys.stderr)
        return 1
    return 0


def make_parser():
    parser = argparse.ArgumentParser(
        prog="python -m harness",
        description="FMI co-simulation of a 2-link arm under four controllers "
                    "(CV-SMC, RV-SMC, state feedback, PID).")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("build", help="build every FMU into fmus/ (rebuilds what changed)")
    p.add_argument("--force", action="store_true", help="rebuild even if up to date")
    p.set_defaults(func=_cmd_build)

    p = sub.add_parser("validate", help="run FMPy's validation on every FMU in fmus/")
    p.add_argument("--dir", default=str(build.FMU_DIR), help="folder of .fmu files (default: fmus/)")
    p.set_defaults(func=_cmd_validate)
    return parser


def main(argv=None):
    parser = make_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except UsageError as exc:
        print("error: %s" % exc, file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
