"""Loading parameter files: ``extends`` chains, ``--set`` overrides and validation.

A file may start from another one with ``extends: other.yaml`` (deep merge, the child wins); any value
can be overridden with ``key.path=value`` (the value parsed as YAML). Every problem is reported as a
:class:`~irs_lib.core.errors.ConfigError` naming the field, the value and the allowed range.
"""

from __future__ import annotations

from pathlib import Path

import yaml
from pydantic import ValidationError

from irs_lib.config.schema import Params
from irs_lib.core.errors import ConfigError


def _deep_merge(base: dict, child: dict) -> dict:
    out = dict(base)
    for key, value in child.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = value
    return out


def _read_yaml(path: Path, seen: tuple[Path, ...] = (), base: Path | None = None) -> dict:
    """The merged mapping of ``path`` and its ``extends`` chain. ``base`` takes the place of the chain's
    root (the ancestor that extends nothing, normally paper.yaml), so a file that extends a figure's file
    keeps that figure's sweep on another profile."""
    path = Path(path)
    if path.resolve() in seen:
        raise ConfigError(f"{path}: 'extends' forms a cycle")
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ConfigError(f"parameter file not found: {path}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: the top level must be a mapping, got {type(data).__name__}")
    parent = data.pop("extends", None)
    if parent is None:
        if base is None:
            return data
        if seen:                                # the root of a chain below the named file: the base instead
            return _read_yaml(base)
        return _deep_merge(_read_yaml(base), data)      # the named file extends nothing: the base goes under it
    return _deep_merge(_read_yaml(path.parent / str(parent), seen + (path.resolve(),), base), data)


def apply_overrides(data: dict, overrides: list[str] | tuple[str, ...]) -> dict:
    """Apply ``key.path=value`` overrides (value parsed as YAML) to a raw parameter mapping."""
    data = _deep_merge({}, data)
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"--set {item!r}: expected key.path=value")
        path, raw = item.split("=", 1)
        parts = [p for p in path.strip().split(".") if p]
        if not parts:
            raise ConfigError(f"--set {item!r}: empty key")
        try:
            value = yaml.safe_load(raw)
        except yaml.YAMLError as exc:
            raise ConfigError(f"--set {path}: value {raw!r} is not valid YAML ({exc})") from None
        node = data
        for part in parts[:-1]:
            nxt = node.get(part)
            if nxt is None:
                nxt = {}
                node[part] = nxt
            if not isinstance(nxt, dict):
                raise ConfigError(f"--set {path}: {part!r} is not a mapping")
            node = nxt
        node[parts[-1]] = value
    return data


def format_validation_error(exc: ValidationError) -> str:
    """One line per problem: ``field.path: message (got value)``."""
    lines = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in err["loc"]) or "(top level)"
        msg = err["msg"]
        if err["type"] == "extra_forbidden":
            msg = "unknown parameter (misspelt or not part of the schema)"
        got = err.get("input")
        shown = "" if isinstance(got, dict) else f" (got {got!r})"
        lines.append(f"{loc}: {msg}{shown}")
    return "invalid parameters:\n  " + "\n  ".join(lines)


def params_from_dict(data: dict) -> Params:
    """Validate a raw mapping; raises ConfigError naming each bad field."""
    try:
        return Params.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc)) from None


def load_params(path: str | Path, overrides: list[str] | tuple[str, ...] = (),
                base: str | Path | None = None) -> Params:
    """Read, merge (``extends``), override and validate a parameter file.

    ``base`` replaces the root of the file's ``extends`` chain (e.g. a figure's sweep, or an ablation
    that extends a figure's file, on the smoke profile).
    """
    return params_from_dict(
        apply_overrides(_read_yaml(Path(path), base=None if base is None else Path(base)), list(overrides))
    )
