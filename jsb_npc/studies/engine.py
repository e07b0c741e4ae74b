"""`jsb-npc study`: a study's runs on Dask, streamed to Parquet as batches finish, resumable, then summarised.

- Engine: `dask.distributed`. By default a LocalCluster of process workers (one thread each, as many as cores;
  forked on Linux: local_nanny) on 127.0.0.1 with no dashboard, started and closed by this process (its workers die
  with it); `--scheduler ADDRESS` uses a running cluster instead (`dask scheduler` / `dask worker`, dask-jobqueue,
  dask-kubernetes).
- Batches: runs are grouped so that each task is long beside its scheduling cost and there are at least eight
  tasks per worker for balance (at most 32 runs a task; `batch` in the study file sets it).
- Tasks: the client submits a bounded window of them (IN_FLIGHT_PER_WORKER per worker) and one more as each
  finishes, so it holds a few batches, not the whole study; each carries the base scenario, its grid points'
  assignments and its runs' draws, and the worker resolves the runs itself (tasks.resolve_run).
- Results: the client gathers finished rows and writes them as one Parquet part (temporary file, then rename) at the
  first batch, then whenever it holds 1/FLUSHES_PER_STUDY of the study (MIN_PART_ROWS at least) or FLUSH_S have
  passed; parts are merged by level (store.compact_parts). A killed study loses only the batches in flight and the
  rows gathered since the last part; a rerun skips the ids already stored. Dask retries the tasks of a worker that
  died elsewhere; the client stores each batch once, and reading dedupes by id anyway.
- The plan (every run's id, grid point, sample, seed and varied values) is `runs-plan.parquet`, written first:
  `jsb-npc run --study DIR --id ID` flies a run again from it, bit for bit.
- A `[search]` (studies.search_run) runs after the Monte Carlo runs on the same cluster: its runs are not in the
  plan (differential evolution picks them a generation at a time); the client resolves them for their ids and sends
  them in the same batch form, and stores them as rows with origin "search" beside the plan's "monte-carlo" rows.
- Nothing is written before the cluster answers: `--scheduler` is checked for its form (tcp://HOST:PORT, ...), then
  asked who it is with a bounded timeout (CONNECT_TIMEOUT_S), so a wrong address is one line, never a hang.
- `--save-runs all`: a run's folder is written before its row, so a stored row always has its folder; a rerun
  flies again the stored runs whose folder is missing (a kill between the two) and removes dead writers' `.tmp`.
"""

from __future__ import annotations

import asyncio
import logging
import math
import os
import re
import signal
import tempfile
import threading
import time
import uuid
from concurrent.futures import ThreadPoolExecutor
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import Iterator, NamedTuple, Sequence

from tqdm import tqdm

from ..errors import UserError
from ..fingerprint import code_fingerprint
from ..toml_io import dumps_toml
from ..atomic import remove_stale_temporaries, write_text_atomic
from .spec import Study
from .store import as_planned, compact_parts, read_rows, stored_ids, write_part, write_plan
from .tasks import batch_of, fly_batch, fly_one, take_kept

__all__ = ["run_study", "StudyOutcome", "SAVE_RUNS", "batch_size", "batches", "check_scheduler", "check_workers",
           "WORST_KEPT", "SCHEDULER_SCHEMES", "CONNECT_TIMEOUT_S", "WORKERS_TIMEOUT_S", "local_cluster"]

