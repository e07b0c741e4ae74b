"""Performance figures, printed as `name: value` lines (not a test: these machines are shared and noisy).

Absolute times differ 2-3x between machines; the figures that mean something are ratios to the bare JSBSim
step measured in the same run. Run it on an otherwise idle machine.

    python scripts/bench.py                  # everything (about 4 minutes), written to bench.json
    python scripts/bench.py --quick          # no reproduce, no study, no cold-compile measurement
    python scripts/bench.py --out FILE.json  # where the figures go (the docs' performance page reads
                                             # docs/bench.json)
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from jsb_npc import build_simulation, load_case, load_study, run_scenario


def compiled_as_installed() -> bool:
    """The package's modules compiled to bytecode beside them, as `pip install` compiles an installed package: an
    editable checkout under PYTHONDONTWRITEBYTECODE (set on these machines) would otherwise compile every module again
    in every `jsb-npc` process timed here, about 0.25 s each, which no installed copy pays. True if every module
    compiled."""
    import compileall

    import jsb_npc
    return bool(compileall.compile_dir(str(Path(jsb_npc.__file__).parent), quiet=1))


def best_of(n: int, fn) -> float:
    """Smallest wall time of n calls, s."""
    times = []
    for _ in range(n):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def per_call(fn, n: int) -> float:
    """Seconds per call of fn over n calls (best of 3 blocks)."""
    return min(best_of(1, lambda: [fn() for _ in range(n)]) for _ in range(3)) / n


def bare_block_s(plant, steps: int) -> float:
    """`steps` bare run() calls of the plant's aircraft from its trim, s."""
    plant.reset(plant.trim_state())
    run = plant.fdm.run
    start = time.perf_counter()
    for _ in range(steps):
        run()
    return time.perf_counter() - start


def ratio_to_bare(scenario, bare_plant, engine: str = "compiled", rounds: int = 7) -> tuple[float, float]:
    """(median over `rounds` of Simulation.run's wall time over as many bare steps timed just before it, median
    bare step in s). Interleaving the two keeps a load change on a shared machine out of the ratio."""
    simulation, x0 = build_simulation(scenario)
    simulation.run(x0, engine=engine)  # warm: compiled code loaded, caches filled
    steps = simulation.n_periods * simulation.n_sub
    ratios, bares = [], []
    for _ in range(rounds):
        bare = bare_block_s(bare_plant, steps)
        start = time.perf_counter()
        simulation.run(x0, engine=engine)
        ratios.append((time.perf_counter() - start) / bare)
        bares.append(bare / steps)
    simulation.plant.close()
    return statistics.median(ratios), statistics.median(bares)


def bench_cosimulation() -> dict[str, float]:
    from jsb_npc.plants.jsbsim_plant import refresh_derivatives

    jsbsim = load_case("A1.2").with_overrides(["plant.model=jsbsim"])
    full = load_case("A1.2").with_overrides(["plant.model=jsbsim-full"])
    sim_j, _ = build_simulation(jsbsim)
    sim_f, _ = build_simulation(full)
    bare, bare_full = bare_block_s(sim_j.plant, 10000) / 10000, bare_block_s(sim_f.plant, 10000) / 10000
    refresh = per_call(lambda: refresh_derivatives(sim_j.plant.fdm), 5000)
    out = {"jsbsim_refresh_run_us": refresh * 1e6}
    for name, scenario, engine, plant in (
            ("cosim_over_bare_ratio", jsbsim, "compiled", sim_j.plant),
            ("cosim_over_bare_ratio_python", jsbsim, "python", sim_j.plant),
            ("cosim_over_bare_ratio_refresh", jsbsim.with_overrides(["plant.input_delay=refresh"]), "compiled",
             sim_j.plant),
            ("cosim_over_bare_ratio_full", full, "compiled", sim_f.plant),
            ("cosim_over_bare_ratio_full_python", full, "python", sim_f.plant),
            ("cosim_over_bare_ratio_control_10ms", jsbsim.with_overrides(["timing.control_dt_s=0.01"]), "compiled",
             sim_j.plant)):
        out[name], step = ratio_to_bare(scenario, plant, engine, rounds=3 if "python" in name else 7)
        if name == "cosim_over_bare_ratio":
            bare = step
        elif name == "cosim_over_bare_ratio_full":
            bare_full = step
    out = {"jsbsim_bare_run_us": bare * 1e6, "jsbsim_full_bare_run_us": bare_full * 1e6, **out}
    paper = best_of(3, lambda: run_scenario(load_case("A1.2")))  # end to end: build, (trim,) fly; the core loaded
    jsb = best_of(3, lambda: run_scenario(jsbsim))
    out.update(paper_case_wall_s=paper, jsbsim_case_wall_s=jsb, paper_over_jsbsim_ratio=paper / jsb)
    runs = 5
    wall = best_of(1, lambda: [run_scenario(full) for _ in range(runs)])
    out["full_runs_per_s_per_core"] = runs / wall
    out["full_runs_per_s_limit"] = 1.0 / (10000 * bare_full)
    return out


