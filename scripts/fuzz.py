"""A long fuzz campaign of the command line: N generated hostile inputs (tests/fuzzing.py) in two processes,
counts per failure class printed as `class: count`, one example per class.

    python scripts/fuzz.py 1000 [--seed S] [--jobs 2]
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
import warnings
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

_spec = importlib.util.spec_from_file_location("fuzzing", Path(__file__).resolve().parent.parent / "tests" / "fuzzing.py")
fuzzing = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fuzzing)


def campaign(args: tuple[int, int]) -> tuple[Counter, dict]:
    """Run n inputs drawn with seed; (counts per class, one recipe per failure class)."""
    from hypothesis import HealthCheck, given, seed, settings

    n, chosen = args
    counts: Counter = Counter()
    examples: dict = {}

    @seed(chosen)
    @settings(max_examples=n, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(fuzzing.command_line())
    def one(recipe):
        verdict, code = fuzzing.outcome(recipe)
        verdict = verdict or "ok"
        counts[verdict] += 1
        counts[f"  (exit code {code})"] += 1
        if verdict != "ok":
            examples.setdefault(verdict, recipe)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        one()
    return counts, examples


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("n", type=int, help="inputs to generate (>= 1)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    started = time.perf_counter()
    shares = [args.n // args.jobs + (1 if i < args.n % args.jobs else 0) for i in range(args.jobs)]
    total: Counter = Counter()
    examples: dict = {}
    with ProcessPoolExecutor(args.jobs) as pool:
        for counts, found in pool.map(campaign, [(share, args.seed * 1000 + i) for i, share in enumerate(shares)]):
            total.update(counts)
            for k, v in found.items():
                examples.setdefault(k, v)
    for verdict, count in total.most_common():
        print(f"{verdict}: {count}")
    print(f"inputs: {sum(v for k, v in total.items() if not k.startswith(' '))}")
    print(f"wall_s: {time.perf_counter() - started:.1f}")
    for verdict, recipe in examples.items():
        print(f"example of {verdict!r}: {recipe}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
