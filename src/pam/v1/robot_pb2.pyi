from pam.v1 import common_pb2 as _common_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class RobotState(_message.Message):
    __slots__ = ("time", "q", "dq", "tau", "ee_pose", "gripper_width", "estop", "fault")
    TIME_FIELD_NUMBER: _ClassVar[int]
    Q_FIELD_NUMBER: _ClassVar[int]
    DQ_FIELD_NUMBER: _ClassVar[int]
    TAU_FIELD_NUMBER: _ClassVar[int]
    EE_POSE_FIELD_NUMBER: _ClassVar[int]
    GRIPPER_WIDTH_FIELD_NUMBER: _ClassVar[int]
    ESTOP_FIELD_NUMBER: _ClassVar[int]
    FAULT_FIELD_NUMBER: _ClassVar[int]
    time: _common_pb2.SimTime
    q: _containers.RepeatedScalarFieldContainer[float]
    dq: _containers.RepeatedScalarFieldContainer[float]
    tau: _containers.RepeatedScalarFieldContainer[float]
    ee_pose: _common_pb2.Pose
    gripper_width: float
    estop: bool
    fault: str
    def __init__(self, time: _Optional[_Union[_common_pb2.SimTime, _Mapping]] = ..., q: _Optional[_Iterable[float]] = ..., dq: _Optional[_Iterable[float]] = ..., tau: _Optional[_Iterable[float]] = ..., ee_pose: _Optional[_Union[_common_pb2.Pose, _Mapping]] = ..., gripper_width: _Optional[float] = ..., estop: _Optional[bool] = ..., fault: _Optional[str] = ...) -> None: ...

class ArmCommand(_message.Message):
    __slots__ = ("time", "ee_target", "joints", "gripper_width", "seq")
    TIME_FIELD_NUMBER: _ClassVar[int]
    EE_TARGET_FIELD_NUMBER: _ClassVar[int]
    JOINTS_FIELD_NUMBER: _ClassVar[int]
    GRIPPER_WIDTH_FIELD_NUMBER: _ClassVar[int]
    SEQ_FIELD_NUMBER: _ClassVar[int]
    time: _common_pb2.SimTime
    ee_target: _common_pb2.Pose
    joints: JointTarget
    gripper_width: float
    seq: int
    def __init__(self, time: _Optional[_Union[_common_pb2.SimTime, _Mapping]] = ..., ee_target: _Optional[_Union[_common_pb2.Pose, _Mapping]] = ..., joints: _Optional[_Union[JointTarget, _Mapping]] = ..., gripper_width: _Optional[float] = ..., seq: _Optional[int] = ...) -> None: ...

class JointTarget(_message.Message):
    __slots__ = ("q",)
    Q_FIELD_NUMBER: _ClassVar[int]
    q: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, q: _Optional[_Iterable[float]] = ...) -> None: ...

class EStop(_message.Message):
    __slots__ = ("engaged", "reason")
    ENGAGED_FIELD_NUMBER: _ClassVar[int]
    REASON_FIELD_NUMBER: _ClassVar[int]
    engaged: bool
    reason: str
    def __init__(self, engaged: _Optional[bool] = ..., reason: _Optional[str] = ...) -> None: ...

class ErrorRecovery(_message.Message):
    __slots__ = ("reason",)
    REASON_FIELD_NUMBER: _ClassVar[int]
    reason: str
    def __init__(self, reason: _Optional[str] = ...) -> None: ...