_PEAK_RSS_MB: list[float] = []


def _cli(*args: str, env: dict | None = None, cwd: str | None = None) -> float:
    """Wall time of one `jsb-npc` process; its peak RSS is appended to _PEAK_RSS_MB. The process is started by
    /usr/bin/time where it exists: a child forked straight from this (large) process would count this
    process's pages in its own peak until it execs."""
    timer = ["/usr/bin/time", "-f", "%M"] if os.path.exists("/usr/bin/time") else []
    start = time.perf_counter()
    done = subprocess.run([*timer, sys.executable, "-m", "jsb_npc", *args], stdout=subprocess.DEVNULL,
                          stderr=subprocess.PIPE, text=True, env=env, cwd=cwd)
    wall = time.perf_counter() - start
    if done.returncode:
        raise SystemExit(f"jsb-npc {' '.join(args)} failed ({done.returncode}): {done.stderr[-300:]}")
    if timer:
        _PEAK_RSS_MB.append(int(done.stderr.strip().splitlines()[-1]) / 1024)
    return wall


def bench_single_runs(cold: bool) -> dict[str, float]:
    """A user's `jsb-npc run` end to end (import, build, run, save, figure), the compiled engine against the
    Python one, and the peak memory of that process."""
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        args = ("run", "A1.2", "--plant", "jsbsim", "--out", tmp)
        _cli(*args)
        python = {**os.environ, "JSB_NPC_ENGINE": "python"}
        auto, ref, peaks = [], [], []
        for _ in range(3):  # interleaved, so that a change of the machine's load falls on both
            _PEAK_RSS_MB.clear()
            auto.append(_cli(*args))
            peaks += _PEAK_RSS_MB
            ref.append(_cli(*args, env=python))
        out["single_run_wall_s"], out["single_run_wall_s_python_engine"] = min(auto), min(ref)
        if peaks:
            out["peak_rss_mb"] = max(peaks)  # one run's process, end to end
        if cold:
            fresh = {**os.environ, "XDG_CACHE_HOME": os.path.join(tmp, "cache")}  # no compiled core, no trims
            out["single_run_wall_s_first_after_install"] = _cli(*args, env=fresh)
    return out


def bench_reproduce(rounds: int = 3) -> dict[str, float]:
    """The default reproduce (2 processes) over its floor: the sum over its runs of steps x the bare step of their
    JSBSim aircraft (0 for the paper plant, which has none; the F-16's own bare step for jsbsim-aircraft), the
    bare steps timed just before and just after each of `rounds` reproduces (their mean); medians over the rounds."""
    scenarios = {"jsbsim": load_case("A1.2").with_overrides(["plant.model=jsbsim"]),
                 "jsbsim-full": load_case("A1.2").with_overrides(["plant.model=jsbsim-full"]),
                 "jsbsim-aircraft": load_case("F16.1")}  # the F-16 as the case flies it
    simulations = {p: build_simulation(scenario)[0] for p, scenario in scenarios.items()}
    for simulation in simulations.values():
        bare_block_s(simulation.plant, 5000)  # warm: the first block of a new aircraft is up to 1.5 times slower
    walls, floors, ratios, bares, size = [], [], [], [], 0.0

    def bare_steps() -> dict[str, float]:
        return {p: statistics.median(bare_block_s(s.plant, 5000) / 5000 for _ in range(3)) for p, s in simulations.items()}

    for _ in range(rounds):
        before = bare_steps()
        with tempfile.TemporaryDirectory() as tmp:
            wall = _cli("reproduce", "--out", tmp, cwd=tmp)
            after = bare_steps()
            bare = {"paper": 0.0, **{p: (before[p] + after[p]) / 2 for p in before}}
            floor = 0.0
            for meta_file in Path(tmp).glob("*/meta.json"):
                plant = json.loads(meta_file.read_text())["plant_model"]
                steps = json.loads((meta_file.parent / "metrics.json").read_text())["steps"]
                floor += steps * bare[plant]
            size = sum(p.stat().st_size for p in Path(tmp).rglob("*") if p.is_file()) / 2**20
        walls.append(wall), floors.append(floor), ratios.append(wall / floor), bares.append(bare)
    for simulation in simulations.values():
        simulation.plant.close()
    return {"f16_bare_run_us": statistics.median(b["jsbsim-aircraft"] for b in bares) * 1e6,
            "reproduce_wall_s": statistics.median(walls), "reproduce_floor_s": statistics.median(floors),
            "reproduce_over_floor": statistics.median(ratios), "reproduce_size_mb": size}


