"""``contactgym curves [LABEL=]RUNS ... --seeds 0 1 2 --out FIGURE.png [--title T]``

Draws the learning curves of training runs (:mod:`contactgym.learning_curves`):
each ``RUNS`` is a run directory, or with ``--seeds`` a pattern naming one per
training seed with ``{seed}`` (``runs/mppo_armchair_s{seed}``). Each pattern is
a group, drawn in its own colour with the mean of its seeds, and labelled
``LABEL`` (default: the pattern). Prints each run's final return and the
mean's.
"""

from __future__ import annotations

import argparse

from contactgym.cli._common import CliError


def add_parser(sub) -> None:
    p = sub.add_parser("curves", help="plot the learning curves of training runs over their seeds")
    p.add_argument("runs", nargs="+", metavar="[LABEL=]RUNS",
                   help="a run directory, or a pattern with {seed} (with --seeds); one group each")
    p.add_argument("--seeds", type=int, nargs="+", help="the training seeds that {seed} stands for")
    p.add_argument("--out", required=True, help="the PNG to write")
    p.add_argument("--title", default="")
    p.set_defaults(func=run)


def groups_of(specs: list[str], seeds: list[int] | None) -> dict[str, list[str]]:
    """``{label: [run directories]}`` from the ``[LABEL=]RUNS`` arguments."""
    groups = {}
    for spec in specs:
        label, _, pattern = spec.rpartition("=")
        label = label or pattern
        if ("{seed}" in pattern) != bool(seeds):
            raise CliError(f"{pattern!r}: a pattern with {{seed}} needs --seeds, and --seeds needs {{seed}} in every pattern")
        if label in groups:
            raise CliError(f"label {label!r} given twice")
        groups[label] = [pattern.format(seed=s) for s in seeds] if seeds else [pattern]
    return groups


def run(args: argparse.Namespace) -> int:
    from contactgym import learning_curves

    try:
        summary = learning_curves.plot(groups_of(args.runs, args.seeds), args.out, args.title)
    except (FileNotFoundError, ValueError) as e:
        raise CliError(str(e)) from e
    for label, s in summary.items():
        finals = ", ".join(f"{r:.2f}" for r in s["final_returns"])
        print(f"{label}: {s['kind']} return at the end {finals}; mean {s['mean_final']['return']:.2f} "
              f"at {s['mean_final']['steps']:.0f} steps")
    print(f"wrote {args.out}")
    return 0
