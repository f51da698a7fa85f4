"""The memory servicer through an in-process server: raw protobuf calls, asserting on the store."""

from __future__ import annotations

import json

import grpc
import pytest
from grpc_health.v1 import health_pb2, health_pb2_grpc
from grpc_reflection.v1alpha import reflection_pb2, reflection_pb2_grpc

from pam import memory
from pam.memory.store import MemoryKey
from pam.memory.wire import to_proto
from pam.v1 import memory_pb2 as pb
from pam.v1 import memory_pb2_grpc as pb_grpc

KEY = pb.MemoryKey(user="alice", name="fsm")
ALICE = MemoryKey("alice", "fsm")


@pytest.fixture
def server(make_server):
    return make_server()


@pytest.fixture
def channel(server):
    with grpc.insecure_channel(server.address) as ch:
        yield ch


@pytest.fixture
def stub(channel) -> pb_grpc.MemoryServiceStub:
    return pb_grpc.MemoryServiceStub(channel)


def _create(stub, m, **kw) -> pb.MemoryVersion:
    return stub.CreateMemory(pb.CreateMemoryRequest(key=KEY, memory=to_proto(m), **kw), timeout=5)


def _code(call) -> tuple[grpc.StatusCode, str]:
    with pytest.raises(grpc.RpcError) as info:
        call()
    return info.value.code(), info.value.details()


def test_create_stores_version_one(server, stub, day1) -> None:
    resp = _create(stub, day1, author=pb.AUTHOR_IMPORT, reason="day 1")
    assert (resp.key.user, resp.info.version, resp.info.author) == ("alice", 1, pb.AUTHOR_IMPORT)
    stored = server.store.get(ALICE)
    assert (stored.memory, stored.info.author, stored.info.reason) == (day1, "import", "day 1")


def test_unspecified_author_counts_as_person(server, stub, day1) -> None:
    _create(stub, day1)
    assert server.store.get(ALICE).info.author == "person"


def test_invalid_memory_is_invalid_argument_with_every_error(server, stub) -> None:
    bad = pb.Memory(fsm=pb.FsmMemory(initial_state="nowhere"))
    bad.fsm.states.add(id="Bad Id", rules=[pb.Rule(trigger="", action="Throw the bowl.")])
    code, details = _code(lambda: stub.CreateMemory(pb.CreateMemoryRequest(key=KEY, memory=bad)))
    assert code == grpc.StatusCode.INVALID_ARGUMENT
    for path in ("states[0].id", "states[0].rules[0].trigger", "states[0].rules[0].action"):
        assert f"\n  {path}: " in details
    assert list(server.store.list()) == []


@pytest.mark.parametrize(
    ("key", "memory", "needle"),
    [
        (pb.MemoryKey(user="", name="fsm"), True, "user must be a non-empty string"),
        (pb.MemoryKey(user="alice", name=""), True, "name must be a non-empty string"),
        (pb.MemoryKey(user="a" * 200, name="fsm"), True, "at most 128"),
        (KEY, False, "memory is required"),
    ],
)
def test_malformed_requests_are_invalid_argument(server, stub, day1, key, memory, needle) -> None:
    req = pb.CreateMemoryRequest(key=key, memory=to_proto(day1) if memory else None)
    code, details = _code(lambda: stub.CreateMemory(req))
    assert code == grpc.StatusCode.INVALID_ARGUMENT and needle in details
    assert list(server.store.list()) == []


def test_negative_versions_are_invalid_argument(stub, day1) -> None:
    _create(stub, day1)
    for call in (
        lambda: stub.GetMemory(pb.GetMemoryRequest(key=KEY, version=-1)),
        lambda: stub.Rollback(pb.RollbackRequest(key=KEY, version=0)),
        lambda: stub.Diff(pb.DiffRequest(key=KEY, from_version=0, to_version=1)),
        lambda: next(stub.Watch(pb.WatchRequest(key=KEY, after_version=-2))),
    ):
        assert _code(call)[0] == grpc.StatusCode.INVALID_ARGUMENT


