"""``dra-report batch``: every cell of a plan on every scene of it (``batch.run_batch``)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from dra_report.cli import common

#: Exit code when the batch ran but some items failed (batch_summary.csv says which).
EXIT_ITEMS_FAILED = 4


def _clock(seconds: float) -> str:
    minutes, secs = divmod(round(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes:02d}:{secs:02d}"


def progress_line(p: Any) -> str:
    """``batch: 5/24 items, 1 failed, 00:12 elapsed, about 00:40 left``."""
    left = "" if p.left_s is None else f", about {_clock(p.left_s)} left"
    resumed = f" ({p.resumed} resumed)" if p.resumed else ""
    return (
        f"batch: {p.done}/{p.total} items{resumed}, {p.failed} failed, "
        f"{_clock(p.elapsed_s)} elapsed{left}"
    )


def _progress(p: Any) -> None:
    """One line on stderr, rewritten in place on a terminal."""
    line = progress_line(p)
    if sys.stderr.isatty():
        end = "\n" if p.done >= p.total else ""
        print(f"\r\033[K{line}", end=end, file=sys.stderr, flush=True)
    elif p.done >= p.total:
        print(line, file=sys.stderr)


def cmd_batch(args: argparse.Namespace) -> int:
    """Assess every cell of a plan on every scene of it, on a Dask cluster.

    Assess every cell file of a batch plan (docs/formats.md section 7) on every scene of it,
    each item once, on a local Dask cluster (this machine's cores) or an existing one, and
    write one Parquet dataset per table partitioned by cell and scene, batch_summary.csv, the
    batch report and the manifest. A rerun of the same plan into the same folder resumes. Exit
    code 4 when some items failed.
    """
    from dra_report.batch import run_batch

    result = run_batch(
        args.plan,
        common.output_of(args),
        scheduler=args.scheduler,
        workers=args.workers,
        progress=_progress,
    )
    for item in result.failed:
        common.print_warning(f"{item.cell} x {item.scene} failed: {item.error}")
    ok = len(result.items) - len(result.failed)
    print(f"{ok} of {len(result.items)} items assessed, {len(result.failed)} failed")
    print(f"summary: {result.output_dir / 'batch_summary.csv'}")
    if result.report is not None:
        pdf = f", {result.report.pdf_path}" if result.report.pdf_path else ""
        print(f"report: {result.report.html_path}{pdf}")
    print(f"manifest: {result.manifest_path}")
    return EXIT_ITEMS_FAILED if result.failed else common.EXIT_OK


def register(sub: Any) -> None:
    """Add ``batch`` to the ``dra-report`` subparsers."""
    p = common.add_command(sub, "batch", cmd_batch)
    p.add_argument("plan", type=Path, metavar="PLAN", help="batch plan YAML file")
    common.add_out_option(p)
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="address of an existing Dask scheduler (tcp://host:port); default: a local "
        "cluster on this machine",
    )
    p.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="worker processes of the local cluster (default: the cores); with --scheduler, "
        "the workers to wait for",
    )
    common.add_output_options(p)
