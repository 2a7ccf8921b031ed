"""Local executors: chunks sized from the tasks' cost, fork only where safe, and the same results
whatever the start method or the number of workers."""

from __future__ import annotations

import contextlib
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterator

import pytest

from fleet.experiments import executors, task_chunks
from fleet.experiments.executors import (
    HTTP2_HELLO,
    PROBE_SECONDS,
    ExecutorUnavailable,
    _start_ray,
    run_local,
    start_method,
    unreachable,
)
from fleet.experiments.task_chunks import ChunkSizer, run_chunk


def square(x: int) -> int:
    return x * x


def test_chunks_hand_out_every_task_once_in_order() -> None:
    sizer = ChunkSizer(iter(range(1000)), workers=2, total=1000)
    handed: list[int] = []
    sizes: list[int] = []
    while chunk := sizer.take():
        handed += chunk
        sizes.append(len(chunk))
        sizer.record(len(chunk), 0.001 * len(chunk))  # 1 ms a task
    assert handed == list(range(1000))
    assert sizes[0] == 1  # nothing timed yet
    assert max(sizes) > 50  # cheap tasks travel in big chunks...
    assert sizes[-1] == 1  # ...which shrink at the end, so the workers finish together


def test_slow_tasks_go_one_by_one() -> None:
    sizer = ChunkSizer(iter(range(100)), workers=2, total=100)
    sizer.record(1, 2 * task_chunks.TARGET_SECONDS)
    assert [len(sizer.take()) for _ in range(5)] == [1] * 5


def test_chunk_of_unknown_length_is_sized_by_time_alone() -> None:
    sizer = ChunkSizer(iter(range(10_000)), workers=2, total=None)
    sizer.record(10, 0.01)
    assert len(sizer.take()) == int(task_chunks.TARGET_SECONDS / 0.001)


def test_run_chunk_keeps_the_order_and_times_it() -> None:
    results, seconds = run_chunk(square, [3, 1, 2])
    assert results == [9, 1, 4] and seconds >= 0


@pytest.mark.parametrize("start", ["fork", "spawn"])
def test_same_results_for_every_start_method(start: str) -> None:
    if start == "fork" and sys.platform != "linux":
        pytest.skip("fork is used on Linux only")
    tasks = list(range(300))
    found = list(run_local(square, tasks, workers=2, start=start))  # type: ignore[arg-type]
    assert sorted(found) == [square(x) for x in tasks]
    assert list(run_local(square, tasks, workers=1)) == [square(x) for x in tasks]


def test_no_fork_while_another_thread_runs() -> None:
    stop = threading.Event()
    thread = threading.Thread(target=stop.wait)
    thread.start()
    try:
        assert start_method() == "spawn"
    finally:
        stop.set()
        thread.join()


def test_fork_on_linux_in_a_plain_process() -> None:
    if sys.platform != "linux" or "ray" in sys.modules:
        pytest.skip("fork is chosen on Linux, in a process that has not loaded Ray")
    deadline = time.monotonic() + 5  # threads of earlier tests may take a moment to end
    while threading.active_count() > 1 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert start_method() == "fork"


def closed_port() -> int:
    """A port on the loopback address that nothing listens on (it was just freed)."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


SETTINGS = bytes((0, 0, 6, 4, 0, 0, 0, 0, 0, 0, 3, 0, 0, 0, 100))
"""What a gRPC server answers an HTTP/2 client's opening with: a SETTINGS frame (as Ray's GCS
does: ``ray start --head`` answered 00 00 18 04 00 00 00 00 00, checked by hand)."""


@contextlib.contextmanager
def listening(
    answer: Callable[[socket.socket], None], family: int = socket.AF_INET
) -> Iterator[int]:
    """A server on the loopback address that hands each connection to ``answer``; its port."""
    server = socket.socket(family)
    server.bind(("::1" if family == socket.AF_INET6 else "127.0.0.1", 0))
    server.listen()

    def serve() -> None:
        while True:
            try:
                connection, _ = server.accept()
            except OSError:  # closed: the test is over
                return
            with connection, contextlib.suppress(OSError):  # (a client hanging up resets)
                answer(connection)

    threading.Thread(target=serve, daemon=True).start()
    try:
        yield server.getsockname()[1]
    finally:
        server.close()


def grpc_like(connection: socket.socket) -> None:
    """Read the client's opening, answer with SETTINGS, as an HTTP/2 server does."""
    got = b""
    while len(got) < len(HTTP2_HELLO) and (part := connection.recv(64)):
        got += part
    if got.startswith(HTTP2_HELLO[:24]):
        connection.sendall(SETTINGS)
        connection.recv(64)  # wait for the client to hang up


