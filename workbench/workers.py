"""Running plain-data jobs on workers: in this process, a local process pool, or a Dask
cluster; results come back as the jobs finish, to the one process that asked.

A job is plain data (it pickles to any worker) and ``fn`` a module-level function of one
job; sweeps (:mod:`workbench.study.sweep.runner`), execution studies
(:mod:`workbench.study.tracking`) and the portfolio's attempts (:func:`workbench.solve.solve`)
share these executors.
"""

from __future__ import annotations

import os
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from multiprocessing import get_context
from typing import Callable, Iterator

from .inputs.errors import InputError, one_line


def serial(todo: list[dict], fn: Callable) -> Iterator:
    """``fn`` on every job, in this process, in order."""
    for job in todo:
        yield fn(job)


def _die_with_parent(parent: int) -> None:
    """The initializer of each pool worker: the worker ends when the sweep's process does,
    even by ``kill -9`` (which runs no clean-up in the parent).  On Linux the kernel sends
    SIGKILL on the parent's death (``prctl(PR_SET_PDEATHSIG)``); everywhere, a daemon
    thread checks every half second that the parent is still the one that started the
    worker, and ends the worker at once when it is not."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            import signal
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)        # PR_SET_PDEATHSIG = 1
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:             # the parent died before the signal was armed
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(0.5)
            if os.getppid() != parent:
                os._exit(1)
    import threading
    threading.Thread(target=watch, name="nhplan-parent-watch", daemon=True).start()


def local_pool(todo: list[dict], workers: int, fn: Callable) -> Iterator:
    """``fn`` on every job in a process pool of ``workers`` (spawned: no CasADi state is
    forked); the workers die with this process (:func:`_die_with_parent`)."""
    with ProcessPoolExecutor(workers, mp_context=get_context("spawn"),
                             initializer=_die_with_parent, initargs=(os.getpid(),)) as pool:
        yield from _windowed(todo, lambda job: pool.submit(fn, job),
                             lambda futures: wait(futures, return_when=FIRST_COMPLETED)[0],
                             lambda future: future.result(), 4 * workers)


def run_jobs(chunk: list[dict], fn: Callable) -> list:
    """``fn`` on each job of a chunk (one Dask task: the scheduler's round
    trip per task costs about as much as a fast plan)."""
    return [fn(job) for job in chunk]


def dask_cluster(todo: list[dict], scheduler: str, fn: Callable) -> Iterator:
    """``fn`` on every job on the workers of the Dask scheduler at ``scheduler``
    (dask.distributed), jobs sent in chunks of up to 8 (fewer when there are few jobs per
    worker)."""
    try:
        from distributed import Client, wait as dask_wait
    except ImportError:
        raise InputError("--scheduler: Dask is not installed; pip install 'nhplan[dask]'") from None
    check_scheduler(scheduler)
    try:
        client = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise InputError(f"--scheduler: cannot connect to {scheduler} "
                         f"({one_line(str(exc), 200)})") from None
    try:
        workers = max(1, sum(w.get("nthreads", 1) for w in
                             client.scheduler_info()["workers"].values()))
        size = max(1, min(8, len(todo) // (4 * workers)))
        chunks = [todo[i:i + size] for i in range(0, len(todo), size)]
        for done in _windowed(chunks, lambda chunk: client.submit(run_jobs, chunk, fn, pure=False),
                              lambda futures: dask_wait(futures, return_when="FIRST_COMPLETED").done,
                              lambda future: future.result(), 3 * workers):
            yield from done
    finally:
        client.close()


def check_scheduler(address: str) -> None:
    """A Dask scheduler address nhplan can connect to: ``tcp://HOST:PORT`` (or ``HOST:PORT``,
    which Dask reads as tcp).  Other transports (``ucx://``, ``tls://``, ``inproc://``)
    need configuration nhplan does not pass (TLS certificates, UCX), so they are refused
    here rather than failing inside Dask."""
    if not isinstance(address, str) or not address.strip():
        raise InputError("--scheduler: give the address of a Dask scheduler, tcp://HOST:PORT")
    scheme, sep, rest = address.partition("://")
    if sep and scheme != "tcp":
        raise InputError(f"--scheduler: the {ascii(scheme[:20])} transport is not supported; "
                         f"nhplan connects to Dask schedulers over tcp:// only (give "
                         f"tcp://HOST:PORT)")
    hostport = rest if sep else address
    host, colon, port = hostport.rpartition(":")
    if not colon or not host or not port.isascii() or not port.isdigit() or \
            not 0 < int(port) < 65536 or any(c.isspace() or c in "/?#@" for c in host):
        raise InputError("--scheduler: expected tcp://HOST:PORT with PORT a number from 1 to "
                         "65535")


def _windowed(todo, submit, wait_any, result, window: int) -> Iterator:
    """At most ``window`` jobs in flight; results in the order they finish."""
    pending, queue = set(), iter(todo)
    for job in queue:
        pending.add(submit(job))
        if len(pending) >= window:
            break
    while pending:
        done = wait_any(pending)
        for future in done:
            pending.discard(future)
            yield result(future)
            job = next(queue, None)
            if job is not None:
                pending.add(submit(job))


def executor(todo: list[dict], fn: Callable, workers: int | None = None,
             scheduler: str | None = None) -> tuple[str, Iterator]:
    """Where the jobs will run (in words) and the iterator of ``fn``'s results: the Dask
    cluster at ``scheduler``, else this process (one worker or job), else a local pool of
    ``workers`` processes (default: the core count)."""
    workers = workers or os.cpu_count() or 1
    if scheduler:
        return f"the Dask cluster at {scheduler}", dask_cluster(todo, scheduler, fn)
    if workers == 1 or len(todo) <= 1:
        return "this process", serial(todo, fn)
    workers = min(workers, len(todo))
    return f"a local pool of {workers} processes", local_pool(todo, workers, fn)