SAVE_RUNS = ("none", "worst", "all")
#: run folders kept by --save-runs worst
WORST_KEPT = 5
_MAX_BATCH = 32
#: tasks submitted per worker ahead of those finished (Dask's own advice for many tasks: a bounded queue, so that
#: the client holds the batches of a few tasks, not of the whole study)
IN_FLIGHT_PER_WORKER = 4
#: a part is written once the rows gathered are 1/FLUSHES_PER_STUDY of the study (a study of 64,000 runs or more
#: writes about this many parts, each merged by level as they come) ...
FLUSHES_PER_STUDY = 64
#: ... but MIN_PART_ROWS at least (a small study's every batch was a part: about 25 ms of the client's CPU each, on
#: the workers' cores) ...
MIN_PART_ROWS = 1000
#: ... or once FLUSH_S have passed since the last part (what a kill -9 can lose beside the batches in flight)
FLUSH_S = 2.0
#: tasks per worker: the last one decides when a study ends, so several keep the workers' loads even (a task of 10
#: 10-s runs is about 1 s; Dask's own cost about 2 ms a task, measured)
TASKS_PER_WORKER = 8
#: once fewer than GUIDED_PER_WORKER tasks of the first size are left per worker, tasks get smaller (to one run)
GUIDED_PER_WORKER = 4
#: the --scheduler transports a client on another machine can reach (inproc:// is within one process; ucx:// needs
#: an extra package)
SCHEDULER_SCHEMES = ("tcp", "tls", "ws", "wss")
#: seconds to reach the scheduler and have it answer as one; seconds to wait for its first worker
CONNECT_TIMEOUT_S = 10.0
WORKERS_TIMEOUT_S = 60.0
#: the Dask setting of the workers' statistical profiler (off on the local cluster: local_cluster)
PROFILER = "distributed.worker.profile.enabled"
_HOST_PORT = re.compile(r"(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9](?:[A-Za-z0-9.-]{0,251}[A-Za-z0-9])?):([0-9]{1,5})")


def check_workers(workers: int | None) -> int | None:
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 512):
        raise UserError(f"--workers {workers!r}: expected a whole number of worker processes, 1..512")
    return workers


def check_scheduler(address: str | None) -> str | None:
    """`address` if it has a form a Dask client can connect with: SCHEME://HOST:PORT, SCHEME one of
    SCHEDULER_SCHEMES (tls and wss only with Dask's TLS settings), PORT 1..65535; UserError in one line otherwise."""
    if address is None:
        return None
    expected = (f"expected a scheduler address {'|'.join(SCHEDULER_SCHEMES)}://HOST:PORT such as "
                "tcp://10.0.0.5:8786")
    if not isinstance(address, str) or "://" not in address or len(address) > 300 or any(c.isspace() for c in address):
        raise UserError(f"--scheduler {str(address)[:80]!r}: {expected}")
    scheme, rest = address.split("://", 1)
    where = f"--scheduler {address[:80]!r}"
    if scheme not in SCHEDULER_SCHEMES:
        raise UserError(f"{where}: the transport {scheme[:20]}:// is not allowed; {expected}")
    match = _HOST_PORT.fullmatch(rest)
    if match is None or not 1 <= int(match.group(2)) <= 65535:
        raise UserError(f"{where}: {expected} (PORT 1..65535)")
    if scheme in ("tls", "wss") and _client_security()["ssl_context"] is None:
        raise UserError(f"{where}: {scheme}:// needs Dask's TLS settings (distributed.comm.tls.ca-file, "
                        ".client.cert, .client.key in the Dask configuration); none are set")
    return address


def _client_security() -> dict:
    """The connection arguments of a client under Dask's configuration (its TLS context, None without)."""
    from .dask_config import dask_config_errors

    with dask_config_errors("Dask's TLS settings"):
        from distributed.security import Security

        return Security().get_connection_args("client")


async def _identity(address: str, timeout: float) -> object:
    """Connect to `address` and ask it who it is (the scheduler's `identity`), each step within `timeout` s."""
    from distributed.comm import connect

    # Dask retries a refused connection until its own timeout and then raises OSError ("cannot connect"); the
    # outer bound is a little longer, so that it never takes that case for a listener that does not answer
    comm = await asyncio.wait_for(connect(address, timeout=timeout, **_client_security()), timeout + 2.0)
    try:
        await asyncio.wait_for(comm.write({"op": "identity", "reply": True}), timeout)
        return await asyncio.wait_for(comm.read(), timeout)
    finally:
        comm.abort()


