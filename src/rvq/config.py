"""Frozen-dataclass configurations: building them from TOML or ``key=value`` strings.

Every experiment and agent is configured by one frozen dataclass whose fields carry their
defaults and documentation. This module turns user input into such a dataclass and
rejects anything it cannot map exactly: an unknown key, a value of the wrong type, or a
value its ``__post_init__`` refuses. Each failure is a :class:`ConfigError` naming the field.
"""

from __future__ import annotations

import ast
import dataclasses
import functools
import inspect
import math
import os
import textwrap
import tomllib
import types
import typing
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any, Literal, TypeVar, get_args, get_origin

from rvq.errors import ConfigError, UnknownKeyError

T = TypeVar("T")

TASKS: dict[type, str] = {}
"""Config class -> the task name ``rvq config show`` takes for it (filled by :func:`task_config`)."""


def task_config(name: str):
    """Class decorator: ``cls`` is what ``rvq config show NAME`` prints, and its key errors point there."""

    def mark(cls: type[T]) -> type[T]:
        TASKS[cls] = name
        return cls

    return mark


def show_hint(cls: type) -> str:
    task = TASKS.get(cls, "TASK")
    return f"'rvq config show {task}' lists every key with its default and meaning"


# --- checks used by the configs' __post_init__ -------------------------------------------


def check_positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ConfigError(f"{name} must be a positive number, got {value!r}: set {name} above 0")


