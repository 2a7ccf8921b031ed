"""Where a sweep's runs execute: local processes, or Ray tasks on this machine or a cluster.

An executor takes a top-level (picklable) function and its tasks and yields the function's
results as they complete, in whatever order that is; the caller does all the writing. Each
function call must be independent of where and when it runs: the results are then the same
for any executor and any number of workers. Stopping the iteration (or Ctrl-C) cancels the
tasks not yet started; the results of those in flight are lost.
"""

from __future__ import annotations

import multiprocessing
import signal
from collections.abc import Callable, Generator, Iterable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from itertools import islice
from typing import Any, Literal, TypeVar

T = TypeVar("T")
R = TypeVar("R")

ExecutorName = Literal["local", "ray"]
EXECUTORS: tuple[ExecutorName, ...] = ("local", "ray")

START_METHOD = "spawn"
"""How local workers start: a fresh interpreter each, the same on every platform (``fork``
would copy whatever threads and state the parent holds)."""

IN_FLIGHT_PER_WORKER = 4
"""Tasks handed out ahead per worker: enough to keep every worker busy between results,
few enough that cancelling on a stop is quick and the queue does not hold a whole sweep."""


class ExecutorError(Exception):
    """An executor that cannot run here (Ray missing, a cluster out of reach) or that broke
    down on the way (a worker killed): the results yielded so far stand, the rest are lost."""


def run_local(fn: Callable[[T], R], tasks: Iterable[T], workers: int) -> Generator[R, None, None]:
    """``fn(task)`` for each task on ``workers`` processes, yielded as each completes.

    One worker runs the tasks in this process, in order (no pool, no pickling).
    """
    if workers < 1:
        raise ValueError(f'"workers" must be >= 1, got {workers}.')
    if workers == 1:
        yield from map(fn, tasks)
        return
    context = multiprocessing.get_context(START_METHOD)
    pool = ProcessPoolExecutor(workers, mp_context=context, initializer=_ignore_interrupts)
    try:
        queue, limit = iter(tasks), workers * IN_FLIGHT_PER_WORKER
        pending = {pool.submit(fn, task) for task in islice(queue, limit)}
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            pending |= {pool.submit(fn, task) for task in islice(queue, limit - len(pending))}
            for future in done:
                yield future.result()
    except BrokenProcessPool as exc:
        raise ExecutorError(f"a worker process died ({exc})") from exc
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def run_ray(
    fn: Callable[[T], R], tasks: Iterable[T], workers: int, address: str | None = None
) -> Generator[R, None, None]:
    """``fn(task)`` for each task as a Ray task, yielded as each completes.

    With ``address`` it joins that cluster (whose workers must have this package installed);
    without, it starts a local Ray with ``num_cpus=workers``. Either way at most ``workers``
    x :data:`IN_FLIGHT_PER_WORKER` tasks are submitted at once. A Ray it started is shut down
    at the end.
    """
    ray = import_ray()
    started = not ray.is_initialized()
    if started:
        try:
            if address:
                ray.init(address=address)
            else:
                # A local cluster on the loopback address: Ray would otherwise pick the
                # machine's network address for its own processes.
                ray.init(
                    num_cpus=workers, include_dashboard=False, _node_ip_address="127.0.0.1"
                )
        except Exception as exc:  # Ray raises many kinds; all mean "cannot run here"
            message = " ".join(f"cannot start Ray at {address or 'this machine'}: {exc}".split())
            raise ExecutorError(message) from exc
    remote = ray.remote(fn)
    pending: list[Any] = []
    try:
        queue, limit = iter(tasks), workers * IN_FLIGHT_PER_WORKER
        pending = [remote.remote(task) for task in islice(queue, limit)]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            pending += [remote.remote(task) for task in islice(queue, limit - len(pending))]
            for ref in done:
                yield ray.get(ref)
    except ray.exceptions.RayError as exc:
        raise ExecutorError(" ".join(f"a Ray task failed: {exc}".split())) from exc
    finally:
        for ref in pending:
            ray.cancel(ref)
        if started:
            ray.shutdown()


def import_ray() -> Any:
    """The ``ray`` module, or an :class:`ExecutorError` saying how to get it."""
    try:
        import ray
    except ImportError:
        raise ExecutorError(
            "the ray executor needs Ray, which is not installed: install the [ray] extra "
            "(pip install 'arp-fleet[ray]')"
        ) from None
    return ray


def run_tasks(
    executor: ExecutorName,
    fn: Callable[[T], R],
    tasks: Iterable[T],
    workers: int,
    address: str | None = None,
) -> Generator[R, None, None]:
    """The results of ``fn`` over ``tasks`` from the executor named, as they complete."""
    if executor == "local":
        if address:
            raise ExecutorError("--address is for the ray executor; the local one runs here")
        return run_local(fn, tasks, workers)
    if executor == "ray":
        import_ray()  # fail now, not at the first result
        return run_ray(fn, tasks, workers, address)
    raise ValueError(f'"executor" must be one of {EXECUTORS}, got {executor!r}.')


def _ignore_interrupts() -> None:
    """In a local worker: leave Ctrl-C to the parent, which cancels what has not started."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