def _check_reachable(address: str, timeout: float) -> None:
    """UserError in one line unless a Dask scheduler answers at `address` within `timeout` s (its own event loop,
    in a thread: the caller's may be running)."""
    from distributed.comm.core import CommClosedError

    where = f"--scheduler {address[:200]}"
    with ThreadPoolExecutor(1) as pool:
        try:
            reply = pool.submit(asyncio.run, _identity(address, timeout)).result()
        except (TimeoutError, asyncio.TimeoutError):
            raise UserError(f"{where}: something listens there but did not answer as a Dask scheduler within "
                            f"{timeout:g} s") from None
        except CommClosedError:
            raise UserError(f"{where}: the listener there closed the connection; not a Dask scheduler") from None
        except (OSError, ValueError, TypeError) as exc:
            raise UserError(f"{where}: cannot connect within {timeout:g} s ({type(exc).__name__}: "
                            f"{' '.join(str(exc).split())[:160]})") from None
    if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
        raise UserError(f"{where}: answered, but not as a Dask scheduler")


def batch_size(pending: int, workers: int, fixed: int | None = None) -> int:
    """Runs per task: `fixed`, else enough tasks for TASKS_PER_WORKER per worker, at most 32 runs a task."""
    if fixed:
        return fixed
    return max(1, min(_MAX_BATCH, math.ceil(pending / (TASKS_PER_WORKER * max(1, workers)))))


def batches(pending: Sequence[int], workers: int, fixed: int | None = None) -> list[Sequence[int]]:
    """The runs `pending` cut into tasks in order: `fixed` runs each, else batch_size's at first and then smaller,
    so that the last tasks are single runs (guided self-scheduling: a task is at most what is left over
    GUIDED_PER_WORKER per worker), and no worker waits long for another's last task."""
    left, start, out = len(pending), 0, []
    first = batch_size(len(pending), workers, fixed)
    while start < len(pending):
        size = first if fixed else max(1, min(first, math.ceil(left / (GUIDED_PER_WORKER * max(1, workers)))))
        out.append(pending[start:start + size])
        start += size
        left -= size
    return out


def local_cluster(n: int, processes: bool = True, local_directory: str | None = None):
    """A LocalCluster of `n` workers (one thread each; processes, forked on Linux, or threads of this process) on
    127.0.0.1, no dashboard, no worker profiler; the workers' scratch space in `local_directory` (default: Dask's
    shared TMPDIR/dask-scratch-space)."""
    import dask
    from dask.distributed import LocalCluster

    # The workers' statistical profiler (a thread that samples the running task's stack every 10 ms) made every run
    # about 45 % slower than the same run in one process (measured: 40 10-s jsbsim-full runs in 9.0 s against 6.3 s;
    # 6.1 s with it off): each sample takes the GIL from the run. Threads read the setting when they start; each
    # process worker's nanny is given it for every worker it starts, a restarted one too (the nanny's copy of the
    # configuration shares its nested parts with this process's, so a setting made only while it starts is undone).
    from .dask_config import check_durations

    check_durations()  # a mistyped timeout: one line now, not after the connect timeout's wait
    off = {PROFILER: False}
    if local_directory:  # the scheduler's scratch space too (it reads the setting when it starts)
        off["temporary-directory"] = local_directory
    nanny = {}
    if processes:  # started by fork on Linux (local_nanny: a cluster of two starts in 0.4-0.6 s instead of 1.6-2.0)
        from .dask_config import check_start_method
        from .local_nanny import START_METHOD, LocalNanny, worker_start_method

        check_start_method(START_METHOD, worker_start_method())  # each nanny's traceback otherwise
        nanny = {"config": off, "worker_class": LocalNanny}
    with dask.config.set(off):
        # no dashboard; the scheduler's small HTTP server (health checks) on a free loopback port, not 8787;
        # threads talk over inproc:// (no port at all). The workers log critical errors only: a heartbeat that
        # meets the closing scheduler printed a traceback after a finished study (the engine reports lost batches)
        return LocalCluster(n_workers=n, threads_per_worker=1, processes=processes,
                            host="127.0.0.1" if processes else None, dashboard_address="127.0.0.1:0",
                            scheduler_kwargs={"dashboard": False}, silence_logs=logging.CRITICAL,
                            local_directory=local_directory, **nanny)


