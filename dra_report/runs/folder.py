"""Output folders that never eat their inputs, and folder names that stay inside them.

:func:`claim_output_dir` creates a run's output folder and holds it for the run: it refuses
(:class:`~dra_report.errors.InputError`, exit 2) an ``--out`` that is, contains or lies
inside an input of the run, that is a symbolic link, or that cannot be written; with
``force`` it also refuses the current folder, the home folder, ``/`` and a log kept inside the
folder, and it replaces only what dra-report wrote there before (the outputs the previous
``manifest.json`` lists): a folder holding any other file is refused, naming the files. A
lock file (:data:`LOCK_NAME`) makes a second run into the same folder exit 2 ("in use by
PID ...") while the first holds it.

:func:`folder_name` and :func:`output_names` turn scene names and cell labels into folder
names: characters other than letters, digits, ``-``, ``_`` and ``.`` become ``_``; a name of
dots only (``.``, ``..``), a name with a path separator or over :data:`MAX_NAME_CHARS`
characters is refused, naming it; repeated names (``a``, ``a_2``, ``a``) get the next free
suffix (``a``, ``a_2``, ``a_3``), so no folder is written twice.
"""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Iterable, Sequence
from pathlib import Path, PurePosixPath
from typing import IO

from dra_report.errors import InputError, Problem
from dra_report.provenance.signing import SIGNATURE_NAME

__all__ = [
    "LOCK_NAME",
    "MAX_NAME_CHARS",
    "RESERVED_NAMES",
    "SIGNATURE_NAME",
    "TOOL_FILES",
    "OutputFolder",
    "check_not_an_input",
    "claim_output_dir",
    "folder_name",
    "output_names",
    "previous_outputs",
]

#: The lock file a run holds in its output folder while it writes (removed at the end).
LOCK_NAME = ".dra-report.lock"
#: Files of an output folder that dra-report writes besides the outputs its manifest lists.
TOOL_FILES = ("manifest.json", SIGNATURE_NAME, LOCK_NAME)
#: Longest folder name made from a scene name or a cell label (file systems allow 255 bytes).
MAX_NAME_CHARS = 100
#: Names a scene or cell folder cannot take: the files and folders of the output folder.
RESERVED_NAMES = frozenset(
    {
        "manifest.json",
        SIGNATURE_NAME,
        LOCK_NAME,
        "report.html",
        "report.pdf",
        "audit.jsonl",
        "variants",
        "items",
    }
    | {
        f"{stem}.{ext}"
        for stem in (
            "risk_register",
            "validation_plan",
            "differences",
            "key_figures",
            "exceedance_counts",
            "tradeoff",
            "sweep",
        )
        for ext in ("csv", "parquet")
    }
)


def folder_name(name: str, what: str = "scene") -> str:
    r"""The folder name of a scene name or cell label, or an error naming it.

    Raises:
        InputError: the name is empty, dots only (``.``, ``..``), holds a path separator
            (``/``, ``\\``) or a NUL, or is longer than :data:`MAX_NAME_CHARS` characters.
    """
    label = f"{what} {name[:60]!r}{'...' if len(name) > 60 else ''}"
    if "/" in name or "\\" in name or "\0" in name:
        raise InputError(
            None,
            [Problem(label, "cannot be a folder name: holds a path separator; rename it")],
        )
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in name.strip())
    if not safe.strip("."):
        raise InputError(
            None,
            [Problem(label, "cannot be a folder name: empty or dots only (., ..); rename it")],
        )
    if len(safe) > MAX_NAME_CHARS:
        raise InputError(
            None,
            [
                Problem(
                    label,
                    f"cannot be a folder name: {len(safe)} characters, at most "
                    f"{MAX_NAME_CHARS} allowed; shorten it",
                )
            ],
        )
    return "_" + safe[1:] if safe.startswith(".") else safe


def output_names(names: Sequence[str], what: str = "scene") -> list[str]:
    """Folder name per name (:func:`folder_name`), unique in the list and never reserved.

    A name already taken (by an earlier name of the list, compared without case so that case
    insensitive file systems do not merge two folders, or by :data:`RESERVED_NAMES`) gets the
    first free suffix ``_2``, ``_3``, ...: ``a, a_2, a`` become ``a, a_2, a_3``.

    Raises:
        InputError: a name cannot be a folder name (:func:`folder_name`).
    """
    taken = {n.casefold() for n in RESERVED_NAMES}
    out = []
    for name in names:
        safe = folder_name(name, what)
        candidate, n = safe, 1
        while candidate.casefold() in taken:
            n += 1
            candidate = f"{safe}_{n}"
        taken.add(candidate.casefold())
        out.append(candidate)
    return out


