"""A study's runs in bulk: validated per grid point, their ids computed without resolving each run, one table.

A run is (grid point, sample); its values are the grid point's assignments, the sample's draws and the sample's
seed. Resolving and validating a run costs about 2 ms (parse_scenario, then the TOML text its id hashes), so a
study of 10^6 runs cannot resolve each in the client. Instead, for each grid point and each combination of
`choice` values that occurs:

- two runs are resolved for real: every normal and uniform key at its smallest draw (and one sample's seed), then
  at its largest (another sample's seed). That validates the grid point with each random key at both ends of its
  draws (a key's allowed range is an interval; a rule over several keys is checked at those two corners);
- the two resolved scenarios are compared: the leaves that differ are where the random values and the seed land
  (q0 lands in each entry of q); each must be one key's value at both ends, nothing else may differ (else that
  grid point resolves each run for real). The resolved TOML text is then cut at those leaves, and a run's text,
  whose sha256 is its id, is the pieces joined with its own values' literals (the same text tomli-w writes, checked
  at both ends). A value that could change the text's shape (a short literal such as 1.0, a default that a
  scenario leaves out; a seed of 0, which is not written) resolves that run for real.

So the run ids are what they always were (sha256 of the resolved scenario's TOML, 16 hex digits): the same run has
the same id in any study, and a study resumed after this change skips the runs it had stored before it.
"""

from __future__ import annotations

import hashlib
import itertools
import zlib
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..toml_io import dumps_toml
from .draws import draw_column, run_seeds

__all__ = ["Plan", "build_plan", "run_id", "SHORT_LITERAL"]

#: a value whose TOML literal is at most this long may be a default (1.0, 0.0, 0.5) that a scenario leaves out: the
#: run with it is resolved for real (a draw of a normal or a uniform has 16-17 digits)
SHORT_LITERAL = 6