@contextmanager
def _client(workers: int | None, scheduler: str | None) -> Iterator[tuple[object, int]]:
    """(client, worker threads) of a LocalCluster on 127.0.0.1 or of the cluster at `scheduler` (which must answer
    within CONNECT_TIMEOUT_S and have a worker within WORKERS_TIMEOUT_S: UserError in one line otherwise). A Dask
    configuration that keeps Dask from being imported or the cluster and client from starting is one line too."""
    from .dask_config import dask_config_errors

    with dask_config_errors("Dask"):
        from dask.distributed import Client

    for name in ("distributed", "distributed.worker", "distributed.nanny", "distributed.scheduler", "tornado"):
        logging.getLogger(name).setLevel(logging.ERROR)
    if scheduler:
        with dask_config_errors(f"the client of --scheduler {scheduler[:200]}"):
            _check_reachable(scheduler, CONNECT_TIMEOUT_S)
            try:
                client = Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s", set_as_default=False)
            except (OSError, TimeoutError) as exc:
                raise UserError(f"--scheduler {scheduler[:200]}: cannot connect ({type(exc).__name__}: "
                                f"{' '.join(str(exc).split())[:160]})") from None
        try:
            try:
                client.wait_for_workers(1, timeout=WORKERS_TIMEOUT_S)
            except (TimeoutError, asyncio.TimeoutError):
                raise UserError(f"--scheduler {scheduler[:200]}: no worker joined within {WORKERS_TIMEOUT_S:g} s; "
                                f"start one (dask worker {scheduler[:200]})") from None
            yield client, max(1, sum(client.nthreads().values()))
        finally:
            client.close()
        return
    n = workers or os.cpu_count() or 1
    # the cluster's scratch space (lock files, spilled data) in a folder of this study's, removed after it, inside
    # the user's Dask temporary-directory if one is set, else TMPDIR (Dask's default leaves TMPDIR/dask-scratch-space)
    import dask

    place = dask.config.get("temporary-directory", None) or None
    try:
        if place:  # made if missing, as Dask makes it
            os.makedirs(place, exist_ok=True)
        space = tempfile.TemporaryDirectory(prefix="jsb-npc-dask-", dir=place, ignore_cleanup_errors=True)
    except (OSError, TypeError) as exc:
        where = f"Dask's temporary-directory {str(place)[:200]!r}" if place else f"TMPDIR {tempfile.gettempdir()[:200]!r}"
        raise UserError(f"{where}: cannot make the cluster's scratch folder there "
                        f"({getattr(exc, 'strerror', None) or exc})") from None
    with space as scratch:
        with dask_config_errors("the local Dask cluster"):
            cluster = _started_cluster(n, scratch)
        try:
            with dask_config_errors("the client of the local Dask cluster"):
                client = Client(cluster, set_as_default=False)
            try:
                yield client, n
            finally:
                client.close()
        finally:
            cluster.close()


def _started_cluster(n: int, scratch: str):
    """local_cluster(n), Ctrl-C held while it starts (half a second) and raised once it has, after closing it: a
    start interrupted halfway left workers that Dask's exit hook met half-started, with a traceback."""
    if threading.current_thread() is not threading.main_thread():
        return local_cluster(n, local_directory=scratch)
    pressed: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda *_: pressed.append(1))
    try:
        cluster = local_cluster(n, local_directory=scratch)
    finally:  # None: a handler not installed from Python (an embedding program's), Python's own put back
        signal.signal(signal.SIGINT, signal.default_int_handler if previous is None else previous)
    if pressed:
        cluster.close()
        raise KeyboardInterrupt
    return cluster