def _bare_rate(barrier, rates, seconds: float) -> None:
    """A spawned child: bare jsbsim-full steps from the trim for `seconds` once all children are ready (`barrier`);
    its steps per second put on `rates`."""
    plant = build_simulation(load_case("A1.2").with_overrides(["plant.model=jsbsim-full"]))[0].plant
    bare_block_s(plant, 10000)  # warm
    barrier.wait()
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        bare_block_s(plant, 10000)
        steps += 10000
    rates.put(steps / (time.perf_counter() - start))
    plant.close()


def host_two_process_scaling(seconds: float = 3.0) -> float:
    """Bare jsbsim-full steps per second of two processes stepping at once over that of one alone: what this
    machine's two cores give two CPU-bound processes (2.0 on two free cores) at the time, beside which a study's
    scaling from 1 to 2 workers is read. One process, two, one again; the two ones' mean."""
    import multiprocessing

    context = multiprocessing.get_context("spawn")  # fresh children, whatever threads this one runs

    def rate(n: int) -> float:
        barrier, rates = context.Barrier(n), context.Queue()
        children = [context.Process(target=_bare_rate, args=(barrier, rates, seconds)) for _ in range(n)]
        for child in children:
            child.start()
        total = sum(rates.get(timeout=120) for _ in children)
        for child in children:
            child.join()
        return total

    first, both, last = rate(1), rate(2), rate(1)
    return both / ((first + last) / 2)


