"""The --workers and --scheduler options of the commands that run batches."""

from __future__ import annotations

import argparse


def add_batch_options(parser: argparse.ArgumentParser) -> None:
    """Add --workers N and --scheduler tcp://HOST:PORT."""
    parser.add_argument(
        '--workers',
        type=int,
        metavar='N',
        help='worker processes of a local Dask cluster (default: one per '
        'core; 1 runs everything in this process)',
    )
    parser.add_argument(
        '--scheduler',
        metavar='tcp://HOST:PORT',
        help='use the Dask cluster of this scheduler instead (started with '
        '"dask scheduler" and "dask worker"; see docs/scaling.md)',
    )


def batch_from_args(args: argparse.Namespace, effect_files=()):
    """The batch the options ask for (mmir_sim.batch.open_batch)."""
    from .engine import open_batch

    return open_batch(args.workers, args.scheduler, effect_files)
