"""Independent figures drawn at once: each in a forked process, up to min(2, cores) at a time, so that a summary's
figures take about the time of the longest, not of all (a study's heat map and ECDF: 0.6 s and 0.45 s, one after
the other)."""

from __future__ import annotations

import multiprocessing
import threading
from typing import Callable, Sequence

from ..studies.pool import run_in_processes, worker_count

__all__ = ["draw_all"]

#: the jobs of the draw_all in progress, inherited by its forked processes (a job is a closure: not picklable);
#: one draw_all at a time in a process (the lock: two threads' jobs would otherwise meet in _JOBS)
_JOBS: Sequence[Callable[[], object]] = ()
_LOCK = threading.Lock()


def _draw(index: int) -> object:
    return _JOBS[index]()


def draw_all(jobs: Sequence[Callable[[], object]]) -> list:
    """Each job's result (what its figure function returned: a path, or None where it drew nothing), in order;
    in up to min(2, cores) forked processes, or here where there is one job, one core or no fork."""
    global _JOBS
    if len(jobs) < 2 or "fork" not in multiprocessing.get_all_start_methods():
        return [job() for job in jobs]
    with _LOCK:
        _JOBS = jobs
        try:
            return list(run_in_processes(_draw, range(len(jobs)), jobs=min(len(jobs), worker_count(None)),
                                         progress=False))
        finally:
            _JOBS = ()