def _batch(study: Study, base: dict, indices: Sequence[int]) -> dict:
    """A task's runs as plain data (tasks.fly_batch): the base, the assignments and cells of the grid points they
    use, and per run (id, grid point, sample, seed, draws, their cells)."""
    return batch_of(base, lambda g: (study.point_values(g), study.point_cells(g)),
                    [study.planned_run(i) for i in indices])


class StudyOutcome(NamedTuple):
    """What run_study did: the study folder, the runs not flown (lost batches, the search's too), the most severe
    runs' results [(id, RunResult)], most severe first (as many as kept: `keep_worst`, or WORST_KEPT with
    --save-runs worst), the table of the study's stored rows, the runs flown now and the seconds from the first
    batch submitted to the last one stored (0 if none flew), and the search's outcome."""

    folder: Path
    missing: int
    worst: list
    table: object
    flown: int = 0
    flying_s: float = 0.0
    #: the worst-case search's SearchOutcome (studies.search), None without [search]
    search: object = None


def run_study(study: Study, out_dir: Path, workers: int | None = None, scheduler: str | None = None,
              save_runs: str = "none", verbose: bool = True, summary: bool = True, keep_worst: int = 0) -> StudyOutcome:
    """Fly the study's missing runs and write its summary (unless `summary` is False: a caller that reports the
    table its own way). The most severe runs are kept by the workers that flew them (never flown again), except
    those flown by an earlier, resumed invocation, which are flown once more for their histories."""
    from ..runs.folder import save_run
    from .summary import by_severity, severity_bounds, write_summary

    if save_runs not in SAVE_RUNS:
        raise UserError(f"--save-runs {save_runs!r}: allowed {', '.join(SAVE_RUNS)}")
    check_workers(workers)
    check_scheduler(scheduler)
    if workers is not None and scheduler is not None:
        raise UserError("--workers and --scheduler: give one (the cluster at --scheduler has its own workers)")
    started = time.perf_counter()
    study_dir = Path(out_dir) / study.name
    done = stored_ids(study_dir)
    ids = study.ids
    refold = _without_folder(study_dir, ids, done) if save_runs == "all" else set()
    pending = [i for i, run_id in enumerate(ids) if run_id not in done or run_id in refold]
    total = len(ids)
    if verbose and len(pending) < total + len(refold):
        again = f" ({len(refold)} stored without their run folder, flown again for it)" if refold else ""
        print(f"study {study.name}: resumed: {total - len(pending) + len(refold)} of {total} done, "
              f"{len(pending) - len(refold)} to go{again}", flush=True)
    n_worst = WORST_KEPT if save_runs == "worst" else keep_worst
    keep = "all" if save_runs == "all" else "worst" if n_worst else "none"
    code = code_fingerprint()
    token = f"{study.name}-{code}-{uuid.uuid4().hex}"  # this invocation's runs kept on the workers
    rule = (n_worst, tuple(study.outputs), severity_bounds(study), token)
    kept: dict[str, object] = {}  # id -> RunResult taken from the workers
    lost = 0
    flown = 0
    used_workers = workers or 0
    flying_s = 0.0
    searched, connection = None, []
    with ExitStack() as stack:

        def connect() -> tuple:  # (client, worker threads), the cluster started on first use
            if not connection:
                connection.append(stack.enter_context(_client(workers, scheduler)))
            return connection[0]

        # the cluster first: nothing is written for a scheduler that does not answer (a search may fly)
        if pending or (study.search and scheduler):
            client, used_workers = connect()
        study_dir.mkdir(parents=True, exist_ok=True)
        write_text_atomic(study_dir / "study.toml", dumps_toml(dict(study.source), header=f"Study {study.name} as read"))
        write_plan(study, study_dir)
        for folder in ("run-folders", "worst"):  # the temporary folders of writers killed meanwhile
            remove_stale_temporaries(study_dir / folder)
        if pending:
            from dask.distributed import as_completed

            flying = time.perf_counter()
            tasks = batches(pending, used_workers, study.batch)
            base = study.base.to_dict()
            window = max(4, IN_FLIGHT_PER_WORKER * used_workers)  # tasks submitted ahead of the finished ones
            queue = iter(tasks)
            futures: dict = {}

            def submit() -> bool:
                batch = next(queue, None)
                if batch is None:
                    return False
                future = client.submit(fly_batch, _batch(study, base, batch), keep, rule, pure=False,
                                       key=f"jsb-npc-{study.name}-{ids[batch[0]]}-{len(batch)}")
                futures[future] = batch
                running.add(future)
                return True

            running = as_completed([], loop=client.loop)
            for _ in range(window):
                if not submit():
                    break
            bar = tqdm(total=len(pending), desc=study.name, unit="run", disable=None if verbose else True,
                       dynamic_ncols=True)
            failed = 0
            buffered: list[dict] = []
            flush_rows = max(MIN_PART_ROWS, total // FLUSHES_PER_STUDY)
            last_flush = -math.inf

            def flush() -> None:
                nonlocal last_flush
                if buffered:
                    write_part(study_dir, buffered)
                    buffered.clear()
                    compact_parts(study_dir)
                last_flush = time.perf_counter()

            try:
                for future in running:
                    batch = futures.pop(future)
                    submit()
                    try:
                        rows, results = future.result()
                    except Exception as exc:  # noqa: BLE001 - a batch Dask gave up on (its workers kept dying)
                        lost += len(batch)
                        if verbose:
                            tqdm.write(f"study {study.name}: a batch of {len(batch)} runs was lost "
                                       f"({type(exc).__name__}); a rerun flies it again")
                        continue
                    for run_id, result in results:  # keep = "all": each folder before its row
                        save_run(result, study_dir / "run-folders", figure=False, folder=run_id)
                    for row in rows:
                        row["pass"] = study.passes(row)
                        row["code"] = code
                        row["origin"] = "monte-carlo"
                    buffered.extend(row for row in rows if row["id"] not in done)  # not those flown for their folder
                    if len(buffered) >= flush_rows or time.perf_counter() - last_flush >= FLUSH_S:
                        flush()
                    flown += len(rows)
                    failed += sum(not row["pass"] for row in rows)
                    bar.set_postfix(failed=failed, refresh=False)
                    bar.update(len(rows))
            finally:
                flush()  # what finished is stored, also when interrupted
                bar.close()
                for future in futures:
                    future.cancel()
            flying_s = time.perf_counter() - flying
        table = _study_table(study, study_dir)
        if study.search:  # after the Monte Carlo runs, beside which the summary puts its worst
            from .search_run import run_searches

            searched = run_searches(study, study_dir, connect, lambda n, w: batch_size(n, w, study.batch), save_runs,
                                    code, verbose, table)
            used_workers = connection[0][1] if connection else used_workers
        winners = _ranked_ids(study, table, by_severity, n_worst)
        if pending and keep == "worst":  # each worker's share, once; a worker that fails to answer: flown again
            for held in client.run(take_kept, token, winners, on_error="ignore").values():
                kept.update(held)
    worst = [(run_id, kept[run_id] if run_id in kept else fly_one(study.scenario(run_id))) for run_id in winners]
    if save_runs == "worst":
        for run_id, result in worst:
            save_run(result, study_dir / "worst", folder=run_id)
    _give_back_memory(flown + (searched.flown if searched else 0))  # before the summary's figures
    before_summary = time.perf_counter() - started  # what the summary can say of itself
    if summary:
        from .search_run import search_blocks

        extra = search_blocks(study, searched) if searched else []
        paths = write_summary(study, table, study_dir, wall_s=before_summary, workers=used_workers, flown=flown,
                              extra=extra)
    else:
        paths = {"markdown": study_dir / "runs"}
    wall = time.perf_counter() - started  # end to end: the summary (its figures, often most of it) included
    if verbose:
        passed = int(table["pass"].sum()) if "pass" in table else 0
        statuses = ", ".join(f"{n} {s}" for s, n in table["status"].value_counts().items()) or "none stored"
        workers_text = f"{used_workers} worker{'s' if used_workers != 1 else ''}"
        of_it = f", the summary {wall - before_summary:.1f} s of it" if summary else ""
        rate = (f" ({flown / flying_s:.2f} runs/s on {workers_text} while flying, {flown / wall:.2f} end to "
                f"end{of_it})" if flown else "")
        missing = f"; {total - len(table)} not flown (rerun to resume)" if len(table) < total else ""
        if total or not searched:
            print(f"study {study.name}: {len(table)} of {total} runs ({statuses}); {passed} passed; {flown} flown in "
                  f"{wall:.1f} s{rate}{missing}; wrote {paths['markdown']}", flush=True)
        else:  # the search is the study (its line is above): no Monte Carlo run to count
            print(f"study {study.name}: no Monte Carlo runs, the search is the study; {wall:.1f} s; wrote "
                  f"{paths['markdown']}", flush=True)
    lost_searching = searched.lost if searched else 0  # a search's lost batches: a rerun goes on from there
    return StudyOutcome(study_dir, total - len(table) + lost_searching, worst, table, flown, flying_s, searched)


#: runs flown by this client from which a full garbage collection is worth its cost (0.1-0.3 s in a process that
#: holds many objects, measured in the test processes) before memory is given back
COLLECT_FROM_RUNS = 1000


def _give_back_memory(flown: int) -> None:
    """Return freed memory to the system: Arrow's pool's unused blocks and, on glibc, the C heap's free pages
    (the cluster, the batches in flight and the parts written leave them; a client of 20,000 runs peaked 80 MB
    lower with this, measured), after collecting the garbage's cycles once `flown` runs reach COLLECT_FROM_RUNS
    (what a few runs leave is not worth a full collection)."""
    import ctypes
    import gc

    if flown >= COLLECT_FROM_RUNS:
        gc.collect()
    try:
        import pyarrow as pa

        pa.default_memory_pool().release_unused()
    except (ImportError, AttributeError):
        pass
    try:
        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):
        pass  # not glibc


