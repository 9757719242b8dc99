"""The checks of a composed config against the schema (:mod:`mimic.config.schema`): every value within its field's
:class:`~mimic.config.fields.Check`, no key missing, no key the schema lacks (Hydra's ``+key=value`` can add one
that composition lets through).

:func:`validate_config` checks a whole composed config (``scripts/train.py`` before anything is built);
:func:`typed_section` checks one section and returns it as its dataclass (what the env factory, the character
and the task loaders build from). A problem is a :class:`~mimic.errors.ConfigError` that names every bad key.
"""

from __future__ import annotations

import dataclasses
import difflib
import typing
from collections.abc import Mapping
from enum import Enum
from typing import Any, TypeVar, Union

from omegaconf import MISSING, DictConfig, ListConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from mimic.config.schema import TASK_SCHEMAS, Config, TaskCfg
from mimic.errors import ConfigError

T = TypeVar("T")


def _plain(cfg) -> Any:
    if isinstance(cfg, (DictConfig, ListConfig)):
        return OmegaConf.to_container(cfg, resolve=True, enum_to_str=True)
    return cfg


def _enum_name(value):
    return value.name if isinstance(value, Enum) else value


def _without_optional(hint):
    if typing.get_origin(hint) is Union:
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        return args[0] if len(args) == 1 else hint
    return hint


def _section_type(hint) -> type | None:
    """The schema a field of type ``hint`` holds (``CharacterCfg``, ``Optional[CharacterCfg]``), or None."""
    hint = _without_optional(hint)
    return hint if isinstance(hint, type) and dataclasses.is_dataclass(hint) else None


def _entry_type(hint) -> type | None:
    """The schema of the values of a ``Dict[str, <schema>]`` field, or None."""
    hint = _without_optional(hint)
    if typing.get_origin(hint) is dict:
        return _section_type(typing.get_args(hint)[1])
    return None


def section_schema(node: Mapping, schema: type) -> type:
    """The schema of a section: ``schema``, but a task section's is the one its ``name`` has (TASK_SCHEMAS)."""
    if issubclass(schema, TaskCfg) and isinstance(node, Mapping):
        return TASK_SCHEMAS.get(str(node.get("name")), schema)
    return schema


def field_schemas(schema: type) -> dict[str, tuple[dataclasses.Field, Any]]:
    """Field name -> (its dataclass field, its resolved type) of ``schema``."""
    hints = typing.get_type_hints(schema)
    return {f.name: (f, hints[f.name]) for f in dataclasses.fields(schema)}


def _is_missing(node: Mapping, key: str) -> bool:
    if isinstance(node, DictConfig):
        return OmegaConf.is_missing(node, key)
    return node[key] == MISSING


def _check_section(node: Mapping, schema: type, prefix: str, problems: list[str]) -> None:
    schema = section_schema(node, schema)
    fields = field_schemas(schema)
    present = set(node.keys())
    for key in present - set(fields):
        close = difflib.get_close_matches(str(key), list(fields), n=1)
        hint = f" (did you mean '{prefix}{close[0]}'?)" if close else ""
        problems.append(f"unknown config key '{prefix}{key}'{hint}: {schema.__name__} in mimic/config/schema.py has "
                        f"no such key, so it would be ignored")
    for name, (f, hint) in fields.items():
        if name not in present:
            if f.default is MISSING and f.default_factory is dataclasses.MISSING:
                problems.append(f"{prefix}{name}: missing (it has no default, so its config must set it)")
            continue
        if _is_missing(node, name):
            problems.append(f"{prefix}{name}: missing (it has no default, so its config must set it)")
            continue
        value = node[name]
        if value is None:
            continue
        if (section := _section_type(hint)) is not None:
            if isinstance(value, Mapping):
                _check_section(value, section, f"{prefix}{name}.", problems)
            continue
        if (entry := _entry_type(hint)) is not None:
            for key, item in value.items() if isinstance(value, Mapping) else ():
                if isinstance(item, Mapping):
                    _check_section(item, entry, f"{prefix}{name}.{key}.", problems)
            continue
        check = f.metadata.get("check")
        if check is not None and (why := check.problem(_enum_name(value))) is not None:
            problems.append(f"{prefix}{name}={_plain(value)!r} is not allowed: {why}")


def typed_section(node: Mapping, schema: type[T], key: str) -> T:
    """Section ``key`` of a config (``node``: a mapping or a DictConfig) as an instance of ``schema`` (of the
    schema its name picks, for a task): a :class:`ConfigError` names every wrong type, unknown or missing key and
    value out of its field's bounds. ``key`` "" names the keys as they are (a config file of its own)."""
    schema = section_schema(node, schema)
    try:
        merged = OmegaConf.merge(OmegaConf.structured(schema), node)
    except OmegaConfBaseException as exc:
        where = ".".join(part for part in (key, exc.full_key) if part) or "config"
        raise ConfigError(f"{where}: {str(exc).splitlines()[0]}") from None
    problems: list[str] = []
    _check_section(merged, schema, f"{key}." if key else "", problems)
    if problems:
        raise ConfigError("; ".join(problems))
    return OmegaConf.to_object(merged)


def validate_config(cfg) -> None:
    """Raise :class:`ConfigError` naming every key of ``cfg`` (a composed config) whose value its field does not
    allow, that is missing, or that the schema does not have (e.g. added with ``+env.num_env=3``)."""
    problems: list[str] = []
    _check_section(cfg, Config, "", problems)
    if problems:
        raise ConfigError("; ".join(problems))
