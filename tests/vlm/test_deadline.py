"""The per-call deadline of ``ChatClient``: a server that stalls or dribbles its answer.

httpx's timeout is per socket read, so a body sent a byte at a time never trips it; the
deadline must. The servers here are real sockets on loopback that send a valid status line
and headers and then stall (nothing more) or dribble (one byte every 0.1 s): the edge a
real server shows when it hangs mid-answer.
"""

from __future__ import annotations

import socket
import threading
import time

import pytest

from pam.vlm.chat import ChatClient, VlmConfig
from tests.fakes.openai_stub import OpenAIStub, Reply

ANSWER = b'{"choices": [{"message": {"content": "late"}, "finish_reason": "stop"}]}'


class HangingServer:
    """Answers each request's headers at once, then its body at ``byte_every_s`` (None: never)."""

    def __init__(self, byte_every_s: float | None) -> None:
        self.byte_every_s = byte_every_s
        self.requests = 0
        self._sock = socket.create_server(("127.0.0.1", 0))
        self._stop = threading.Event()
        threading.Thread(target=self._serve, daemon=True).start()

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self._sock.getsockname()[1]}/v1"

    def _serve(self) -> None:
        while not self._stop.is_set():
            try:
                conn, _ = self._sock.accept()
            except OSError:
                return
            threading.Thread(target=self._answer, args=(conn,), daemon=True).start()

    def _answer(self, conn: socket.socket) -> None:
        with conn:
            data = b""
            while b"\r\n\r\n" not in data:
                data += conn.recv(65536)
            self.requests += 1
            head = f"HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: {len(ANSWER)}\r\n\r\n"
            try:
                conn.sendall(head.encode())
                for i in range(len(ANSWER)):
                    if self.byte_every_s is None or self._stop.wait(self.byte_every_s):
                        self._stop.wait()
                        return
                    conn.sendall(ANSWER[i : i + 1])
            except OSError:
                return  # the client hung up

    def close(self) -> None:
        self._stop.set()
        self._sock.close()


def _timed_call(server: HangingServer, cfg: VlmConfig):
    """One completion against ``server`` (closed after): (reply, seconds it took)."""
    try:
        with ChatClient(cfg) as client:
            t0 = time.monotonic()
            reply = client.complete([{"role": "user", "content": "hi"}])
            return reply, time.monotonic() - t0
    finally:
        server.close()


@pytest.mark.parametrize("byte_every_s", [None, 0.1], ids=["stalled", "dribbling"])
def test_a_stalled_or_dribbling_answer_is_cut_at_the_deadline(byte_every_s) -> None:
    server = HangingServer(byte_every_s)
    cfg = VlmConfig(base_url=server.url, model="m", timeout_s=5.0, deadline_s=1.0, backoff_s=0.01)
    reply, took = _timed_call(server, cfg)
    assert reply.error is not None and reply.error.startswith("timeout:"), reply
    assert "1.0 s deadline" in reply.error
    assert 0.9 <= took < 1.5, took  # the read timeout (5 s) alone would wait far longer
    assert server.requests == 1  # no retry once the deadline is spent


def test_without_a_deadline_a_dribbled_answer_outlasts_the_read_timeout() -> None:
    """The control: what the deadline is for (each read comes within timeout_s)."""
    server = HangingServer(0.01)  # about 0.8 s for the whole body, reads 10 ms apart
    cfg = VlmConfig(base_url=server.url, model="m", timeout_s=0.3, retries=0)
    reply, took = _timed_call(server, cfg)
    assert reply.error is None and reply.content == "late"
    assert took > 0.3  # longer than the read timeout, and not cut


def test_within_the_deadline_answers_come_through_and_slow_ones_are_cut() -> None:
    with OpenAIStub(model="m") as stub:
        cfg = VlmConfig(base_url=stub.url, model="m", deadline_s=0.5, backoff_s=0.01)
        stub.script(Reply.json({"a": 1}), Reply.slow(2.0), Reply.json({"a": 2}))
        with ChatClient(cfg) as client:
            first = client.complete([{"role": "user", "content": "1"}])
            t0 = time.monotonic()
            slow = client.complete([{"role": "user", "content": "2"}])
            took = time.monotonic() - t0
            after = client.complete([{"role": "user", "content": "3"}])
        assert stub.problems == []
    assert first.error is None and first.content == '{"a": 1}'
    assert slow.error is not None and slow.error.startswith("timeout:") and took < 0.9
    assert after.error is None and after.content == '{"a": 2}'  # the client is still usable
    assert client.stats.calls == 3 and client.stats.failures == 1


def test_a_deadline_must_be_positive() -> None:
    with pytest.raises(ValueError, match="deadline_s must be positive, got 0"):
        VlmConfig(deadline_s=0)
