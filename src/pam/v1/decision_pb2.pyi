from pam.v1 import common_pb2 as _common_pb2
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class Decision(_message.Message):
    __slots__ = ("time", "observation", "reasoning", "task_index", "action", "error", "fsm_state", "memory_version", "dispatched", "veto", "dropped_ticks", "decided_at_s", "model_calls", "prompt_tokens", "completion_tokens")
    TIME_FIELD_NUMBER: _ClassVar[int]
    OBSERVATION_FIELD_NUMBER: _ClassVar[int]
    REASONING_FIELD_NUMBER: _ClassVar[int]
    TASK_INDEX_FIELD_NUMBER: _ClassVar[int]
    ACTION_FIELD_NUMBER: _ClassVar[int]
    ERROR_FIELD_NUMBER: _ClassVar[int]
    FSM_STATE_FIELD_NUMBER: _ClassVar[int]
    MEMORY_VERSION_FIELD_NUMBER: _ClassVar[int]
    DISPATCHED_FIELD_NUMBER: _ClassVar[int]
    VETO_FIELD_NUMBER: _ClassVar[int]
    DROPPED_TICKS_FIELD_NUMBER: _ClassVar[int]
    DECIDED_AT_S_FIELD_NUMBER: _ClassVar[int]
    MODEL_CALLS_FIELD_NUMBER: _ClassVar[int]
    PROMPT_TOKENS_FIELD_NUMBER: _ClassVar[int]
    COMPLETION_TOKENS_FIELD_NUMBER: _ClassVar[int]
    time: _common_pb2.SimTime
    observation: str
    reasoning: str
    task_index: int
    action: str
    error: str
    fsm_state: str
    memory_version: str
    dispatched: bool
    veto: str
    dropped_ticks: int
    decided_at_s: float
    model_calls: int
    prompt_tokens: int
    completion_tokens: int
    def __init__(self, time: _Optional[_Union[_common_pb2.SimTime, _Mapping]] = ..., observation: _Optional[str] = ..., reasoning: _Optional[str] = ..., task_index: _Optional[int] = ..., action: _Optional[str] = ..., error: _Optional[str] = ..., fsm_state: _Optional[str] = ..., memory_version: _Optional[str] = ..., dispatched: _Optional[bool] = ..., veto: _Optional[str] = ..., dropped_ticks: _Optional[int] = ..., decided_at_s: _Optional[float] = ..., model_calls: _Optional[int] = ..., prompt_tokens: _Optional[int] = ..., completion_tokens: _Optional[int] = ...) -> None: ...

class DayEnd(_message.Message):
    __slots__ = ("time", "recording_dir", "feedback")
    TIME_FIELD_NUMBER: _ClassVar[int]
    RECORDING_DIR_FIELD_NUMBER: _ClassVar[int]
    FEEDBACK_FIELD_NUMBER: _ClassVar[int]
    time: _common_pb2.SimTime
    recording_dir: str
    feedback: str
    def __init__(self, time: _Optional[_Union[_common_pb2.SimTime, _Mapping]] = ..., recording_dir: _Optional[str] = ..., feedback: _Optional[str] = ...) -> None: ...
