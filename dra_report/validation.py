"""Reading YAML input files; pydantic validation errors as problems.

One wording for every input file (cell, scene, skeleton, catalog): the YAML path of the key,
what was found and what is allowed; unknown keys get the nearest valid key suggested.
"""

from __future__ import annotations

import types
import typing
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ValidationError

from dra_report.errors import InputError, Problem, unknown_name_message


def _strip_optional(annotation: Any) -> Any:
    """``X | None`` -> ``X``; ``Annotated[X, ...]`` -> ``X``."""
    if typing.get_origin(annotation) is Annotated:
        annotation = typing.get_args(annotation)[0]
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        if len(args) == 1:
            return _strip_optional(args[0])
    return annotation


def _is_model(annotation: Any) -> bool:
    return isinstance(annotation, type) and issubclass(annotation, BaseModel)


def _step(annotation: Any, part: str | int) -> Any:
    """The annotation one step down a pydantic error location (None when unknown)."""
    annotation = _strip_optional(annotation)
    if _is_model(annotation):
        for name, field in annotation.model_fields.items():
            if part in (name, field.alias):
                return field.annotation
        return None
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin in (list, tuple, Sequence) and isinstance(part, int) and args:
        return args[0]
    if origin is dict and args:
        return args[1]
    if origin in (typing.Union, types.UnionType):
        # A discriminated union puts the tag into the location: pick the member it names.
        for member in args:
            if _is_model(member):
                for field in member.model_fields.values():
                    if typing.get_origin(field.annotation) is Literal and part in typing.get_args(
                        field.annotation
                    ):
                        return member
    return None


def _allowed_keys(model: type[BaseModel], loc: Sequence[str | int]) -> list[str] | None:
    annotation: Any = model
    for part in loc:
        annotation = _step(annotation, part)
        if annotation is None:
            return None
    annotation = _strip_optional(annotation)
    if _is_model(annotation):
        return [field.alias or name for name, field in annotation.model_fields.items()]
    return None


def _format_loc(loc: Sequence[str | int]) -> str:
    text = ""
    for part in loc:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text


def _shown_loc(model: type[BaseModel], loc: Sequence[str | int]) -> list[str | int]:
    """The location without discriminated-union tags (keys the user did not write)."""
    shown: list[str | int] = []
    annotation: Any = model
    for part in loc:
        stripped = _strip_optional(annotation) if annotation is not None else None
        is_tag = typing.get_origin(stripped) in (typing.Union, types.UnionType)
        annotation = _step(annotation, part) if annotation is not None else None
        if not is_tag:
            shown.append(part)
    return shown


def _num(x: Any) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


def _describe(value: Any) -> str:
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return repr(value)


def _message(err: Any) -> str:
    """What was found and what is allowed, in plain words, for one pydantic error."""
    kind, ctx, got = err["type"], err.get("ctx", {}), err.get("input")
    if kind == "greater_than":
        return f"must be > {_num(ctx['gt'])}, got {_describe(got)}"
    if kind == "greater_than_equal":
        return f"must be >= {_num(ctx['ge'])}, got {_describe(got)}"
    if kind == "less_than":
        return f"must be < {_num(ctx['lt'])}, got {_describe(got)}"
    if kind == "less_than_equal":
        return f"must be <= {_num(ctx['le'])}, got {_describe(got)}"
    if kind in ("float_parsing", "float_type", "int_parsing", "int_type", "int_from_float"):
        return f"must be a number, got {_describe(got)}"
    if kind == "string_type":
        return f"must be a text, got {_describe(got)}"
    if kind == "string_too_short":
        return "must not be empty"
    if kind == "literal_error":
        return f"must be one of {ctx['expected']}, got {_describe(got)}"
    if kind in ("model_type", "dict_type", "model_attributes_type"):
        return f"must be a mapping of keys, got {_describe(got)}"
    if kind == "list_type":
        return f"must be a list, got {_describe(got)}"
    if kind == "value_error":
        return str(ctx.get("error", err["msg"]))
    if kind == "finite_number":
        return f"must be a finite number, got {_describe(got)}"
    return f"{err['msg']}, got {_describe(got)}"


def pydantic_problems(error: ValidationError, model: type[BaseModel]) -> list[Problem]:
    """Turn a pydantic validation error into problems naming the YAML key.

    Args:
        error: the error raised by ``model.model_validate``.
        model: the model that was validated (to list the allowed keys at each location).

    Returns:
        One problem per pydantic error, in pydantic's order.
    """
    problems: list[Problem] = []
    for item in error.errors(include_url=False):
        loc = list(item["loc"])
        shown = _shown_loc(model, loc)
        kind = item["type"]
        if kind == "extra_forbidden":
            allowed = _allowed_keys(model, loc[:-1]) or []
            problems.append(
                Problem(_format_loc(shown), unknown_name_message("key", str(loc[-1]), allowed))
            )
        elif kind == "missing":
            problems.append(Problem(_format_loc(shown), "required key is missing"))
        elif kind == "union_tag_invalid":
            ctx = item.get("ctx", {})
            problems.append(
                Problem(
                    _format_loc([*shown, ctx.get("discriminator", "").strip("'")]),
                    f"must be one of {ctx.get('expected_tags')}, got {ctx.get('tag')!r}",
                )
            )
        else:
            problems.append(Problem(_format_loc(shown), _message(item)))
    return problems


def read_yaml_mapping(path: Path, error: type[InputError] = InputError) -> dict[str, Any]:
    """Read a YAML file that must hold a mapping, with ``yaml.safe_load`` only.

    Raises:
        InputError: (of class ``error``) missing file, YAML syntax error, not a mapping.
    """
    if not path.is_file():
        raise error(path, [Problem("", "file not found")])
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise error(path, [Problem(where, f"not valid YAML: {problem}")]) from None
    except UnicodeDecodeError as exc:
        raise error(path, [Problem("", f"not a UTF-8 text file ({exc.reason})")]) from None
    if not isinstance(data, dict):
        raise error(path, [Problem("", f"must be a YAML mapping, got {type(data).__name__}")])
    return data
