"""Every Zenoh key expression of the system, in one place, each with its contract.

Keys are hierarchical under ``pam/<robot>/`` so that several robots (or a simulated and
a real one) can share a router. Payloads are serialised protobuf messages of
``proto/pam/v1``; the Zenoh encoding carries the message name as its schema
(``application/protobuf;pam.v1.Frame``), so a subscriber can check what it got.
"""

from __future__ import annotations

from dataclasses import dataclass

from google.protobuf.message import Message

from pam.v1 import common_pb2, decision_pb2, perception_pb2, robot_pb2


@dataclass(frozen=True)
class Topic:
    """One key expression and its contract."""

    pattern: str  # with {robot} and, where present, {view} / {service}
    message: type[Message]
    publisher: str
    subscribers: str
    rate: str

    def key(self, robot: str, **parts: str) -> str:
        return self.pattern.format(robot=robot, **parts)


CAMERA_RAW = Topic(
    "pam/{robot}/camera/{view}/raw",
    perception_pb2.Frame,
    publisher="robot_sim (--render) or camera (a day replay or a local camera source)",
    subscribers="camera (left_back and right_back only: the feed pairs and records those), "
    "dashboard, executor (LeRobot policy views)",
    rate="robot_sim: --render-fps per view (left_back, right_back, and 'wrist', the FR3's "
    "wrist camera, unless --no-wrist), stamped seq / fps of the day; a source: its own rate",
)
CAMERA_FEED = Topic(
    "pam/{robot}/camera/feed",
    perception_pb2.Frame,
    publisher="camera",
    subscribers="predictor, dashboard",
    rate="1 fps; view 'back_pair' (left_back | right_back side by side), JPEG",
)
SCENE_EVENTS = Topic(
    "pam/{robot}/scene/events",
    perception_pb2.SceneEvent,
    publisher="robot_sim (or a perception module)",
    subscribers="predictor (embedded backend), camera recorder, dashboard",
    rate="as events happen",
)
SCENE_STATE = Topic(
    "pam/{robot}/scene/state",
    perception_pb2.SceneState,
    publisher="robot_sim (or a perception module)",
    subscribers="predictor (safety rules), executor (refusals), dashboard",
    rate="10 Hz",
)
ARM_STATE = Topic(
    "pam/{robot}/arm/state",
    robot_pb2.RobotState,
    publisher="robot_sim (or the real arm's bridge)",
    subscribers="executor, dashboard",
    rate="20 Hz",
)
ARM_COMMAND = Topic(
    "pam/{robot}/arm/command",
    robot_pb2.ArmCommand,
    publisher="executor",
    subscribers="robot_sim (or the real arm's bridge)",
    rate="20 Hz while a task runs",
)
ARM_ESTOP = Topic(
    "pam/{robot}/arm/estop",
    robot_pb2.EStop,
    publisher="anyone (dashboard, CLI, executor)",
    subscribers="robot_sim (or the real arm's bridge)",
    rate="on demand",
)
ARM_RECOVER = Topic(
    "pam/{robot}/arm/recover",
    robot_pb2.ErrorRecovery,
    publisher="executor (before a task, when a reflex is latched), CLI",
    subscribers="robot_sim (or the real arm's bridge)",
    rate="on demand",
)
DECISION = Topic(
    "pam/{robot}/predictor/decision",
    decision_pb2.Decision,
    publisher="predictor",
    subscribers="dashboard, evaluation log, reflector",
    rate="1 Hz",
)
DAY_END = Topic(
    "pam/{robot}/day/end",
    decision_pb2.DayEnd,
    publisher="robot_sim, camera, or a schedule",
    subscribers="reflector",
    rate="once a day",
)
CLOCK = Topic(
    "pam/{robot}/clock",
    common_pb2.ClockTick,
    publisher="whoever owns time (robot_sim for simulated days, camera for wall time)",
    subscribers="every service",
    rate="10 Hz of wall time; in lockstep once per simulation tick, after every ack",
)
LOCKSTEP_ACK = Topic(
    "pam/{robot}/lockstep/{participant}",
    common_pb2.LockstepAck,
    publisher="each lockstep participant (camera, predictor, executor), on its own key; the"
    " same key is its liveliness token (it takes part while the token lives)",
    subscribers="robot_sim (waits for every live participant), downstream participants",
    rate="once per lockstep tick",
)

ALL_TOPICS: tuple[Topic, ...] = (
    CAMERA_RAW,
    CAMERA_FEED,
    SCENE_EVENTS,
    SCENE_STATE,
    ARM_STATE,
    ARM_COMMAND,
    ARM_ESTOP,
    ARM_RECOVER,
    DECISION,
    DAY_END,
    CLOCK,
    LOCKSTEP_ACK,
)


# The service layer's request/reply and notification keys (robot_sim, camera). Payloads of
# ``SIM_PICK_PLACE`` are small JSON documents (no proto message exists for a scripted
# pick-and-place request yet; the arm-level path is ``ARM_COMMAND``).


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
    rate="once a day, after robot_sim's DAY_END",
)

CAMERA_RECORDING = Queryable(
    "pam/{robot}/camera/recording",
    request="empty; query <key>/day_NN/** with consolidation=ConsolidationMode.NONE",
    reply="<key>/day_NN/.manifest.json (JSON: path, size, sha256 of every file), then one"
    " reply per file of that finished day folder, keyed <key>/day_NN/<path>, raw bytes",
    server="camera (with --record-dir; pam.day.transfer.RecordingServer)",
    clients="reflector (a recording_dir that is not on its host: pam.day.transfer.fetch_day)",
)


def health_key(robot: str, service: str) -> str:
    """The liveliness token a running service declares: pam/<robot>/health/<service>."""
    return f"pam/{robot}/health/{service}"


def health_pattern(robot: str) -> str:
    return f"pam/{robot}/health/*"


def lockstep_key(robot: str, participant: str) -> str:
    """A lockstep participant's liveliness token and ack key: pam/<robot>/lockstep/<name>."""
    return LOCKSTEP_ACK.key(robot, participant=participant)


def lockstep_pattern(robot: str) -> str:
    return LOCKSTEP_ACK.key(robot, participant="*")


def encoding_of(message: type[Message]) -> str:
    """The Zenoh encoding string for a protobuf message type."""
    return f"application/protobuf;{message.DESCRIPTOR.full_name}"
