"""Performance figures, printed as `name: value` lines (not a test: these machines are shared and noisy).

    python scripts/bench.py            # everything
    python scripts/bench.py --quick    # skip the full reproduce run
"""

from __future__ import annotations

import argparse
import resource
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
        subprocess.run([sys.executable, "-m", "jsb_npc", "reproduce", "--out", out, "--plants", plants],
                       check=True, capture_output=True)
        wall = time.perf_counter() - start
    print(f"reproduce_wall_s: {wall:.2f} (plants {plants}, 8 cases, figures included, new process)")


def _per_step(fn, n: int) -> float:
    """Seconds per call of fn over n calls (best of 3 blocks)."""
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - start) / n)
    return best


def bench_jsbsim() -> None:
    from jsb_npc.aircraft.flight_condition import load_flight_condition
    from jsb_npc.aircraft.paper_xml import aircraft_name
    from jsb_npc.plants.jsbsim_plant import JSBSimPlant, refresh_derivatives

    fc = load_flight_condition("FC2")
    plant = JSBSimPlant(aircraft_name(fc), fc, 0.001)
    plant.reset((0.0, 0.0, 0.0, fc.alpha0_rad, 0.0, 0.0, 0.0))
    fdm = plant.fdm
    bare = _per_step(fdm.run, 10000)

    refresh_cost = _per_step(lambda: refresh_derivatives(fdm), 10000)
    read_cost = _per_step(plant.state, 10000)
    scenario = load_case("A1.2").with_overrides(["plant.model=jsbsim"])
    steps = round(scenario.duration_s / scenario.timing.control_dt_s)
    wall = best_of(3, lambda: run_scenario(scenario))
    slow = scenario.with_overrides(["timing.control_dt_s=0.01"])
    wall_slow = best_of(3, lambda: run_scenario(slow))

    from jsb_npc.sim.build import build_simulation

    simulation, x0 = build_simulation(scenario)
    simulation.plant.reset(x0)
    commands = simulation.command.evaluate([0.0], 2).tolist()[0]
    state = simulation.plant.state()
    controller_cost = _per_step(lambda: simulation.controller.control(state, commands), 10000)

    print(f"jsbsim_bare_run_us: {bare * 1e6:.2f}")
    print(f"jsbsim_refresh_run_us: {refresh_cost * 1e6:.2f}")
    print(f"jsbsim_state_read_us: {read_cost * 1e6:.2f}")
    print(f"controller_update_us: {controller_cost * 1e6:.2f}")
    print(f"jsbsim_case_wall_s: {wall:.3f} (A1.2, 10 s, 1 ms plant and controller; target < 0.5)")
    print(f"cosim_step_us: {wall / steps * 1e6:.2f}")
    print(f"cosim_over_bare_ratio: {wall / steps / bare:.2f} (target <= 2.0, goal 1.5)")
    print(f"cosim_over_bare_ratio_control_10ms: {wall_slow / steps / bare:.2f} (controller period 10 ms)")


def bench_robustness() -> None:
    from jsb_npc.studies.robustness import quick_grid, robustness

    points = quick_grid()
    for jobs in (1, 2):
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            robustness(out, points=points, jobs=jobs, verbose=False)
            wall = time.perf_counter() - start
        print(f"robustness_runs_per_s_{jobs}_process{'es' if jobs > 1 else ''}: {len(points) / wall:.2f} "
              f"({len(points)} jsbsim-full runs of 10 s, table and figures included)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="skip the reproduce timing")
    args = parser.parse_args()
    bench_paper_case()
    bench_jsbsim()
    bench_robustness()
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak_rss_mb: {peak_mb:.0f} (this process, after the runs above)")
    if not args.quick:
        bench_reproduce("paper")
        bench_reproduce("paper,jsbsim")
        bench_reproduce("paper,jsbsim,jsbsim-full")


if __name__ == "__main__":
    main()
