from google.protobuf.internal import containers as _containers
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class SimTime(_message.Message):
    __slots__ = ("day", "t_s")
    DAY_FIELD_NUMBER: _ClassVar[int]
    T_S_FIELD_NUMBER: _ClassVar[int]
    day: int
    t_s: float
    def __init__(self, day: _Optional[int] = ..., t_s: _Optional[float] = ...) -> None: ...

class ClockTick(_message.Message):
    __slots__ = ("now", "rate", "day_running", "lockstep", "seq", "waiting_for")
    NOW_FIELD_NUMBER: _ClassVar[int]
    RATE_FIELD_NUMBER: _ClassVar[int]
    DAY_RUNNING_FIELD_NUMBER: _ClassVar[int]
    LOCKSTEP_FIELD_NUMBER: _ClassVar[int]
    SEQ_FIELD_NUMBER: _ClassVar[int]
    WAITING_FOR_FIELD_NUMBER: _ClassVar[int]
    now: SimTime
    rate: float
    day_running: bool
    lockstep: bool
    seq: int
    waiting_for: _containers.RepeatedScalarFieldContainer[str]
    def __init__(self, now: _Optional[_Union[SimTime, _Mapping]] = ..., rate: _Optional[float] = ..., day_running: _Optional[bool] = ..., lockstep: _Optional[bool] = ..., seq: _Optional[int] = ..., waiting_for: _Optional[_Iterable[str]] = ...) -> None: ...

class LockstepAck(_message.Message):
    __slots__ = ("participant", "seq", "time")
    PARTICIPANT_FIELD_NUMBER: _ClassVar[int]
    SEQ_FIELD_NUMBER: _ClassVar[int]
    TIME_FIELD_NUMBER: _ClassVar[int]
    participant: str
    seq: int
    time: SimTime
    def __init__(self, participant: _Optional[str] = ..., seq: _Optional[int] = ..., time: _Optional[_Union[SimTime, _Mapping]] = ...) -> None: ...

class Vec3(_message.Message):
    __slots__ = ("x", "y", "z")
    X_FIELD_NUMBER: _ClassVar[int]
    Y_FIELD_NUMBER: _ClassVar[int]
    Z_FIELD_NUMBER: _ClassVar[int]
    x: float
    y: float
    z: float
    def __init__(self, x: _Optional[float] = ..., y: _Optional[float] = ..., z: _Optional[float] = ...) -> None: ...

class Quat(_message.Message):
    __slots__ = ("w", "x", "y", "z")
    W_FIELD_NUMBER: _ClassVar[int]
    X_FIELD_NUMBER: _ClassVar[int]
    Y_FIELD_NUMBER: _ClassVar[int]
    Z_FIELD_NUMBER: _ClassVar[int]
    w: float
    x: float
    y: float
    z: float
    def __init__(self, w: _Optional[float] = ..., x: _Optional[float] = ..., y: _Optional[float] = ..., z: _Optional[float] = ...) -> None: ...

class Pose(_message.Message):
    __slots__ = ("position", "orientation")
    POSITION_FIELD_NUMBER: _ClassVar[int]
    ORIENTATION_FIELD_NUMBER: _ClassVar[int]
    position: Vec3
    orientation: Quat
    def __init__(self, position: _Optional[_Union[Vec3, _Mapping]] = ..., orientation: _Optional[_Union[Quat, _Mapping]] = ...) -> None: ...
