from pam.v1 import common_pb2 as _common_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class ImageEncoding(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    IMAGE_ENCODING_UNSPECIFIED: _ClassVar[ImageEncoding]
    IMAGE_ENCODING_JPEG: _ClassVar[ImageEncoding]
    IMAGE_ENCODING_PNG: _ClassVar[ImageEncoding]
    IMAGE_ENCODING_RGB8: _ClassVar[ImageEncoding]

class ObjectPlace(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    OBJECT_PLACE_UNSPECIFIED: _ClassVar[ObjectPlace]
    OBJECT_PLACE_STORAGE: _ClassVar[ObjectPlace]
    OBJECT_PLACE_DESK: _ClassVar[ObjectPlace]
    OBJECT_PLACE_NEAR_PERSON: _ClassVar[ObjectPlace]
    OBJECT_PLACE_HAND: _ClassVar[ObjectPlace]
    OBJECT_PLACE_GRIPPER: _ClassVar[ObjectPlace]
    OBJECT_PLACE_TRASH: _ClassVar[ObjectPlace]
    OBJECT_PLACE_GONE: _ClassVar[ObjectPlace]
IMAGE_ENCODING_UNSPECIFIED: ImageEncoding
IMAGE_ENCODING_JPEG: ImageEncoding
IMAGE_ENCODING_PNG: ImageEncoding
IMAGE_ENCODING_RGB8: ImageEncoding
OBJECT_PLACE_UNSPECIFIED: ObjectPlace
OBJECT_PLACE_STORAGE: ObjectPlace
OBJECT_PLACE_DESK: ObjectPlace
OBJECT_PLACE_NEAR_PERSON: ObjectPlace
OBJECT_PLACE_HAND: ObjectPlace
OBJECT_PLACE_GRIPPER: ObjectPlace
OBJECT_PLACE_TRASH: ObjectPlace
OBJECT_PLACE_GONE: ObjectPlace

class Frame(_message.Message):
    __slots__ = ("time", "view", "width", "height", "encoding", "data", "seq")
    TIME_FIELD_NUMBER: _ClassVar[int]
    VIEW_FIELD_NUMBER: _ClassVar[int]
    WIDTH_FIELD_NUMBER: _ClassVar[int]
    HEIGHT_FIELD_NUMBER: _ClassVar[int]
    ENCODING_FIELD_NUMBER: _ClassVar[int]
    DATA_FIELD_NUMBER: _ClassVar[int]
    SEQ_FIELD_NUMBER: _ClassVar[int]
    time: _common_pb2.SimTime
    view: str
    width: int
    height: int
    encoding: ImageEncoding
    data: bytes
    seq: int
    def __init__(self, time: _Optional[_Union[_common_pb2.SimTime, _Mapping]] = ..., view: _Optional[str] = ..., width: _Optional[int] = ..., height: _Optional[int] = ..., encoding: _Optional[_Union[ImageEncoding, str]] = ..., data: _Optional[bytes] = ..., seq: _Optional[int] = ...) -> None: ...

class ObjectState(_message.Message):
    __slots__ = ("name", "place", "pose", "touched_by_person", "state")
    NAME_FIELD_NUMBER: _ClassVar[int]
    PLACE_FIELD_NUMBER: _ClassVar[int]
    POSE_FIELD_NUMBER: _ClassVar[int]
    TOUCHED_BY_PERSON_FIELD_NUMBER: _ClassVar[int]
    STATE_FIELD_NUMBER: _ClassVar[int]
    name: str
    place: ObjectPlace
    pose: _common_pb2.Pose
    touched_by_person: bool
    state: str
    def __init__(self, name: _Optional[str] = ..., place: _Optional[_Union[ObjectPlace, str]] = ..., pose: _Optional[_Union[_common_pb2.Pose, _Mapping]] = ..., touched_by_person: _Optional[bool] = ..., state: _Optional[str] = ...) -> None: ...

class PersonState(_message.Message):
    __slots__ = ("posture", "activity", "holding")
    POSTURE_FIELD_NUMBER: _ClassVar[int]
    ACTIVITY_FIELD_NUMBER: _ClassVar[int]
    HOLDING_FIELD_NUMBER: _ClassVar[int]
    posture: str
    activity: str
    holding: _containers.RepeatedScalarFieldContainer[str]
    def __init__(self, posture: _Optional[str] = ..., activity: _Optional[str] = ..., holding: _Optional[_Iterable[str]] = ...) -> None: ...

class SceneEvent(_message.Message):
    __slots__ = ("time", "caption", "kind", "actor", "objects")
    TIME_FIELD_NUMBER: _ClassVar[int]
    CAPTION_FIELD_NUMBER: _ClassVar[int]
    KIND_FIELD_NUMBER: _ClassVar[int]
    ACTOR_FIELD_NUMBER: _ClassVar[int]
    OBJECTS_FIELD_NUMBER: _ClassVar[int]
    time: _common_pb2.SimTime
    caption: str
    kind: str
    actor: str
    objects: _containers.RepeatedScalarFieldContainer[str]
    def __init__(self, time: _Optional[_Union[_common_pb2.SimTime, _Mapping]] = ..., caption: _Optional[str] = ..., kind: _Optional[str] = ..., actor: _Optional[str] = ..., objects: _Optional[_Iterable[str]] = ...) -> None: ...

class SceneState(_message.Message):
    __slots__ = ("time", "person", "objects")
    TIME_FIELD_NUMBER: _ClassVar[int]
    PERSON_FIELD_NUMBER: _ClassVar[int]
    OBJECTS_FIELD_NUMBER: _ClassVar[int]
    time: _common_pb2.SimTime
    person: PersonState
    objects: _containers.RepeatedCompositeFieldContainer[ObjectState]
    def __init__(self, time: _Optional[_Union[_common_pb2.SimTime, _Mapping]] = ..., person: _Optional[_Union[PersonState, _Mapping]] = ..., objects: _Optional[_Iterable[_Union[ObjectState, _Mapping]]] = ...) -> None: ...