def http1_like(connection: socket.socket) -> None:
    """An HTTP/1 server (Ray's dashboard, say): it refuses the opening as a bad request."""
    connection.recv(64)
    connection.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n")


def silent(connection: socket.socket) -> None:
    """Takes the connection and never says a word."""
    connection.recv(64)
    time.sleep(1.0)


def test_an_address_that_answers_as_grpc_does_passes_the_probe() -> None:
    with listening(grpc_like) as port:
        assert unreachable(f"127.0.0.1:{port}") is None
        assert unreachable(f"ray://127.0.0.1:{port}") is None


@pytest.mark.parametrize("answer", [http1_like, silent])
def test_an_address_that_answers_but_not_as_ray_does_says_so(
    answer: Callable[[socket.socket], None], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(executors, "PROBE_SECONDS", 0.3)
    with listening(answer) as port:
        problem = unreachable(f"127.0.0.1:{port}")
    assert problem is not None
    assert problem.startswith("something takes connections there, but it does not answer as")
    assert "6379" in problem and "8265" in problem


def test_with_tls_only_the_connection_is_probed(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("RAY_USE_TLS", "1")  # Ray's own switch: the answer would be TLS's
    with listening(silent) as port:
        assert unreachable(f"127.0.0.1:{port}") is None


@pytest.mark.parametrize(
    "address", ["auto", "local", "http://", "ray://", "head", "ray://head", "http://127.0.0.1:1"]
)
def test_rays_own_forms_are_left_to_ray(address: str) -> None:
    assert unreachable(address) is None


def test_an_address_that_refuses_or_is_no_address_says_why() -> None:
    port = closed_port()
    assert unreachable(f"127.0.0.1:{port}") == (
        "nothing takes a connection there (Connection refused)"
    )
    assert unreachable(f"[::1]:{port}") is not None
    assert unreachable("127.0.0.1:99999") == "99999 is no port (ports are 1 to 65535)"
    assert unreachable("127.0.0.1:0") == "0 is no port (ports are 1 to 65535)"
    assert "nothing takes a connection there" in unreachable("no-such-host.invalid:6379")


def test_an_address_that_does_not_answer_times_out(monkeypatch: pytest.MonkeyPatch) -> None:
    asked: list[tuple[object, float]] = []

    def silent(where: object, timeout: float) -> socket.socket:
        asked.append((where, timeout))
        raise TimeoutError("timed out")

    monkeypatch.setattr(socket, "create_connection", silent)
    assert unreachable("10.1.2.3:6379") == "no answer there within 5 s"
    assert asked == [(("10.1.2.3", 6379), PROBE_SECONDS)]


def test_ray_is_not_asked_to_join_an_address_that_refuses(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    class NoRay:  # what _start_ray asks of Ray, failing loudly if it gets as far as init
        def is_initialized(self) -> bool:
            return False

        def init(self, **_: object) -> None:
            raise AssertionError("ray.init was called: it retries in silence for minutes")

    address = f"127.0.0.1:{closed_port()}"
    with pytest.raises(ExecutorUnavailable, match=f"cannot start Ray at {address}: nothing"):
        _start_ray(NoRay(), 2, address)


def test_an_ipv6_address_in_brackets_is_probed_without_them() -> None:
    try:
        with listening(grpc_like, socket.AF_INET6) as port:
            assert unreachable(f"[::1]:{port}") is None
    except OSError:
        pytest.skip("no IPv6 loopback here")
