"""Where a sweep's runs execute: local processes, or Ray tasks on this machine or a cluster.

An executor takes a top-level (picklable) function and its tasks and yields the function's results
as they complete, in whatever order that is; the caller does all the writing. Each function call
must be independent of where and when it runs: the results are then the same for any executor, start
method and number of workers. Tasks travel in chunks sized from their cost
(:mod:`fleet.experiments.task_chunks`). Stopping the iteration (or Ctrl-C) cancels the chunks not
yet started; the results of those in flight are lost.

Local workers are forked where that is safe, else spawned. A spawned worker is a fresh
interpreter that imports numpy, pydantic, networkx, SimPy and PettingZoo again, about a second
per worker before its first task, longer than a whole sweep of short runs takes on one core. A
forked worker is a copy of this process, modules loaded, ready in milliseconds. Forking is safe
only when no other thread of this process can be holding a lock at that moment (the child keeps
only the forking thread, and a lock held by another stays held for ever): so on Linux, and only
while this process runs no Python thread but the main one and has not loaded Ray (whose gRPC
threads outlive ``ray.shutdown``). numpy's OpenBLAS threads are always there and are fork-safe:
OpenBLAS stops them around a fork (``pthread_atfork``). macOS system libraries are not fork-safe
(Python spawns there by default), and Windows cannot fork. A forked worker also holds a copy of
this process's open files: the standard streams are flushed before the fork, and a worker ends
with ``os._exit``, which never flushes another file's buffer. A local worker ends when the
process that started it does, however that ends (it looks twice a second): left behind, it
would hold the sweep folder's lock.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable, Generator, Iterable, Sized
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Literal, TypeVar

from fleet.experiments.task_chunks import ChunkSizer, run_chunk

T = TypeVar("T")
R = TypeVar("R")

ExecutorName = Literal["local", "ray"]
EXECUTORS: tuple[ExecutorName, ...] = ("local", "ray")

StartMethod = Literal["fork", "spawn"]
"""How local worker processes start (see the module docstring)."""


def start_method() -> StartMethod:
    """``fork`` where it is safe (Linux, no other Python thread, no Ray loaded), else ``spawn``."""
    if (
        sys.platform.startswith("linux")
        and "fork" in multiprocessing.get_all_start_methods()
        and threading.active_count() == 1
        and "ray" not in sys.modules
    ):
        return "fork"
    return "spawn"


class ExecutorError(Exception):
    """An executor that cannot run here (Ray missing, a cluster out of reach) or that broke
    down on the way (a worker killed): the results yielded so far stand, the rest are lost."""


class ExecutorUnavailable(ExecutorError):
    """An executor that cannot run here: raised before any task is started."""


def run_local(
    fn: Callable[[T], R],
    tasks: Iterable[T],
    workers: int,
    start: StartMethod | None = None,
) -> Generator[R, None, None]:
    """``fn(task)`` for each task on ``workers`` processes, yielded as each chunk completes.

    One worker runs the tasks in this process, in order (no pool, no pickling). ``start``
    forces a start method; by default :func:`start_method` picks one.
    """
    if workers < 1:
        raise ValueError(f'"workers" must be >= 1, got {workers}.')
    if workers == 1:
        yield from map(fn, tasks)
        return
    method = start or start_method()
    if method == "fork":
        sys.stdout.flush()  # a forked worker flushes its copy of the streams when it ends
        sys.stderr.flush()
    context = multiprocessing.get_context(method)
    pool = ProcessPoolExecutor(
        workers, mp_context=context, initializer=_start_worker, initargs=(os.getpid(),)
    )
    sizer = ChunkSizer(iter(tasks), workers, _length(tasks))
    try:
        pending = {pool.submit(run_chunk, fn, chunk) for chunk in sizer.chunks(sizer.in_flight)}
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            finished = [future.result() for future in done]
            for results, seconds in finished:
                sizer.record(len(results), seconds)
            # Refilled before the caller gets the results, so no worker idles while it writes.
            more = sizer.chunks(sizer.in_flight - len(pending))
            pending |= {pool.submit(run_chunk, fn, chunk) for chunk in more}
            for results, _ in finished:
                yield from results
    except BrokenProcessPool as exc:
        raise ExecutorError(f"a worker process died ({exc})") from exc
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def run_ray(
    fn: Callable[[T], R], tasks: Iterable[T], workers: int, address: str | None = None
) -> Generator[R, None, None]:
    """``fn(task)`` for each task, a Ray task per chunk, yielded as each chunk completes.

    With ``address`` it joins that cluster (whose workers must have this package installed);
    without, it starts a local Ray with ``num_cpus=workers``. Either way at most ``workers`` x
    :data:`~fleet.experiments.task_chunks.IN_FLIGHT_PER_WORKER` chunks are submitted at once. A Ray
    it started is shut down at the end of the iteration.

    Ray is started here, before the results are asked for: a Ray that cannot start raises
    :class:`ExecutorUnavailable` from this call.
    """
    ray = import_ray()
    started = _start_ray(ray, workers, address)
    return _ray_results(ray, fn, tasks, workers, started)


def _start_ray(ray: Any, workers: int, address: str | None) -> bool:
    """Start or join Ray unless it runs already; whether this started it."""
    started = not ray.is_initialized()
    if started:
        if address and (problem := unreachable(address)):
            # Ray itself retries an address that does not answer for minutes, in silence.
            raise ExecutorUnavailable(f"cannot start Ray at {address}: {problem}")
        try:
            if address:
                ray.init(address=address)
            else:
                # A local cluster on the loopback address: Ray would otherwise pick the
                # machine's network address for its own processes.
                ray.init(num_cpus=workers, include_dashboard=False, _node_ip_address="127.0.0.1")
        except Exception as exc:  # Ray raises many kinds; all mean "cannot run here"
            message = " ".join(f"cannot start Ray at {address or 'this machine'}: {exc}".split())
            raise ExecutorUnavailable(message) from exc
    return started


def _ray_results(
    ray: Any, fn: Callable[[T], R], tasks: Iterable[T], workers: int, started: bool
) -> Generator[R, None, None]:
    remote = ray.remote(run_chunk)
    sizer = ChunkSizer(iter(tasks), workers, _length(tasks))
    pending: list[Any] = []
    try:
        pending = [remote.remote(fn, chunk) for chunk in sizer.chunks(sizer.in_flight)]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            finished = [ray.get(ref) for ref in done]
            for results, seconds in finished:
                sizer.record(len(results), seconds)
            more = sizer.chunks(sizer.in_flight - len(pending))
            pending += [remote.remote(fn, chunk) for chunk in more]
            for results, _ in finished:
                yield from results
    except ray.exceptions.RayError as exc:
        raise ExecutorError(" ".join(f"a Ray task failed: {exc}".split())) from exc
    finally:
        for ref in pending:
            ray.cancel(ref)
        if started:
            ray.shutdown()


PROBE_SECONDS = 5.0
"""How long to wait for a cluster's address to take a connection, and then to answer as Ray
does, before saying it does not."""

HTTP2_HELLO = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + bytes((0, 0, 0, 4, 0, 0, 0, 0, 0))
"""An HTTP/2 client's opening (its preface and an empty SETTINGS frame): Ray's GCS and its
client server speak gRPC, over HTTP/2, and answer it with a SETTINGS frame of their own."""


def unreachable(address: str) -> str | None:
    """Why ``address`` (``host:port`` or ``ray://host:port``) is no Ray to join: nothing takes
    a connection there, or what does is not gRPC, as Ray's GCS and client server are (the
    dashboard's HTTP port, say, where ``ray.init`` would wait for minutes). None if it
    answers as gRPC does, or if ``address`` is another of Ray's forms (``auto``, another
    scheme, no port): those are left to Ray. With ``RAY_USE_TLS`` set, the answer is Ray's
    TLS handshake, not checked here: only the connection is."""
    where = address.removeprefix("ray://")
    host, colon, port = where.rpartition(":")
    if "://" in where or not (colon and host and port.isdigit()):
        return None  # Ray's other forms (auto, another scheme): Ray says what it makes of them
    host = host.removeprefix("[").removesuffix("]")  # [::1]:6379
    if not 0 < int(port) < 1 << 16:
        return f"{port} is no port (ports are 1 to 65535)"
    try:
        with socket.create_connection((host, int(port)), timeout=PROBE_SECONDS) as connection:
            tls = os.environ.get("RAY_USE_TLS", "0").lower() in ("1", "true")  # (Ray's switch)
            if tls or _answers_http2(connection):
                return None
            return (
                "something takes connections there, but it does not answer as Ray does (gRPC): "
                "a cluster's address is its head's GCS port (ray start --port, 6379 unless "
                "set) or ray://head:10001, not its dashboard's (8265)"
            )
    except TimeoutError:
        return f"no answer there within {PROBE_SECONDS:g} s"
    except OSError as exc:  # refused, unknown host, no route
        reason = exc.strerror or exc
        return f"nothing takes a connection there ({reason})"


def _answers_http2(connection: socket.socket) -> bool:
    """Whether the other end answers :data:`HTTP2_HELLO` with an HTTP/2 SETTINGS frame (type 4,
    stream 0) within :data:`PROBE_SECONDS`."""
    try:
        connection.sendall(HTTP2_HELLO)
        answer = b""
        while len(answer) < 9:  # a frame's header: length (3), type, flags, stream (4)
            part = connection.recv(9 - len(answer))
            if not part:
                return False  # closed on us
            answer += part
    except OSError:  # reset, or silent until the timeout
        return False
    return answer[3] == 4 and answer[5:9] == bytes(4)


def import_ray() -> Any:
    """The ``ray`` module, or an :class:`ExecutorError` saying how to get it."""
    try:
        import ray
    except ImportError:
        raise ExecutorUnavailable(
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
            raise ExecutorUnavailable("--address is for the ray executor; the local one runs here")
        return run_local(fn, tasks, workers)
    if executor == "ray":
        return run_ray(fn, tasks, workers, address)  # started now, not at the first result
    raise ValueError(f'"executor" must be one of {EXECUTORS}, got {executor!r}.')


def _length(tasks: Iterable[Any]) -> int | None:
    """How many tasks there are, if ``tasks`` can tell without being consumed."""
    return len(tasks) if isinstance(tasks, Sized) else None


PARENT_CHECK_SECONDS = 0.5
"""How often a local worker checks that the process that started it is still there."""


def _start_worker(parent: int) -> None:
    """In a local worker: leave Ctrl-C to the parent, which cancels what has not started, and
    end when the parent is gone, however it went (a worker left behind would hold the
    sweep's folder lock, and its files, for ever)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_end_with, args=(parent,), daemon=True).start()


def _end_with(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_CHECK_SECONDS)
    os._exit(1)  # orphaned: nobody will read its results
