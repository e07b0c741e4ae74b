"""A scenario key as data (type, default, unit, range, plant models, help), and a section read from its keys.

A section is one table of a scenario file. Reading it checks that every key given is one of its keys, then
reads each key in table order: a key with a `parse` function is read by it, a simple key (number, whole,
choice, boolean, text) by its kind and range. An absent key reads as its default (as if written in the file);
an absent key without a default is left out. `check_models` refuses a key set (away from its default) on a
plant model that does not take it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

from ..plants.options import PLANT_MODELS
from .fields import MAX_MAGNITUDE, ScenarioError, boolean, choice, number, table, text, whole

__all__ = ["Key", "Section", "Reading", "SIMPLE_KINDS", "JSBSIM_PLANTS", "check_models", "models_phrase", "to_toml"]

#: the kinds a key is read by without a parse function of its own
SIMPLE_KINDS = ("number", "whole", "choice", "boolean", "text")
#: the plants flown in JSBSim (every model but the paper's)
JSBSIM_PLANTS = tuple(m for m in PLANT_MODELS if m != "paper")


@dataclass
class Reading:
    """What a key's parse function sees: the section as given, the keys read so far, and facts from elsewhere
    (m: the number of outputs, scheduled: the law is scheduled)."""

    raw: Mapping[str, Any]
    values: dict[str, Any]
    outer: Mapping[str, Any]


@dataclass(frozen=True)
class Key:
    """One scenario key: its facts, its reading, and how `Scenario.to_dict` writes it."""

    name: str
    #: number, whole, choice, boolean, text, or (with `parse`) list, table, ...
    kind: str
    #: the resolved default; None: none (absent = not set, `help` says what that means)
    default: Any = None
    help: str = ""
    unit: str = ""
    #: the plant models that take the key (any other refuses it away from its default)
    models: tuple[str, ...] = PLANT_MODELS
    choices: tuple[str, ...] = ()
    positive: bool = False
    nonnegative: bool = False
    magnitude: float = MAX_MAGNITUDE
    #: number: allowed low..high (open: strictly between); whole: low..high
    bounds: tuple[float, float] | None = None
    open_bounds: bool = False
    #: text: the most characters (None: fields' default, 2000)
    max_length: int | None = None
    #: parse(where, value, reading) -> the resolved value, for keys that are not simple
    parse: Callable[[str, Any, Reading], Any] | None = field(default=None, compare=False)
    #: the allowed values in words, for a key with its own parse
    allowed: str = ""
    #: the key must be given; the missing-key message's hint
    required: str = ""
    #: keys this one replaces (`--set` of one removes the others)
    excludes: tuple[str, ...] = ()
    #: to_dict writes the key: always; changed (only away from its default); model (only on a model in `models`)
    write: str = "always"

    def read(self, where: str, value: Any, reading: Reading) -> Any:
        """The key's value checked and resolved; `where` names it in errors."""
        if self.parse is not None:
            return self.parse(where, value, reading)
        if self.kind == "number":
            x = number(where, value, positive=self.positive, nonnegative=self.nonnegative, magnitude=self.magnitude)
            if self.bounds is not None:
                lo, hi = self.bounds
                if not (lo < x < hi if self.open_bounds else lo <= x <= hi):
                    span = f"strictly between {lo:g} and {hi:g}" if self.open_bounds else f"{lo:g}..{hi:g}"
                    raise ScenarioError(f"{where}: {x:g} is out of range; allowed {span}{f' ({self.unit})' if self.unit else ''}")
            return x
        if self.kind == "whole":
            return whole(where, value, *self.bounds)
        if self.kind == "choice":
            return choice(where, value, self.choices)
        if self.kind == "boolean":
            return boolean(where, value)
        if self.kind == "text":
            return text(where, value) if self.max_length is None else text(where, value, max_length=self.max_length)
        raise AssertionError(f"{where}: kind {self.kind!r} needs a parse function")


@dataclass(frozen=True)
class Section:
    """One table of a scenario file (name "" for the top level), its keys in order; `tables` are further keys
    that are sections of their own."""

    name: str
    keys: tuple[Key, ...]
    tables: tuple[str, ...] = ()

    def __getitem__(self, name: str) -> Key:
        return next(k for k in self.keys if k.name == name)

    @property
    def names(self) -> tuple[str, ...]:
        """Every key allowed here, in table order."""
        return tuple(k.name for k in self.keys) + self.tables

    def where(self, key: Key) -> str:
        return f"{self.name}.{key.name}" if self.name else key.name

    def default(self, name: str) -> Any:
        """A dataclass field with the key's default (a fresh copy of a table's)."""
        value = self[name].default
        return field(default_factory=lambda: dict(value)) if isinstance(value, Mapping) else field(default=value)

    def read(self, value: Any, outer: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """The section's keys checked and resolved, in table order; keys without a default or parse of their
        own (e.g. controller.q0, read with q by the schema) are left out."""
        raw = table(self.name, value, self.names)
        for key in self.keys:
            if key.required and key.name not in raw:
                raise ScenarioError(f"{self.where(key)}: missing; {key.required}")
        reading = Reading(raw, {}, outer or {})
        for key in self.keys:
            if key.parse is None and key.kind not in SIMPLE_KINDS:
                continue
            if key.name in raw:
                reading.values[key.name] = key.read(self.where(key), raw[key.name], reading)
            elif key.default is not None:
                reading.values[key.name] = key.read(self.where(key), _as_given(key.default), reading)
        return reading.values


def check_models(section: Section, values: Mapping[str, Any], model: str) -> None:
    """Refuse the first key (table order) set away from its default on a plant model that does not take it."""
    for key in section.keys:
        if model not in key.models and key.name in values and values[key.name] != key.default:
            raise ScenarioError(f"{section.where(key)}: applies to {models_phrase(key.models)} only (model is {model!r})")


def models_phrase(models: tuple[str, ...]) -> str:
    """The plant models in words: the JSBSim plants, model 'x', models 'x' and 'y'."""
    if models == JSBSIM_PLANTS:
        return "the JSBSim plants"
    quoted = [f"'{m}'" for m in models]
    if len(quoted) == 1:
        return f"model {quoted[0]}"
    return f"models {', '.join(quoted[:-1])} and {quoted[-1]}"


def to_toml(value: Any) -> Any:
    """A resolved value as TOML-ready data: tuples as lists, mappings as dicts (copies)."""
    if isinstance(value, (tuple, list)):
        return [to_toml(v) for v in value]
    if isinstance(value, Mapping):
        return {k: to_toml(v) for k, v in value.items()}
    return value


def _as_given(default: Any) -> Any:
    """A default as a file would give it (tuples as lists), for the key's own check."""
    return list(default) if isinstance(default, tuple) else default