def _without_folder(study_dir: Path, ids: Sequence[str], done: set[str]) -> set[str]:
    """Ids of this study's stored runs whose run folder (`run-folders/<id>/`) is missing."""
    folder = study_dir / "run-folders"
    present = {p.name for p in folder.iterdir()} if folder.is_dir() else set()
    return {run_id for run_id in ids if run_id in done and run_id not in present}


def _study_table(study: Study, study_dir: Path):
    """The stored rows of this study's runs (a folder may hold rows of an earlier version of the study too), where
    its plan puts them and with their pass under its [pass] rule."""
    table = read_rows(study_dir)
    table = table[table["id"].isin(set(study.ids))].reset_index(drop=True)
    return as_planned(table, study.ids, study.plan.grid_point, study.plan.sample, study)


def _ranked_ids(study: Study, table, by_severity, n: int) -> list[str]:
    """The ids of the table's n most severe runs that flew (a run with status `error` has no history; ties: the
    smaller id first, as the summary ranks them). Their results come from the workers that flew them (take_kept);
    a run of an earlier, resumed invocation, or of a worker that died since, is flown again for its history."""
    if not n or table.empty or "status" not in table:
        return []
    flew = table[table["status"] != "error"].reset_index(drop=True)
    return [flew["id"].iloc[i] for i in by_severity(study, flew)[:n]]