def _refused(path: Path, message: str) -> InputError:
    return InputError(path, [Problem("--out", message)])


def _inside(child: Path, parent: Path) -> bool:
    return child == parent or parent in child.parents


def check_not_an_input(path: Path, inputs: Iterable[str | os.PathLike[str]]) -> None:
    """Refuse an output folder that is, contains or lies inside one of ``inputs``.

    Raises:
        InputError: naming the input (``--out``).
    """
    out = Path(path).resolve()
    for given in inputs:
        item = Path(given).resolve()
        if item == out:
            raise _refused(path, f"is an input of the run ({given}); choose another folder")
        if out in item.parents:
            raise _refused(path, f"contains an input of the run ({given}); choose another folder")
        if item in out.parents:
            raise _refused(
                path, f"lies inside an input of the run ({given}); choose another folder"
            )


def _check_place(
    path: Path, *, force: bool, inputs: Iterable[Path], log: Path | None, non_empty: bool
) -> None:
    """Refuse an output folder that would overwrite or remove what the user has."""
    if path.is_symlink():
        raise _refused(
            path,
            f"is a symbolic link (to {os.readlink(path)}); name the folder itself, not a link",
        )
    if path.exists() and not path.is_dir():
        raise _refused(path, "exists and is not a folder")
    out = path.resolve()
    check_not_an_input(path, inputs)
    if log is not None:
        where = Path(log).resolve()
        if where == out:
            raise _refused(path, f"is the assessment log {log}")
        if force and out in where.parents:
            raise _refused(
                path,
                f"holds the assessment log {log}: with --force keep the log outside the output "
                "folder (--log), so that replacing the folder cannot touch it",
            )
    if force and non_empty:
        for label, place in (("the current folder", Path.cwd()), ("the home folder", Path.home())):
            with contextlib.suppress(OSError, RuntimeError):
                if _inside(place.resolve(), out):
                    raise _refused(
                        path,
                        f"is {label} or a folder above it; --force replaces only an output "
                        "folder of dra-report; choose a new folder",
                    )
        if out.parent == out:
            raise _refused(path, "is the file system's root; choose a new folder")


def previous_outputs(folder: Path) -> set[str]:
    """The files (relative, ``/``) the folder's ``manifest.json`` lists as outputs, if any.

    A manifest of a run or of a batch; nothing when there is none or it cannot be read.
    """
    try:
        data = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        return set()  # nothing is taken for dra-report's: the folder is refused
    outputs = data.get("outputs") if isinstance(data, dict) else None
    found = set()
    for entry in outputs if isinstance(outputs, list) else []:
        rel = entry.get("path") if isinstance(entry, dict) else None
        if not isinstance(rel, str) or "\\" in rel or "\0" in rel:
            continue
        parts = PurePosixPath(rel).parts
        if parts and not PurePosixPath(rel).is_absolute() and ".." not in parts:
            found.add(PurePosixPath(*parts).as_posix())
    return found


def _foreign_and_owned(folder: Path, listed: set[str]) -> tuple[list[str], list[Path]]:
    """Files of ``folder`` not written by dra-report, and those it wrote (links never owned)."""
    foreign: list[str] = []
    owned: list[Path] = []
    for root, dirs, files in os.walk(folder, followlinks=False):
        base = Path(root)
        for name in sorted(dirs):
            if (base / name).is_symlink():
                foreign.append((base / name).relative_to(folder).as_posix())
        for name in sorted(files):
            path = base / name
            rel = path.relative_to(folder).as_posix()
            tool = rel in TOOL_FILES or (base == folder and name.startswith(".manifest-"))
            if not path.is_symlink() and (rel in listed or tool):
                owned.append(path)
            else:
                foreign.append(rel)
    return foreign, owned


def _is_empty(path: Path) -> bool:
    if not path.is_dir():
        return True
    return all(p.name == LOCK_NAME for p in path.iterdir())


def _remove_empty_dirs(folder: Path) -> None:
    for root, dirs, _files in os.walk(folder, topdown=False, followlinks=False):
        for name in dirs:
            with contextlib.suppress(OSError):
                (Path(root) / name).rmdir()  # only when empty