def test_oversized_request_is_refused(make_server, day5) -> None:
    server = make_server(max_message_bytes=1024)
    with grpc.insecure_channel(server.address) as ch:
        code, _ = _code(lambda: _create(pb_grpc.MemoryServiceStub(ch), day5))
    assert code == grpc.StatusCode.RESOURCE_EXHAUSTED
    assert list(server.store.list()) == []


def test_stale_update_is_aborted_and_changes_nothing(server, stub, day1, day5) -> None:
    _create(stub, day1)
    ok = stub.UpdateMemory(
        pb.UpdateMemoryRequest(key=KEY, memory=to_proto(day5), expected_version=1)
    )
    assert ok.info.version == 2
    stale = pb.UpdateMemoryRequest(key=KEY, memory=to_proto(day1), expected_version=1)
    code, details = _code(lambda: stub.UpdateMemory(stale))
    assert code == grpc.StatusCode.ABORTED and "version 2" in details
    assert [i.version for i in server.store.history(ALICE)] == [1, 2]
    assert server.store.get(ALICE).memory == day5


def test_not_found_and_already_exists(stub, day1) -> None:
    assert (
        _code(lambda: stub.GetMemory(pb.GetMemoryRequest(key=KEY)))[0] == grpc.StatusCode.NOT_FOUND
    )
    _create(stub, day1)
    assert _code(lambda: _create(stub, day1))[0] == grpc.StatusCode.ALREADY_EXISTS
    get9 = pb.GetMemoryRequest(key=KEY, version=9)
    assert _code(lambda: stub.GetMemory(get9))[0] == grpc.StatusCode.NOT_FOUND


def test_list_history_delete(server, stub, day1, day5) -> None:
    _create(stub, day1)
    server.store.update(ALICE, day5, expected_version=1, author="reflector", reason="r")
    listed = stub.ListMemories(pb.ListMemoriesRequest(user="alice")).memories
    assert [(m.key.name, m.kind, m.latest.version) for m in listed] == [("fsm", "fsm", 2)]
    hist = stub.History(pb.HistoryRequest(key=KEY)).versions
    assert [(v.version, v.author) for v in hist] == [
        (1, pb.AUTHOR_PERSON),
        (2, pb.AUTHOR_REFLECTOR),
    ]
    assert stub.DeleteMemory(pb.DeleteMemoryRequest(key=KEY)).versions_deleted == 2
    assert list(server.store.list()) == []


def test_diff_returns_text_and_json(server, stub, day1, day5) -> None:
    _create(stub, day1)
    server.store.update(ALICE, day5, expected_version=1)
    resp = stub.Diff(pb.DiffRequest(key=KEY, from_version=1, to_version=2))
    assert resp.text.startswith("alice/fsm: version 1 -> 2\n~ state meal_preparation")
    assert json.loads(resp.json) == memory.diff(day1, day5).to_dict()


def test_rollback_writes_a_new_version(server, stub, day1, day5) -> None:
    _create(stub, day1)
    server.store.update(ALICE, day5, expected_version=1)
    resp = stub.Rollback(
        pb.RollbackRequest(key=KEY, version=1, author=pb.AUTHOR_PERSON, reason="undo")
    )
    assert (resp.info.version, resp.info.reason) == (3, "undo")
    assert server.store.get(ALICE).memory == day1


def test_watch_streams_catch_up_live_and_deletion(server, stub, day1, day5) -> None:
    _create(stub, day1)
    server.store.update(ALICE, day5, expected_version=1)
    stream = stub.Watch(pb.WatchRequest(key=KEY, after_version=1), timeout=10)
    assert next(stream).version.info.version == 2
    server.store.update(ALICE, day1, expected_version=2)
    assert next(stream).version.info.version == 3
    server.store.delete(ALICE)
    last = next(stream)
    assert last.WhichOneof("event") == "deleted" and last.deleted.user == "alice"
    assert list(stream) == []


