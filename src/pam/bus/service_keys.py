"""Key expressions added by the service layer (robot_sim, camera), each with its contract.

They complement ``pam.bus.keys`` (which holds the wire topics of the design) with the two
light RPC/notification keys the simulated stack needs. Payloads of ``SIM_PICK_PLACE`` are
small JSON documents (no proto message exists for a scripted pick-and-place request yet;
the arm-level path is ``keys.ARM_COMMAND``).
"""

from __future__ import annotations

from dataclasses import dataclass

from google.protobuf.message import Message

from pam.v1 import decision_pb2


@dataclass(frozen=True)
class Queryable:
    """A Zenoh queryable (request/reply) and its contract."""

    pattern: str  # with {robot}
    request: str  # the JSON request document
    reply: str  # the JSON reply document
    server: str
    clients: str

    def key(self, robot: str) -> str:
        return self.pattern.format(robot=robot)


@dataclass(frozen=True)
class Notice:
    """A published notification (protobuf payload) and its contract."""

    pattern: str
    message: type[Message]
    publisher: str
    subscribers: str
    rate: str

    def key(self, robot: str) -> str:
        return self.pattern.format(robot=robot)


SIM_PICK_PLACE = Queryable(
    "pam/{robot}/sim/pick_place",
    request='{"task": "T1" | 0} or {"object": "cereal", "destination": "near_person"}'
    " (destination one of near_person, storage, trash, desk)",
    reply='{"accepted": true|false, "reason": "...", "t_s": <sim time>, "day": <day>}',
    server="robot_sim (DeskSim.perform / DeskSim.pick_place with the scripted arm)",
    clients="executor (until the arm-level ArmCommand path lands), tests, CLI",
)

SIM_EVENTS = Queryable(
    "pam/{robot}/sim/events",
    request="empty; query with consolidation=ConsolidationMode.NONE (all replies share the key)",
    reply="one pam.v1.SceneEvent (protobuf) per event perceived so far in the running day,"
    " oldest first; no reply between days",
    server="robot_sim",
    clients="camera recorder (catching up on the events it missed while it was down)",
)

CAMERA_DAY_RECORDED = Notice(
    "pam/{robot}/camera/day_recorded",
    decision_pb2.DayEnd,
    publisher="camera (after it finalised a day folder; recording_dir is set)",
    subscribers="reflector (to read the day the camera recorded), dashboard",
    rate="once a day, after robot_sim's keys.DAY_END",
)