class OutputFolder:
    """An output folder held by this run (the lock file) until :meth:`release`.

    Use it as a context manager: the lock is released when the run ends, also on an error.

    Attributes:
        path: the output folder.
    """

    def __init__(self, path: Path, lock: IO[str]):
        self.path = path
        self._lock: IO[str] | None = lock

    def release(self) -> None:
        """Remove the lock file and release the lock (once)."""
        if self._lock is None:
            return
        with contextlib.suppress(OSError):
            (self.path / LOCK_NAME).unlink()
        self._lock.close()  # closing the file releases the lock
        self._lock = None

    def __enter__(self) -> Path:
        return self.path

    def __exit__(self, *exc: object) -> None:
        self.release()


def _lock(path: Path) -> IO[str]:
    """Open and lock ``path/LOCK_NAME``; an error naming the PID holding it."""
    lock_path = path / LOCK_NAME
    fh = open(lock_path, "a+", encoding="utf-8")  # noqa: SIM115 (held for the whole run)
    try:
        import fcntl
    except ImportError:  # Windows: no lock, the folder checks still hold
        return fh
    try:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.seek(0)
        holder = fh.read().strip() or "?"
        fh.close()
        raise _refused(
            path, f"in use by PID {holder} (another dra-report run writes there); try later"
        ) from None
    fh.seek(0)
    fh.truncate()
    fh.write(f"{os.getpid()}\n")
    fh.flush()
    return fh


def claim_output_dir(
    path: str | os.PathLike[str],
    *,
    force: bool,
    inputs: Iterable[str | os.PathLike[str]] = (),
    log: str | os.PathLike[str] | None = None,
    keep: bool = False,
) -> OutputFolder:
    """Create and lock a run's output folder; refuse one that would lose the user's files.

    Args:
        path: the output folder (``--out``).
        force: replace what dra-report wrote there before (the outputs the folder's previous
            ``manifest.json`` lists, the manifest and its signature); a folder that also holds
            other files is refused, naming them.
        inputs: every input of the run (cell files, scene folders, the register, the plan).
        log: the assessment log the run is appended to.
        keep: keep the folder's content (a batch resuming the same plan); only checked and
            locked.

    Returns:
        The folder, locked until :meth:`OutputFolder.release` (or the ``with`` block's end).

    Raises:
        InputError: the folder is, contains or lies inside an input, is a link, is not
            empty (without ``force``), holds files dra-report did not write (with
            ``force``), is the current, home or root folder (with ``force``), holds the log
            (with ``force``), is in use by another run, or cannot be created or written.
    """
    path = Path(path)
    inputs = [Path(p) for p in inputs]
    log_path = None if log is None else Path(log)
    try:
        non_empty = not _is_empty(path)
        _check_place(path, force=force, inputs=inputs, log=log_path, non_empty=non_empty)
        if non_empty and not force and not keep:
            raise _refused(
                path,
                "folder exists and is not empty; choose another folder or pass --force to "
                "replace its content",
            )
        path.mkdir(parents=True, exist_ok=True)
        lock = _lock(path)
    except InputError:
        raise
    except OSError as exc:
        raise _refused(path, f"cannot be created or written: {exc.strerror or exc}") from None
    folder = OutputFolder(path, lock)
    if keep:
        return folder
    try:
        _replace_previous(path, force=force)
    except BaseException:
        folder.release()
        raise
    return folder


def _replace_previous(path: Path, *, force: bool) -> None:
    """Remove what dra-report wrote into ``path`` before, under the lock."""
    foreign, owned = _foreign_and_owned(path, previous_outputs(path))
    if not foreign and not [p for p in owned if p.name != LOCK_NAME]:
        return
    if not force:  # written there between the check and the lock
        raise _refused(path, "folder exists and is not empty; choose another folder")
    if foreign:
        shown = ", ".join(foreign[:5]) + (
            f" and {len(foreign) - 5} more" if len(foreign) > 5 else ""
        )
        raise _refused(
            path,
            f"holds {len(foreign)} file(s) that the folder's manifest.json does not list as "
            f"outputs of dra-report ({shown}); --force replaces only what dra-report wrote: "
            "move them away or choose another folder",
        )
    try:
        for p in owned:
            if p.name != LOCK_NAME or p.parent != path:
                p.unlink()
        _remove_empty_dirs(path)
    except OSError as exc:
        raise _refused(path, f"cannot replace its content: {exc.strerror or exc}") from None
