"""Perception values <-> pam.v1 messages (SceneEvent, SceneState), both ways; a Frame's
pixels."""

from __future__ import annotations

from typing import TYPE_CHECKING

from pam.perception.model import ObjectSeen, SceneEvent, SceneState
from pam.v1 import common_pb2, perception_pb2

if TYPE_CHECKING:
    import numpy as np

_TO_PB = {
    name.removeprefix("OBJECT_PLACE_").lower(): value
    for name, value in perception_pb2.ObjectPlace.items()
    if name != "OBJECT_PLACE_UNSPECIFIED"
}
_FROM_PB = {v: k for k, v in _TO_PB.items()}


def event_to_pb(event: SceneEvent, day: int) -> perception_pb2.SceneEvent:
    return perception_pb2.SceneEvent(
        time=common_pb2.SimTime(day=day, t_s=event.t),
        caption=event.caption,
        kind=event.kind,
        actor=event.actor,
        objects=list(event.objects),
    )


def event_from_pb(msg: perception_pb2.SceneEvent) -> SceneEvent:
    return SceneEvent(
        t=msg.time.t_s,
        caption=msg.caption,
        kind=msg.kind,
        actor=msg.actor,
        objects=tuple(msg.objects),
    )


def state_to_pb(state: SceneState, day: int) -> perception_pb2.SceneState:
    objects = []
    for o in state.objects:
        pose = None
        if o.position is not None:
            x, y, z = o.position
            pose = common_pb2.Pose(position=common_pb2.Vec3(x=x, y=y, z=z))
        objects.append(
            perception_pb2.ObjectState(
                name=o.name,
                place=_TO_PB.get(o.place, perception_pb2.OBJECT_PLACE_UNSPECIFIED),
                pose=pose,
                touched_by_person=o.touched,
                state=o.state,
            )
        )
    return perception_pb2.SceneState(
        time=common_pb2.SimTime(day=day, t_s=state.t),
        person=perception_pb2.PersonState(
            posture=state.posture, activity=state.activity, holding=list(state.holding)
        ),
        objects=objects,
    )


def state_from_pb(msg: perception_pb2.SceneState) -> SceneState:
    objects = []
    for o in msg.objects:
        pos = None
        if o.HasField("pose"):
            p = o.pose.position
            pos = (p.x, p.y, p.z)
        objects.append(
            ObjectSeen(
                name=o.name,
                place=_FROM_PB.get(o.place, "desk"),
                touched=o.touched_by_person,
                state=o.state,
                position=pos,
            )
        )
    return SceneState(
        t=msg.time.t_s,
        posture=msg.person.posture or "absent",
        holding=tuple(msg.person.holding),
        objects=tuple(objects),
        activity=msg.person.activity,
    )


def frame_bgr(frame: perception_pb2.Frame) -> np.ndarray:
    """A Frame's image as (H, W, 3) uint8 BGR, OpenCV's order (JPEG, PNG or raw RGB8);
    ValueError naming the view when it cannot be decoded."""
    import cv2  # the sim extra's; not needed by the rest of this module
    import numpy as np

    if frame.encoding == perception_pb2.IMAGE_ENCODING_RGB8:
        rgb = np.frombuffer(frame.data, np.uint8)
        if rgb.size != frame.width * frame.height * 3:
            raise ValueError(f"view {frame.view!r}: RGB8 payload of {rgb.size} bytes is not WxHx3")
        return cv2.cvtColor(rgb.reshape(frame.height, frame.width, 3), cv2.COLOR_RGB2BGR)
    image = cv2.imdecode(np.frombuffer(frame.data, np.uint8), cv2.IMREAD_COLOR)
    if image is None:
        raise ValueError(f"view {frame.view!r}: the frame is not a decodable image")
    return image
