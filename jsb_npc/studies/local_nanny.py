"""The local cluster's nanny: it starts its worker process by fork on Linux, a restarted one too, and the worker
dies with the command.

Dask starts worker processes by spawn: a new interpreter that imports Dask again and finalises itself at exit. A
forked worker inherits what this process has imported and leaves with os._exit. Measured on a cluster of two, in a
160-run study from a process that had imported the study engine: 1.6-2.0 s to start and 0.6-1.2 s to close by
spawn, 0.4-0.6 s and 0.03-0.05 s by fork. A forked worker also inherits this process's open files and sockets, its
Dask configuration as it is while the nanny starts (the start method fork among it), and the thread pools of the
libraries already loaded here (Dask's `distributed.nanny.pre-spawn-environ`, such as OMP_NUM_THREADS=1, is set
before the fork but cannot resize a pool numpy's BLAS has already made; the workers' matrices are 3x3 to 20x20).

Dask reads its start method when a nanny starts a process; this nanny sets it while nannies start only, so the rest
of this process keeps the user's Dask configuration. A method the user names in Dask's configuration (a YAML file,
a DASK_ environment variable, or a value other than Dask's default set in this process) is kept.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
import threading

import dask
from distributed import Nanny

from .pool import die_with_parent

__all__ = ["LocalNanny", "START_METHOD", "worker_start_method", "dask_setup"]

#: Dask's setting of how a nanny starts its worker process
START_METHOD = "distributed.worker.multiprocessing-method"
_DASK_DEFAULT = "spawn"


def worker_start_method() -> str:
    """'fork' on Linux where Dask's setting is its default and the user's configuration does not name it; the
    configured method otherwise."""
    configured = dask.config.get(START_METHOD)
    named = dask.config.get(START_METHOD, default=None, config=dask.config.collect())
    if (configured != _DASK_DEFAULT or named is not None or not sys.platform.startswith("linux")
            or "fork" not in multiprocessing.get_all_start_methods()):
        return configured
    return "fork"


def _deaf_to_ctrl_c() -> None:
    """A local worker ignores SIGINT: a terminal's Ctrl-C reaches every process of the command, and each worker
    printed its own KeyboardInterrupt traceback. The command stops the study (and its workers die with it)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _after_fork_in_child() -> None:
    if LocalNanny._starting:  # a worker forked by a starting LocalNanny: from its first instruction on
        _deaf_to_ctrl_c()
        die_with_parent()


def dask_setup(worker) -> None:
    """Dask's preload hook, run in each local worker as it starts: the kernel kills the worker when the command that
    started it dies, even by kill -9. Dask's own way, a pipe whose other end only the nanny's process holds, fails
    for forked workers: each holds a copy of the ends of the pipes made before it was forked, so two workers forked
    at once kept each other alive after the command was killed (seen: both outlived it in 2 of 5 tries). A spawned
    worker is made deaf to Ctrl-C here (a forked one is at its fork)."""
    _deaf_to_ctrl_c()
    die_with_parent()
    if LocalNanny.parent_pid is not None and os.getppid() != LocalNanny.parent_pid:
        os._exit(1)  # the command died before this worker asked to die with it


class LocalNanny(Nanny):
    """A Nanny whose every worker process (the first and each restart) starts by worker_start_method() and dies with
    this process (dask_setup)."""

    #: this process, as a forked worker sees it (None in a spawned one, which imports this module anew)
    parent_pid: int | None = None
    #: the setting made while nannies start (entered by the first, undone by the last: two nannies starting at once
    #: would otherwise each undo into the other's value); the lock: clusters of other threads' loops
    _setting: dask.config.set | None = None
    _starting = 0
    _lock = threading.Lock()

    def __init__(self, *args, preload=None, preload_argv=None, **kwargs):
        # this module's dask_setup in each of its workers, after the user's preloads (read from Dask's configuration
        # where none are given, as Nanny does: a list given replaces the configured one); a per-preload argv list
        # gets an empty one for it
        preload = dask.config.get("distributed.worker.preload") if preload is None else preload
        argv = dask.config.get("distributed.worker.preload-argv") if preload_argv is None else preload_argv
        if argv and isinstance(argv[0], list):
            argv = [*argv, []]
        super().__init__(*args, preload=[*([preload] if isinstance(preload, str) else preload), __name__],
                         preload_argv=argv, **kwargs)

    async def instantiate(self):
        cls = LocalNanny
        cls.parent_pid = os.getpid()
        with cls._lock:
            if not cls._starting:
                cls._setting = dask.config.set({START_METHOD: worker_start_method()})
            cls._starting += 1
        try:
            return await super().instantiate()
        finally:
            with cls._lock:
                cls._starting -= 1
                if not cls._starting:
                    cls._setting.__exit__(None, None, None)
                    cls._setting = None


os.register_at_fork(after_in_child=_after_fork_in_child)
