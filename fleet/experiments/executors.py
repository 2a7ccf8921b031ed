"""Where a sweep's runs execute: local processes, or Ray tasks on this machine or a cluster.

An executor takes a top-level (picklable) function and its tasks and yields the results as their
chunks (:mod:`fleet.experiments.task_chunks`) complete, in any order; they do not depend on the
executor or the workers. Stopping (or Ctrl-C) cancels the chunks not yet started; those in flight
are lost. Local workers are forked where safe, else spawned, and end with their parent.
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
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from functools import partial
from typing import Any, Literal, TypeVar

from fleet.experiments.task_chunks import ChunkSizer, run_chunk

T = TypeVar("T")
R = TypeVar("R")

ExecutorName = Literal["local", "ray"]
EXECUTORS: tuple[ExecutorName, ...] = ("local", "ray")

StartMethod = Literal["fork", "spawn"]


def start_method() -> StartMethod:
    """``fork`` where it is safe (Linux, no other Python thread, no Ray loaded), else ``spawn``."""
    linux = sys.platform.startswith("linux") and "fork" in multiprocessing.get_all_start_methods()
    alone = threading.active_count() == 1 and "ray" not in sys.modules
    return "fork" if linux and alone else "spawn"


class ExecutorError(Exception):
    """An executor that cannot run here (Ray missing, a cluster out of reach) or that broke
    down on the way (a worker killed): the results yielded so far stand, the rest are lost."""


class ExecutorUnavailable(ExecutorError):
    """An executor that cannot run here: raised before any task is started."""


def run_local(
    fn: Callable[[T], R], tasks: Iterable[T], workers: int, start: StartMethod | None = None
) -> Generator[R, None, None]:
    """``fn(task)`` for each task on ``workers`` processes, yielded as each chunk completes; one
    worker runs them here, in order (no pool). ``start`` forces a start method."""
    if workers < 1:
        raise ValueError(f'"workers" must be >= 1, got {workers}.')
    if workers == 1:
        yield from map(fn, tasks)
        return
    method = start or start_method()
    if method == "fork":
        sys.stdout.flush()  # else a forked worker flushes its copy of the streams
        sys.stderr.flush()
    context = multiprocessing.get_context(method)
    pool = ProcessPoolExecutor(
        workers, mp_context=context, initializer=_start_worker, initargs=(os.getpid(),)
    )
    submit = partial(pool.submit, run_chunk, fn)
    wait_some = partial(wait, return_when=FIRST_COMPLETED)
    try:
        yield from _chunked(submit, wait_some, Future.result, tasks, workers, pending=[])
    except BrokenProcessPool as exc:
        raise ExecutorError(f"a worker process died ({exc})") from exc
    except BaseException:  # (a signal, a full disk: stop now, not after the chunks under way)
        for process in list(getattr(pool, "_processes", {}).values()):
            process.terminate()
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    else:
        pool.shutdown(wait=True, cancel_futures=True)


def run_ray(
    fn: Callable[[T], R], tasks: Iterable[T], workers: int, address: str | None = None
) -> Generator[R, None, None]:
    """``fn(task)`` for each task, a Ray task per chunk, yielded as each chunk completes: on the
    cluster at ``address`` (its workers need this package), else on a local Ray of ``workers``
    CPUs shut down at the end. Ray starts in this call (:class:`ExecutorUnavailable` if not)."""
    ray = import_ray()
    return _ray_results(ray, fn, tasks, workers, started=_start_ray(ray, workers, address))


def _start_ray(ray: Any, workers: int, address: str | None) -> bool:
    """Start or join Ray unless it runs already; whether this started it."""
    started = not ray.is_initialized()
    if started:
        if address and (problem := unreachable(address)):
            # Ray itself would retry an address that does not answer for minutes.
            raise ExecutorUnavailable(f"cannot start Ray at {address}: {problem}")
        try:
            if address:
                ray.init(address=address)
            else:  # on the loopback address, not the machine's network address
                ray.init(num_cpus=workers, include_dashboard=False, _node_ip_address="127.0.0.1")
        except Exception as exc:  # Ray raises many kinds; all mean "cannot run here"
            message = " ".join(f"cannot start Ray at {address or 'this machine'}: {exc}".split())
            raise ExecutorUnavailable(message) from exc
    return started


def _ray_results(
    ray: Any, fn: Callable[[T], R], tasks: Iterable[T], workers: int, started: bool
) -> Generator[R, None, None]:
    submit = partial(ray.remote(run_chunk).remote, fn)
    wait_some = partial(ray.wait, num_returns=1)
    pending: list[Any] = []
    try:
        yield from _chunked(submit, wait_some, ray.get, tasks, workers, pending)
    except ray.exceptions.RayError as exc:
        raise ExecutorError(" ".join(f"a Ray task failed: {exc}".split())) from exc
    finally:
        for ref in pending:
            ray.cancel(ref)
        if started:
            ray.shutdown()


def _chunked(
    submit: Callable[[list[T]], Any],
    wait_some: Callable[[list[Any]], tuple[Iterable[Any], Iterable[Any]]],
    result: Callable[[Any], tuple[list[R], float]],
    tasks: Iterable[T],
    workers: int,
    pending: list[Any],
) -> Generator[R, None, None]:
    """The results of the chunks ``submit`` starts, as ``wait_some`` finds them done (and the
    rest still running); ``pending`` holds the chunks in flight, for the caller to cancel."""
    sizer = ChunkSizer(iter(tasks), workers, len(tasks) if isinstance(tasks, Sized) else None)
    pending += map(submit, sizer.chunks(sizer.in_flight))
    while pending:
        done, pending[:] = wait_some(pending)
        finished = [result(chunk) for chunk in done]
        for results, seconds in finished:
            sizer.record(len(results), seconds)
        # Refilled before the caller gets the results: no worker idles while it writes.
        pending += map(submit, sizer.chunks(sizer.in_flight - len(pending)))
        for results, _ in finished:
            yield from results


PROBE_SECONDS = 5.0
"""How long to wait for a cluster's address to take a connection, and then to answer."""