def check_non_negative(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
        raise ConfigError(f"{name} must be a non-negative number, got {value!r}: set {name} to 0 or more")


def check_noise(name: str, value: float, most: float) -> None:
    """A noise's std is non-negative and at most ``most`` (its module's named bound)."""
    check_non_negative(name, value)
    if value > most:
        raise ConfigError(f"{name} must be at most {most:g}, got {value!r}: set {name} between 0 and {most:g}")


def check_unit_interval(name: str, value: float, *, open_left: bool = False, open_right: bool = False) -> None:
    ok = isinstance(value, (int, float)) and (0 < value if open_left else 0 <= value) and (
        value < 1 if open_right else value <= 1)
    if not ok:
        bound = ("(0" if open_left else "[0") + (", 1)" if open_right else ", 1]")
        raise ConfigError(f"{name} must lie in {bound}, got {value!r}: set {name} to a number in {bound}")


def check_seed(name: str, value: int) -> None:
    """numpy's SeedSequence takes non-negative integers only."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ConfigError(f"{name} must be a non-negative integer, got {value!r}: set {name} to 0, 1, 2, ...")


def check_budget(seeds: int, episodes: int, bytes_per_episode: int = 200, bytes_per_seed: int = 2_000_000) -> None:
    """Refuse a run whose per-seed results could not fit in this machine's memory.

    The estimate is generous on purpose (a seed's episode rows and its agent): it only
    stops the budgets that would end in a MemoryError, not the merely large ones.
    """
    need = seeds * (episodes * bytes_per_episode + bytes_per_seed)
    try:
        have = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return
    if need > have:
        raise ConfigError(f"seeds = {seeds} x {episodes} episodes needs about {need / 2**30:.3g} GiB of memory, "
                          f"more than this machine's {have / 2**30:.3g} GiB; run fewer seeds (or several sweeps)")


MAX_EPISODE_STEPS = 1_000_000
"""The longest step limit of an episode or trial (``env.max_episode_steps``, ``env.max_cycles``): two thousand
times the paper's navigation limit (500), a thousand times its bar limit (1000)."""
MAX_RUN_STEPS = 10**10
"""The most environment steps one run may schedule (seeds x episodes x the step limit): about a thousand times
the paper's largest experiment (20 seeds x 600 trials x 1000 cycles), so a mistyped budget is refused before it
starts instead of running without end in sight."""


def check_step_limit(name: str, value: int) -> None:
    """A step limit is a whole number of steps in [1, MAX_EPISODE_STEPS]."""
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_EPISODE_STEPS:
        raise ConfigError(f"{name} must be an integer in [1, {MAX_EPISODE_STEPS}] (MAX_EPISODE_STEPS), got {value!r}: "
                          f"set {name} to the longest episode worth waiting for (500, say)")


def check_run_steps(seeds: int, episodes: int, step_limit: int, eval_every: int = 0, eval_episodes: int = 0) -> None:
    """Refuse a run whose budget could schedule more than MAX_RUN_STEPS environment steps: its training
    episodes and, every ``eval_every`` of them, ``eval_episodes`` evaluation episodes (and two greedy ones)."""
    evaluated = -(-episodes // eval_every) * (eval_episodes + 2) if eval_every else 0
    total = seeds * (episodes + evaluated) * step_limit
    if total > MAX_RUN_STEPS:
        also = f" + {evaluated} evaluation" if evaluated else ""
        raise ConfigError(f"seeds = {seeds} x ({episodes} training{also}) episodes x {step_limit} steps is up to "
                          f"{total:.3g} environment steps, more than {MAX_RUN_STEPS:.0e} (MAX_RUN_STEPS): run fewer "
                          "seeds, episodes or evaluation episodes (eval_epsilon_episodes, eval_episodes), or a "
                          "shorter step limit")


def check_reward_scale(value: float) -> None:
    """A reward scale divides the units' reinforcement: 0, NaN, a negative or an infinite one would wreck it."""
    if not (math.isfinite(value) and value > 0.0):
        raise ConfigError(f"reward_scale must be a finite positive number, got {value!r}: set reward_scale to the size "
                          "of the task's rewards (1 leaves them as they are)")


def check_finite(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value)):
        raise ConfigError(f"{name} must be a finite number, got {value!r}: set {name} to a finite number")


# --- building a dataclass from plain data ------------------------------------------------


def _type_name(tp: Any) -> str:
    if get_origin(tp) is Literal:
        return "one of " + ", ".join(repr(a) for a in get_args(tp))
    if get_origin(tp) is not None:
        return str(tp).replace("typing.", "")
    return getattr(tp, "__name__", str(tp))


def _coerce(name: str, tp: Any, value: Any) -> Any:
    origin = get_origin(tp)
    if isinstance(value, Mapping) and not dataclasses.is_dataclass(tp) and not _takes_table(tp):
        # a table where a value goes names no key of this value: refuse it rather than guess
        where = f"[{name}] in a config file or --set {name}.KEY=..."
        also = ""
        if name.rpartition(".")[2] == "agent":
            also = f"; an agent's parameters go under its kind's table, e.g. [rvq] or --set rvq.alpha=0.3"
        raise ConfigError(f"{name} takes {_type_name(tp)}, not a table ({where} gave {dict(value)!r}){also}")
    if origin is Literal:
        if value not in get_args(tp):
            raise ConfigError(f"{name} must be {_type_name(tp)}, got {value!r}")
        return value
    if origin in (typing.Union, types.UnionType):
        options = get_args(tp)
        if value is None and type(None) in options:
            return None
        errors = []
        for option in options:
            if option is type(None):
                continue
            try:
                return _coerce(name, option, value)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(errors[0] if len(errors) == 1 else f"{name}: no allowed type fits {value!r}")
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{name} must be a list, got {value!r}")
        args = get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(f"{name}[{i}]", args[0], v) for i, v in enumerate(value))
        if len(args) != len(value):
            raise ConfigError(f"{name} must have {len(args)} entries, got {len(value)}")
        return tuple(_coerce(f"{name}[{i}]", a, v) for i, (a, v) in enumerate(zip(args, value)))
    if origin is dict:  # a table of named values (a gym task's env_kwargs)
        if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
            raise ConfigError(f"{name} must be a table of named values ([{name}] in TOML), got {value!r}")
        return dict(value)
    if dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return value
        if not isinstance(value, Mapping):
            raise ConfigError(f"{name} must be a table, got {value!r}")
        return from_mapping(tp, value, prefix=f"{name}.")
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{name} must be true or false, got {value!r}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{name} must be an integer, got {value!r}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{name} must be a number, got {value!r}")
        # TOML spells nan and inf; no rvq setting means either, and both poison every result downstream
        if not math.isfinite(value):
            raise ConfigError(f"{name} must be a finite number, got {value!r}: set {name} to a finite number")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{name} must be a string, got {value!r}")
        return value
    return value


def _takes_table(tp: Any) -> bool:
    if get_origin(tp) in (typing.Union, types.UnionType):
        return any(_takes_table(t) or dataclasses.is_dataclass(t) for t in get_args(tp))
    return tp is Any or get_origin(tp) in (dict, Mapping) or tp in (dict, Mapping)


def from_mapping(cls: type[T], data: Mapping[str, Any], *, prefix: str = "") -> T:
    """Build the dataclass ``cls`` from ``data``, rejecting unknown keys and wrong types."""
    try:
        return _from_mapping(cls, data, prefix)
    except UnknownKeyError as exc:
        if prefix:  # the outermost call knows the config the user typed keys for
            raise
        raise UnknownKeyError(f"{exc}; {show_hint(cls)}") from None


def _from_mapping(cls: type[T], data: Mapping[str, Any], prefix: str) -> T:
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = [k for k in data if k not in fields]
    if unknown:
        known = ", ".join(sorted(fields))
        raise UnknownKeyError(f"unknown config key '{prefix}{unknown[0]}' (known keys: {known})")
    kwargs = {}
    for key, value in data.items():
        default = _field_default(fields[key])
        if dataclasses.is_dataclass(default) and isinstance(value, Mapping):
            # a table overlays the field's own default (which may differ from its class's defaults)
            value = merge(to_dict(default), value, strict=False)  # _coerce names a mismatch precisely
        kwargs[key] = _coerce(prefix + key, hints[key], value)
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        # a message that opens with one of the class's fields names it in the table the user typed it in
        opening = str(exc).split(" ", 1)[0].rstrip(":,")
        if prefix and not str(exc).startswith(prefix) and opening in {f.name for f in dataclasses.fields(cls)}:
            raise ConfigError(prefix + str(exc)) from None
        raise


def _field_default(f: dataclasses.Field) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return None


def to_dict(config: Any) -> dict[str, Any]:
    """The dataclass as plain data (tuples become lists), for JSON and TOML output."""

    def plain(value: Any) -> Any:
        if dataclasses.is_dataclass(value):
            return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
        if isinstance(value, (list, tuple)):
            return [plain(v) for v in value]
        return value

    return plain(config)


def unrecorded(recorded: dict, written: dict) -> list[str]:
    """The keys of ``written`` (a config as :func:`to_dict` gives it) that ``recorded`` (a config file read back)
    lacks, dotted, tables included: keys added to rvq after the file was written, which read back as today's
    defaults and so may not be what its run ran. A None is written as no key."""
    missing = []
    for key, value in written.items():
        if value is None:
            continue
        if key not in recorded:
            missing.append(key)
        elif isinstance(value, dict) and isinstance(recorded[key], dict):
            missing += [f"{key}.{k}" for k in unrecorded(recorded[key], value)]
    return missing


def parse_value(text: str) -> Any:
    """A ``--set`` value read as a TOML literal (``0.5``, ``true``, ``[1, 2]``), else a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text
    except RecursionError:
        raise ConfigError(f"--set value {text[:40]!r}... is nested too deeply: give a flat value or list") from None


def parse_overrides(items: Iterable[str]) -> dict[str, Any]:
    """``["a=1", "b.c=x"]`` as a nested mapping ``{"a": 1, "b": {"c": "x"}}``."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError(f"override '{item}' is not of the form key=value")
        node = out
        parts = key.split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ConfigError(f"override '{item}' conflicts with another override")
        node[parts[-1]] = parse_value(text.strip())
    return out


def merge(base: Mapping[str, Any], extra: Mapping[str, Any], *, strict: bool = True,
          _path: str = "") -> dict[str, Any]:
    """``extra`` laid over ``base``, tables merged key by key.

    A table on one side and a value on the other is a ConfigError naming the key: replacing
    one by the other would silently drop what the user wrote (``[agent]`` in a file beside ``--agent``).
    """
    out = dict(base)
    for key, value in extra.items():
        old = out.get(key)
        if isinstance(value, Mapping) and isinstance(old, Mapping):
            out[key] = merge(old, value, strict=strict, _path=f"{_path}{key}.")
            continue
        if strict and old is not None and value is not None and isinstance(old, Mapping) != isinstance(value, Mapping):
            table, plain = (old, value) if isinstance(old, Mapping) else (value, old)
            raise ConfigError(f"{_path}{key} is given both as a table ({dict(table)!r}) and as a value ({plain!r}); "
                              f"it is one or the other ('rvq config show TASK' says which)")
        out[key] = value
    return out


MAX_TOML_BYTES = 1 << 20
"""The largest TOML file rvq reads (a config, a layout, a sweep spec): 1 MiB is thousands of times any real one,
and a bound keeps ``--config /dev/zero`` or a runaway file from filling memory before a line is parsed."""


def read_text_file(path: str | Path, what: str = "file", limit: int = MAX_TOML_BYTES) -> str:
    """A regular UTF-8 file's text, at most ``limit`` bytes; anything else is a one-line ConfigError naming ``path``."""
    path = Path(path)
    try:
        # a device or a pipe (/dev/zero, a FIFO) has no size to check and may never end
        if path.exists() and not path.is_file():
            kind = "a folder" if path.is_dir() else "not a regular file"
            raise ConfigError(f"{what} {path} is {kind}: give the path of a TOML file")
        with path.open("rb") as fh:
            data = fh.read(limit + 1)
    except FileNotFoundError:
        raise ConfigError(f"{what} not found: {path}") from None
    except IsADirectoryError:
        raise ConfigError(f"{what} {path} is a folder, not a TOML file") from None
    except OSError as exc:
        raise ConfigError(f"cannot read {what} {path}: {exc.strerror}") from None
    if len(data) > limit:
        raise ConfigError(f"{what} {path} is larger than {limit} bytes (MAX_TOML_BYTES): give a smaller file")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path} is not UTF-8 text (byte {exc.start}); TOML files must be UTF-8") from None


