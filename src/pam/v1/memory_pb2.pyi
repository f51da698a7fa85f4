import datetime

from google.protobuf import timestamp_pb2 as _timestamp_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class Author(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    AUTHOR_UNSPECIFIED: _ClassVar[Author]
    AUTHOR_REFLECTOR: _ClassVar[Author]
    AUTHOR_PERSON: _ClassVar[Author]
    AUTHOR_IMPORT: _ClassVar[Author]
AUTHOR_UNSPECIFIED: Author
AUTHOR_REFLECTOR: Author
AUTHOR_PERSON: Author
AUTHOR_IMPORT: Author

class Provenance(_message.Message):
    __slots__ = ("day", "t_start_s", "t_end_s", "reflection", "cue", "signature")
    DAY_FIELD_NUMBER: _ClassVar[int]
    T_START_S_FIELD_NUMBER: _ClassVar[int]
    T_END_S_FIELD_NUMBER: _ClassVar[int]
    REFLECTION_FIELD_NUMBER: _ClassVar[int]
    CUE_FIELD_NUMBER: _ClassVar[int]
    SIGNATURE_FIELD_NUMBER: _ClassVar[int]
    day: int
    t_start_s: float
    t_end_s: float
    reflection: str
    cue: str
    signature: _containers.RepeatedScalarFieldContainer[str]
    def __init__(self, day: _Optional[int] = ..., t_start_s: _Optional[float] = ..., t_end_s: _Optional[float] = ..., reflection: _Optional[str] = ..., cue: _Optional[str] = ..., signature: _Optional[_Iterable[str]] = ...) -> None: ...

class RuleMeta(_message.Message):
    __slots__ = ("provenance", "times_fired", "times_undone")
    PROVENANCE_FIELD_NUMBER: _ClassVar[int]
    TIMES_FIRED_FIELD_NUMBER: _ClassVar[int]
    TIMES_UNDONE_FIELD_NUMBER: _ClassVar[int]
    provenance: _containers.RepeatedCompositeFieldContainer[Provenance]
    times_fired: int
    times_undone: int
    def __init__(self, provenance: _Optional[_Iterable[_Union[Provenance, _Mapping]]] = ..., times_fired: _Optional[int] = ..., times_undone: _Optional[int] = ...) -> None: ...

class Rule(_message.Message):
    __slots__ = ("trigger", "action", "meta")
    TRIGGER_FIELD_NUMBER: _ClassVar[int]
    ACTION_FIELD_NUMBER: _ClassVar[int]
    META_FIELD_NUMBER: _ClassVar[int]
    trigger: str
    action: str
    meta: RuleMeta
    def __init__(self, trigger: _Optional[str] = ..., action: _Optional[str] = ..., meta: _Optional[_Union[RuleMeta, _Mapping]] = ...) -> None: ...

class Transition(_message.Message):
    __slots__ = ("to", "on", "meta")
    TO_FIELD_NUMBER: _ClassVar[int]
    ON_FIELD_NUMBER: _ClassVar[int]
    META_FIELD_NUMBER: _ClassVar[int]
    to: str
    on: str
    meta: RuleMeta
    def __init__(self, to: _Optional[str] = ..., on: _Optional[str] = ..., meta: _Optional[_Union[RuleMeta, _Mapping]] = ...) -> None: ...

class State(_message.Message):
    __slots__ = ("id", "description", "rules", "next")
    ID_FIELD_NUMBER: _ClassVar[int]
    DESCRIPTION_FIELD_NUMBER: _ClassVar[int]
    RULES_FIELD_NUMBER: _ClassVar[int]
    NEXT_FIELD_NUMBER: _ClassVar[int]
    id: str
    description: str
    rules: _containers.RepeatedCompositeFieldContainer[Rule]
    next: _containers.RepeatedCompositeFieldContainer[Transition]
    def __init__(self, id: _Optional[str] = ..., description: _Optional[str] = ..., rules: _Optional[_Iterable[_Union[Rule, _Mapping]]] = ..., next: _Optional[_Iterable[_Union[Transition, _Mapping]]] = ...) -> None: ...

class FsmMemory(_message.Message):
    __slots__ = ("initial_state", "states")
    INITIAL_STATE_FIELD_NUMBER: _ClassVar[int]
    STATES_FIELD_NUMBER: _ClassVar[int]
    initial_state: str
    states: _containers.RepeatedCompositeFieldContainer[State]
    def __init__(self, initial_state: _Optional[str] = ..., states: _Optional[_Iterable[_Union[State, _Mapping]]] = ...) -> None: ...

class ListMemory(_message.Message):
    __slots__ = ("rules",)
    RULES_FIELD_NUMBER: _ClassVar[int]
    rules: _containers.RepeatedCompositeFieldContainer[Rule]
    def __init__(self, rules: _Optional[_Iterable[_Union[Rule, _Mapping]]] = ...) -> None: ...

class Memory(_message.Message):
    __slots__ = ("fsm", "list")
    FSM_FIELD_NUMBER: _ClassVar[int]
    LIST_FIELD_NUMBER: _ClassVar[int]
    fsm: FsmMemory
    list: ListMemory
    def __init__(self, fsm: _Optional[_Union[FsmMemory, _Mapping]] = ..., list: _Optional[_Union[ListMemory, _Mapping]] = ...) -> None: ...

class MemoryKey(_message.Message):
    __slots__ = ("user", "name")
    USER_FIELD_NUMBER: _ClassVar[int]
    NAME_FIELD_NUMBER: _ClassVar[int]
    user: str
    name: str
    def __init__(self, user: _Optional[str] = ..., name: _Optional[str] = ...) -> None: ...

class VersionInfo(_message.Message):
    __slots__ = ("version", "author", "reason", "created_at")
    VERSION_FIELD_NUMBER: _ClassVar[int]
    AUTHOR_FIELD_NUMBER: _ClassVar[int]
    REASON_FIELD_NUMBER: _ClassVar[int]
    CREATED_AT_FIELD_NUMBER: _ClassVar[int]
    version: int
    author: Author
    reason: str
    created_at: _timestamp_pb2.Timestamp
    def __init__(self, version: _Optional[int] = ..., author: _Optional[_Union[Author, str]] = ..., reason: _Optional[str] = ..., created_at: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ...) -> None: ...

class MemoryVersion(_message.Message):
    __slots__ = ("key", "info", "memory")
    KEY_FIELD_NUMBER: _ClassVar[int]
    INFO_FIELD_NUMBER: _ClassVar[int]
    MEMORY_FIELD_NUMBER: _ClassVar[int]
    key: MemoryKey
    info: VersionInfo
    memory: Memory
    def __init__(self, key: _Optional[_Union[MemoryKey, _Mapping]] = ..., info: _Optional[_Union[VersionInfo, _Mapping]] = ..., memory: _Optional[_Union[Memory, _Mapping]] = ...) -> None: ...

class MemorySummary(_message.Message):
    __slots__ = ("key", "kind", "latest")
    KEY_FIELD_NUMBER: _ClassVar[int]
    KIND_FIELD_NUMBER: _ClassVar[int]
    LATEST_FIELD_NUMBER: _ClassVar[int]
    key: MemoryKey
    kind: str
    latest: VersionInfo
    def __init__(self, key: _Optional[_Union[MemoryKey, _Mapping]] = ..., kind: _Optional[str] = ..., latest: _Optional[_Union[VersionInfo, _Mapping]] = ...) -> None: ...

class CreateMemoryRequest(_message.Message):
    __slots__ = ("key", "memory", "author", "reason")
    KEY_FIELD_NUMBER: _ClassVar[int]
    MEMORY_FIELD_NUMBER: _ClassVar[int]
    AUTHOR_FIELD_NUMBER: _ClassVar[int]
    REASON_FIELD_NUMBER: _ClassVar[int]
    key: MemoryKey
    memory: Memory
    author: Author
    reason: str
    def __init__(self, key: _Optional[_Union[MemoryKey, _Mapping]] = ..., memory: _Optional[_Union[Memory, _Mapping]] = ..., author: _Optional[_Union[Author, str]] = ..., reason: _Optional[str] = ...) -> None: ...

class GetMemoryRequest(_message.Message):
    __slots__ = ("key", "version")
    KEY_FIELD_NUMBER: _ClassVar[int]
    VERSION_FIELD_NUMBER: _ClassVar[int]
    key: MemoryKey
    version: int
    def __init__(self, key: _Optional[_Union[MemoryKey, _Mapping]] = ..., version: _Optional[int] = ...) -> None: ...

class ListMemoriesRequest(_message.Message):
    __slots__ = ("user",)
    USER_FIELD_NUMBER: _ClassVar[int]
    user: str
    def __init__(self, user: _Optional[str] = ...) -> None: ...

class ListMemoriesResponse(_message.Message):
    __slots__ = ("memories",)
    MEMORIES_FIELD_NUMBER: _ClassVar[int]
    memories: _containers.RepeatedCompositeFieldContainer[MemorySummary]
    def __init__(self, memories: _Optional[_Iterable[_Union[MemorySummary, _Mapping]]] = ...) -> None: ...

class UpdateMemoryRequest(_message.Message):
    __slots__ = ("key", "memory", "expected_version", "author", "reason")
    KEY_FIELD_NUMBER: _ClassVar[int]
    MEMORY_FIELD_NUMBER: _ClassVar[int]
    EXPECTED_VERSION_FIELD_NUMBER: _ClassVar[int]
    AUTHOR_FIELD_NUMBER: _ClassVar[int]
    REASON_FIELD_NUMBER: _ClassVar[int]
    key: MemoryKey
    memory: Memory
    expected_version: int
    author: Author
    reason: str
    def __init__(self, key: _Optional[_Union[MemoryKey, _Mapping]] = ..., memory: _Optional[_Union[Memory, _Mapping]] = ..., expected_version: _Optional[int] = ..., author: _Optional[_Union[Author, str]] = ..., reason: _Optional[str] = ...) -> None: ...

class DeleteMemoryRequest(_message.Message):
    __slots__ = ("key",)
    KEY_FIELD_NUMBER: _ClassVar[int]
    key: MemoryKey
    def __init__(self, key: _Optional[_Union[MemoryKey, _Mapping]] = ...) -> None: ...

class DeleteMemoryResponse(_message.Message):
    __slots__ = ("versions_deleted",)
    VERSIONS_DELETED_FIELD_NUMBER: _ClassVar[int]
    versions_deleted: int
    def __init__(self, versions_deleted: _Optional[int] = ...) -> None: ...

class HistoryRequest(_message.Message):
    __slots__ = ("key",)
    KEY_FIELD_NUMBER: _ClassVar[int]
    key: MemoryKey
    def __init__(self, key: _Optional[_Union[MemoryKey, _Mapping]] = ...) -> None: ...

class HistoryResponse(_message.Message):
    __slots__ = ("versions",)
    VERSIONS_FIELD_NUMBER: _ClassVar[int]
    versions: _containers.RepeatedCompositeFieldContainer[VersionInfo]
    def __init__(self, versions: _Optional[_Iterable[_Union[VersionInfo, _Mapping]]] = ...) -> None: ...

class DiffRequest(_message.Message):
    __slots__ = ("key", "from_version", "to_version")
    KEY_FIELD_NUMBER: _ClassVar[int]
    FROM_VERSION_FIELD_NUMBER: _ClassVar[int]
    TO_VERSION_FIELD_NUMBER: _ClassVar[int]
    key: MemoryKey
    from_version: int
    to_version: int
    def __init__(self, key: _Optional[_Union[MemoryKey, _Mapping]] = ..., from_version: _Optional[int] = ..., to_version: _Optional[int] = ...) -> None: ...

class DiffResponse(_message.Message):
    __slots__ = ("text", "json")
    TEXT_FIELD_NUMBER: _ClassVar[int]
    JSON_FIELD_NUMBER: _ClassVar[int]
    text: str
    json: str
    def __init__(self, text: _Optional[str] = ..., json: _Optional[str] = ...) -> None: ...

class RollbackRequest(_message.Message):
    __slots__ = ("key", "version", "author", "reason")
    KEY_FIELD_NUMBER: _ClassVar[int]
    VERSION_FIELD_NUMBER: _ClassVar[int]
    AUTHOR_FIELD_NUMBER: _ClassVar[int]
    REASON_FIELD_NUMBER: _ClassVar[int]
    key: MemoryKey
    version: int
    author: Author
    reason: str
    def __init__(self, key: _Optional[_Union[MemoryKey, _Mapping]] = ..., version: _Optional[int] = ..., author: _Optional[_Union[Author, str]] = ..., reason: _Optional[str] = ...) -> None: ...

class WatchRequest(_message.Message):
    __slots__ = ("key", "after_version")
    KEY_FIELD_NUMBER: _ClassVar[int]
    AFTER_VERSION_FIELD_NUMBER: _ClassVar[int]
    key: MemoryKey
    after_version: int
    def __init__(self, key: _Optional[_Union[MemoryKey, _Mapping]] = ..., after_version: _Optional[int] = ...) -> None: ...

class WatchEvent(_message.Message):
    __slots__ = ("version", "deleted")
    VERSION_FIELD_NUMBER: _ClassVar[int]
    DELETED_FIELD_NUMBER: _ClassVar[int]
    version: MemoryVersion
    deleted: MemoryKey
    def __init__(self, version: _Optional[_Union[MemoryVersion, _Mapping]] = ..., deleted: _Optional[_Union[MemoryKey, _Mapping]] = ...) -> None: ...

class FeedbackEntry(_message.Message):
    __slots__ = ("key", "day", "text", "author", "id", "created_at")
    KEY_FIELD_NUMBER: _ClassVar[int]
    DAY_FIELD_NUMBER: _ClassVar[int]
    TEXT_FIELD_NUMBER: _ClassVar[int]
    AUTHOR_FIELD_NUMBER: _ClassVar[int]
    ID_FIELD_NUMBER: _ClassVar[int]
    CREATED_AT_FIELD_NUMBER: _ClassVar[int]
    key: MemoryKey
    day: int
    text: str
    author: Author
    id: int
    created_at: _timestamp_pb2.Timestamp
    def __init__(self, key: _Optional[_Union[MemoryKey, _Mapping]] = ..., day: _Optional[int] = ..., text: _Optional[str] = ..., author: _Optional[_Union[Author, str]] = ..., id: _Optional[int] = ..., created_at: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ...) -> None: ...

class AddFeedbackRequest(_message.Message):
    __slots__ = ("key", "day", "text", "author")
    KEY_FIELD_NUMBER: _ClassVar[int]
    DAY_FIELD_NUMBER: _ClassVar[int]
    TEXT_FIELD_NUMBER: _ClassVar[int]
    AUTHOR_FIELD_NUMBER: _ClassVar[int]
    key: MemoryKey
    day: int
    text: str
    author: Author
    def __init__(self, key: _Optional[_Union[MemoryKey, _Mapping]] = ..., day: _Optional[int] = ..., text: _Optional[str] = ..., author: _Optional[_Union[Author, str]] = ...) -> None: ...

class ListFeedbackRequest(_message.Message):
    __slots__ = ("key", "day")
    KEY_FIELD_NUMBER: _ClassVar[int]
    DAY_FIELD_NUMBER: _ClassVar[int]
    key: MemoryKey
    day: int
    def __init__(self, key: _Optional[_Union[MemoryKey, _Mapping]] = ..., day: _Optional[int] = ...) -> None: ...

class ListFeedbackResponse(_message.Message):
    __slots__ = ("entries",)
    ENTRIES_FIELD_NUMBER: _ClassVar[int]
    entries: _containers.RepeatedCompositeFieldContainer[FeedbackEntry]
    def __init__(self, entries: _Optional[_Iterable[_Union[FeedbackEntry, _Mapping]]] = ...) -> None: ...
