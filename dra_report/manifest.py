"""Manifests, their verification, and the append-only assessment log.

Every output folder of ``dra-report assess``, ``demo``, ``compare`` and ``sweep`` holds a
``manifest.json`` that says what produced it: the command, every input file with its size and
SHA-256 and a path to find it again, the derived parameters, the capsule fit key, the software
versions, and every output file with its size and SHA-256. :func:`verify` re-hashes all of them
and reruns the assessment to show that the recorded timelines and exceedances follow from the
recorded inputs.

Paths in a manifest are relative to the manifest's folder wherever possible, so that a copy of
the whole tree (inputs and outputs) stays verifiable. Files of a ROS package are named by their
``package://NAME/...`` URI and files shipped with dra_report by their ``dra_report:...`` name
(:func:`dra_report.audit.display_name`), so they are found again in another installation.

Two runs with the same inputs write the same manifest except for ``created_utc``: JSON with
sorted keys, two-space indentation and one trailing newline.

Manifest layout (schema version 1)::

    {
      "format": "dra_report manifest",
      "schema_version": 1,
      "created_utc": "2025-05-17T09:30:00Z",
      "command": {"kind": "assess", "argv": [...], "command_line": "dra-report ...",
                  "cwd": "..", "options": {...}},
      "cells": [{"key": "CELL-UR10-A", "id": ..., "name": ..., "revision": ...,
                 "path": "../cell.yaml", "parameters": {...}, "geometry": {...},
                 "scenes": [{"name": ..., "path": "../scene", "output": "scene"}]}],
      "inputs": [{"role": "scene", "name": ..., "path": "../scene/robot.csv",
                  "size_bytes": 166367, "sha256": "..."}],
      "software": {"dra_report": ..., "Python": ..., "numpy": ..., ...},
      "outputs": [{"path": "scene/timeline.csv", "size_bytes": ..., "sha256": "..."}],
      "log": "../audit.jsonl"
    }

``cells[].key`` labels a cell within the run (the cell id for ``assess``); ``scenes[].output``
is the folder of that scene's tables. ``outputs`` lists every file of the folder except
``manifest.json`` (and the log, when kept there); ``log`` is where the run was logged.

The assessment log (default ``audit.jsonl`` beside the output folder) gets one JSON line per
run. Each line carries the SHA-256 of the line before it (64 zeros for the first), a running
number and the SHA-256 of its own content, so :func:`verify_log` finds an edited, removed or
reordered entry. Lines are only ever appended.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import getpass
import hashlib
import json
import math
import os
import shlex
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path, PurePath, PurePosixPath
from typing import IO, TYPE_CHECKING, Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from dra_report.audit import display_name, input_paths, sha256_file, software_versions
from dra_report.errors import DraError, InputError, Problem
from dra_report.resources import PACKAGE_DIR, data_dir, resolve_uri

if TYPE_CHECKING:
    from dra_report.assessment import Assessment
    from dra_report.parameters import Parameters

__all__ = [
    "KINDS",
    "LOG_NAME",
    "MANIFEST_NAME",
    "SCHEMA_VERSION",
    "ZERO_HASH",
    "Difference",
    "HistoryEntry",
    "LogError",
    "LogProblem",
    "ManifestError",
    "VerifyResult",
    "append_log_entry",
    "build_manifest",
    "default_log_path",
    "default_scene_outputs",
    "entry_hash",
    "history",
    "path_ref",
    "read_manifest",
    "resolve_ref",
    "verify",
    "verify_log",
    "write_manifest",
]

FORMAT = "dra_report manifest"
SCHEMA_VERSION = 1
MANIFEST_NAME = "manifest.json"
LOG_NAME = "audit.jsonl"
#: ``prev_sha256`` of the first log entry.
ZERO_HASH = "0" * 64
#: Commands that write a manifest.
KINDS = ("assess", "demo", "compare", "sweep")
#: Shipped data folders, named ``dra_report:<folder>/...`` (:func:`dra_report.resources.data_dir`).
_DATA_FOLDERS = ("templates", "hazard_catalog", "examples")
#: Input roles in the order they are listed.
ROLES = ("cell", "URDF", "mesh", "skeleton", "scene", "catalog", "template")

Kind = Literal["assess", "demo", "compare", "sweep"]
DifferenceKind = Literal[
    "input changed",
    "input missing",
    "output changed",
    "output missing",
    "output not in manifest",
    "rerun differs",
    "rerun failed",
]
LogProblemKind = Literal["malformed", "edited", "removed", "reordered", "chain broken"]


class ManifestError(InputError):
    """A manifest cannot be read: missing, not JSON, or not a valid manifest."""

    kind = "manifest"


class LogError(InputError):
    """An assessment log cannot be read at all (a damaged entry is a :class:`LogProblem`)."""

    kind = "log"


# --------------------------------------------------------------------------- JSON


def _json_safe(value: Any) -> Any:
    """Plain JSON data: paths as strings, tuples as lists, non-finite floats as strings."""
    if isinstance(value, Mapping):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, PurePath):
        return str(value)
    if isinstance(value, bool) or value is None or isinstance(value, int | str):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else repr(value)
    if hasattr(value, "item"):  # numpy scalar
        return _json_safe(value.item())
    return str(value)


def _dumps_manifest(manifest: Mapping[str, Any]) -> str:
    return (
        json.dumps(manifest, sort_keys=True, indent=2, ensure_ascii=False, allow_nan=False) + "\n"
    )


def _dumps_line(entry: Mapping[str, Any]) -> str:
    return json.dumps(
        entry, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False
    )


def _utc_now() -> str:
    return _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


# --------------------------------------------------------------------------- paths


def _posix_relpath(path: Path, start: Path) -> str | None:
    try:
        return Path(os.path.relpath(path, start)).as_posix()
    except ValueError:  # another drive on Windows
        return None


def path_ref(path: Path, manifest_dir: Path) -> str:
    """How a manifest points at ``path`` so that it is found again.

    ``package://...`` for a ROS package file, ``dra_report:...`` for a file shipped with
    dra_report, else the path relative to ``manifest_dir`` (absolute only when no relative path
    exists, e.g. another drive).
    """
    name = display_name(path)
    if name.startswith(("package://", "dra_report:")):
        return name
    resolved = path.resolve()
    rel = _posix_relpath(resolved, manifest_dir.resolve())
    return rel if rel is not None else resolved.as_posix()


def resolve_ref(ref: str, manifest_dir: Path) -> Path:
    """The file or folder a :func:`path_ref` names, seen from ``manifest_dir``.

    The result may not exist; a ``package://`` URI whose package is missing raises.

    Raises:
        InputError: a ``package://`` file is not found in the package folders.
    """
    if ref.startswith("package://"):
        return resolve_uri(ref, manifest_dir, source=None, location=ref)
    if ref.startswith("dra_report:"):
        rest = ref[len("dra_report:") :]
        top, _, sub = rest.partition("/")
        candidates = []
        if top in _DATA_FOLDERS:
            with contextlib.suppress(FileNotFoundError):
                candidates.append(data_dir(top) / sub)
        if top == "dra_report":  # the form of display_name before its data folders were named
            candidates.append(PACKAGE_DIR / sub)
        candidates.append(PACKAGE_DIR / rest)
        return next((c for c in candidates if c.exists()), candidates[0])
    path = Path(ref)
    return path if path.is_absolute() else manifest_dir / path


# --------------------------------------------------------------------------- manifest schema


Sha256 = Annotated[str, Field(pattern=r"^[0-9a-f]{64}$")]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class _Command(_Strict):
    kind: Kind
    argv: list[str]
    command_line: str
    cwd: str
    options: dict[str, Any]


class _SceneRun(_Strict):
    name: str
    path: str
    output: str

    @field_validator("output")
    @classmethod
    def _inside(cls, value: str) -> str:
        return _inside_folder(value)


class _CellEntry(_Strict):
    key: str
    id: str
    name: str
    revision: str
    path: str
    parameters: dict[str, Any]
    geometry: dict[str, Any]
    scenes: list[_SceneRun]


class _InputEntry(_Strict):
    role: str
    name: str
    path: str
    size_bytes: int = Field(ge=0)
    sha256: Sha256


class _OutputEntry(_Strict):
    path: str
    size_bytes: int = Field(ge=0)
    sha256: Sha256

    @field_validator("path")
    @classmethod
    def _inside(cls, value: str) -> str:
        return _inside_folder(value)


class _Manifest(_Strict):
    format: Literal["dra_report manifest"]
    schema_version: Literal[1]
    created_utc: str
    command: _Command
    cells: list[_CellEntry] = Field(min_length=1)
    inputs: list[_InputEntry]
    software: dict[str, str]
    outputs: list[_OutputEntry]
    log: str | None = None


def _inside_folder(value: str) -> str:
    parts = PurePosixPath(value).parts
    if not parts or PurePosixPath(value).is_absolute() or ".." in parts or "\\" in value:
        raise ValueError("must be a path inside the manifest's folder, with '/' separators")
    return value


# --------------------------------------------------------------------------- build and write


def _input_records(found: Sequence[tuple[str, Path]], manifest_dir: Path) -> list[dict[str, Any]]:
    seen: dict[Path, dict[str, Any]] = {}
    for role, p in found:
        path = Path(p)
        if path.is_file() and path.resolve() not in seen:
            seen[path.resolve()] = {
                "role": role,
                "name": display_name(path),
                "path": path_ref(path, manifest_dir),
                "size_bytes": path.stat().st_size,
                "sha256": sha256_file(path),
            }
    order = {role: i for i, role in enumerate(ROLES)}
    return sorted(seen.values(), key=lambda r: (order.get(r["role"], len(ROLES)), r["name"]))


def default_scene_outputs(
    assessments_by_cell: Mapping[str, Sequence[Assessment]],
) -> dict[str, list[str]]:
    """Output folder of each run, relative to the output folder, as ``assess`` lays them out.

    One cell: the scene's folder name (:func:`dra_report.outputs.scene_output_names`). Several
    cells: ``<cell key>/<scene folder name>``.
    """
    from dra_report.outputs import scene_output_names

    several = len(assessments_by_cell) > 1
    out = {}
    for key, assessments in assessments_by_cell.items():
        names = scene_output_names([a.scene.meta.name for a in assessments])
        out[key] = [f"{key}/{n}" if several else n for n in names]
    return out


def build_manifest(
    *,
    kind: str,
    argv: Sequence[str],
    cell_paths: Mapping[str, Path] | Sequence[Path],
    scene_paths: Sequence[Path],
    assessments_by_cell: Mapping[str, Sequence[Assessment]],
    params_by_cell: Mapping[str, Parameters],
    output_dir: Path,
    options: Mapping[str, Any] | None = None,
    scene_outputs_by_cell: Mapping[str, Sequence[str]] | None = None,
    cwd: Path | None = None,
    created_utc: str | None = None,
) -> dict[str, Any]:
    """The manifest of one run, without its ``outputs`` (:func:`write_manifest` adds them).

    Args:
        kind: ``assess``, ``demo``, ``compare`` or ``sweep``.
        argv: the command's arguments after ``dra-report``, as typed.
        cell_paths: the cell file of each key of ``assessments_by_cell`` (a mapping, or a
            sequence in the order of its keys). A sweep's variants must be cell files for the
            rerun to find them.
        scene_paths: the scene folders, in the order of each cell's assessments.
        assessments_by_cell: the assessments of each cell, keyed by a label unique in the run
            (the cell id for ``assess``).
        params_by_cell: the parameters each cell was assessed with, same keys.
        output_dir: the folder the manifest is written to; paths are relative to it.
        options: the command's options (``--revision``, ``--no-pdf``, a sweep's grid, ...);
            ``revision`` overrides the cells' own revision.
        scene_outputs_by_cell: folder of each assessment's tables, relative to
            ``output_dir`` (default: :func:`default_scene_outputs`).
        cwd: the working folder ``argv`` is relative to (default: the current one); recorded
            relative to ``output_dir``.
        created_utc: the time of the run (default: now), ISO 8601 UTC.

    Returns:
        Plain JSON data; the layout is in the module docstring.

    Raises:
        ValueError: the mappings do not match, or a run's output folder does not exist (a
            programming error of the caller, not an input error).
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
    output_dir = Path(output_dir)
    keys = list(assessments_by_cell)
    if isinstance(cell_paths, Mapping):
        paths = {k: Path(cell_paths[k]) for k in keys}
    else:
        if len(cell_paths) != len(keys):
            raise ValueError(f"{len(cell_paths)} cell paths for {len(keys)} cells")
        paths = {k: Path(p) for k, p in zip(keys, cell_paths, strict=True)}
    if set(params_by_cell) != set(keys):
        raise ValueError("params_by_cell and assessments_by_cell must have the same keys")
    outputs = (
        {k: list(v) for k, v in scene_outputs_by_cell.items()}
        if scene_outputs_by_cell is not None
        else default_scene_outputs(assessments_by_cell)
    )
    opts = _json_safe(dict(options or {}))
    cells = []
    found: list[tuple[str, Path]] = []
    for key in keys:
        assessments = list(assessments_by_cell[key])
        if not assessments:
            raise ValueError(f"cell {key!r} has no assessments")
        if len(assessments) != len(scene_paths) or len(outputs.get(key, [])) != len(scene_paths):
            raise ValueError(f"cell {key!r}: assessments, scene paths and outputs differ in number")
        cell = assessments[0].cell
        scenes = []
        for a, scene_path, out in zip(assessments, scene_paths, outputs[key], strict=True):
            if not (output_dir / out).is_dir():
                raise ValueError(f"output folder {out!r} of scene {a.scene.meta.name!r} missing")
            scenes.append(
                {
                    "name": a.scene.meta.name,
                    "path": path_ref(Path(scene_path), output_dir),
                    "output": PurePosixPath(out).as_posix(),
                }
            )
        cells.append(
            {
                "key": key,
                "id": cell.id,
                "name": cell.spec.cell.name,
                "revision": str(opts.get("revision") or cell.spec.cell.revision or ""),
                "path": path_ref(paths[key], output_dir),
                "parameters": _json_safe(params_by_cell[key].to_dict()),
                "geometry": _json_safe(assessments[0].geometry),
                "scenes": scenes,
            }
        )
        found += input_paths(cell, assessments)
    work = Path.cwd() if cwd is None else Path(cwd)
    return {
        "format": FORMAT,
        "schema_version": SCHEMA_VERSION,
        "created_utc": created_utc or _utc_now(),
        "command": {
            "kind": kind,
            "argv": [str(a) for a in argv],
            "command_line": shlex.join(["dra-report", *map(str, argv)]),
            "cwd": _posix_relpath(work.resolve(), output_dir.resolve()) or work.as_posix(),
            "options": opts,
        },
        "cells": cells,
        "inputs": _input_records(found, output_dir),
        "software": software_versions(),
        "outputs": [],
    }