def run_id(scenario: Mapping[str, Any]) -> str:
    """A run's stable id: sha256 of its resolved scenario as TOML (seed included), 16 hex digits."""
    return hashlib.sha256(dumps_toml(dict(scenario)).encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Plan:
    """Every run of a study, grid point major: ids, grid points, samples, seeds (each one per run) and the draws
    (one per sample: the same at every grid point)."""

    ids: list
    grid_point: np.ndarray
    sample: np.ndarray
    seed: np.ndarray
    #: random key -> its draws per sample: float64 (normal, uniform) or the index into its choice values (int64)
    draws: Mapping[str, np.ndarray]
    #: runs resolved for real (no template fitted, or a value that could change the text's shape)
    resolved: int = 0

    def __len__(self) -> int:
        return len(self.ids)


class _NoTemplate(Exception):
    pass


def _literal(value: Any, kind: type) -> str:
    return repr(float(value)) if kind is float else str(int(value))


def _diff(a: Any, b: Any, path: tuple, in_aot: bool, out: list) -> None:
    """The leaves where a and b differ: (path, a, b, inside an array of tables); _NoTemplate if their shapes do."""
    if isinstance(a, Mapping):
        if not isinstance(b, Mapping) or list(a) != list(b):
            raise _NoTemplate
        for k in a:
            _diff(a[k], b[k], path + (k,), in_aot, out)
    elif isinstance(a, list):
        if not isinstance(b, list) or len(a) != len(b):
            raise _NoTemplate
        aot = in_aot or (bool(a) and all(isinstance(v, Mapping) for v in a))
        for i, (x, y) in enumerate(zip(a, b)):
            _diff(x, y, path + (i,), aot, out)
    elif type(a) is not type(b) or a != b:
        out.append((path, a, b, in_aot))


def _set(data: Any, path: tuple, value: Any) -> Any:
    """A copy of `data` with the leaf at `path` replaced (the containers on the way copied)."""
    if not path:
        return value
    head, rest = path[0], path[1:]
    copy = dict(data) if isinstance(data, Mapping) else list(data)
    copy[head] = _set(data[head], rest, value)
    return copy


@dataclass(frozen=True)
class _Template:
    pieces: tuple[str, ...]
    slots: tuple[tuple[str, type], ...]  # (value name, float or int) between consecutive pieces

    def fill(self, values: Mapping[str, Any]) -> str:
        """The text with each slot's value (of its kind, float or int) written as tomli-w writes it."""
        return self.fill_literals({name: _literal(values[name], kind) for name, kind in self.slots})

    def fill_literals(self, literals: Mapping[str, str]) -> str:
        parts = [self.pieces[0]]
        for (name, _), piece in zip(self.slots, self.pieces[1:]):
            parts.append(literals[name])
            parts.append(piece)
        return "".join(parts)


def _template(a: dict, b: dict, ends: Mapping[str, tuple[Any, Any]]) -> _Template | None:
    """The text template of the scenarios resolved at both ends (a, b) of the varying values `ends` (name ->
    (value at a, value at b)), or None where the scenarios differ otherwise than in those values' leaves."""
    leaves: list = []
    try:
        _diff(a, b, (), False, leaves)
    except _NoTemplate:
        return None
    marked, markers = a, []
    for i, (path, x, y, in_aot) in enumerate(leaves):
        kind = type(x)
        if in_aot or kind not in (float, int) or type(y) is not kind:
            return None  # an array of tables is laid out by its text's length; bools and strings are not drawn
        names = [n for n, (va, vb) in ends.items() if type(va) is kind and va == x and vb == y]
        if len(names) != 1:
            return None
        literal = f"7.{i:05d}13579246e-299"
        marked = _set(marked, path, float(literal))
        markers.append((literal, names[0], kind))
    text = dumps_toml(marked)
    pieces, slots, rest = [], [], text
    placed = sorted(markers, key=lambda m: text.find(m[0]))
    for literal, name, kind in placed:
        if text.count(literal) != 1:
            return None
        head, rest = rest.split(literal, 1)
        pieces.append(head)
        slots.append((name, kind))
    pieces.append(rest)
    template = _Template(tuple(pieces), tuple(slots))
    at_a = {n: va for n, (va, _) in ends.items()}
    at_b = {n: vb for n, (_, vb) in ends.items()}
    if template.fill(at_a) != dumps_toml(a) or template.fill(at_b) != dumps_toml(b):
        return None
    return template


def build_plan(grid: Mapping[str, Sequence[tuple[Any, Mapping[str, Any]]]], random: Mapping[str, tuple[str, tuple]],
               samples: int, seed: int, max_seed: int,
               resolve: Callable[[Mapping[str, Any], str], dict]) -> Plan:
    """Every run's id, grid point, sample and seed, and the draws. `resolve(values, which)` is the resolved scenario
    (a dict) of the base with `values` set, or a one-line StudyError naming `which` and the key."""
    j = np.arange(samples, dtype=np.int64)
    if not samples:  # no Monte Carlo (a study that is only a search): no run planned, nothing to validate here
        empty = np.zeros(0, dtype=np.int64)
        return Plan(ids=[], grid_point=empty, sample=empty, seed=empty,
                    draws={k: np.zeros(0, dtype=np.int64 if kind == "choice" else np.float64)
                           for k, (kind, _) in random.items()})
    draws = {key: draw_column(seed, j, zlib.crc32(key.encode()), kind, params)
             for key, (kind, params) in random.items()}
    seeds = run_seeds(seed, j, max_seed)
    continuous = [k for k, (kind, _) in random.items() if kind != "choice"]
    choices = [k for k, (kind, _) in random.items() if kind == "choice"]
    if choices:
        stacked = np.stack([draws[k] for k in choices], axis=1)
        combos, which_combo = np.unique(stacked, axis=0, return_inverse=True)
        which_combo = which_combo.reshape(-1)
    else:
        combos, which_combo = np.zeros((1, 0), dtype=np.int64), np.zeros(samples, dtype=np.int64)
    members = [np.flatnonzero(which_combo == c) for c in range(len(combos))]
    low = {k: float(draws[k].min()) for k in continuous}
    high = {k: float(draws[k].max()) for k in continuous}
    columns = {k: draws[k].tolist() for k in continuous}  # Python floats, read once per run
    seed_list = seeds.tolist()
    axes = list(grid)
    n_points = int(np.prod([len(levels) for levels in grid.values()])) if grid else 1
    ids: list = [None] * (n_points * samples)
    run_seed = np.empty(n_points * samples, dtype=np.int64)
    resolved = 0
    for g, point in enumerate(itertools.product(*grid.values())):
        fixed: dict[str, Any] = {}
        for _, assign in point:
            fixed.update(assign)
        shown_point = ", ".join(f"{a}={label}" for a, (label, _) in zip(axes, point))[:200]
        where_point = f"study grid point {g}" + (f" ({shown_point})" if shown_point else "")
        for c, combo in enumerate(combos):
            rows = members[c]
            if not len(rows):
                continue
            chosen = {k: random[k][1][int(i)] for k, i in zip(choices, combo)}
            base = {**fixed, **chosen}
            seed_slot = "seed" not in base
            ends: dict[str, tuple[Any, Any]] = {}
            if seed_slot:
                first, second = int(rows[0]), int(rows[-1])
                ends["seed"] = (seed_list[first], seed_list[second])
            for k in continuous:
                ends[k] = (low[k], high[k])
            at_a = {**base, **{k: va for k, (va, _) in ends.items()}}
            at_b = {**base, **{k: vb for k, (_, vb) in ends.items()}}
            varied = f"{where_point}, random keys at their smallest draws" if continuous else where_point
            a = resolve(at_a, f"{varied} ({_shown(at_a, fixed)})")
            b = a if at_b == at_a else resolve(at_b, f"{where_point}, random keys at their largest draws "
                                                      f"({_shown(at_b, fixed)})")
            resolved += 1 + (b is not a)
            template = _template(a, b, {n: e for n, e in ends.items() if e[0] != e[1]} if b is not a else {})
            slotted = dict(template.slots) if template else {}
            constant = {n: va for n, (va, _) in ends.items() if n not in slotted}  # the text holds these values
            fixed_seed = None if seed_slot else int(base["seed"])
            for s in rows.tolist():
                index = g * samples + s
                values = {k: columns[k][s] for k in continuous}
                values["seed"] = seed_list[s] if seed_slot else fixed_seed
                run_seed[index] = values["seed"]
                literals = {n: _literal(values[n], kind) for n, kind in slotted.items()}
                if template is not None and all(values[n] == v for n, v in constant.items()) and all(
                        (len(lit) > SHORT_LITERAL) if slotted[n] is float else (lit != "0")
                        for n, lit in literals.items()):
                    ids[index] = hashlib.sha256(template.fill_literals(literals).encode()).hexdigest()[:16]
                else:
                    full = {**base, **{k: values[k] for k in continuous}}
                    full.setdefault("seed", values["seed"])
                    ids[index] = run_id(resolve(full, f"{where_point} sample {s} ({_shown(full, fixed)})"))
                    resolved += 1
    grid_point = np.repeat(np.arange(n_points, dtype=np.int64), samples)
    sample = np.tile(j, n_points)
    return Plan(ids=ids, grid_point=grid_point, sample=sample, seed=run_seed, draws=draws, resolved=resolved)


def _shown(values: Mapping[str, Any], fixed: Mapping[str, Any]) -> str:
    return ", ".join(f"{k}={v!r}" for k, v in values.items() if k not in fixed)[:300]
