"""The executor's view of robot_sim's scene holds together while scene states arrive.

Measured in a five-day live run: a task crashed with ``KeyError: 'laptop'`` because the
observation listed the objects of one scene state and read their poses from the next one,
which no longer had the laptop. ``poses()`` now reads one snapshot.
"""

from __future__ import annotations

import numpy as np

from pam.executor import bus_arm
from pam.executor.bus_arm import BusDeskWorld
from pam.robot.skill import SkillConfig
from pam.sim.routine import load_routine
from pam.v1 import common_pb2, perception_pb2


def _object(name: str, xyz, place=perception_pb2.OBJECT_PLACE_DESK) -> perception_pb2.ObjectState:
    x, y, z = (float(v) for v in xyz)
    pose = common_pb2.Pose(
        position=common_pb2.Vec3(x=x, y=y, z=z), orientation=common_pb2.Quat(w=1.0)
    )
    return perception_pb2.ObjectState(name=name, place=place, pose=pose)


def _scene(t: float, names: list[str], *extra) -> perception_pb2.SceneState:
    objects = [_object(n, (0.3 + 0.1 * i, 0.1, 0.8)) for i, n in enumerate(names)]
    return perception_pb2.SceneState(
        time=common_pb2.SimTime(day=1, t_s=t), objects=[*objects, *extra]
    )


def test_poses_come_from_one_scene_state_even_when_the_next_arrives_meanwhile(
    hub, monkeypatch
) -> None:
    session, _ = hub
    world = BusDeskWorld(session, "snap", load_routine("scenario_a"))
    site = bus_arm.grasp_site
    arrived = []

    def next_state_arrives(spec, *args):  # the subscriber's thread, in the middle
        if not arrived:
            arrived.append(spec.name)
            world._on_state(_scene(1.1, ["bowl"]))  # the laptop has left the scene
        return site(spec, *args)

    try:
        world._on_state(_scene(1.0, ["bowl", "laptop"]))
        monkeypatch.setattr(bus_arm, "grasp_site", next_state_arrives)
        poses = world.poses()
        assert arrived == ["bowl"] and set(poses) == {"bowl", "laptop"}  # the first, whole
        assert set(world.poses()) == {"bowl"}  # and the next one after it
    finally:
        world.close()


def test_a_place_next_to_the_person_keeps_clear_of_their_hands(hub) -> None:
    """Measured: the arm lowered the milk 8 cm from the cereal the person held while
    putting it back, and touched their forearm. The spot chosen avoids the hands seen (and
    the skill waits while one is near its spot, tests/robot/test_motion_profile.py)."""
    session, _ = hub
    world = BusDeskWorld(session, "hands", load_routine("scenario_a"))
    try:
        world._on_state(_scene(1.0, [], _object("milk", (-0.5, -0.5, 0.95))))
        free = world.destination("next to the person", "milk")
        assert free is not None and world.person_hands() == []
        spot = np.array(free.centre[:2])
        held = _object("cereal", (*spot, 0.95), perception_pb2.OBJECT_PLACE_HAND)
        world._on_state(_scene(2.0, [], _object("milk", (-0.5, -0.5, 0.95)), held))
        (hand,) = world.person_hands()
        assert np.allclose(hand[:2], spot)
        moved = world.destination("next to the person", "milk")
        assert moved is not None
        assert np.linalg.norm(np.array(moved.centre[:2]) - spot) >= SkillConfig().person_clearance
    finally:
        world.close()