def bench_study(runs: int) -> dict[str, float]:
    """A study of `runs` 10-s jsbsim-full runs (a grid over the initial speed and the throttle policy) on a
    LocalCluster of 1 and of 2 workers: runs per second while its batches fly (first submitted to last stored; the
    workers are forked from this process, which has loaded the compiled core, so they do not load it again: a
    `jsb-npc study` client does not load it, and its workers each load it at their first batch) and end to end
    (cluster start and close, summary and its figures included), and the cost of starting and closing the cluster
    alone; and the same runs flown one after the other in this process with run_scenario, beside which a study's run
    may cost at most 15 % more. The limit is that of the bare
    jsbsim-full step, timed before the first and after the last study (their mean)."""
    from dask.distributed import Client

    from jsb_npc.studies.engine import local_cluster, run_study
    from jsb_npc.studies.spec import parse_study

    offsets = [round(-20.0 + 40.0 * i / (runs // 4 - 1), 3) for i in range(runs // 4)]
    raw = {"name": "bench", "base": "A1.2", "plant": "jsbsim-full",
           "grid": {"plant.speed_offset_pct": offsets, "plant.throttle": ["trim", "idle", "full", "speed-hold"]}}
    out = {}
    study = parse_study(raw)
    scenarios = [study.scenario(run_id) for run_id in study.ids]
    for scenario in scenarios:  # the trims solved (and cached on disk) first, so that every measurement finds them
        build_simulation(scenario)[0].plant.close()

    def one_process_s() -> float:  # the same runs in this process, one after the other (run_scenario: build, trim
        start = time.perf_counter()  # from the cache, fly, metrics)
        for scenario in scenarios:
            run_scenario(scenario)
        return time.perf_counter() - start

    bare_plant = build_simulation(load_case("A1.2").with_overrides(["plant.model=jsbsim-full"]))[0].plant
    bare_block_s(bare_plant, 10000)  # warm
    bare_before = min(bare_block_s(bare_plant, 10000) for _ in range(3)) / 10000
    host_before = host_two_process_scaling()
    alone = one_process_s()
    for workers in (1, 2):
        if workers == 2:  # timed before and after the study of one worker: a change of the machine's speed between
            alone = (alone + one_process_s()) / 2  # them falls on both
            out["study_runs_per_s_one_process"] = len(scenarios) / alone
        with tempfile.TemporaryDirectory() as tmp:
            study = parse_study(raw)
            start = time.perf_counter()
            outcome = run_study(study, Path(tmp), workers=workers, verbose=False)
            suffix = f"{workers}_worker{'s' if workers > 1 else ''}"
            out[f"study_runs_per_s_{suffix}"] = outcome.flown / outcome.flying_s  # batches in flight
            out[f"study_end_to_end_runs_per_s_{suffix}"] = len(study) / (time.perf_counter() - start)
            # the share of the workers' time spent in runs (the rest: Dask's scheduling and transfers, each
            # worker's first batch, the wait for the last batch)
            busy = load_study(outcome.folder)["wall_s"].sum()
            out[f"study_busy_fraction_{suffix}"] = busy / (outcome.flying_s * workers)
        start = time.perf_counter()
        cluster = local_cluster(workers)
        Client(cluster, set_as_default=False).close()
        cluster.close()
        out[f"study_cluster_start_s_{workers}"] = time.perf_counter() - start
    out["study_scaling_1_to_2"] = out["study_runs_per_s_2_workers"] / out["study_runs_per_s_1_worker"]
    out["study_end_to_end_scaling_1_to_2"] = (out["study_end_to_end_runs_per_s_2_workers"]
                                              / out["study_end_to_end_runs_per_s_1_worker"])
    bare = (bare_before + min(bare_block_s(bare_plant, 10000) for _ in range(3)) / 10000) / 2
    out["host_two_process_scaling"] = (host_before + host_two_process_scaling()) / 2
    bare_plant.close()
    out["study_jsbsim_full_bare_run_us"] = bare * 1e6
    out["study_runs_per_s_limit_2_cores"] = 2.0 / (10000 * bare)
    # a run's cost in a study of one worker (its share of the workers' time while flying) over its cost alone
    out["study_over_one_process_cost"] = out["study_runs_per_s_one_process"] / out["study_runs_per_s_1_worker"]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="skip the reproduce timing and the cold compile")
    parser.add_argument("--out", default="bench.json", help="the JSON file of the figures (default bench.json)")
    args = parser.parse_args()
    from jsb_npc.sim.warm import warm_up

    bytecode = compiled_as_installed()
    figures = {"core_compile_or_load_s": best_of(1, warm_up)}  # as a batch does
    figures.update(bench_cosimulation())
    figures.update(bench_single_runs(cold=not args.quick))
    if not args.quick:
        figures.update(bench_reproduce())
        figures.update(bench_study(160))
    if "study_runs_per_s_2_workers" in figures:
        figures["study_over_limit_2_workers"] = (figures["study_runs_per_s_2_workers"]
                                                 / figures["study_runs_per_s_limit_2_cores"])
    targets = {"cosim_over_bare_ratio": "<= 1.4", "cosim_over_bare_ratio_full": "<= 1.4",
               "paper_over_jsbsim_ratio": "<= 0.2", "full_runs_per_s_per_core": ">= 5", "reproduce_over_floor": "<= 4",
               "peak_rss_mb": "<= 231", "study_over_limit_2_workers": ">= 0.6",
               "study_end_to_end_scaling_1_to_2": ">= 1.8", "study_over_one_process_cost": "<= 1.15"}
    for name, value in figures.items():
        target = f" (target {targets[name]})" if name in targets else ""
        print(f"{name}: {value:.3f}{target}" if value < 100 else f"{name}: {value:.0f}{target}")
    record = {"measured_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "quick": args.quick,
              "machine": {"cores": os.cpu_count(), "python": sys.version.split()[0], "bytecode_compiled": bytecode},
              "figures": {name: round(value, 4) for name, value in figures.items()}, "targets": targets}
    target = Path(args.out)
    partial = target.with_name(target.name + ".tmp")
    partial.write_text(json.dumps(record, indent=1) + "\n")
    partial.replace(target)
    print(f"wrote {target}")


if __name__ == "__main__":
    main()