def parse_toml(text: str, source: str) -> dict[str, Any]:
    """TOML text as data; malformed or absurdly nested text is a one-line ConfigError naming ``source``."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"malformed TOML in {source}: {exc}") from None
    except RecursionError:
        raise ConfigError(f"malformed TOML in {source}: nested too deeply; flatten its arrays or tables") from None


def load_toml(path: str | Path, what: str = "config file") -> dict[str, Any]:
    """Read a TOML file; a missing, oversized or malformed file is a one-line ConfigError."""
    return parse_toml(read_text_file(path, what), str(path))


def _toml_literal(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        if isinstance(value, float) and not math.isfinite(value):
            return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_literal(v) for v in value) + "]"
    if isinstance(value, dict):  # an inline table (a gym task's env_kwargs)
        return "{" + ", ".join(f"{_toml_literal(str(k))} = {_toml_literal(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"cannot write {value!r} as TOML")


def dumps_toml(data: Mapping[str, Any], _prefix: str = "") -> str:
    """A small TOML writer for resolved configs (scalars, lists and nested tables).

    ``None`` values are left out: TOML has no null, and leaving the key out restores the
    dataclass default, which is what ``None`` stands for in rvq's configs.
    """
    lines = [f"{k} = {_toml_literal(v)}" for k, v in data.items() if v is not None and not isinstance(v, Mapping)]
    for key, value in data.items():
        if isinstance(value, Mapping):
            name = f"{_prefix}{key}"
            lines.append(f"\n[{name}]")
            lines.append(dumps_toml(value, _prefix=name + ".").rstrip("\n"))
    return "\n".join(line for line in lines if line) + "\n"


# --- documentation of the fields, for ``rvq config show`` -----------------------------------


def field_docs(cls: type) -> dict[str, str]:
    """Each field's attribute docstring (the string literal right under it), base classes included."""
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if dataclasses.is_dataclass(klass):
            docs.update(_own_field_docs(klass))
    return docs


