"""The physical FR3 beside a DeskSim day: one world for the person and the arm."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pam.robot.description import Q_HOME
from pam.robot.skill import WithdrawSkill
from pam.sim.arm_scene import build_arm_desk, grasp_site
from pam.sim.desk import DeskSim
from pam.sim.live_arm import LiveArm
from pam.sim.routine import Routine


def _play(sim: DeskSim, arm: LiveArm, until: float, drive=None) -> None:
    arm.after_period = drive
    while sim.time < until and not sim.done:
        sim.step()  # the person, then the arm's physics (DeskSim's arm slot), then the tracker


@pytest.fixture
def day(routine_a: Routine) -> tuple[DeskSim, LiveArm]:
    sim = DeskSim(routine_a, seed=0, day=1)
    sim.step()
    return sim, LiveArm(sim)


def test_objects_follow_the_person_and_the_idle_arm_costs_no_physics(day) -> None:
    sim, arm = day
    q0 = arm.controller.state().q
    _play(sim, arm, 9.0)
    # The person came in with the bowl and put it down: MuJoCo has it where DeskSim says.
    assert sim.world.place_of("bowl") == "near_person"
    assert arm.view.place_of("bowl") == "near_person"
    assert (
        np.linalg.norm(arm.desk.body_position("bowl")[:2] - sim.world.position("bowl")[:2]) < 0.01
    )
    # Nothing commanded: the arm held still and most periods skipped their physics.
    assert np.abs(arm.controller.state().q - q0).max() < 1e-3
    assert arm.stats.periods_skipped > 3 * arm.stats.periods_run
    held = next(iter(sim.world.person.holding), None)
    if held is not None:  # an object in the person's hand rides on it
        assert np.linalg.norm(arm.desk.body_position(held) - sim.world.position(held)) < 1e-6


def test_the_arm_carries_t1_and_desksim_records_the_robots_pick_and_place(day) -> None:
    sim, arm = day
    _play(sim, arm, 9.5)  # T1 (cereal next to the person) is appropriate from 9.3 s
    assert sim.world.place_of("cereal") == "storage"
    skill = arm.skill("cereal", "next to the person")

    def drive() -> None:
        if skill.outcome is None:
            arm.act(skill)

    _play(sim, arm, 45.0, drive)
    picks = [e for e in sim.true_events if e.actor == "robot"]
    assert [e.kind for e in picks] == ["robot_pick", "robot_place"]
    record = next(a for a in sim.actions if a.actor == "robot")
    assert (record.kind, record.objects, record.result) == ("pick_place", ("cereal",), "done")
    assert record.destination == "near_person"
    assert record.t_start == pytest.approx(picks[0].t) and record.t_end == pytest.approx(picks[1].t)
    # The person was waiting for the cereal while the robot held it, then took it.
    waits = [a for a in sim.actions if a.kind == "wait" and "cereal" in a.objects]
    assert waits and waits[0].t_end >= record.t_end - 1e-6
    assert not arm.stats.person_contacts


def test_the_grasp_site_model_is_the_built_site(routine_a: Routine) -> None:
    sim = DeskSim(routine_a, seed=0, day=1)
    desk = build_arm_desk(sim.world, crumple_wipes=True)
    for name in desk.present:
        spec = sim.world.specs[name]
        if spec.shape == "laptop":
            continue
        pos, yaw, frame = grasp_site(spec, crumpled="wipe" in name)
        body = desk.data.body(name)
        rot = Rotation.from_quat(np.roll(body.xquat, -1))
        expect = body.xpos + rot.apply(pos)
        assert np.allclose(desk.grasp_pose(name)[:3], expect, atol=1e-9), name
        assert frame.half_extents == desk.grasps[name].half_extents, name
        site_yaw = (rot * Rotation.from_euler("z", yaw)).as_euler("xyz")[2]
        got = Rotation.from_quat(np.roll(desk.grasp_pose(name)[3:], -1)).as_euler("xyz")[2]
        assert np.isclose(np.cos(site_yaw - got), 1.0), name


def test_a_grasp_held_still_for_30_s_does_not_creep(day) -> None:
    """A grasp the arm holds in the air (as after the watchdog's hold) stays where the
    fingers closed on it: at MuJoCo's default impratio the cereal slid 3.7 cm in 2 s."""
    sim, arm = day
    _play(sim, arm, 9.5)
    skill = arm.skill("cereal", "next to the person")
    arm.after_period = lambda: arm.act(skill) if skill.outcome is None else None
    while sim.hand.holding != "cereal" and sim.time < 40.0:
        sim.step()
    _play(sim, arm, sim.time + 1.0, arm.after_period)  # lifted; then no more targets
    assert sim.hand.holding == "cereal" and arm.controller.gripping
    tcp = arm.data.site(arm.desk.arm.tcp_site)
    offset0 = arm.desk.body_position("cereal") - tcp.xpos
    _play(sim, arm, sim.time + 30.0)
    assert sim.hand.holding == "cereal"
    offset = arm.desk.body_position("cereal") - tcp.xpos
    assert np.linalg.norm(offset - offset0) < 0.01


def _until(sim: DeskSim, done, limit: float) -> None:
    t0 = sim.time
    while not done() and sim.time < t0 + limit and not sim.done:
        sim.step()


@pytest.mark.slow
def test_after_an_interrupted_task_the_withdraw_lets_the_next_one_reach_its_object(
    routine_a: Routine,
) -> None:
    """As on a live day 5: the wet wipe's task fires before the person uses the wipe, the
    person takes it mid-approach and the arm stops there. Planned from that posture, the
    next task's descent to the wipe was blocked by link 5 on the laptop; from the home
    posture (WithdrawSkill) it succeeds."""
    sim = DeskSim(routine_a, seed=0, day=5)
    sim.step()
    arm = LiveArm(sim)
    _until(sim, lambda: sim.person.current and sim.person.current.step.id == "type_more", 400)
    _until(sim, lambda: sim.time >= sim.person.current.end_tick / 10 - 4.0, 100)
    first = arm.skill("wet_wipe", "in the trash can")
    arm.after_period = lambda: arm.act(first)
    _until(sim, lambda: sim.world.is_touched("wet_wipe"), 20)
    arm.controller.hold()  # the executor holds: the person took it
    q_stopped = arm.controller.state().q
    assert abs(q_stopped[2]) > 0.8  # the elbow twisted (joint 3) on the way
    withdraw = WithdrawSkill()
    arm.after_period = lambda: arm.act(withdraw) if withdraw.outcome is None else None
    _until(sim, lambda: withdraw.outcome is not None, 10)
    assert withdraw.outcome is not None and withdraw.outcome.success
    assert np.abs(arm.controller.state().q - Q_HOME).max() < 0.1
    arm.after_period = None
    left = ("desk", "near_person")
    _until(sim, lambda: sim.world.objects["wet_wipe"].state == "used"
           and sim.world.place_of("wet_wipe") in left, 60)  # fmt: skip
    retry = arm.skill("wet_wipe", "in the trash can")
    arm.after_period = lambda: arm.act(retry) if retry.outcome is None else None
    _until(sim, lambda: retry.outcome is not None, 40)
    assert retry.outcome is not None and retry.outcome.success, retry.outcome
    assert sim.world.place_of("wet_wipe") == "trash"


def test_the_day_ends_after_the_arm_is_done_not_while_it_is_commanded(day) -> None:
    sim, arm = day
    _until(sim, lambda: sim.person.current and sim.person.current.step.id == "leave", 400)
    arm.after_period = arm.mark_active  # as robot_sim does for each ArmCommand
    _until(sim, lambda: sim.person.done, 10.0)
    _until(sim, lambda: False, 5.0)
    assert sim.person.done and not sim.done  # a task still streaming targets: the day waits
    arm.after_period = None
    t_quiet = sim.time
    _until(sim, lambda: False, 5.0)
    assert sim.done and sim.time < t_quiet + 2.0
