"""The dashboard's recording read back with rerun's own reader: one continuous timeline over
days, memory versions at reflection times, every panel's entities, the FR3 posed from its
joints, and a change logged once."""

from __future__ import annotations

from collections import defaultdict
from datetime import UTC, datetime
from pathlib import Path

import cv2
import numpy as np
import pytest
import rerun as rr
import rerun.chunk as rc

from pam.dashboard import rrd
from pam.dashboard.blueprint import PANEL_ENTITIES, blueprint
from pam.dashboard.logger import DashboardLogger
from pam.dashboard.timeline import DAY_GAP_S
from pam.memory import codec
from pam.memory.store import MemoryKey, MemoryVersion, VersionInfo
from pam.robot import description as desc
from pam.sim import layout
from pam.v1 import common_pb2, decision_pb2, perception_pb2, robot_pb2

ROOT = Path(__file__).resolve().parents[2]
DAY_END_S = {1: 30.0, 2: 25.0, 3: 28.0}
CEREAL = "Pick up the cereal and place it next to the person."


def _t(day: int, t: float) -> common_pb2.SimTime:
    return common_pb2.SimTime(day=day, t_s=t)


def _jpeg(w: int, h: int, shade: int) -> bytes:
    img = np.full((h, w, 3), shade, np.uint8)
    img[:, w // 2 :] = 255 - shade
    return cv2.imencode(".jpg", img)[1].tobytes()


def _version(v: int, reason: str) -> MemoryVersion:
    fsm = codec.load(ROOT / "examples/memories/fsm_day1.yaml")
    return MemoryVersion(
        MemoryKey("alice", "fsm"), VersionInfo(v, "reflector", reason, datetime.now(UTC)), fsm
    )


def _rows(path: Path) -> dict[str, list[dict]]:
    """Every row of the recording by entity path, as {column: value} (static rows too)."""
    rows: dict[str, list[dict]] = defaultdict(list)
    for chunk in rc.RrdReader(path).stream():
        batch = chunk.to_record_batch().to_pylist()
        rows[chunk.entity_path].extend(batch)
    return rows


def _s(value) -> float:
    """A duration column read back (a timedelta) in seconds."""
    return value.total_seconds()


def _record(
    tmp_path: Path, codec_name: str = "av1", batcher: rr.ChunkBatcherConfig | None = None
) -> tuple[Path, DashboardLogger]:
    """Three days of messages as the bus carries them, with a reflection after each day."""
    out = tmp_path / "dash.rrd"
    rec = rr.RecordingStream("pam_dashboard", recording_id="test-recording", batcher_config=batcher)
    rec.save(out, default_blueprint=blueprint())
    log = DashboardLogger(rec, routine="scenario_a", codec=codec_name)
    log.memory_version(_version(1, "initial memory"))
    for day, end in DAY_END_S.items():
        for i in range(int(end)):
            t = float(i)
            log.frame(
                perception_pb2.Frame(
                    time=_t(day, t), view="back_pair", width=128, height=48,
                    encoding=perception_pb2.IMAGE_ENCODING_JPEG, data=_jpeg(128, 48, 8 * i % 250),
                )
            )  # fmt: skip
            if i % 5 == 0:
                log.frame(
                    perception_pb2.Frame(
                        time=_t(day, t), view="wrist", width=64, height=48,
                        encoding=perception_pb2.IMAGE_ENCODING_JPEG, data=_jpeg(64, 48, 3 * i),
                    )
                )  # fmt: skip
            acting = 10 <= i < 20
            log.decision(
                decision_pb2.Decision(
                    time=_t(day, t), observation="the person sat down", reasoning="cereal next",
                    task_index=0 if acting else -1, action=CEREAL if acting else "",
                    fsm_state="eating" if i >= 5 else "start", dispatched=i == 10,
                    veto="a task is running" if 10 < i < 20 else "",
                )
            )  # fmt: skip
            moving = 10 <= i < 16
            q = desc.Q_HOME + (0.05 * (i - 10) if moving else 0.0)
            log.arm(
                robot_pb2.RobotState(
                    time=_t(day, t), q=list(q), dq=[0.05 if moving else 0.0] * 7,
                    tau=[2.0 + (i if moving else 0)] * 7,
                    ee_pose=common_pb2.Pose(position=common_pb2.Vec3(x=0.02 * i, y=-0.05, z=1.2)),
                    gripper_width=0.0 if 13 <= i < 18 else 0.08, estop=i == 22,
                    fault="joint 4 limit" if i == 23 else "",
                )
            )  # fmt: skip
            log.scene_state(
                perception_pb2.SceneState(
                    time=_t(day, t),
                    person=perception_pb2.PersonState(
                        posture="seated" if i >= 3 else "absent", activity="eating"
                    ),
                    objects=[
                        perception_pb2.ObjectState(
                            name="bowl", place=perception_pb2.OBJECT_PLACE_DESK,
                            pose=common_pb2.Pose(position=common_pb2.Vec3(x=0.1, y=0.2, z=0.79)),
                        )
                    ],
                )
            )  # fmt: skip
            if i == 10:
                log.scene_event(
                    perception_pb2.SceneEvent(
                        time=_t(day, t), caption="Robot places the cereal", kind="robot_place"
                    )
                )
        log.day_end(decision_pb2.DayEnd(time=_t(day, end)))
        log.memory_version(_version(day + 1, f"reflection after day {day}"))
    rec.flush()
    rec.disconnect()
    return out, log


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> tuple[Path, dict[str, list[dict]], DashboardLogger]:
    out, log = _record(tmp_path_factory.mktemp("dash"))
    return out, _rows(out), log


def _day_start(day: int) -> float:
    return sum(DAY_END_S[d] + DAY_GAP_S for d in DAY_END_S if d < day)


def test_run_timeline_lays_the_days_end_to_end(recorded) -> None:
    _, rows, _ = recorded
    timed = [r for path in rows for r in rows[path] if r.get("run") is not None]
    assert timed
    for r in timed:
        # run = where the day starts + seconds of the day (up to the step plots' 1 ms).
        assert _s(r["run"]) == pytest.approx(_day_start(r["day"]) + _s(r["sim"]), abs=2e-3)
    for day in (1, 2):
        last = max(_s(r["run"]) for r in timed if r["day"] == day)
        first = min(_s(r["run"]) for r in timed if r["day"] == day + 1)
        assert last < first, (day, last, first)  # days never overlap on `run`
    starts = [r["TextLog:text"][0] for r in rows["/run/days"]]
    assert "day 2 starts (run 31 s)" in starts


def test_memory_versions_sit_at_reflection_times(recorded) -> None:
    _, rows, _ = recorded
    versions = {r["TextLog:text"][0]: r for r in rows["/memory/version"]}
    first = versions["alice/fsm@1 by reflector: initial memory"]
    assert _s(first["run"]) == 0.0
    for day, end in DAY_END_S.items():
        v = versions[f"alice/fsm@{day + 1} by reflector: reflection after day {day}"]
        assert (v["day"], _s(v["sim"])) == (day, end)
        assert _s(v["run"]) == pytest.approx(_day_start(day) + end)
    # The graph is logged again with each version, at the same time.
    graph_runs = {round(_s(r["run"]), 3) for r in rows["/memory/graph"]}
    assert {round(_day_start(d) + e, 3) for d, e in DAY_END_S.items()} <= graph_runs


def test_every_panel_has_its_entities(recorded) -> None:
    out, rows, _ = recorded
    assert len(rc.RrdReader(out).blueprints()) == 1
    missing = [p for p in PANEL_ENTITIES if f"/{p}" not in rows]
    assert not missing, missing
    for view in ("left_back", "right_back", "wrist"):
        samples = [r for r in rows[f"/camera/{view}"] if r.get("VideoStream:sample")]
        assert samples, view
    # The feed is split into its two views, one frame a second each: 83 s over three days.
    assert len([r for r in rows["/camera/left_back"] if r.get("run") is not None]) == 83


def test_the_graph_labels_transitions_and_marks_state_and_fired_rule(recorded) -> None:
    _, rows, _ = recorded
    labels = [x for r in rows["/memory/graph"] for x in (r["GraphNodes:labels"] or [])]
    ids = [x for r in rows["/memory/graph"] for x in (r["GraphNodes:node_ids"] or [])]
    assert "[eating]" in labels
    assert any(i.endswith(":fired") for i in ids)
    assert any(lbl.startswith("fired: Pick up the cereal") for lbl in labels)
    fsm = codec.load(ROOT / "examples/memories/fsm_day1.yaml")
    transitions = {f"{s.id}->{t.to}" for s in fsm.states for t in s.next}
    assert transitions and transitions <= set(ids)
    text = rows["/memory/text"][-1]["TextDocument:text"][0]
    assert text.startswith("## Now\n### State `eating`")


def test_a_change_is_logged_once(recorded) -> None:
    _, rows, _ = recorded
    tasks = [r["TextLog:text"][0] for r in rows["/tasks/dispatched"]]
    # Nine ticks of the same veto per day: one line each day, one dispatch each day.
    assert sum(t.startswith("vetoed T1") for t in tasks) == 3
    assert sum(t.startswith("dispatched T1") for t in tasks) == 3
    states = [
        r["StateChange:state"][0] for r in rows["/decisions/task"] if r.get("run") is not None
    ]
    assert states == ["NO_ACT"] + ["T1", "NO_ACT"] * 3
    # The decision text only when something in it changed (30 + 25 + 28 ticks in all).
    assert len(rows["/decisions"]) < 10 * 3
    person = [r for r in rows["/scene/person_state"]]
    assert [r["StateChange:state"] for r in person][:2] == [
        ["absent", "eating"],
        ["seated", "eating"],
    ]


def test_joint_plots_and_the_fr3_posed_by_forward_kinematics(recorded) -> None:
    _, rows, _ = recorded
    q = [r["Scalars:scalars"] for r in rows["/arm/joints/q"] if r.get("run") is not None]
    assert q[0] == pytest.approx(list(desc.Q_HOME))
    assert 1 < len(q) <= 3 * 8  # logged while the joints move, not every tick
    assert any(r.get("Asset3D:blob") for r in rows["/world/arm/fr3/panda_link3/geometry"])
    # At Q_HOME the hand flange sits TCP_OFFSET above the TCP's home point.
    hand = next(r for r in rows["/world/arm/fr3/panda_hand"] if r.get("run") is not None)
    x, y, z = hand["Transform3D:translation"][0]
    hx, hy, hz = layout.GRIPPER_HOME
    assert (x, y, z) == pytest.approx((hx, hy, hz + desc.TCP_OFFSET), abs=2e-3)
    widths = [
        r["Scalars:scalars"][0] for r in rows["/arm/gripper_width"] if r.get("run") is not None
    ]
    assert set(widths) == {0.0, 0.08}
    status = [r["StateChange:state"][0] for r in rows["/arm/status"] if r.get("run") is not None]
    assert status[:4] == ["ok", "e-stop", "fault", "ok"]
    faults = [r["TextLog:text"][0] for r in rows["/arm/fault"]]
    assert faults[:2] == ["fault: joint 4 limit", "fault cleared"]


def test_the_trail_starts_again_each_day(recorded) -> None:
    _, rows, _ = recorded
    trail = [r for r in rows["/world/arm/trail"] if r.get("run") is not None]
    for day in (2, 3):
        strips = [r for r in trail if r["day"] == day and r.get("LineStrips3D:strips")]
        first = min(strips, key=lambda r: _s(r["run"]))
        cleared = [r for r in trail if r["day"] == day and not r.get("LineStrips3D:strips")]
        assert cleared and _s(cleared[0]["run"]) <= _s(first["run"])
        # The day's first trail holds only that day's points (x = 0.02 * i from i = 0).
        assert len(first["LineStrips3D:strips"][0]) <= 2


def test_objects_are_their_shapes_in_their_colours(recorded) -> None:
    _, rows, _ = recorded
    bowl = rows["/world/objects/bowl"][0]
    assert bowl["Cylinders3D:radii"] == [pytest.approx(0.075)]
    color = bowl["Cylinders3D:colors"][0]
    assert color == (round(0.20 * 255) << 24) | (round(0.45 * 255) << 16) | (round(0.90 * 255) << 8) | 255  # fmt: skip
    assert len(rows["/world/objects/bowl"]) == 1  # it never moved
    for static in ("/world/desk", "/world/storage", "/world/trash", "/world/chair"):
        assert rows[static][0]["Boxes3D:half_sizes"]


def test_optimize_compacts_the_file_and_keeps_the_blueprint(tmp_path: Path) -> None:
    # Flushed at every log call: the many small chunks of a live recording, in a short test.
    out, _ = _record(tmp_path, codec_name="jpeg", batcher=rr.ChunkBatcherConfig.ALWAYS_TEST_ONLY())
    before = rrd.chunk_count(out)
    rows_before = sum(len(v) for v in _rows(out).values())
    assert rrd.optimize(out) is None
    after = rrd.chunk_count(out)
    assert after < before / 3, (before, after)
    assert sum(len(v) for v in _rows(out).values()) == rows_before
    assert len(rc.RrdReader(out).blueprints()) == 1


def test_a_day_with_truth_is_scored_when_it_ends(tmp_path: Path) -> None:
    from pam.sim.generate import generate_day
    from pam.sim.routine import load_routine

    generate_day(load_routine("scenario_a"), 1, 0, tmp_path)
    out = tmp_path / "score.rrd"
    rec = rr.RecordingStream("pam_dashboard", recording_id="test-score")
    rec.save(out)
    log = DashboardLogger(rec, routine="scenario_a", codec="jpeg")
    for i in range(40):
        log.decision(decision_pb2.Decision(time=_t(1, float(i)), task_index=-1))
    log.day_end(decision_pb2.DayEnd(time=_t(1, 40.0), recording_dir=str(tmp_path / "day_01")))
    rec.flush()
    rec.disconnect()
    assert log.scores[1]["decisions"] == 40
    rows = _rows(out)
    f1 = [r["Scalars:scalars"] for r in rows["/metrics/f1"] if r.get("run") is not None]
    assert f1 == [[pytest.approx(log.scores[1]["f1"])]]
    # the day's scores sit at its end on the run timeline (rows come in no fixed order)
    ends = [_s(r["run"]) for r in rows["/metrics/precision"] if r.get("run") is not None]
    assert ends == [40.0]


@pytest.mark.parametrize("codec_name", ["av1", "h264"])
def test_each_view_is_a_stream_that_decodes_and_starts_each_day_on_a_keyframe(
    tmp_path: Path, codec_name: str
) -> None:
    import av

    out, _ = _record(tmp_path, codec_name=codec_name)
    rows = _rows(out)
    codec = next(r["VideoStream:codec"] for r in rows["/camera/left_back"] if r.get("VideoStream:codec"))  # fmt: skip
    assert codec == [rr.VideoCodec.AV1.value if codec_name == "av1" else rr.VideoCodec.H264.value]
    samples = sorted(
        (r for r in rows["/camera/left_back"] if r.get("VideoStream:sample")),
        key=lambda r: _s(r["run"]),
    )
    decoder = av.CodecContext.create("libdav1d" if codec_name == "av1" else "h264", "r")
    frames = []
    for r in samples:
        frames += decoder.decode(av.Packet(bytes(r["VideoStream:sample"][0])))
    frames += decoder.decode(None)
    assert len(frames) == len(samples) == 83
    assert (frames[0].width, frames[0].height) == (64, 48)  # the left half of 128 x 48
    # The first frame of each day is a keyframe: a day seeks on its own.
    for day in DAY_END_S:
        first = next(i for i, r in enumerate(samples) if r["day"] == day)
        assert frames[first].key_frame, day
