"""Run many independent jobs in worker processes, results in submission order, with a progress bar.

One pool for `reproduce` and the robustness grid. Workers are started with fork where the platform has
it (they inherit the imported modules); the bar (tqdm) goes to stderr and shows rate and time left.
"""

from __future__ import annotations

import ctypes
import gc
import multiprocessing
import os
import signal
import sys
from concurrent.futures import ProcessPoolExecutor
from typing import Callable, Iterable, Iterator, TypeVar

from tqdm import tqdm

from ..errors import Redelivering, UserError, raise_terminated

__all__ = ["run_in_processes", "worker_count", "die_with_parent"]

T = TypeVar("T")
R = TypeVar("R")


def worker_count(jobs: int | None) -> int:
    """`jobs`, or by default min(2, cores); UserError unless it is a whole number >= 1."""
    if jobs is None:
        return min(2, os.cpu_count() or 1)
    if isinstance(jobs, bool) or not isinstance(jobs, int) or not 1 <= jobs <= 256:
        raise UserError(f"--jobs {jobs!r}: expected a whole number of worker processes, 1..256")
    return jobs


_PR_SET_PDEATHSIG = 1


def die_with_parent() -> None:
    """On Linux the kernel kills this process when the thread that started it dies (its process even by kill -9)."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):
        pass  # elsewhere the workers end when they find the pool's pipe closed


def _pool_worker() -> None:
    """A pool worker's start: it dies with its parent, and SIGTERM and SIGHUP (sent to the command's process group,
    or by closing its terminal) end its task as Ctrl-C does, with Terminated sent back (a worker that died by them
    broke the pool: a traceback from the pool's thread)."""
    die_with_parent()
    for number in (signal.SIGTERM, signal.SIGHUP):
        if signal.getsignal(number) is not signal.SIG_IGN:
            signal.signal(number, raise_terminated)
    sys.unraisablehook = Redelivering(sys.unraisablehook)  # one raised in a figure's weakref callback too


def run_in_processes(function: Callable[[T], R], items: Iterable[T], jobs: int | None = None, label: str = "",
                     progress: bool = True, unit: str = "run") -> Iterator[R]:
    """Yield function(item) for each item, in order, computed in `jobs` processes (in this one if jobs == 1); the
    bar counts each item as a `unit` when its result is ready (before it is yielded: a consumer that stops after the
    last item, as zip does, still sees the bar full)."""
    items = list(items)
    workers = worker_count(jobs)
    # on a terminal only (disable=None): a pipe or a log file gets the summary line alone
    bar = tqdm(total=len(items), desc=label, unit=unit, disable=None if progress else True, leave=True,
               dynamic_ncols=True)
    try:
        if workers == 1:
            for item in items:
                result = function(item)
                bar.update()
                yield result
            return
        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
        # the objects alive now (numba's, matplotlib's, ...: about 200,000) leave the collector's generations, so
        # that the workers' collections do not walk them again and again (a fifth of drawing a figure) and the
        # forked pages stay shared
        gc.freeze()
        try:
            with ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_pool_worker) as pool:
                for result in pool.map(function, items):
                    bar.update()
                    yield result
        finally:
            gc.unfreeze()  # this process's later garbage cycles among them are collected again
    finally:
        bar.close()
