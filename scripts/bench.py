"""Performance figures, printed as `name: value` lines (not a test: these machines are shared and noisy).

    python scripts/bench.py            # everything
    python scripts/bench.py --quick    # skip the full reproduce run
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time

from jsb_npc import load_case, run_scenario


def best_of(n: int, fn) -> float:
    """Smallest wall time of n calls, s."""
    times = []
    for _ in range(n):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def bench_paper_case() -> None:
    scenario = load_case("A1.2")
    wall = best_of(3, lambda: run_scenario(scenario))
    steps = round(scenario.duration_s / scenario.timing.control_dt_s)
    print(f"paper_case_wall_s: {wall:.3f}")
    print(f"paper_steps_per_s: {steps / wall:.0f}")
    print(f"paper_case_target_s: 0.5 ({'met' if wall < 0.5 else 'NOT met'})")


def bench_reproduce(plants: str) -> None:
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "jsb_npc.cli", "reproduce", "--out", out, "--plants", plants],
                       check=True, capture_output=True)
        wall = time.perf_counter() - start
    print(f"reproduce_wall_s: {wall:.2f} (plants {plants}, 8 cases, figures included, new process)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="skip the reproduce timing")
    args = parser.parse_args()
    bench_paper_case()
    if not args.quick:
        bench_reproduce("paper")


if __name__ == "__main__":
    main()
