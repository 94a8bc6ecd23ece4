"""The ``contactgym`` command line (console script ``contactgym``, and
``python -m contactgym``).

One module per subcommand, each with ``add_parser(sub)`` (its options) and
``run(args)``, and documented there:

* ``contactgym info [MODEL]``: a robot model's summary (:mod:`contactgym.cli.info`);
* ``contactgym bench [--json] ...``: the benchmarks (:mod:`contactgym.cli.bench`);
* ``contactgym eval ...``: a saved agent and the baselines on held-out seeds
  (:mod:`contactgym.cli.eval`);
* ``contactgym demo ...``: one episode written as a video (:mod:`contactgym.cli.demo`);
* ``contactgym report ...``: the papers' experiments (:mod:`contactgym.cli.report`);
* ``contactgym soak ...``: random valid actions on every environment, invariants
  asserted (:mod:`contactgym.cli.soak`);
* ``contactgym longrun ...``: hours of standing under small pushes, drift bounds
  asserted (:mod:`contactgym.cli.longrun`);
* ``contactgym curves ...``: learning curves of training runs over their seeds
  (:mod:`contactgym.cli.curves`).

A :class:`~contactgym.cli._common.CliError` is printed as one line on stderr,
exit status 2.
"""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

import contactgym
from contactgym.cli import bench, curves, demo, info, longrun, report, soak
from contactgym.cli import eval as eval_
from contactgym.cli._common import CliError

#: The subcommands, in the order ``contactgym --help`` lists them.
COMMANDS = (info, bench, eval_, demo, report, soak, longrun, curves)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="contactgym",
        description="contactgym: Rust rigid-body dynamics and hierarchical-QP control for a humanoid.",
    )
    parser.add_argument("--version", action="version", version=f"contactgym {contactgym.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``contactgym`` console script; returns the exit status."""
    parser = build_parser()
    args, rest = parser.parse_known_args(argv)
    try:
        if args.command == "eval":
            return eval_.run(args, rest)
        if rest:
            parser.error(f"unrecognized arguments: {' '.join(rest)}")
        return args.func(args)
    except CliError as e:
        print(f"contactgym {args.command}: error: {e}", file=sys.stderr)
        return 2