@functools.cache
def _own_field_docs(cls: type) -> dict[str, str]:
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    except (OSError, TypeError, SyntaxError):  # no source (a frozen app): the keys without their text
        return {}
    body = tree.body[0].body if tree.body and isinstance(tree.body[0], ast.ClassDef) else []
    docs = {}
    for node, after in zip(body, body[1:]):
        if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and isinstance(after, ast.Expr)
                and isinstance(after.value, ast.Constant) and isinstance(after.value.value, str)):
            docs[node.target.id] = " ".join(inspect.cleandoc(after.value.value).split())
    return docs


@dataclasses.dataclass(frozen=True)
class KeyDoc:
    """One key of a config as ``rvq config show`` prints it."""

    key: str
    default: Any
    kind: str
    doc: str


def describe(config: Any, *, skip: Callable[[str], bool] = lambda key: False, prefix: str = "") -> list[KeyDoc]:
    """Every leaf key of a config instance (nested tables flattened to ``a.b``), its value, type and doc.

    ``skip(key)``: leave out a key (and a table with everything under it).
    """
    cls = type(config)
    hints = typing.get_type_hints(cls)
    docs = field_docs(cls)
    out: list[KeyDoc] = []
    # plain keys before tables, as a TOML file lays them out (an inherited table would come first otherwise)
    ordered = sorted(dataclasses.fields(cls), key=lambda f: dataclasses.is_dataclass(getattr(config, f.name)))
    for f in ordered:
        key = prefix + f.name
        if not f.init or skip(key):
            continue
        value = getattr(config, f.name)
        if dataclasses.is_dataclass(value):
            if docs.get(f.name):
                out.append(KeyDoc(key, None, "table", docs[f.name]))
            out.extend(describe(value, skip=skip, prefix=key + "."))
        else:
            out.append(KeyDoc(key, value, _type_name(hints[f.name]), docs.get(f.name, "")))
    return out


def toml_value(value: Any) -> str:
    """A value as ``--set`` and TOML take it; None (a key left out) as ``(unset)``."""
    return "(unset)" if value is None else _toml_literal(value)
