"""The MuJoCo scene: composable, and renders show objects where the state says they are."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from PIL import Image

from pam.cli.main import main
from pam.day import load_day
from pam.sim.arm_scene import FR3_REACH, reach
from pam.sim.desk import DeskSim
from pam.sim.generate import RenderConfig, generate
from pam.sim.layout import GRIPPER_HOME, HIDDEN, ROBOT_MOUNT
from pam.sim.routine import Routine, load_routine
from pam.sim.scene import BACK_VIEWS, DeskScene, build_desk, build_spec

W, H = 160, 120


@pytest.fixture(scope="module")
def scene_a(routine_a: Routine):
    scene = DeskScene(routine_a.objects, W, H)
    yield scene
    scene.close()


def test_scene_has_the_mounts_cameras_and_free_objects(routine_a: Routine) -> None:
    spec = build_spec(routine_a.objects)
    # Composable: another module can attach to the robot mount before compiling.
    arm = spec.body("robot_mount").add_body(name="arm_base", pos=[0, 0, 0.05])
    arm.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.06, 0.05, 0])
    m = spec.compile()
    for name in ("robot_mount", "arm_base", "storage", "trash_can", "desk"):
        assert m.body(name).id >= 0
    assert m.site("robot_mount").id >= 0
    for cam in BACK_VIEWS:
        assert m.camera(cam).id >= 0
    for obj in routine_a.objects:
        joint = m.joint(obj.name)
        assert (
            joint.type[0] == mujoco.mjtJoint.mjJNT_FREE and m.body(joint.bodyid[0]).name == obj.name
        )


def test_the_desk_has_the_arm_and_its_wrist_camera(routine_a: Routine) -> None:
    spec, names = build_desk(routine_a.objects)
    m = spec.compile()
    assert m.camera(names.wrist_camera).id >= 0 and m.site(names.tcp_site).id >= 0
    # The arm's base sits on the mount and faces the person (+y).
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    base = d.body(names.base_body)
    assert np.allclose(base.xpos, ROBOT_MOUNT, atol=1e-6)
    assert np.allclose(base.xmat.reshape(3, 3)[:, 0], [0.0, 1.0, 0.0], atol=1e-6)


def test_every_place_is_within_the_arms_reach(routine_a: Routine, routine_b: Routine) -> None:
    for routine in (routine_a, routine_b):
        places = reach(DeskSim(routine, seed=0).world)
        assert set(places) == {"storage", "trash", "near_person"}
        assert all(d < FR3_REACH for d in places.values()), places


def _window(img: np.ndarray, u: float, v: float, r: int = 1) -> np.ndarray:
    x, y = int(round(u)), int(round(v))
    return img[max(0, y - r) : y + r + 1, max(0, x - r) : x + r + 1].reshape(-1, 3).astype(float)


def _visible_difference(
    scene: DeskScene, name: str, camera: str
) -> tuple[float, np.ndarray] | None:
    """How much the pixels at the object's projection change when it is removed, and their colour."""
    adr = scene._qadr[name]
    point = scene.data.qpos[adr : adr + 3].copy()
    u, v, depth = scene.project(tuple(point), camera)
    if depth <= 0 or not (2 <= u < W - 2 and 2 <= v < H - 2):
        return None
    with_obj = scene.render(camera)
    scene.data.qpos[adr : adr + 3] = HIDDEN
    mujoco.mj_kinematics(scene.model, scene.data)
    without = scene.render(camera)
    scene.data.qpos[adr : adr + 3] = point
    mujoco.mj_kinematics(scene.model, scene.data)
    a, b = _window(with_obj, u, v), _window(without, u, v)
    return float(np.abs(a - b).mean()), a.mean(axis=0)


def test_renders_show_objects_where_the_state_says(routine_a: Routine, scene_a: DeskScene) -> None:
    sim = DeskSim(routine_a, "day1", 0)
    checked = {}
    # Look at the scene at several moments; each object where the state puts it must show up.
    for t_check in (15.0, 45.0, 120.0, 200.0):
        while sim.time < t_check:
            sim.step()
        scene_a.update(sim.world)
        for name, rec in sim.world.objects.items():
            if rec.place in ("gone", "trash") or name == "laptop":
                continue
            spec = routine_a.object(name)
            expected = np.array(spec.color) * 255
            seen = [r for cam in BACK_VIEWS if (r := _visible_difference(scene_a, name, cam))]
            assert seen, f"{name} ({rec.place}) projects outside both views at t={t_check}"
            best = max(seen, key=lambda r: r[0])
            assert best[0] > 20, (
                f"{name} ({rec.place}) not visible at its projected pixel, t={t_check}"
            )
            # The pixel's colour is the object's colour (up to shading).
            colour = best[1]
            cos = float(
                np.dot(colour, expected)
                / (np.linalg.norm(colour) * np.linalg.norm(expected) + 1e-9)
            )
            assert cos > 0.9, f"{name}: colour {colour.round()} is not {expected.round()}"
            checked[(name, rec.place)] = True
    places = {p for _, p in checked}
    assert {"storage", "near_person", "desk"} <= places, checked