def _output_records(output_dir: Path, exclude: Sequence[Path] = ()) -> list[dict[str, Any]]:
    skip = {(output_dir / MANIFEST_NAME).resolve(), *(Path(p).resolve() for p in exclude)}
    records = []
    for path in sorted(output_dir.rglob("*")):
        if path.is_file() and path.resolve() not in skip:
            records.append(
                {
                    "path": path.relative_to(output_dir).as_posix(),
                    "size_bytes": path.stat().st_size,
                    "sha256": sha256_file(path),
                }
            )
    return records


def write_manifest(
    output_dir: Path, manifest: Mapping[str, Any], *, log_path: Path | None = None
) -> Path:
    """Hash every output file now in ``output_dir`` and write ``manifest.json`` there.

    Call it after every output is written: the manifest itself is the only file not listed.

    Args:
        output_dir: the output folder.
        manifest: from :func:`build_manifest`.
        log_path: the assessment log the run will be appended to; recorded as ``log`` so that
            :func:`verify` finds the run's entry (and not listed as an output when it is
            kept in the folder).

    Returns:
        The manifest's path.
    """
    output_dir = Path(output_dir)
    data = dict(manifest)
    exclude = []
    if log_path is not None:
        data["log"] = path_ref(Path(log_path), output_dir)
        exclude.append(Path(log_path))
    data["outputs"] = _output_records(output_dir, exclude)
    text = _dumps_manifest(_json_safe(data))
    path = output_dir / MANIFEST_NAME
    fd, tmp = tempfile.mkstemp(dir=output_dir, prefix=".manifest-", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    return path


def _validation_problems(exc: ValidationError) -> list[Problem]:
    return [Problem(".".join(str(p) for p in err["loc"]), err["msg"]) for err in exc.errors()]


def _load_manifest(path: Path) -> tuple[Path, _Manifest, dict[str, Any]]:
    path = Path(path)
    if path.is_dir():
        path = path / MANIFEST_NAME
    if not path.is_file():
        raise ManifestError(
            path, [Problem("", "manifest not found; is this an output folder of dra-report?")]
        )
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise ManifestError(path, [Problem("", f"cannot be read: {exc}")]) from None
    except json.JSONDecodeError as exc:
        raise ManifestError(
            path, [Problem(f"line {exc.lineno}, column {exc.colno}", f"not JSON: {exc.msg}")]
        ) from None
    if not isinstance(data, dict):
        raise ManifestError(path, [Problem("", "must hold a JSON object")])
    try:
        model = _Manifest.model_validate(data)
    except ValidationError as exc:
        raise ManifestError(path, _validation_problems(exc)) from None
    return path, model, data


def read_manifest(path: Path) -> dict[str, Any]:
    """Read and check a manifest (``path`` is the output folder or the ``manifest.json``).

    Returns:
        The manifest's plain data.

    Raises:
        ManifestError: missing, unreadable, not JSON, or not a manifest of this schema
            version (every problem listed).
    """
    return _load_manifest(path)[2]


# --------------------------------------------------------------------------- verify


@dataclass(frozen=True)
class Difference:
    """One file that does not match its manifest.

    Attributes:
        kind: ``input changed``, ``input missing``, ``output changed``, ``output missing``,
            ``output not in manifest``, ``rerun differs`` or ``rerun failed``.
        file: the file as the manifest names it (paths relative to the manifest's folder).
        detail: what was expected and what was found.
    """

    kind: DifferenceKind
    file: str
    detail: str

    def __str__(self) -> str:
        return f"{self.kind}: {self.file}: {self.detail}"


@dataclass(frozen=True)
class VerifyResult:
    """The outcome of :func:`verify`.

    Attributes:
        manifest_path: the manifest checked.
        differences: every mismatch, inputs first, then outputs, then the rerun.
        inputs_checked: input files re-hashed.
        outputs_checked: output files re-hashed.
        rerun_files_checked: files of the rerun compared with the recorded ones (0 without
            the rerun).
        notes: facts that explain a difference without being one (other software versions).
    """

    manifest_path: Path
    differences: tuple[Difference, ...]
    inputs_checked: int
    outputs_checked: int
    rerun_files_checked: int
    notes: tuple[str, ...] = field(default=())

    @property
    def ok(self) -> bool:
        """True when every file matches."""
        return not self.differences


def _short(sha: str) -> str:
    return sha[:12]


_MISSING: dict[str, DifferenceKind] = {"input": "input missing", "output": "output missing"}
_CHANGED: dict[str, DifferenceKind] = {"input": "input changed", "output": "output changed"}


def _check_file(
    path: Path | None, size: int, sha: str, label: str, what: Literal["input", "output"]
) -> Difference | None:
    if path is None or not path.is_file():
        return Difference(_MISSING[what], label, "not found")
    now = sha256_file(path)
    if now == sha:
        return None
    return Difference(
        _CHANGED[what],
        label,
        f"SHA-256 {_short(now)}... ({path.stat().st_size} bytes), recorded {_short(sha)}... "
        f"({size} bytes)",
    )


def _dict_changes(recorded: Mapping[str, Any], now: Mapping[str, Any]) -> list[str]:
    keys = sorted(set(recorded) | set(now))
    return [k for k in keys if recorded.get(k) != now.get(k)]


def _rerun(
    manifest: _Manifest, folder: Path, recorded: Mapping[str, str]
) -> tuple[list[Difference], int]:
    from dra_report.assessment import assess
    from dra_report.cell import load_cell
    from dra_report.outputs import write_assessment
    from dra_report.parameters import derive_parameters
    from dra_report.scene import load_scene

    differences: list[Difference] = []
    compared = 0
    with tempfile.TemporaryDirectory(prefix="dra-verify-") as tmp:
        for index, entry in enumerate(manifest.cells):
            try:
                cell = load_cell(resolve_ref(entry.path, folder))
                params = derive_parameters(cell)
            except DraError as exc:
                differences.append(Difference("rerun failed", entry.path, str(exc)))
                continue
            changed = _dict_changes(entry.parameters, _json_safe(params.to_dict()))
            if changed:
                differences.append(
                    Difference(
                        "rerun differs",
                        entry.path,
                        f"derived parameters differ from the recorded ones: {', '.join(changed)}",
                    )
                )
            for i, run in enumerate(entry.scenes):
                try:
                    result = assess(
                        cell, load_scene(resolve_ref(run.path, folder)), parameters=params
                    )
                except DraError as exc:
                    differences.append(Difference("rerun failed", run.path, str(exc)))
                    continue
                if i == 0:
                    key = entry.geometry.get("capsule_fit_key")
                    if key != result.geometry.get("capsule_fit_key"):
                        differences.append(
                            Difference(
                                "rerun differs",
                                entry.path,
                                f"capsule fit key {result.geometry.get('capsule_fit_key')}, "
                                f"recorded {key}",
                            )
                        )
                target = Path(tmp) / str(index) / run.output
                for written in write_assessment(result, target):
                    rel = f"{run.output}/{written.name}"
                    compared += 1
                    sha = sha256_file(written)
                    if rel not in recorded:
                        differences.append(
                            Difference("rerun differs", rel, "written by the rerun, not recorded")
                        )
                    elif recorded[rel] != sha:
                        differences.append(
                            Difference(
                                "rerun differs",
                                rel,
                                f"the rerun gives SHA-256 {_short(sha)}..., recorded "
                                f"{_short(recorded[rel])}...",
                            )
                        )
    return differences, compared


def _log_of(manifest: _Manifest, folder: Path) -> Path | None:
    if manifest.log is None:
        return None
    try:
        return resolve_ref(manifest.log, folder)
    except DraError:
        return None


def _log_notes(manifest: _Manifest, manifest_path: Path, log_path: Path | None) -> list[str]:
    """Whether the assessment log still holds this run (a removed last entry is found here)."""
    if manifest.log is None:
        return []
    if log_path is None or not log_path.is_file():
        return [f"assessment log {manifest.log} not found: the run's log entry is not checked"]
    sha = sha256_file(manifest_path)
    try:
        entries = [_parse_entry(raw) for raw in _read_log_lines(log_path)]
    except LogError as exc:
        return [str(exc)]
    if any(e is not None and e.get("manifest_sha256") == sha for e in entries):
        return []
    return [
        f"assessment log {manifest.log} has no entry for this manifest (SHA-256 {_short(sha)}...)"
    ]


def verify(output_dir: Path, *, rerun: bool = True) -> VerifyResult:
    """Check an output folder against its manifest.

    Re-hashes every input and output file listed, reports files in the folder that the
    manifest does not list, and (with ``rerun``) assesses every recorded scene again from the
    recorded paths, writes its tables into a temporary folder and compares their SHA-256 with
    the recorded outputs. Reports (HTML, PDF) hold the date: they are re-hashed, not rerun.

    Args:
        output_dir: the output folder (or its ``manifest.json``).
        rerun: rerun the assessment (the slow part).

    Returns:
        Every difference found; ``result.ok`` when there is none.

    Raises:
        ManifestError: the manifest is missing, unreadable or invalid.
    """
    manifest_path, manifest, _ = _load_manifest(Path(output_dir))
    folder = manifest_path.parent
    differences: list[Difference] = []
    for item in manifest.inputs:
        try:
            path: Path | None = resolve_ref(item.path, folder)
        except DraError:
            path = None
        diff = _check_file(path, item.size_bytes, item.sha256, item.path, "input")
        if diff is not None:
            differences.append(Difference(diff.kind, diff.file, f"{item.role} file: {diff.detail}"))
    recorded = {o.path: o.sha256 for o in manifest.outputs}
    for out in manifest.outputs:
        diff = _check_file(folder / out.path, out.size_bytes, out.sha256, out.path, "output")
        if diff is not None:
            differences.append(diff)
    listed = set(recorded) | {MANIFEST_NAME}
    log_path = _log_of(manifest, folder)
    for path in sorted(folder.rglob("*")):
        rel = path.relative_to(folder).as_posix()
        if log_path is not None and path.resolve() == log_path.resolve():
            continue
        if path.is_file() and rel not in listed and not rel.startswith(".manifest-"):
            differences.append(
                Difference("output not in manifest", rel, "added after the run was recorded")
            )
    compared = 0
    if rerun:
        rerun_diffs, compared = _rerun(manifest, folder, recorded)
        differences += rerun_diffs
    notes = _log_notes(manifest, manifest_path, log_path)
    current = software_versions()
    changed = _dict_changes(manifest.software, current)
    if changed:
        notes.append(
            "software differs from the recorded run: "
            + ", ".join(
                f"{k} {manifest.software.get(k, 'absent')} -> {current.get(k, 'absent')}"
                for k in changed
            )
        )
    return VerifyResult(
        manifest_path=manifest_path,
        differences=tuple(differences),
        inputs_checked=len(manifest.inputs),
        outputs_checked=len(manifest.outputs),
        rerun_files_checked=compared,
        notes=tuple(notes),
    )


# --------------------------------------------------------------------------- assessment log


def default_log_path(output_dir: Path) -> Path:
    """The default assessment log of an output folder: ``audit.jsonl`` in its parent."""
    return Path(output_dir).resolve().parent / LOG_NAME


def _sha_text(text: str | bytes) -> str:
    data = text.encode("utf-8") if isinstance(text, str) else text
    return hashlib.sha256(data).hexdigest()


def entry_hash(entry: Mapping[str, Any]) -> str:
    """SHA-256 of a log entry's content: its canonical JSON without ``entry_sha256``."""
    return _sha_text(_dumps_line({k: v for k, v in entry.items() if k != "entry_sha256"}))


def _current_user() -> str:
    try:
        return getpass.getuser() or "unknown"
    except Exception:  # no login name, no USER variable, no passwd entry (containers)
        return "unknown"


@contextlib.contextmanager
def _locked(fh: IO[bytes]) -> Iterator[None]:
    """An exclusive lock so that concurrent runs do not fork the chain (POSIX only)."""
    try:
        import fcntl
    except ImportError:  # Windows: appends are not serialised
        yield
        return
    fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
    try:
        yield
    finally:
        fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def _last_line(data: bytes) -> bytes | None:
    stripped = data.rstrip(b"\n")
    return stripped.rsplit(b"\n", 1)[-1] if stripped else None


def _next_seq(data: bytes) -> int:
    """The next entry's number: one more than the last entry's, damaged lines counted."""
    lines = data.rstrip(b"\n").split(b"\n") if data.strip() else []
    for after, raw in enumerate(reversed(lines)):
        entry = _parse_entry(raw)
        if entry is not None:
            return int(entry["seq"]) + after + 1
    return len(lines) + 1


def append_log_entry(
    log_path: Path,
    *,
    kind: str,
    cells: Sequence[tuple[str, str]],
    output_dir: Path,
    manifest_sha256: str,
    time_utc: str | None = None,
    user: str | None = None,
) -> dict[str, Any]:
    """Append one run to the assessment log (created when missing); never rewrites a line.

    Args:
        log_path: the JSON Lines log.
        kind: the command (``assess``, ``demo``, ``compare``, ``sweep``).
        cells: ``(cell id, revision)`` of each cell of the run.
        output_dir: the run's output folder, recorded relative to the log's folder.
        manifest_sha256: SHA-256 of the run's ``manifest.json``.
        time_utc: the time of the entry (default: now), ISO 8601 UTC.
        user: who ran it (default: the login name, ``unknown`` when there is none).

    Raises:
        LogError: the log cannot be created or appended to.

    Returns:
        The entry written: ``seq`` (1, 2, ...), ``time_utc``, ``user``, ``kind``, ``cells``
        (``[{"id", "revision"}]``), ``output``, ``manifest_sha256``, ``prev_sha256`` (SHA-256
        of the previous line, 64 zeros for the first) and ``entry_sha256``.
    """
    log_path = Path(log_path)
    rel = _posix_relpath(Path(output_dir).resolve(), log_path.resolve().parent)
    try:
        log_path.parent.mkdir(parents=True, exist_ok=True)
        with log_path.open("a+b") as fh, _locked(fh):
            fh.seek(0)
            data = fh.read()
            last = _last_line(data)
            seq = _next_seq(data)
            entry: dict[str, Any] = {
                "seq": seq,
                "time_utc": time_utc or _utc_now(),
                "user": user if user is not None else _current_user(),
                "kind": kind,
                "cells": [{"id": str(i), "revision": str(r)} for i, r in cells],
                "output": rel if rel is not None else Path(output_dir).name,
                "manifest_sha256": manifest_sha256,
                "prev_sha256": _sha_text(last) if last is not None else ZERO_HASH,
            }
            entry["entry_sha256"] = entry_hash(entry)
            line = _dumps_line(entry).encode("utf-8") + b"\n"
            if data and not data.endswith(b"\n"):
                line = b"\n" + line  # a partial last line stays a line of its own
            fh.write(line)
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as exc:
        raise LogError(log_path, [Problem("", f"cannot append to the log: {exc}")]) from None
    return entry


@dataclass(frozen=True)
class LogProblem:
    """One problem of an assessment log.

    Attributes:
        line: the line number (1-based) concerned.
        kind: ``malformed``, ``edited``, ``removed``, ``reordered`` or ``chain broken``.
        message: what was found, naming the entry by its time and cell.
    """

    line: int
    kind: LogProblemKind
    message: str

    def __str__(self) -> str:
        return f"line {self.line}: {self.kind}: {self.message}"


_ENTRY_KEYS = {"seq": int, "time_utc": str, "prev_sha256": str, "entry_sha256": str, "cells": list}


def _read_log_lines(path: Path) -> list[bytes]:
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise LogError(path, [Problem("", "assessment log not found")]) from None
    except OSError as exc:
        raise LogError(path, [Problem("", f"cannot be read: {exc}")]) from None
    lines = data.split(b"\n")
    if lines and lines[-1] == b"":
        lines.pop()
    return lines


def _parse_entry(raw: bytes) -> dict[str, Any] | None:
    try:
        entry = json.loads(raw)
    except (ValueError, UnicodeDecodeError):
        return None
    if not isinstance(entry, dict):
        return None
    for key, kind in _ENTRY_KEYS.items():
        if not isinstance(entry.get(key), kind) or isinstance(entry.get(key), bool):
            return None
    return entry


def _cell_ids(entry: Mapping[str, Any]) -> list[str]:
    return [str(c.get("id", "?")) for c in entry.get("cells", []) if isinstance(c, dict)]


def _describe(entry: Mapping[str, Any]) -> str:
    return f"entry {entry['seq']} ({entry['time_utc']}, cell {', '.join(_cell_ids(entry))})"


def _label(n: int, entry: Mapping[str, Any] | None) -> str:
    return f"line {n}" if entry is None else f"line {n}, {_describe(entry)}"


def verify_log(path: Path) -> list[LogProblem]:
    """Check an assessment log's hash chain.

    Finds a malformed line, an entry edited in place (its content no longer matches its
    ``entry_sha256``), a removed entry (a gap in ``seq``), a reordered entry (``seq`` going
    back), and an entry rewritten with a recomputed hash (the next line's ``prev_sha256`` no
    longer matches). Removing the last entries leaves no trace in the log itself;
    :func:`verify` notes an output folder whose run has no entry in its log.

    Args:
        path: the JSON Lines log.

    Returns:
        Every problem found, in line order; empty when the log is intact.

    Raises:
        LogError: the log does not exist or cannot be read.
    """
    lines = _read_log_lines(path)
    entries = [_parse_entry(raw) for raw in lines]
    problems: list[LogProblem] = []
    edited: set[int] = set()
    reordered: set[int] = set()
    gap_before: set[int] = set()
    seen: dict[int, int] = {}
    highest = 0
    for n, (raw, entry) in enumerate(zip(lines, entries, strict=True), start=1):
        if entry is None:
            what = "an empty line" if not raw.strip() else "not a log entry (JSON object)"
            problems.append(LogProblem(n, "malformed", f"{what}; the log was edited"))
            continue
        seq = entry["seq"]
        if entry_hash(entry) != entry["entry_sha256"]:
            edited.add(n)
            problems.append(
                LogProblem(
                    n, "edited", f"{_describe(entry)}: its content does not match its entry hash"
                )
            )
        if seq in seen:
            reordered.add(n)
            problems.append(
                LogProblem(
                    n,
                    "reordered",
                    f"{_describe(entry)}: appears a second time (first at line {seen[seq]})",
                )
            )
        elif seq < highest:
            reordered.add(n)
            problems.append(
                LogProblem(
                    n, "reordered", f"{_describe(entry)}: out of order, comes after entry {highest}"
                )
            )
        seen.setdefault(seq, n)
        highest = max(highest, seq)
    present = set(seen)
    numbered = [(n, e) for n, e in enumerate(entries, start=1) if e is not None]
    malformed = [n for n, e in enumerate(entries, start=1) if e is None]
    gaps: dict[tuple[int, int], list[int]] = {}
    for missing in sorted(set(range(1, highest + 1)) - present):
        before = [(n, e) for n, e in numbered if e["seq"] < missing]
        after = [(n, e) for n, e in numbered if e["seq"] > missing]
        prev_n = max(before, key=lambda x: x[1]["seq"])[0] if before else 0
        next_n = min(after, key=lambda x: x[1]["seq"])[0]
        gaps.setdefault((prev_n, next_n), []).append(missing)
    for (prev_n, next_n), missing_seqs in gaps.items():
        gap_before.add(next_n)
        damaged = sum(1 for n in malformed if min(prev_n, next_n) < n < max(prev_n, next_n))
        if len(missing_seqs) <= damaged:
            continue  # the entries are there, damaged: reported as malformed above
        prev_e = entries[prev_n - 1] if prev_n else None
        where = f"between {_label(prev_n, prev_e)} and " if prev_e is not None else "before "
        numbers = ", ".join(str(m) for m in missing_seqs)
        problems.append(
            LogProblem(
                next_n,
                "removed",
                f"entr{'y' if len(missing_seqs) == 1 else 'ies'} {numbers} "
                f"{'is' if len(missing_seqs) == 1 else 'are'} missing: removed {where}"
                f"{_label(next_n, entries[next_n - 1])}",
            )
        )
    for n, entry in numbered:
        expected = ZERO_HASH if n == 1 else _sha_text(lines[n - 2])
        if entry["prev_sha256"] == expected:
            continue
        previous = entries[n - 2] if n > 1 else None
        consecutive = (previous is not None and previous["seq"] + 1 == entry["seq"]) or (
            n == 1 and entry["seq"] == 1
        )
        explained = n - 1 in edited or n in reordered or n - 1 in reordered or n in gap_before
        if not consecutive or explained:
            continue
        if previous is None:
            message = (
                f"{_describe(entry)}: the first entry's previous hash is not 64 zeros: the start "
                "of the log was rewritten"
            )
        else:
            message = (
                f"{_describe(previous)} does not match the hash recorded by the entry after "
                "it: one of them was rewritten with a recomputed entry hash"
            )
        problems.append(LogProblem(max(n - 1, 1), "chain broken", message))
    return sorted(problems, key=lambda p: p.line)


@dataclass(frozen=True)
class HistoryEntry:
    """One run of a cell, for a report's revision history.

    Attributes:
        line: line of the log.
        time_utc: when the run was recorded (ISO 8601 UTC).
        user: who ran it.
        kind: the command.
        cell_id: the cell asked for.
        revision: that cell's revision in this run.
        output: the output folder, relative to the log's folder.
        manifest_sha256: SHA-256 of the run's manifest.
    """

    line: int
    time_utc: str
    user: str
    kind: str
    cell_id: str
    revision: str
    output: str
    manifest_sha256: str


def history(log_path: Path, cell_id: str) -> list[HistoryEntry]:
    """Every run of cell ``cell_id`` in an assessment log, oldest first.

    Lines that are not entries are skipped (:func:`verify_log` reports them); a missing log
    has no history.
    """
    if not Path(log_path).is_file():
        return []
    found = []
    for n, raw in enumerate(_read_log_lines(log_path), start=1):
        entry = _parse_entry(raw)
        if entry is None:
            continue
        for cell in entry["cells"]:
            if isinstance(cell, dict) and cell.get("id") == cell_id:
                found.append(
                    HistoryEntry(
                        line=n,
                        time_utc=entry["time_utc"],
                        user=str(entry.get("user", "")),
                        kind=str(entry.get("kind", "")),
                        cell_id=cell_id,
                        revision=str(cell.get("revision", "")),
                        output=str(entry.get("output", "")),
                        manifest_sha256=str(entry.get("manifest_sha256", "")),
                    )
                )
                break
    return found
