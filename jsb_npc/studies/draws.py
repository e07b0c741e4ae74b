"""A study's random draws in bulk, bit for bit those of `default_rng(SeedSequence(seed, spawn_key=...))` per run.

numpy's SeedSequence hashes its entropy in Python-level steps (about 20 us each) and a Generator built on it costs
as much again: 40 us a draw, 8 s for 200,000 runs of two keys. Here the hash runs on whole columns of uint32 words
at once (numpy's own algorithm: mix_entropy, then generate_state), PCG64's seeding (pcg_setseq_128_srandom_r) is done
on Python integers, and one Generator is put into each run's state in turn to draw: every value is the one numpy
would give (tested against SeedSequence and default_rng for each distribution).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = ["seed_words", "run_seeds", "draw_column"]

_INIT_A, _MULT_A = 0x43B0D7E5, 0x931E8875
_INIT_B, _MULT_B = 0x8B51F9DD, 0x58F38DED
_MIX_L, _MIX_R = 0xCA01F9DD, 0x4973F715
_POOL = 4
_MASK32 = 0xFFFFFFFF
_MASK128 = (1 << 128) - 1
_MASK64 = (1 << 64) - 1
_TO_DOUBLE = 1.0 / 9007199254740992.0
#: PCG64's default multiplier (PCG_DEFAULT_MULTIPLIER_128)
_PCG_MULT = (2549297995355413924 << 64) + 4865540595714422341


def _words(value: int) -> list[int]:
    """An entropy integer as numpy's little-endian uint32 words (0 is one word)."""
    if value < 0:
        raise ValueError("entropy must be >= 0")
    words = [value & _MASK32] if value == 0 else []
    while value > 0:
        words.append(value & _MASK32)
        value >>= 32
    return words


def seed_words(seed: int, spawn: Sequence[np.ndarray | int], n_words: int) -> np.ndarray:
    """SeedSequence(seed, spawn_key=(spawn[0][i], spawn[1][i], ...)).generate_state(n_words) for every i at once:
    an (n_words, n) uint32 array. Each spawn entry is an array of values below 2**32 (one word each) or one int."""
    n = max((len(s) for s in spawn if isinstance(s, np.ndarray)), default=1)
    run = _words(int(seed))
    run += [0] * max(0, _POOL - len(run))  # numpy pads the run entropy to the pool when there is a spawn key
    columns = [np.full(n, w, dtype=np.uint32) for w in run]
    for s in spawn:
        if isinstance(s, np.ndarray):
            if len(s) and (s.min() < 0 or s.max() > _MASK32):
                raise ValueError("spawn-key words must lie in 0..2**32-1")
            columns.append(s.astype(np.uint32))
        else:
            columns.extend(np.full(n, w, dtype=np.uint32) for w in _words(int(s)))
    hash_const = _INIT_A

    def hashmix(value: np.ndarray) -> np.ndarray:
        nonlocal hash_const
        value = value ^ np.uint32(hash_const)
        hash_const = (hash_const * _MULT_A) & _MASK32
        value = value * np.uint32(hash_const)
        return value ^ (value >> np.uint32(16))

    def mix(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        result = np.uint32(_MIX_L) * x - np.uint32(_MIX_R) * y
        return result ^ (result >> np.uint32(16))

    with np.errstate(over="ignore"):
        zero = np.zeros(n, dtype=np.uint32)
        pool = [hashmix(columns[i] if i < len(columns) else zero) for i in range(_POOL)]
        for src in range(_POOL):
            for dst in range(_POOL):
                if src != dst:
                    pool[dst] = mix(pool[dst], hashmix(pool[src]))
        for src in range(_POOL, len(columns)):
            for dst in range(_POOL):
                pool[dst] = mix(pool[dst], hashmix(columns[src]))
        out = np.empty((n_words, n), dtype=np.uint32)
        hash_const = _INIT_B
        for i in range(n_words):
            value = pool[i % _POOL] ^ np.uint32(hash_const)
            hash_const = (hash_const * _MULT_B) & _MASK32
            value = value * np.uint32(hash_const)
            out[i] = value ^ (value >> np.uint32(16))
    return out


def run_seeds(seed: int, samples: np.ndarray, mask: int) -> np.ndarray:
    """int(SeedSequence(seed, spawn_key=(j,)).generate_state(1)[0]) & mask for every sample j, as int64."""
    return seed_words(seed, [samples], 1)[0].astype(np.int64) & mask


def _pcg_states(words: np.ndarray) -> list[tuple[int, int]]:
    """PCG64(seed sequence)'s (state, inc) from each column of generate_state(4, uint64) (8 uint32 words)."""
    w = [words[i].astype(np.uint64) for i in range(8)]
    v = [(w[2 * i] | (w[2 * i + 1] << np.uint64(32))).tolist() for i in range(4)]
    states = []
    for s_hi, s_lo, i_hi, i_lo in zip(*v):
        inc = ((((i_hi << 64) | i_lo) << 1) | 1) & _MASK128
        # state 0, a step (state = inc), += the seed, a step
        state = ((((inc + ((s_hi << 64) | s_lo)) & _MASK128) * _PCG_MULT) + inc) & _MASK128
        states.append((state, inc))
    return states


def draw_column(seed: int, samples: np.ndarray, key_word: int, kind: str, params: tuple) -> np.ndarray:
    """The draws of one random key for every sample j, each from default_rng(SeedSequence(seed, spawn_key=(j,
    key_word))): float64 for normal and uniform, the index into `params` (int64) for choice."""
    states = _pcg_states(seed_words(seed, [samples, int(key_word)], 8))
    if kind == "uniform":  # PCG64's next64 and next_double, then Generator.uniform's low + (high - low) * u
        low, span = float(params[0]), float(params[1]) - float(params[0])
        out = []
        for state, inc in states:
            state = (state * _PCG_MULT + inc) & _MASK128
            hi, lo = state >> 64, state & _MASK64
            rot = hi >> 58
            word = ((hi ^ lo) >> rot | (hi ^ lo) << (64 - rot)) & _MASK64
            out.append(low + span * ((word >> 11) * _TO_DOUBLE))
        return np.array(out, dtype=np.float64)
    bit_generator = np.random.PCG64(0)
    rng = np.random.Generator(bit_generator)
    template = {"bit_generator": "PCG64", "state": {"state": 0, "inc": 0}, "has_uint32": 0, "uinteger": 0}
    out = np.empty(len(samples), dtype=np.int64 if kind == "choice" else np.float64)
    a, b = (params[0], params[1]) if kind != "choice" else (0, 0)
    n_choice = len(params)
    for i, (state, inc) in enumerate(states):
        template["state"]["state"], template["state"]["inc"] = state, inc
        bit_generator.state = template
        if kind == "normal":
            out[i] = rng.normal(a, b)
        elif kind == "uniform":
            out[i] = rng.uniform(a, b)
        else:
            out[i] = rng.integers(n_choice)
    return out
