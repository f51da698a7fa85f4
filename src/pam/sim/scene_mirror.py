"""``SceneMirror``: a :class:`pam.sim.scene.DeskScene` posed from the physical arm's desk.

With the physical arm (:class:`pam.sim.live_arm.LiveArm`) the FR3, its fingers and the
objects it moves have their pose in the arm's MuJoCo state, not in the world model: the
renders must show that state, not the kinematic arm solved after the world's gripper point.
The mirror copies, joint by joint (matched by name, once per day), the arm's seven joints,
the two fingers, every object's free joint and the laptop lids from the live desk into the
render scene; the mannequin and the objects the world says are gone stay as
:meth:`DeskScene.update` poses them (the live desk parks gone objects out of the scene). A
copy of a few dozen numbers and one ``mj_kinematics``: no physics, no solve.
"""

from __future__ import annotations

import mujoco
import numpy as np

from pam.sim.scene import DeskScene
from pam.sim.world import World

_JOINT = mujoco.mjtObj.mjOBJ_JOINT
# qpos width of each joint type (free, ball, slide, hinge)
_WIDTH = {
    mujoco.mjtJoint.mjJNT_FREE: 7,
    mujoco.mjtJoint.mjJNT_BALL: 4,
    mujoco.mjtJoint.mjJNT_SLIDE: 1,
    mujoco.mjtJoint.mjJNT_HINGE: 1,
}


class SceneMirror:
    """Poses ``scene`` from the state of ``source`` (the live desk's model) on each
    :meth:`apply`; build one per (scene, live desk) pair."""

    def __init__(self, scene: DeskScene, source: mujoco.MjModel) -> None:
        self.scene = scene
        self.source = source
        self._objects = {o.name for o in scene.objects}
        dst_idx: list[int] = []
        src_idx: list[int] = []
        self._object_idx: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for name in self._joint_names():
            dst, src = self._slices(name)
            if name in self._objects:  # an object's free joint: copied unless gone
                self._object_idx[name] = (dst, src)
            else:
                dst_idx += dst.tolist()
                src_idx += src.tolist()
        self._dst = np.array(dst_idx, dtype=int)
        self._src = np.array(src_idx, dtype=int)

    def _joint_names(self) -> list[str]:
        """The scene's joints that the live desk has too: the arm, the fingers, the objects'
        free joints and the lid hinges (the mannequin is mocap: no joints)."""
        m = self.scene.model
        names = [m.joint(j).name for j in range(m.njnt)]
        return [n for n in names if n and mujoco.mj_name2id(self.source, _JOINT, n) >= 0]

    def _slices(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        dst_j, src_j = self.scene.model.joint(name), self.source.joint(name)
        if int(dst_j.type[0]) != int(src_j.type[0]):
            raise ValueError(f"joint {name!r} differs in type between the scene and the arm's desk")
        width = _WIDTH[mujoco.mjtJoint(int(dst_j.type[0]))]
        d0, s0 = int(dst_j.qposadr[0]), int(src_j.qposadr[0])
        return np.arange(d0, d0 + width), np.arange(s0, s0 + width)

    def apply(self, world: World, data: mujoco.MjData) -> None:
        """Pose the scene as ``world`` says (the mannequin, gone objects hidden), then the arm,
        the fingers, the lids and every object in the scene as ``data`` (the live desk's
        state) has them; kinematics and camera poses recomputed, ready to render."""
        scene = self.scene
        scene.update(world, arm=False)
        q = scene.data.qpos
        q[self._dst] = data.qpos[self._src]
        for name, (dst, src) in self._object_idx.items():
            if world.place_of(name) != "gone":
                q[dst] = data.qpos[src]
        mujoco.mj_kinematics(scene.model, scene.data)
        mujoco.mj_camlight(scene.model, scene.data)
