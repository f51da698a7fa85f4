"""The dashboard end to end in-process: bus messages and a memory service's watch stream in,
an .rrd out, read back with rerun.chunk.RrdReader."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest
import rerun as rr
import rerun.chunk as rc

from pam.bus import keys
from pam.bus.session import ZenohConfig, publish
from pam.dashboard.blueprint import blueprint
from pam.dashboard.dashboard import Dashboard, MemorySource
from pam.memory import codec
from pam.memory.client import RemoteMemoryStore
from pam.memory.store import MemoryKey
from pam.v1 import common_pb2, decision_pb2, perception_pb2, robot_pb2
from tests.services.conftest import ep

pytestmark = pytest.mark.slow
ROBOT = "dash"
ROOT = Path(__file__).resolve().parents[2]


def _until(
    pred: Callable[[], bool], timeout: float, poke: Callable[[], None] | None = None
) -> bool:
    """Re-check ``pred`` (re-sending with ``poke`` until the first one lands) until it holds."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        if poke is not None:
            poke()
        time.sleep(0.05)
    return pred()


def _t(t: float) -> common_pb2.SimTime:
    return common_pb2.SimTime(day=1, t_s=t)


def test_dashboard_logs_every_panel(hub, tmp_path: Path) -> None:
    from pam_memory_service.process import ServiceProcess

    session, port = hub
    rrd = tmp_path / "dash.rrd"
    with ServiceProcess(tmp_path / "memory.db") as mem, RemoteMemoryStore(mem.address) as store:
        key = MemoryKey("alice", "fsm")
        fsm = codec.load(ROOT / "examples/memories/fsm_day1.yaml")
        store.create(key, fsm, author="import", reason="day 1")
        rec = rr.RecordingStream("pam_dashboard", recording_id="test-dash")
        rec.save(rrd, default_blueprint=blueprint())
        dash = Dashboard(
            rec, ZenohConfig(connect=(ep(port),)), ROBOT, MemorySource(mem.address, "alice")
        )
        stop = threading.Event()
        worker = threading.Thread(target=dash.run, args=(stop,))
        worker.start()
        try:
            counts = dash.logger.counts
            jpeg = (ROOT / "tests/services/data/pair.jpg").read_bytes()
            feed = perception_pb2.Frame(
                time=_t(1.0),
                view="back_pair",
                width=64,
                height=24,
                encoding=perception_pb2.IMAGE_ENCODING_JPEG,
                data=jpeg,
            )
            assert _until(
                lambda: counts.get("frame", 0) >= 1,
                20,
                lambda: publish(session, keys.CAMERA_FEED.key(ROBOT), feed),
            )
            publish(
                session,
                keys.SCENE_EVENTS.key(ROBOT),
                perception_pb2.SceneEvent(
                    time=_t(2.0),
                    caption="Robot places the cereal",
                    kind="robot_place",
                    actor="robot",
                ),
            )
            publish(
                session,
                keys.DECISION.key(ROBOT),
                decision_pb2.Decision(
                    time=_t(2.5),
                    observation="The person sat down with a bowl",
                    reasoning="cereal comes next",
                    task_index=0,
                    action="Pick up the cereal and place it next to the person.",
                    fsm_state="eating",
                    dispatched=True,
                ),
            )
            pose = common_pb2.Pose(position=common_pb2.Vec3(x=0.4, y=0.1, z=0.9))
            for i in range(3):
                publish(
                    session,
                    keys.ARM_STATE.key(ROBOT),
                    robot_pb2.RobotState(time=_t(3.0 + i), ee_pose=pose),
                )
            publish(
                session,
                keys.SCENE_STATE.key(ROBOT),
                perception_pb2.SceneState(
                    time=_t(3.0),
                    person=perception_pb2.PersonState(posture="seated", activity="eating"),
                    objects=[
                        perception_pb2.ObjectState(
                            name="bowl", place=perception_pb2.OBJECT_PLACE_DESK, pose=pose
                        )
                    ],
                ),
            )
            assert _until(
                lambda: (
                    counts.get("arm", 0) >= 3
                    and counts.get("decision")
                    and counts.get("event")
                    and counts.get("state")
                    and counts.get("memory")
                ),
                20,
            ), counts
            publish(session, keys.DAY_END.key(ROBOT), decision_pb2.DayEnd(time=_t(6.0)))
            assert _until(lambda: counts.get("day_end", 0) >= 1, 20), counts
            # A new version written while the dashboard follows the watch stream.
            store.update(key, fsm, expected_version=1, author="reflector", reason="day 2")
            assert _until(lambda: counts.get("memory", 0) >= 2, 20), counts
        finally:
            stop.set()
            worker.join(timeout=10)
        rec.flush()
        rec.disconnect()

    reader = rc.RrdReader(rrd)
    assert len(reader.blueprints()) == 1
    columns: dict[str, set[str]] = {}
    values: dict[str, list] = {}
    for chunk in reader.store().stream().collect().stream():
        batch = chunk.to_record_batch()
        columns.setdefault(chunk.entity_path, set()).update(batch.schema.names)
        for name in batch.schema.names:
            values.setdefault(f"{chunk.entity_path}:{name}", []).extend(
                batch.column(name).to_pylist()
            )
    # The back_pair feed, split into its two labelled views.
    for view in ("/camera/left_back", "/camera/right_back"):
        assert {"VideoStream:sample"} & columns[view] or {"EncodedImage:blob"} & columns[view]
    assert {"GraphNodes:node_ids", "GraphEdges:edges"} <= columns["/memory/graph"]
    assert any("TextLog:text" in c for p, c in columns.items() if p == "/decisions")
    assert "/tasks/dispatched" in columns and "/tasks/outcomes" in columns
    assert "Transform3D:translation" in columns["/world/arm/ee"]
    assert "Boxes3D:half_sizes" in columns["/world/objects/bowl"]
    labels = [x for row in values["/memory/graph:GraphNodes:labels"] for x in row]
    assert "[eating]" in labels  # the current state, highlighted
    texts = [x for row in values["/memory/version:TextLog:text"] for x in row]
    assert any("@2 by reflector" in t for t in texts), texts
    # The reflector's version is stamped at the end of the day it followed, not at 0 s.
    runs = values["/memory/version:run"]
    assert runs[texts.index(next(t for t in texts if "@2" in t))].total_seconds() == 6.0
    decision = [x for row in values["/decisions:TextLog:text"] for x in row][0]
    assert "reasoning: cereal comes next" in decision
