"""``dra-report verify`` and ``dra-report log verify``: check an output folder and the log.

Exit codes: 0 when everything matches, 3 when anything differs, 2 when the manifest or the log
cannot be read at all (the usual exit code of an input error).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from dra_report.cli.common import EXIT_DIFFERS, EXIT_OK, add_command
from dra_report.provenance import verify, verify_log

__all__ = ["cmd_log_verify", "cmd_verify", "register"]


def cmd_verify(args: argparse.Namespace) -> int:
    """Check an output folder against its manifest and rerun the assessment.

    Re-hash every input and output file listed in DIR/manifest.json, rerun the assessment from
    the recorded inputs and compare its timelines and exceedances with the recorded ones. DIR
    may be a run's output folder or a batch folder (every item is assessed again). The robot's
    capsules are fitted afresh (a capsule cache is not trusted); the report of assess and demo
    is rendered again and its text compared (other reports are re-hashed only); the run's
    entry must be in its log. Exit code 0 when everything matches, 3 when anything differs, 2
    when the manifest is unreadable.
    """
    from dra_report.batch.verify import is_batch_folder, verify_batch

    check = verify_batch if is_batch_folder(args.dir) else verify
    result = check(args.dir, rerun=not args.no_rerun)
    for difference in result.differences:
        print(difference)
    for note in result.notes:
        print(f"note: {note}")
    rerun = (
        f", {result.rerun_files_checked} rerun files compared"
        if not args.no_rerun
        else " (no rerun)"
    )
    counts = f"{result.inputs_checked} inputs, {result.outputs_checked} outputs{rerun}"
    if result.ok:
        print(f"{result.manifest_path}: verified: {counts}, every file matches")
        return EXIT_OK
    n = len(result.differences)
    print(f"{result.manifest_path}: {n} difference{'s' if n != 1 else ''} ({counts})")
    return EXIT_DIFFERS


def cmd_log_verify(args: argparse.Namespace) -> int:
    """Check the log's hash chain.

    Check that no entry of the log was edited, removed or reordered. Exit code 0 when intact, 3
    when not, 2 when the log cannot be read.
    """
    problems = verify_log(args.path)
    for problem in problems:
        print(problem)
    if not problems:
        print(f"{args.path}: intact")
        return EXIT_OK
    n = len(problems)
    print(f"{args.path}: {n} problem{'s' if n != 1 else ''}")
    return EXIT_DIFFERS


def register(subparsers: Any) -> None:
    """Add ``verify`` and ``log`` to the ``dra-report`` subparsers.

    Args:
        subparsers: the object returned by ``parser.add_subparsers()``.
    """
    p = add_command(subparsers, "verify", cmd_verify)
    p.add_argument("dir", type=Path, metavar="DIR", help="output folder holding manifest.json")
    p.add_argument("--no-rerun", action="store_true", help="re-hash the files only, do not rerun")

    p = subparsers.add_parser(
        "log",
        help="check the assessment log",
        description="Work with the append-only assessment log (JSON Lines, one entry per run).",
    )
    log_sub = p.add_subparsers(dest="log_command", metavar="ACTION", required=True)
    v = add_command(log_sub, "verify", cmd_log_verify)
    v.add_argument("path", type=Path, metavar="PATH", help="the log (audit.jsonl)")