HTTP2_HELLO = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + bytes((0, 0, 0, 4, 0, 0, 0, 0, 0))
"""An HTTP/2 client's preface and an empty SETTINGS frame, which gRPC (Ray's GCS and client
server) answers with a SETTINGS frame."""


def unreachable(address: str) -> str | None:
    """Why ``address`` (``host:port`` or ``ray://host:port``) is no Ray to join: nothing takes
    a connection there, or what does is not gRPC. None if it answers as gRPC does, or if
    ``address`` is another of Ray's forms (``auto``, another scheme, no port). With
    ``RAY_USE_TLS`` set only the connection is checked."""
    where = address.removeprefix("ray://")
    host, colon, port = where.rpartition(":")
    if "://" in where or not (colon and host and port.isdigit()):
        return None  # left to Ray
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
        return f"nothing takes a connection there ({exc.strerror or exc})"


def _answers_http2(connection: socket.socket) -> bool:
    """Whether the other end answers :data:`HTTP2_HELLO` with an HTTP/2 SETTINGS frame (type 4)."""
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
    """The ``ray`` module, or an :class:`ExecutorUnavailable` saying how to get it."""
    try:
        import ray
    except ImportError:
        how = "install the [ray] extra (pip install 'arp-fleet[ray]')"
        message = f"the ray executor needs Ray, which is not installed: {how}"
        raise ExecutorUnavailable(message) from None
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
        return run_ray(fn, tasks, workers, address)
    raise ValueError(f'"executor" must be one of {EXECUTORS}, got {executor!r}.')


PARENT_CHECK_SECONDS = 0.5
"""How often a local worker checks that the process that started it is still there."""


def _start_worker(parent: int) -> None:
    """In a local worker: leave Ctrl-C and SIGTERM to the parent (which stops the workers; a
    whole process group signalled, as by a batch system, must not print a traceback from each),
    and end when the parent is gone (a worker left behind would hold the sweep's folder lock)."""
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, signal.SIG_IGN)
    sys.unraisablehook = sys.__unraisablehook__  # (the parent's re-delivers its signals)
    threading.Thread(target=_end_with, args=(parent,), daemon=True).start()


def _end_with(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_CHECK_SECONDS)
    os._exit(1)  # orphaned: nobody will read its results