def test_stopping_the_server_ends_watches_with_unavailable(make_server, day1) -> None:
    server = make_server()
    server.store.create(ALICE, day1)
    with grpc.insecure_channel(server.address) as ch:
        stream = pb_grpc.MemoryServiceStub(ch).Watch(pb.WatchRequest(key=KEY), timeout=10)
        assert next(stream).version.info.version == 1
        server.stop(1)
        with pytest.raises(grpc.RpcError) as info:
            next(stream)
    assert info.value.code() == grpc.StatusCode.UNAVAILABLE


def test_add_and_list_feedback_on_the_wire(server, stub) -> None:
    add = pb.AddFeedbackRequest(key=KEY, day=2, text="Please don't bring me the milk.")
    entry = stub.AddFeedback(add, timeout=5)  # no memory under KEY yet: allowed
    assert (entry.key.user, entry.day, entry.author, entry.id) == ("alice", 2, pb.AUTHOR_PERSON, 1)
    stub.AddFeedback(pb.AddFeedbackRequest(key=KEY, day=3, text="Thanks."), timeout=5)
    stored = server.store.list_feedback(ALICE)
    assert [(e.day, e.text, e.author) for e in stored] == [
        (2, "Please don't bring me the milk.", "person"),
        (3, "Thanks.", "person"),
    ]
    every = stub.ListFeedback(pb.ListFeedbackRequest(key=KEY), timeout=5).entries
    assert [e.day for e in every] == [2, 3]
    (only,) = stub.ListFeedback(pb.ListFeedbackRequest(key=KEY, day=3), timeout=5).entries
    assert only.text == "Thanks."
    assert list(server.store.list()) == []  # feedback makes no memory


@pytest.mark.parametrize(
    ("request_", "needle"),
    [
        (pb.AddFeedbackRequest(key=KEY, day=0, text="ok"), "day must be an integer >= 1, got 0"),
        (pb.AddFeedbackRequest(key=KEY, day=-4, text="ok"), "day must be an integer >= 1, got -4"),
        (pb.AddFeedbackRequest(key=KEY, day=1, text=""), "text is empty"),
        (pb.AddFeedbackRequest(key=KEY, day=1, text="x" * 5000), "5000 bytes of UTF-8"),
        (pb.AddFeedbackRequest(key=KEY, day=1, text="ok", author=9), "unknown author"),
        (pb.AddFeedbackRequest(day=1, text="ok"), "user must be a non-empty string"),
    ],
)
def test_bad_feedback_is_invalid_argument_naming_the_field(server, stub, request_, needle) -> None:
    code, details = _code(lambda: stub.AddFeedback(request_, timeout=5))
    assert code == grpc.StatusCode.INVALID_ARGUMENT and needle in details, details
    assert list(server.store.list_feedback(ALICE)) == []


def test_listing_feedback_of_a_negative_day_is_invalid_argument(stub) -> None:
    code, details = _code(lambda: stub.ListFeedback(pb.ListFeedbackRequest(key=KEY, day=-1)))
    assert code == grpc.StatusCode.INVALID_ARGUMENT and "day must be >= 0" in details


def test_health_check_is_serving(channel) -> None:
    health = health_pb2_grpc.HealthStub(channel)
    for service in ("", "pam.v1.MemoryService"):
        resp = health.Check(health_pb2.HealthCheckRequest(service=service), timeout=5)
        assert resp.status == health_pb2.HealthCheckResponse.SERVING


def test_reflection_lists_the_memory_service(channel) -> None:
    stub = reflection_pb2_grpc.ServerReflectionStub(channel)
    req = reflection_pb2.ServerReflectionRequest(list_services="")
    (resp,) = list(stub.ServerReflectionInfo(iter([req]), timeout=5))
    names = {s.name for s in resp.list_services_response.service}
    assert {"pam.v1.MemoryService", "grpc.health.v1.Health"} <= names
