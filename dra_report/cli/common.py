"""What the ``dra-report`` subcommands share: exit codes, the output options, printing a run.

A subcommand is added with :func:`add_command`, which takes its help and description from
its handler's docstring. A run's subcommand turns its arguments into a
:class:`dra_report.runs.Output` with :func:`output_of` and prints the returned
:class:`dra_report.runs.RunResult` with :func:`print_run`.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import inspect
import shlex
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from dra_report.errors import DraError

if TYPE_CHECKING:
    from dra_report.runs import Output, RunResult

EXIT_OK = 0
#: Exit code of an input error (every problem printed, no traceback).
EXIT_INPUT = 2
#: Exit code when a file differs from its manifest or the log's chain is broken.
EXIT_DIFFERS = 3

#: Namespace attributes that are not options of the command.
_NOT_OPTIONS = ("handler", "argv")


def print_error(message: str) -> None:
    """``dra-report: error: <message>`` on stderr."""
    print(f"dra-report: error: {message}", file=sys.stderr)


def print_warning(message: str) -> None:
    """``dra-report: warning: <message>`` on stderr."""
    print(f"dra-report: warning: {message}", file=sys.stderr)


def add_command(
    subparsers: Any, name: str, handler: Callable[[argparse.Namespace], int]
) -> argparse.ArgumentParser:
    """Add a subcommand run by ``handler``, described by the handler's docstring.

    The docstring's first line is the subcommand's line in ``dra-report --help`` (lower case,
    without the full stop, like the options' help); the paragraphs after it are the
    description of ``dra-report NAME --help``.

    Args:
        subparsers: the object returned by ``parser.add_subparsers()``.
        name: the subcommand.
        handler: the function that runs it (``handler(args) -> exit code``).

    Returns:
        The subcommand's parser, for its arguments.
    """
    summary, _, body = (inspect.getdoc(handler) or "").partition("\n\n")
    p: argparse.ArgumentParser = subparsers.add_parser(
        name,
        help=summary[:1].lower() + summary[1:].removesuffix("."),
        description=" ".join(body.split()),
    )
    p.set_defaults(handler=handler)
    return p


def add_cell_argument(p: argparse.ArgumentParser, help: str = "cell YAML file") -> None:
    """The positional ``CELL`` argument: the cell file."""
    p.add_argument("cell", type=Path, metavar="CELL", help=help)


def add_out_option(p: argparse.ArgumentParser) -> None:
    """``--out DIR`` (required): the output folder of a run."""
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")


def add_log_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--log PATH`` (the assessment log a run is appended to) to a subcommand."""
    parser.add_argument(
        "--log",
        type=Path,
        metavar="PATH",
        help="append-only assessment log to record the run in (default: audit.jsonl in the "
        "output folder's parent)",
    )


def add_output_options(p: argparse.ArgumentParser) -> None:
    """``--out`` companions of every run: log, force, report switches and cover fields."""
    add_log_option(p)
    p.add_argument(
        "--force",
        action="store_true",
        help="replace what dra-report wrote into an existing output folder (a folder holding "
        "other files, an input, the current or home folder is refused)",
    )
    p.add_argument(
        "--sign-key",
        type=Path,
        metavar="FILE",
        help="Ed25519 private key (dra-report keys new): sign manifest.json (manifest.json.sig) "
        "and the log entry",
    )
    p.add_argument("--no-pdf", action="store_true", help="write report.html only")
    p.add_argument("--no-report", action="store_true", help="write the tables only, no report")
    g = p.add_argument_group("report metadata (default: the cell file's cell: section)")
    g.add_argument("--project", help="project name on the cover")
    g.add_argument("--assessor", help="assessor on the cover")
    g.add_argument("--revision", help="document revision")
    g.add_argument("--status", help="document status (draft, for review, released, ...)")
    g.add_argument("--date", help="date on the cover, YYYY-MM-DD (default: today)")


def add_register_option(p: argparse.ArgumentParser, default: str = "") -> None:
    """``--register FILE``: the risk register evaluated over the run's scenes."""
    p.add_argument(
        "--register",
        type=Path,
        metavar="FILE",
        help="risk register YAML file (docs/formats.md section 4): the report gets the verdict "
        "per task and hazard, the sign-off and the validation plan, and the run writes "
        f"risk_register.csv/.parquet{default}",
    )


def output_of(args: argparse.Namespace) -> Output:
    """The :class:`~dra_report.runs.Output` of a run's arguments.

    Raises:
        DraError: ``--date`` is not a date.
    """
    from dra_report.report import ReportMeta
    from dra_report.runs import Output

    if args.date:
        try:
            _dt.date.fromisoformat(args.date)
        except ValueError:
            raise DraError(f"--date: must be a date YYYY-MM-DD, got {args.date!r}") from None
    meta = ReportMeta(
        project=args.project or "",
        assessor=args.assessor or "",
        revision=args.revision or "",
        status=args.status or "",
        date=args.date or "",
        command_line=shlex.join(["dra-report", *args.argv]),
    )
    if args.sign_key is not None:  # a key that cannot sign is refused before anything is written
        from dra_report.provenance.signing import load_private_key

        load_private_key(args.sign_key)
    options: dict[str, Any] = {k: v for k, v in sorted(vars(args).items()) if k not in _NOT_OPTIONS}
    return Output(
        folder=args.out,
        force=args.force,
        report=not args.no_report,
        pdf=not args.no_pdf,
        meta=meta,
        log_path=args.log,
        argv=tuple(args.argv),
        options=options,
        mcap=bool(getattr(args, "mcap", False)),
        sign_key=args.sign_key,
    )


def print_run(result: RunResult) -> None:
    """The report's files, the manifest and the output folder of a run."""
    if result.report is not None:
        pdf = f", {result.report.pdf_path}" if result.report.pdf_path else ""
        print(f"report: {result.report.html_path}{pdf}")
    print(f"manifest: {result.manifest_path}")
    print(f"results written to {result.output_dir}")