def test_person_is_rendered_only_when_present(routine_a: Routine, scene_a: DeskScene) -> None:
    sim = DeskSim(routine_a, "day1", 0)
    scene_a.update(sim.world)  # absent before the first step
    empty = scene_a.render("left_back")
    for _ in range(100):
        sim.step()
    scene_a.update(sim.world)
    present = scene_a.render("left_back")
    head = sim.world.layout.person(sim.world.person.posture, "idle", None).head
    u, v, _ = scene_a.project(head, "left_back")
    assert np.abs(_window(present, u, v) - _window(empty, u, v)).mean() > 20


def test_generate_with_frames(tmp_path, tiny_doc, write_routine) -> None:
    routine = load_routine(write_routine(tmp_path, tiny_doc))
    out = tmp_path / "out"
    generate(routine, 1, 0, out, render=RenderConfig(64, 48))
    generate(routine, 1, 0, tmp_path / "again", render=RenderConfig(64, 48))
    frames = sorted((out / "day_01" / "frames").rglob("*.jpg"))
    assert frames and all(
        f.read_bytes() == (tmp_path / "again" / f.relative_to(out)).read_bytes() for f in frames
    ), "same seed, same frames"
    day = load_day(out / "day_01")
    assert day.rendered and day.n_frames >= 10
    pair = Image.open(day.frame_path(0))
    assert pair.size == (128, 48)
    assert Image.open(day.frame_path(day.n_frames - 1, "right_back")).size == (64, 48)
    assert main(["sim", "view", str(out / "day_01"), "--video", str(tmp_path / "day.mp4")]) == 0
    assert (out / "day_01" / "contact_sheet.png").exists() and (
        tmp_path / "day.mp4"
    ).stat().st_size > 0
    (day.frame_path(3, "left_back")).unlink()
    with pytest.raises(Exception, match="left_back/000003.jpg: missing"):
        load_day(out / "day_01")


def test_a_frame_posed_as_the_one_before_is_the_bytes_a_new_render_gives(
    tmp_path, routine_b: Routine, monkeypatch
) -> None:
    """Frames whose scene did not change since the frame before are not rendered again; the
    day written is, byte for byte, the day rendered afresh at every frame."""
    from pam.sim.generate import FrameWriter, generate_day

    written: list[tuple[int, int]] = []  # (frames, renders) of each day
    close = FrameWriter.close

    def counted(self: FrameWriter) -> None:
        written.append((self.index, self.rendered))
        close(self)

    monkeypatch.setattr(FrameWriter, "close", counted)
    render = RenderConfig(64, 48)
    generate_day(routine_b, 1, 0, tmp_path / "reused", render=render)
    fresh = iter(range(10**9))  # a new key each frame: every frame rendered
    with monkeypatch.context() as m:
        m.setattr(DeskScene, "pose_key", lambda self: next(fresh).to_bytes(8, "little"))
        generate_day(routine_b, 1, 0, tmp_path / "fresh", render=render)
    (frames, reused), (again, rendered) = written
    assert frames == again == rendered > 100
    assert reused < frames // 3  # most frames of a desk day repeat the one before
    files = sorted(p.relative_to(tmp_path / "fresh") for p in (tmp_path / "fresh").rglob("*.*"))
    assert len(files) > 3 * frames
    for rel in files:
        assert (tmp_path / "reused" / rel).read_bytes() == (tmp_path / "fresh" / rel).read_bytes()


def test_rendered_days_show_the_arm_following_the_gripper(
    routine_a: Routine, scene_a: DeskScene
) -> None:
    sim = DeskSim(routine_a, "day1", 0)
    world = sim.world
    scene_a.update(world)
    assert np.allclose(scene_a.arm.tcp(), GRIPPER_HOME, atol=1e-3)  # home, exactly
    home = scene_a.render("left_back")
    # Above the cereal's shelf slot, as the scripted arm passes it.
    target = np.add(world.layout.resting("cereal", "storage"), (0.0, 0.0, 0.06))
    world.gripper = tuple(target)
    scene_a.update(world)
    assert np.linalg.norm(scene_a.arm.tcp() - target) < 0.005
    moved = scene_a.render("left_back")
    assert np.abs(moved.astype(float) - home).mean() > 1.0  # the arm is in the picture
    world.gripper = GRIPPER_HOME
    scene_a.update(world)
    assert np.allclose(scene_a.arm.tcp(), GRIPPER_HOME, atol=1e-3)
