"""Optional security of the memory service: a bearer token for writes, and TLS."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import grpc
import pytest
from grpc_health.v1 import health_pb2, health_pb2_grpc

from pam.memory.client import RemoteMemoryStore
from pam.memory.store import MemoryKey, NotFound, StoreUnavailable, Unauthorized
from pam.memory.wire import to_proto
from pam.v1 import memory_pb2 as pb
from pam.v1 import memory_pb2_grpc as pb_grpc

ALICE = MemoryKey("alice", "fsm")
TOKEN = "s3cret-token"


def test_writes_need_the_token_reads_do_not(make_server, day1) -> None:
    server = make_server(token=TOKEN)
    for token in (None, "wrong"):
        with RemoteMemoryStore(server.address, token=token, timeout=5) as anon:
            with pytest.raises(Unauthorized):
                anon.create(ALICE, day1)
            assert list(anon.list()) == []
            with pytest.raises(NotFound):  # a read goes through to the store
                anon.get(ALICE)
    with RemoteMemoryStore(server.address, token=TOKEN, timeout=5) as writer:
        writer.create(ALICE, day1)
    with RemoteMemoryStore(server.address, timeout=5) as reader:
        assert reader.get(ALICE).memory == day1
        assert next(iter(reader.watch(ALICE))).version == 1
        for write in (
            lambda: reader.update(ALICE, day1, expected_version=1),
            lambda: reader.rollback(ALICE, 1),
            lambda: reader.delete(ALICE),
        ):
            with pytest.raises(Unauthorized):
                write()
    assert [i.version for i in server.store.history(ALICE)] == [1]


def test_adding_feedback_needs_the_token_listing_does_not(make_server) -> None:
    server = make_server(token=TOKEN)
    for token in (None, "wrong"):
        with (
            RemoteMemoryStore(server.address, token=token, timeout=5) as anon,
            pytest.raises(Unauthorized),
        ):
            anon.add_feedback(ALICE, 1, "Don't bring me the milk.")
    assert list(server.store.list_feedback(ALICE)) == []
    with RemoteMemoryStore(server.address, token=TOKEN, timeout=5) as writer:
        entry = writer.add_feedback(ALICE, 1, "Don't bring me the milk.")
    with RemoteMemoryStore(server.address, timeout=5) as reader:
        assert list(reader.list_feedback(ALICE, 1)) == [entry]
    with grpc.insecure_channel(server.address) as ch:
        req = pb.AddFeedbackRequest(key=pb.MemoryKey(user="alice", name="fsm"), day=1, text="x")
        with pytest.raises(grpc.RpcError) as info:
            pb_grpc.MemoryServiceStub(ch).AddFeedback(req, timeout=5)
    assert info.value.code() == grpc.StatusCode.UNAUTHENTICATED
    assert [e.id for e in server.store.list_feedback(ALICE)] == [entry.id]


def test_unauthenticated_status_on_the_wire(make_server, day1) -> None:
    server = make_server(token=TOKEN)
    with grpc.insecure_channel(server.address) as ch:
        stub = pb_grpc.MemoryServiceStub(ch)
        req = pb.CreateMemoryRequest(
            key=pb.MemoryKey(user="alice", name="fsm"), memory=to_proto(day1)
        )
        with pytest.raises(grpc.RpcError) as info:
            stub.CreateMemory(req, timeout=5)
        assert info.value.code() == grpc.StatusCode.UNAUTHENTICATED
        stub.CreateMemory(req, timeout=5, metadata=(("authorization", f"Bearer {TOKEN}"),))
    assert server.store.get(ALICE).version == 1


def test_the_bearer_scheme_is_case_insensitive_the_token_is_not(make_server, day1) -> None:
    server = make_server(token=TOKEN)
    with grpc.insecure_channel(server.address) as ch:
        stub = pb_grpc.MemoryServiceStub(ch)

        def create(name: str, authorization: str) -> grpc.StatusCode:
            req = pb.CreateMemoryRequest(
                key=pb.MemoryKey(user="alice", name=name), memory=to_proto(day1)
            )
            try:
                stub.CreateMemory(req, timeout=5, metadata=(("authorization", authorization),))
            except grpc.RpcError as exc:
                return exc.code()
            return grpc.StatusCode.OK

        # RFC 7235: the scheme is case-insensitive and one or more spaces follow it.
        for i, scheme in enumerate(("bearer", "BEARER", "bEaReR", "Bearer ")):
            assert create(f"ok{i}", f"{scheme} {TOKEN}") == grpc.StatusCode.OK, scheme
        for i, wrong in enumerate(
            (f"bearer {TOKEN.upper()}", "bearer wrong", f"Basic {TOKEN}", TOKEN, f"Bearer{TOKEN}",
             "bearer", "", f"bearer {TOKEN} extra")
        ):  # fmt: skip
            assert create(f"no{i}", wrong) == grpc.StatusCode.UNAUTHENTICATED, wrong
    assert [s.key.name for s in server.store.list()] == ["ok0", "ok1", "ok2", "ok3"]


@pytest.fixture(scope="module")
def self_signed(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    if shutil.which("openssl") is None:
        pytest.skip("the openssl command is not installed")
    d = tmp_path_factory.mktemp("tls")
    cert, key = d / "cert.pem", d / "key.pem"
    subprocess.run(
        ["openssl", "req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
         "-nodes", "-keyout", str(key), "-out", str(cert), "-days", "1", "-subj", "/CN=localhost",
         "-addext", "subjectAltName=DNS:localhost,IP:127.0.0.1"],
        check=True, capture_output=True, timeout=30,
    )  # fmt: skip
    return cert, key


def test_tls_with_a_self_signed_certificate(make_server, self_signed, day1) -> None:
    cert, key = self_signed
    server = make_server(tls_cert=cert, tls_key=key)
    address = f"localhost:{server.port}"
    with RemoteMemoryStore(address, tls_ca=cert, timeout=5) as store:
        store.create(ALICE, day1)
        assert store.get(ALICE).memory == day1
    with RemoteMemoryStore(address, timeout=2) as plaintext, pytest.raises(StoreUnavailable):
        plaintext.list()
    creds = grpc.ssl_channel_credentials(root_certificates=cert.read_bytes())
    with grpc.secure_channel(address, creds) as ch:
        resp = health_pb2_grpc.HealthStub(ch).Check(health_pb2.HealthCheckRequest(), timeout=5)
    assert resp.status == health_pb2.HealthCheckResponse.SERVING
