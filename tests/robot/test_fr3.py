"""The FR3 model composes into another spec and carries its hand, actuators and camera."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from pam.robot import description as desc
from pam.robot.fr3 import Fr3Names, attach_fr3, build_fr3_spec, set_home


def test_attach_at_body_mount_with_prefix():
    spec = mujoco.MjSpec()
    desk = spec.worldbody.add_body(name="robot_mount", pos=[1.0, 2.0, 0.7])
    desk.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.1, 0.01])
    names = attach_fr3(spec, mount="robot_mount", prefix="left/")
    model = spec.compile()
    data = mujoco.MjData(model)
    set_home(model, data, names)
    np.testing.assert_allclose(data.body(names.base_body).xpos, [1.0, 2.0, 0.7])
    assert model.nu == 8 and model.nv == 9
    assert model.camera(names.wrist_camera).id >= 0
    # Home: the hand points down and is open.
    np.testing.assert_allclose(
        data.site(names.tcp_site).xmat.reshape(3, 3)[:, 2], [0, 0, -1], atol=1e-9
    )
    width = sum(data.qpos[model.joint(j).qposadr[0]] for j in names.finger_joints)
    assert width == pytest.approx(desc.GRIPPER_MAX_WIDTH)


def test_two_arms_in_one_scene():
    spec = mujoco.MjSpec()
    spec.worldbody.add_site(name="a", pos=[0, 0, 0])
    spec.worldbody.add_site(name="b", pos=[0, 1, 0])
    attach_fr3(spec, mount="a", prefix="a/")
    attach_fr3(spec, mount="b", prefix="b/")
    assert spec.compile().nu == 16


def test_missing_mount_is_a_clear_error():
    with pytest.raises(KeyError, match="no site or body named 'nowhere'"):
        attach_fr3(mujoco.MjSpec(), mount="nowhere")


def test_gripper_closes_and_opens():
    spec = build_fr3_spec()
    spec.option.timestep = 0.002
    spec.option.gravity = [0, 0, 0]
    model = spec.compile()
    data = mujoco.MjData(model)
    set_home(model, data, Fr3Names(""))
    width = lambda: data.qpos[7] + data.qpos[8]  # noqa: E731
    data.ctrl[model.actuator("gripper").id] = 0.0
    for _ in range(500):
        mujoco.mj_step(model, data)
    assert width() < 0.002
    assert abs(data.qpos[7] - data.qpos[8]) < 1e-3  # coupled fingers
    data.ctrl[model.actuator("gripper").id] = 0.06
    for _ in range(500):
        mujoco.mj_step(model, data)
    assert width() == pytest.approx(0.06, abs=2e-3)


def test_wrist_camera_renders():
    spec = build_fr3_spec()
    spec.worldbody.add_light(pos=[0, 0, 2])
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    try:
        renderer = mujoco.Renderer(model, 48, 64)
    except Exception as exc:  # no OpenGL context on this machine (set MUJOCO_GL=egl)
        pytest.skip(f"no rendering context: {exc}")
    renderer.update_scene(data, camera="wrist_cam")
    image = renderer.render()
    renderer.close()
    assert image.shape == (48, 64, 3) and image.dtype == np.uint8
