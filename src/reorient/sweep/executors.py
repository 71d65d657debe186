"""Where a sweep's chunks run: in this process, in local processes, or on Dask.

An executor maps a picklable ``fn(*args)`` over tasks and yields the results as they finish
(any order); the runner alone writes the store, so every executor gives the same rows.

* ``inprocess`` (default): one after the other, here;
* ``processes``: a :class:`concurrent.futures.ProcessPoolExecutor` of ``workers`` (spawned),
  each tied to its parent (:func:`_tie_to_parent`): on Linux the kernel kills it when the
  parent dies (``PR_SET_PDEATHSIG``, so even a SIGKILLed parent leaves no worker, and with the
  workers gone multiprocessing's resource tracker exits too), elsewhere a watchdog thread
  exits it within :data:`WATCHDOG_PERIOD`;
* ``dask``: a ``distributed`` :class:`~distributed.Client` on a ``LocalCluster`` of
  ``workers`` single-threaded processes, or on the scheduler at ``scheduler`` (a real cluster;
  the ``scale`` extra installs Dask).
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from reorient._validate import integer, label, positive
from reorient.errors import InvalidParameterError

#: executor names
EXECUTORS = ("inprocess", "processes", "dask")
#: seconds to wait for a Dask scheduler before refusing its address
CONNECT_TIMEOUT = 10.0

#: seconds between a worker's checks that its parent lives (where there is no PDEATHSIG)
WATCHDOG_PERIOD = 1.0
#: ``prctl`` option: the signal the kernel sends a process when its parent exits (linux/prctl.h)
PR_SET_PDEATHSIG = 1

Mapper = Callable[[Callable[..., Any], Sequence[tuple[Any, ...]]], Iterator[Any]]


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)))


def _serial(fn: Callable[..., Any], tasks: Sequence[tuple[Any, ...]]) -> Iterator[Any]:
    for args in tasks:
        yield fn(*args)


def _tie_to_parent(parent: int) -> None:
    """Worker initializer: end this process when ``parent`` (the pid that started it) dies."""
    import signal
    import sys
    import threading

    if sys.platform.startswith("linux"):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
            if os.getppid() != parent:  # the parent died before the call
                os._exit(1)
            return

    def watch() -> None:
        import time

        while os.getppid() == parent:
            time.sleep(WATCHDOG_PERIOD)
        os._exit(1)

    threading.Thread(target=watch, name="reorient-parent-watchdog", daemon=True).start()


def _compiled() -> None:
    """The kernels compiled once here before workers start (``reorient compile``; nothing when
    it already ran for these sources), so the workers load them instead of each compiling."""
    from reorient.scenarios.warm import ensure_compiled

    ensure_compiled()


@contextlib.contextmanager
def _processes(workers: int) -> Iterator[Mapper]:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    _compiled()
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                             initializer=_tie_to_parent, initargs=(os.getpid(),)) as pool:
        def mapper(fn: Callable[..., Any], tasks: Sequence[tuple[Any, ...]]) -> Iterator[Any]:
            futures = [pool.submit(fn, *args) for args in tasks]
            try:
                for f in as_completed(futures):
                    yield f.result()
            finally:
                for f in futures:
                    f.cancel()
        yield mapper


@contextlib.contextmanager
def _dask(workers: int, scheduler: str | None, connect_timeout: float) -> Iterator[Mapper]:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise InvalidParameterError("executor", "dask", "installed Dask (pip install "
                                    "'reorient[scale]')") from None
    cluster = None
    if scheduler is None:
        _compiled()
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout=connect_timeout)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InvalidParameterError("scheduler", scheduler, f"a reachable Dask scheduler "
                                        f"address ({type(exc).__name__})") from None
    try:
        def mapper(fn: Callable[..., Any], tasks: Sequence[tuple[Any, ...]]) -> Iterator[Any]:
            futures = [client.submit(fn, *args, pure=False) for args in tasks]
            try:
                for f in as_completed(futures):
                    yield f.result()
            finally:
                client.cancel(futures)
        yield mapper
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def check_executor(field: str, name: object) -> str:
    """``name`` if it is one of :data:`EXECUTORS`, else :class:`InvalidParameterError` naming
    ``field`` (the argument that gave it)."""
    label("field", field)
    if not isinstance(name, str) or name not in EXECUTORS:
        raise InvalidParameterError(field, name, f"an executor, one of {EXECUTORS}")
    return name


@contextlib.contextmanager
def executor(name: str = "inprocess", workers: int | None = None,
             scheduler: str | None = None, connect_timeout: float = CONNECT_TIMEOUT
             ) -> Iterator[Mapper]:
    """The mapper of executor ``name`` (module docstring) for the duration of the block;
    ``connect_timeout`` (s) bounds the wait for a Dask ``scheduler``."""
    check_executor("name", name)
    if scheduler is not None and (name != "dask" or not isinstance(scheduler, str)):
        raise InvalidParameterError("scheduler", scheduler, "an address, given only with executor 'dask'")
    n = default_workers() if workers is None else integer("workers", workers)
    if n < 1:
        raise InvalidParameterError("workers", workers, "an integer >= 1")
    connect_timeout = positive("connect_timeout", connect_timeout)
    if name == "inprocess":
        yield _serial
    elif name == "processes":
        with _processes(n) as m:
            yield m
    else:
        with _dask(n, scheduler, connect_timeout) as m:
            yield m
